"""The memory-switching table (analysis.studies.memory) on runs of a Markov chain
dressed as disc runs: with no memory, the discs' MFPT and tau_int and the lag-time
models fitted on separate runs agree with the chain's exact values within 3 SE, and the
chain built from the runs' crossing rows is the chain itself (its bookkeeping)."""

import numpy as np
import pandas as pd
import pytest

from analysis.studies.memory import memory_table
from reduced.chain import exact, gillespie
from reduced.theory.models import SimplifiedFlux

N, LO, HI, DT = 30, 7, 23, 0.005


def _as_disc_runs(run, model):
    """Per replica: n_left, the jumps per unit time, and the pooled rows of a crossings
    table: the time each side held N_side (read off the samples) and the crossings that
    the model's rates give in that time, so that the chain of the rows is the model."""
    F = np.exp(model.log_rates()[0])
    k = np.arange(1, N + 1)
    out = []
    for i, n in enumerate(run.n):
        time_at = np.bincount(n, minlength=N + 1) * DT
        t = time_at[k] + time_at[N - k]  # the left side holds k at n = k, the right one at n = N - k
        out.append({"n": n, "nu": run.events[i] / run.t[-1],
                    "both": pd.DataFrame({"N_side": k, "crossings": F[k] * t, "time": t})})
    return out


def test_markov_runs_agree_with_the_exact_chain_on_every_row():
    m = SimplifiedFlux(N, 5.0)
    runs = gillespie.simulate(m, 3000.0, DT, n_replicas=10, n0=N // 2, rng=4, progress=False)
    dressed = _as_disc_runs(runs, m)
    ms = {"N": N, "W": 0.2, "h": 1.0, "lower": LO, "upper": HI, "sample_dt": DT, "taus": [0.5, 2.0], "pieces": 10,
          "resamples": 20}
    tab, fit = memory_table(ms, dressed[:6], dressed[6:], rng=3)
    T, tau = exact.mfpt(m, HI, LO), exact.integrated_autocorrelation_time(m, "eps")
    d = tab[tab.source == "discs direct"].iloc[0]
    assert d["count"] > 500 and abs(d.mfpt - T) < 3 * d.mfpt_se, (d.mfpt, T, d.mfpt_se)
    assert abs(d.tau_int - tau) < 3 * d.tau_int_se, (d.tau_int, tau)
    c = tab[tab.source == "chain (disc rates)"].iloc[0]
    assert c.mfpt == pytest.approx(T, rel=1e-9) and c.tau_int == pytest.approx(tau, rel=1e-9)
    np.testing.assert_allclose(c[["R_2", "R_8"]].to_numpy(float), exact.increment_variance_ratio(m, [2.0, 8.0]),
                               rtol=1e-9)
    for _, r in tab[tab.source.str.startswith("memory")].iterrows():
        assert abs(r.mfpt - T) < 3 * r.mfpt_se < 0.3 * T, (r.source, r.tau, r.mfpt, T, r.mfpt_se)
    plain = tab[tab.source == "memory: lag-time MSM"]
    assert plain.R_2.notna().all() and plain.R_128.notna().all() and plain.R_8.notna().all()
    assert abs(fit["mfpt"] - T) < 3 * fit["mfpt_se"]
