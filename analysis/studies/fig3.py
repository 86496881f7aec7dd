"""Stages of the paper's Fig. 3 beyond the theory: the exact hopping chain with the
paper's hydrodynamic rates at many heights (its <|eps|>, Binder cumulant and within-state
std), and at the heights of the disc sweep with the granular and the windowed rates,
beside the disc sweep itself (``analysis.studies.discs``); the finite-N critical height of
each from its Binder cumulant."""

import math

import numpy as np
import pandas as pd

from reduced import exact

from ..stages import stage
from .crosscheck import granular_model
from .disc_statistics import binder_crossing, hydro_models
from .discs import disc_settings, run_system
from .windowed import jackknife, resampled, windowed_model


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
    out["windowed"]["h_c_se"] = critical_height_se(deps["windowed_rates"], N, d["seed"])
    return out


_BOOTSTRAP = 100  # resamples of the held windows' rate tables for the error of the chain's h_c


def critical_height_se(rates, N, seed):
    """Standard error of the windowed chain's Binder critical height (NaN with fewer than
    two heights, or when a left-out batch or a resample loses the crossing).

    From the ensemble (``rates["batches"]``): a delete-one jackknife over each height's
    batches, one height at a time with the others on all their batches; the heights are
    independent, so their variances add. It carries the correlation between the rates
    of neighbouring occupations (the walkers of one bin share their past), which
    resampling each rate alone leaves out. From held windows: every table resampled
    lognormally with its relative errors, the crossing found again (fixed seed)."""
    tables = rates["tables"]
    hs = sorted(tables)
    if len(hs) < 2:
        return float("nan")

    def binder(table):
        return exact.stationary_moments(windowed_model(table, N)).binder

    def crossing(U):
        return binder_crossing(pd.Series(hs), pd.Series(U))

    if rates.get("batches"):
        U = [binder(tables[h]) for h in hs]
        var = 0.0
        for i, h in enumerate(hs):
            _, se = jackknife(rates["batches"][h], N, lambda table, i=i: crossing(U[:i] + [binder(table)] + U[i + 1:]))
            var += float(se) ** 2
        return math.sqrt(var)
    rng = np.random.default_rng([seed, 3])
    found = np.asarray([crossing([binder(resampled(tables[h], rng)) for h in hs]) for _ in range(_BOOTSTRAP)], float)
    return float(np.nanstd(found, ddof=1)) if np.isfinite(found).sum() > 1 else float("nan")
