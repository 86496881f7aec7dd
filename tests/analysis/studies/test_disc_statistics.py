"""The disc-run estimators of analysis.studies.disc_statistics on runs whose law is
known: Markov chain trajectories (reduced.chain.gillespie) dressed as disc-run results."""

import numpy as np
import pandas as pd

from analysis.studies.disc_statistics import disc_increment_ratio, eps_statistics
from reduced.chain import exact, gillespie
from reduced.theory.models import SimplifiedFlux


def _as_disc_run(t, eps, events, N, t_warmup):
    """A disc task's result for a chain trajectory: its jumps split between the sides
    (the estimator reads their sum) over the measured time."""
    T = t[-1] - t_warmup
    half = events / 2.0
    cr = pd.DataFrame({"side": ["left", "right", "both"], "N_side": [N // 2] * 3,
                       "crossings": [half, half, events], "time": [T, T, 2 * T]})
    return {"t": t, "eps": eps, "t_warmup": t_warmup, "N": N, "crossings": cr}


def test_increment_ratio_of_markov_runs_is_the_exact_chains():
    """For Markov jumps the measured R(dt) (reduced.core.estimators.increment_ratio) equals the chain's exact R(dt)
    (reduced.chain.exact.increment_variance_ratio) within 3 SE at every lag (fixed seed)."""
    m = SimplifiedFlux(60, 3.0)
    dt, t_end = 0.002, 40.0
    run = gillespie.simulate(m, t_end, dt, n_replicas=8, rng=5, progress=False)
    # the jumps after the "warm-up" (the first half): half the run's, as the chain starts
    # at its symmetric state and mu < 4 keeps it there (stationary from the start)
    runs = [_as_disc_run(run.t, run.eps[i], run.events[i] / 2, m.N, t_end / 2) for i in range(8)]
    lags = (1, 4, 16, 64)
    R, se = disc_increment_ratio(runs, lags)
    ref = exact.increment_variance_ratio(m, dt * np.asarray(lags, float))
    assert np.all(se > 0)
    assert np.all(np.abs(R - ref) < 3 * se), (R, ref, se)
    assert ref[-1] < 0.9  # the lags reach where the drift pulls increments back


def test_binder_cumulant_and_its_jackknife_error_on_runs_of_a_known_chain():
    """At mu = 4 the chain's eps is far from Gaussian (U = 0.348): over 80 independent
    pairs of runs the pooled Binder cumulant is unbiased against the exact one and its
    jackknife error matches the spread, and so does the integrated autocorrelation
    time of eps against the chain's exact one, and the error of <|eps|> (fixed seed)."""
    m = SimplifiedFlux(60, 4.0)
    tau = exact.integrated_autocorrelation_time(m, "eps")
    t_end = 800 * tau  # half of it measured: 20 blocks of 20 tau
    run = gillespie.simulate(m, t_end, tau / 4, n_replicas=160, rng=3, progress=False)
    stats = [eps_statistics([{"t": run.t, "eps": run.eps[2 * k + j], "t_warmup": t_end / 2, "cpu_time": 0.0,
                              "counts": {"pair": 0}} for j in range(2)]) for k in range(80)]
    U = np.array([s["binder"] for s in stats])
    se = np.array([s["binder_se"] for s in stats])
    spread = U.std(ddof=1)  # known to 8 %
    assert abs(U.mean() - exact.stationary_moments(m).binder) < 3 * spread / np.sqrt(U.size)
    assert 0.8 < se.mean() / spread < 1.25
    # the same runs' integrated autocorrelation time against the chain's exact one
    t_int = np.array([s["tau_int"] for s in stats])
    t_se = np.array([s["tau_int_rel_se"] * s["tau_int"] for s in stats])
    assert all(s["tau_int_converged"] for s in stats)
    assert abs(t_int.mean() - tau) < 3 * t_int.std(ddof=1) / np.sqrt(t_int.size), (t_int.mean(), tau)
    assert 0.8 < t_se.mean() / t_int.std(ddof=1) < 1.6
    # and the error of <|eps|> from that time
    A = np.array([s["mean_abs"] for s in stats])
    assert abs(A.mean() - exact.stationary_moments(m).mean_abs) < 3 * A.std(ddof=1) / np.sqrt(A.size)
    assert 0.8 < np.mean([s["mean_abs_se"] for s in stats]) / A.std(ddof=1) < 1.25
