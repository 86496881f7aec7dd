"""Stages of the paper's Fig. 3 beyond the theory: the exact hopping chain with the
paper's hydrodynamic rates at many heights (its <|eps|>, Binder cumulant and within-state
std), and at the heights of the disc sweep with the granular and the windowed rates,
beside the disc sweep itself (``analysis.studies.discs``); the finite-N critical height of
each from its Binder cumulant."""

import math

import numpy as np
import pandas as pd

from particles.rates import jackknife, resampled, windowed_model
from reduced.chain import exact

from ..stages import stage
from .crosscheck import granular_model
from .disc_statistics import binder_crossing, hydro_models
from .discs import disc_settings, run_system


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
    err = windowed_errors(deps["windowed_rates"], N, d["seed"])
    out["windowed"]["h_c_se"] = err["h_c_se"]
    t = out["windowed"]["table"]
    t["mean_abs_se"] = [err["mean_abs_se"].get(h, np.nan) for h in t.h]
    return out


_BOOTSTRAP = 100  # resamples of the held windows' rate tables for the errors of the chain


def windowed_errors(rates, N, seed):
    """Standard errors of what the windowed chain predicts: its Binder critical height
    (``h_c_se``; NaN with fewer than two heights, or when a left-out batch or a resample
    loses the crossing) and its <|eps|> at each height (``mean_abs_se``, {h: se}).

    From the ensemble (``rates["batches"]``): a delete-one jackknife over each height's
    batches, one height at a time with the others on all their batches; the heights are
    independent, so the variances of h_c add. It carries the correlation between the rates
    of neighbouring occupations (the walkers of one bin share their past), which
    resampling each rate alone leaves out. From held windows: every table resampled
    lognormally with its relative errors, the statistics found again (fixed seed)."""
    tables = rates["tables"]
    hs = sorted(tables)

    def moments(table):
        m = exact.stationary_moments(windowed_model(table, N))
        return m.binder, m.mean_abs

    def crossing(U):
        return binder_crossing(pd.Series(hs), pd.Series(U)) if len(hs) > 1 else np.nan

    if rates.get("batches"):
        U = [moments(tables[h])[0] for h in hs]
        var, mean_abs_se = 0.0, {}
        for i, h in enumerate(hs):
            lost = []  # tables on which the crossing vanishes: h_c's error is then undefined (NaN)

            def stat(table, i=i, lost=lost):
                b, m = moments(table)
                c = crossing(U[:i] + [b] + U[i + 1:])
                lost.append(not np.isfinite(c))
                return (c if np.isfinite(c) else 0.0), m  # the jackknife takes finite values only
            _, (se_hc, se_m) = jackknife(rates["batches"][h], N, stat)
            var += np.nan if any(lost) else float(se_hc) ** 2
            mean_abs_se[h] = float(se_m)
        return {"h_c_se": math.sqrt(var) if len(hs) > 1 else np.nan, "mean_abs_se": mean_abs_se}
    rng = np.random.default_rng([seed, 3])
    draws = np.asarray([[moments(resampled(tables[h], rng)) for h in hs] for _ in range(_BOOTSTRAP)], float)
    found = np.asarray([crossing(list(d[:, 0])) for d in draws], float)
    h_c_se = float(np.nanstd(found, ddof=1)) if np.isfinite(found).sum() > 1 else float("nan")
    return {"h_c_se": h_c_se, "mean_abs_se": dict(zip(hs, draws[:, :, 1].std(axis=0, ddof=1).tolist()))}
