"""Stage of the cross-check of the reduced models against the discs: the hopping chain
with the paper's hydrodynamic rates, the granular rates (``reduced.theory.granular``), the
windowed disc rates (``analysis.studies.windowed``) and the rates measured in the same
runs, and the Langevin equation with the paper's rates, against the discs in <|eps|>, the
within-state std and the integrated autocorrelation time, at each height of the sweep.

For the chain fed by the flux measured in the same runs, agreement in the static moments
is nearly an identity (the occupation times of any birth-death path satisfy detailed
balance with its own jump rates), so its test of the Markov assumption (uncorrelated
slit passages) is dynamic: the discs' integrated autocorrelation time over the chain's.
The windowed rates come from other runs (held in windows of n_left), so for them the
static moments are a prediction too.
"""

import math

import numpy as np
import pandas as pd

from particles.rates import jackknife, resampled, same_run_rates, windowed_model
from reduced.chain import exact
from reduced.chain.exact.reference import exact_value
from reduced.theory.models import TabulatedFlux

from ..stages import stage
from .disc_statistics import disc_increment_ratio, hydro_models, window_chain_statistics
from .discs import by_height, disc_settings, run_system

# model labels (crosscheck.csv's "model" column): "granular" names the granular rates and
# "windowed" the windowed disc rates only
PAPER, GRANULAR, WINDOWED, SAME_RUN, LANGEVIN = (
    "chain, paper's hydrodynamic rates", "chain, granular hydrodynamic rates", "chain, windowed disc rates",
    "chain, rates measured in the same runs (visited states)", "Langevin, paper's rates (Fokker-Planck)")
MODELS = (PAPER, GRANULAR, WINDOWED, SAME_RUN, LANGEVIN)


def static_statistics(model, folded):
    """<|eps|> and the within-state std of the exact stationary chain, each in the discs'
    definition (|eps| when the runs sit in one state, else eps)."""
    m = exact.stationary_moments(model)
    return m.mean_abs, exact.well_moments(model, split="halves").std if folded else math.sqrt(m.second)


def chain_statistics(model, folded):
    """<|eps|>, the within-state std and tau_int of the exact stationary chain."""
    tau = exact.integrated_autocorrelation_time(model, "abs_eps" if folded else "eps")
    return *static_statistics(model, folded), tau


_BOOTSTRAP = 200  # resamples of a held windows' rate table for the prediction's own error


def prediction_errors(rates, h, N, folded, seed):
    """Standard errors of the windowed chain's <|eps|> and std from what its rates were
    measured with: from the ensemble a delete-one jackknife over its batches (which
    carries the correlation between neighbouring rates); from held windows each rate
    resampled lognormally with its relative standard error, the exact chain solved again
    ``_BOOTSTRAP`` times (fixed seed)."""
    if h in rates.get("batches", {}):
        return jackknife(rates["batches"][h], N, lambda table: static_statistics(windowed_model(table, N), folded))[1]
    rng = np.random.default_rng(seed)
    out = [static_statistics(windowed_model(resampled(rates["tables"][h], rng), N), folded) for _ in range(_BOOTSTRAP)]
    return np.std(out, axis=0, ddof=1)


def granular_model(log_flux, N):
    n = np.arange(1, N + 1, dtype=float)
    return TabulatedFlux(N, n, np.exp(np.asarray(log_flux)[1:]))


def _rows(h, st, models, model_se):
    """One row per model; z combines the discs' standard error with the model's own (the
    windowed chain's, from its measured rates; 0 for the theories)."""
    rows = []
    for name, (m_abs, sd, tau) in models.items():
        se_m, se_s = model_se.get(name, (0.0, 0.0))
        rows.append(dict(h=h, model=name, disc_tau_int=st.tau_int, model_tau_int=tau,
                         tau_ratio=st.tau_int / tau if tau else np.nan, tau_ratio_rel_se=st.tau_int_rel_se,
                         disc_mean_abs=st.mean_abs, disc_mean_abs_se=st.mean_abs_se,
                         model_mean_abs=m_abs, model_mean_abs_se=se_m, diff_mean_abs=st.mean_abs - m_abs,
                         z_mean_abs=(st.mean_abs - m_abs) / math.hypot(st.mean_abs_se, se_m),
                         disc_std=st.std_within, disc_std_se=st.std_within_se, model_std=sd, model_std_se=se_s,
                         diff_std=st.std_within - sd, z_std=(st.std_within - sd) / math.hypot(st.std_within_se, se_s)))
    return rows


