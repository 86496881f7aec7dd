"""Stages of the paper's Fig. 3 beyond the theory: the exact hopping chain with the
paper's hydrodynamic rates at many heights (its <|eps|>, Binder cumulant and within-state
std), and at the heights of the disc sweep with the granular and the windowed rates,
beside the disc sweep itself (``analysis.studies.discs``); the finite-N critical height of
each from its Binder cumulant."""

import numpy as np
import pandas as pd

from reduced import exact

from ..stages import stage
from .crosscheck import granular_model
from .disc_statistics import binder_crossing, hydro_models
from .discs import disc_settings, run_system
from .windowed import resampled, windowed_model


def chain_row(h, model):
    """Exact stationary <|eps|>, Binder cumulant and within-state std of a chain."""
    m = exact.stationary_moments(model)
    return dict(h=h, mean_abs=m.mean_abs, binder=m.binder, std_within=exact.well_moments(model, split="halves").std)


def hopping_table(s, N, hs):
    """Exact stationary statistics of the hopping chain with hydrodynamic rates at each h."""
    return pd.DataFrame([chain_row(h, model) for h, model in zip(hs, hydro_models(s, N, hs))])


@stage("hopping_sweep", reads=("system", "discs"), needs=("bifurcation_full",))
def _hopping_sweep(settings, deps, ctx):
    d = disc_settings(settings)
    hc = deps["bifurcation_full"]["h_c"]
    hs = np.unique(np.concatenate([np.linspace(0.5 * hc, 2.0 * hc, 61), d["hs"]]))
    table = hopping_table(run_system(settings), d["N"], hs)
    return {"table": table, "h_c": binder_crossing(table.h, table.binder)}



@stage("fig3_chains", reads=("discs",), needs=("granular_rates", "windowed_rates"))
def _fig3_chains(settings, deps, ctx):
    """The chain with the granular and with the windowed rates at the disc heights."""
    d = disc_settings(settings)
    N = d["N"]
    out = {}
    for name, make in (("granular", lambda h: granular_model(deps["granular_rates"]["log_flux"][h], N)),
                       ("windowed", lambda h: windowed_model(deps["windowed_rates"]["tables"][h], N))):
        table = pd.DataFrame([chain_row(h, make(h)) for h in d["hs"]]).sort_values("h", ignore_index=True)
        out[name] = {"table": table, "h_c": binder_crossing(table.h, table.binder) if len(table) > 1 else np.nan}
    out["windowed"]["h_c_se"] = critical_height_se(deps["windowed_rates"]["tables"], N, d["seed"])
    return out


_BOOTSTRAP = 100  # resamples of the windowed rate tables for the error of the chain's h_c


def critical_height_se(tables, N, seed):
    """Standard error of the windowed chain's Binder critical height from the errors of
    its rates: every table resampled lognormally with its relative errors, the exact
    chain's Binder cumulant and its crossing found again (fixed seed; NaN with fewer
    than two heights or when no resample crosses)."""
    hs = sorted(tables)
    if len(hs) < 2:
        return float("nan")
    rng = np.random.default_rng([seed, 3])
    found = []
    for _ in range(_BOOTSTRAP):
        U = [exact.stationary_moments(windowed_model(resampled(tables[h], rng), N)).binder for h in hs]
        found.append(binder_crossing(pd.Series(hs), pd.Series(U)))
    found = np.asarray(found, float)
    return float(np.nanstd(found, ddof=1)) if np.isfinite(found).sum() > 1 else float("nan")
