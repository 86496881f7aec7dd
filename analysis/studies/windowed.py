"""Stage of the windowed disc rates: the emission rates F_l(n_left) and F_r(n_left) of the
two compartments at every occupation, the barrier between the two states included, from
runs held in windows of n_left (``method = "reflect"``) or from a weighted ensemble of
free runs (``method = "ensemble"``). What is measured and how its errors come about is
``particles.rates``; this module holds the scene section, the seeds of the replicas and
the map of the runs over the executor (``analysis.tasks.window_run``,
``analysis.ensemble_tasks.ensemble_run``). ``ensemble_focus`` gives more replicas to the
heights where a critical height is decided.
"""

from dataclasses import dataclass, field

import numpy as np

from particles.rates import batch_rates, ensemble_batches, pooled_rates, windows

from ..ensemble_tasks import ensemble_run
from ..executors import replica_seeds
from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
from ..tasks import window_run
from .discs import disc_settings, run_system


register_section("windowed", {
    "method": Field("str", "reflect", "how the runs reach every occupation: 'reflect' holds one run per window "
                    "(a crossing that would leave it is reflected); 'ensemble' runs a weighted ensemble of free "
                    "runs in bins of n_left (no reflection; unbiased where the compartments adapt to a long stay)",
                    choices=("reflect", "ensemble")),
    "width": Field("int", 15, "states of n_left per window", lo=3, hi=1000),
    "margin": Field("int", 5, "states at each edge of a window whose rates are not used", lo=0, hi=400),
    "attempts": Field("int", 2500, "attempts per side and occupation a window aims at (2500: 2% Poisson error)",
                      lo=10),
    "t_warmup": Field("float", 200.0, "simulated time discarded at the start of each window", lo=0.0),
    "chunk": positive_float(500.0, "simulated time of one chunk (the batches of the error)"),
    "t_max": positive_float(60000.0, "longest simulated time of one window"),
    "n_min": Field("int", 1, "smallest n_side measured (fewer discs emit too rarely)", lo=1),
    "ensemble_tau": positive_float(1.0, "ensemble: simulated time between resamplings"),
    "ensemble_iterations": Field("int", 2000, "ensemble: resampling iterations per replica", lo=2),
    "ensemble_burn": Field("int", 200, "ensemble: iterations discarded while the weights relax", lo=0),
    "ensemble_bin_width": Field("int", 5, "ensemble: occupations of n_left per bin", lo=1),
    "ensemble_per_bin": Field("int", 4, "ensemble: walkers kept in every visited bin", lo=1),
    "ensemble_replicas": Field("int", 2, "ensemble: independent replicas per height (their blocks are the "
                               "batches of the error; from 5 replicas on, the replicas are)", lo=1, hi=1000),
    "ensemble_focus": Field("list", [], "ensemble: [h_lo, h_hi], the heights of [discs] hs in this range get "
                            "ensemble_focus_replicas replicas (where a critical height is decided); [] for none",
                            item=Field("float", lo=0.0), min_items=0),
    "ensemble_focus_replicas": Field("int", 8, "ensemble: replicas per height inside ensemble_focus", lo=1, hi=1000),
    "ensemble_perturbation": Field("float", 1e-9, "ensemble: relative velocity kick of a split copy", lo=0.0),
    "seed": seed_field(13),
}, "emission rates of the discs at every occupation, from runs held in windows of n_left or from a weighted "
   "ensemble of free runs (its N, h, W from [discs])",
   rules=[lambda w: (f"margin must leave a centre: 2 margin < width, got width = {w['width']}, "
                     f"margin = {w['margin']}") if 2 * w["margin"] >= w["width"] else None,
          lambda w: (f"ensemble_burn must be below ensemble_iterations, got {w['ensemble_burn']} >= "
                     f"{w['ensemble_iterations']}") if w["ensemble_burn"] >= w["ensemble_iterations"] else None,
          lambda w: (f"ensemble_focus must be [] or [h_lo, h_hi] with h_lo <= h_hi, got {w['ensemble_focus']}")
          if w["ensemble_focus"] and (len(w["ensemble_focus"]) != 2 or w["ensemble_focus"][0] > w["ensemble_focus"][1])
          else None])


def ensemble_seeds(seed, hs, w):
    """The replicas' seeds, a list per height. The first ``ensemble_replicas`` of height
    i are children i R + k of ``seed`` (R children per height, in order); a focus
    height's further replicas are the children with spawn key (i, k), so raising
    ``ensemble_focus_replicas`` keeps every replica already run."""
    R = w["ensemble_replicas"]
    plain = replica_seeds(seed, len(hs) * R)
    entropy = np.random.SeedSequence(seed).entropy
    return [[plain[i * R + k] if k < R else np.random.SeedSequence(entropy, spawn_key=(i, k)) for k in range(r)]
            for i, r in enumerate(ensemble_replicas(hs, w))]