@stage("crosscheck", reads=("system", "discs"), needs=("disc_sweep", "granular_rates", "windowed_rates"))
def _crosscheck(settings, deps, ctx):
    disc = deps["disc_sweep"]
    d = disc_settings(settings)
    s = run_system(settings)
    N = d["N"]
    rows = []
    groups = by_height(disc["runs"], d["hs"], d["n_replicas"])
    for i, (h, paper) in enumerate(zip(d["hs"], hydro_models(s, N, d["hs"]))):
        st = disc["table"].iloc[i]
        folded = bool(st.folded)
        meas = window_chain_statistics(same_run_rates([r["crossings"] for r in groups[i]]), N)
        fp_mean = exact_value(paper, "mean_abs", of="diffusion")
        fp_std = exact_value(paper, "well_std", of="diffusion") if folded else \
            math.sqrt(exact_value(paper, "second_moment", of="diffusion"))
        win = deps["windowed_rates"]["tables"][h]
        models = {
            PAPER: chain_statistics(paper, folded),
            GRANULAR: chain_statistics(granular_model(deps["granular_rates"]["log_flux"][h], N), folded),
            WINDOWED: chain_statistics(windowed_model(win, N), folded),
            SAME_RUN: (meas["mean_abs"], meas["std_abs"] if folded else meas["rms"],
                       meas["tau_abs"] if folded else meas["tau_eps"]),
            LANGEVIN: (fp_mean, fp_std, np.nan),
        }
        se = prediction_errors(deps["windowed_rates"], h, N, folded, [d["seed"], i])
        rows += _rows(h, st, models, {WINDOWED: se})
    return pd.DataFrame(rows)


@stage("crosscheck_flux", reads=("system", "discs"), needs=("disc_sweep", "granular_rates", "windowed_rates"))
def _crosscheck_flux(settings, deps, ctx):
    """F(n_side) at each height from every route: the paper's theory, the granular theory,
    the windowed disc rates and the rates measured in the free runs (with errors)."""
    disc = deps["disc_sweep"]
    d = disc_settings(settings)
    s = run_system(settings)
    N = d["N"]
    n = np.arange(1, N + 1)
    parts = []
    groups = by_height(disc["runs"], d["hs"], d["n_replicas"])
    for i, (h, paper) in enumerate(zip(d["hs"], hydro_models(s, N, d["hs"]))):
        parts.append(pd.DataFrame({"h": h, "route": "paper's theory", "N_side": n,
                                   "F": np.exp(paper.log_rate(n.astype(float))), "F_err": 0.0}))
        parts.append(pd.DataFrame({"h": h, "route": "granular theory", "N_side": n,
                                   "F": np.exp(deps["granular_rates"]["log_flux"][h][1:]), "F_err": 0.0}))
        w = deps["windowed_rates"]["tables"][h]
        parts.append(pd.DataFrame({"h": h, "route": "windowed discs", "N_side": w.N_side, "F": w.F,
                                   "F_err": w.F_err, "edge_distance": w.edge_distance}))
        m = same_run_rates([r["crossings"] for r in groups[i]])
        parts.append(pd.DataFrame({"h": h, "route": "free discs (same runs)", "N_side": m.N_side, "F": m.F,
                                   "F_err": m.F_err}))
    return pd.concat(parts, ignore_index=True)


MEMORY_LAGS = (1, 2, 4, 8, 16)  # in units of the runs' sample_dt


@stage("crosscheck_memory", reads=("system", "discs"), needs=("disc_sweep", "windowed_rates"))
def _crosscheck_memory(settings, deps, ctx):
    """The Markov assumption at short lags: the discs' increment-variance ratio R(dt)
    against the exact R(dt) of the chain with the windowed and with the paper's rates."""
    disc = deps["disc_sweep"]
    d = disc_settings(settings)
    s = run_system(settings)
    N = d["N"]
    dts = d["sample_dt"] * np.asarray(MEMORY_LAGS, float)
    rows = []
    groups = by_height(disc["runs"], d["hs"], d["n_replicas"])
    for i, (h, paper) in enumerate(zip(d["hs"], hydro_models(s, N, d["hs"]))):
        R, se = disc_increment_ratio(groups[i], MEMORY_LAGS)
        win = exact.increment_variance_ratio(windowed_model(deps["windowed_rates"]["tables"][h], N), dts)
        pap = exact.increment_variance_ratio(paper, dts)
        rows += [dict(h=h, dt=t, disc_R=a, disc_R_se=b, windowed_chain_R=c, paper_chain_R=e)
                 for t, a, b, c, e in zip(dts, R, se, win, pap)]
    return pd.DataFrame(rows)