def ensemble_replicas(hs, w):
    """Replicas of the ensemble at each height: ``ensemble_focus_replicas`` inside
    ``ensemble_focus``, ``ensemble_replicas`` elsewhere."""
    focus = w["ensemble_focus"]
    return [w["ensemble_focus_replicas"] if focus and focus[0] <= h <= focus[1] else w["ensemble_replicas"]
            for h in hs]


@dataclass(frozen=True)
class MeasuredRates:
    """Windowed rate tables of a sweep of heights.

    Attributes
    ----------
    tables : dict
        {h: DataFrame} of F(n_side) with its error (:func:`pooled_rates`,
        :func:`batch_rates`).
    cpu_time : dict
        {h: CPU seconds of its runs}.
    pair_collisions : int or None
        Of every window (None for the ensemble, whose walkers share their past).
    batches : dict
        {h: (attempts, time)}, the ensemble's batches behind each table, each of shape
        (batches, N + 1), for :func:`jackknife` errors; empty for windows.
    """

    tables: dict
    cpu_time: dict
    pair_collisions: object = None
    batches: dict = field(default_factory=dict)


def measure_rates(ctx, system, N, hs, w, seed, tc=1e-5, v_elastic=None):
    """Windowed rate tables of the N-disc box of ``system`` at each height, every window
    (or ensemble replica) of every height one task of a single map on the executor;
    ``w`` is a resolved [windowed] section. Returns :class:`MeasuredRates`."""
    if w["method"] == "ensemble":
        return _measure_ensemble(ctx, system, N, hs, w, seed, tc, v_elastic)
    wins = windows(N, w["width"], w["margin"], w["n_min"])
    seeds = replica_seeds(seed, len(hs) * len(wins))
    args = [(system.params(), N, h, lo, hi, c_lo, c_hi, w["attempts"], w["t_warmup"], w["chunk"], w["t_max"], tc,
             v_elastic, seeds[i * len(wins) + k], ctx.cache)
            for i, h in enumerate(hs) for k, (lo, hi, c_lo, c_hi) in enumerate(wins)]
    results = ctx.map(window_run, args, desc="windows")
    tables, cpu = {}, {}
    for i, h in enumerate(hs):
        group = results[i * len(wins):(i + 1) * len(wins)]
        tables[h] = pooled_rates(group, N, w["attempts"])
        cpu[h] = float(sum(r["cpu_time"] for r in group))
    return MeasuredRates(tables, cpu, int(sum(r["pair_collisions"] for r in results)))


def _measure_ensemble(ctx, system, N, hs, w, seed, tc, v_elastic):
    seeds = ensemble_seeds(seed, hs, w)
    args = [(system.params(), N, h, w["ensemble_tau"], w["ensemble_iterations"], w["ensemble_burn"],
             w["ensemble_bin_width"], w["ensemble_per_bin"], w["t_warmup"], w["ensemble_perturbation"], tc,
             v_elastic, s, ctx.cache) for h, group in zip(hs, seeds) for s in group]
    results = ctx.map(ensemble_run, args, desc="ensembles")
    tables, cpu, batches, start = {}, {}, {}, np.cumsum([0] + [len(group) for group in seeds])
    for i, h in enumerate(hs):
        group = results[start[i]:start[i + 1]]
        batches[h] = ensemble_batches([r["blocks"] for r in group])
        tables[h] = batch_rates(*batches[h], N)
        cpu[h] = float(sum(r["cpu_time"] for r in group))
    return MeasuredRates(tables, cpu, None, batches)


@stage("windowed_rates", reads=("system", "discs", "windowed"))
def _windowed_rates(settings, deps, ctx):
    """Windowed rate tables at every height of the [discs] sweep."""
    d = disc_settings(settings)
    w = settings["windowed"]
    s = run_system(settings)
    m = measure_rates(ctx, s, d["N"], d["hs"], w, w["seed"], d["tc"], d["v_elastic"])
    wins = windows(d["N"], w["width"], w["margin"], w["n_min"]) if w["method"] == "reflect" else []
    return {"tables": m.tables, "cpu_time": m.cpu_time, "N": d["N"], "W": s.W, "seed": w["seed"],
            "method": w["method"], "windows": wins, "pair_collisions": m.pair_collisions, "batches": m.batches}
