"""Stage of the windowed disc rates: the emission rates F_l(n_left) and F_r(n_left) of the
two compartments, measured in disc runs held in windows of n_left, so that every
occupation is measured, the barrier between the two states included, which free runs
rarely visit (issue 13; ``particles.Simulation(window=...)``).

**Windows.** A run held in ``lo <= n_left <= hi`` reflects at the slit every crossing that
would leave the window; every arrival at the slit is an *attempt* of the emitting side,
booked to the occupation at that moment, so ``attempts / time`` at an occupation is the
emission rate there. A reflection keeps a hot disc of the dilute side on its side, which
perturbs the gas near the slit close to a window's edges (``particles.simulation``
docstring: a 3-state window makes the dilute side 12-17 % thinner and 23-27 % hotter;
7 states from the edges a 15-state window agrees with a free run within 2 SE). So the
windows overlap and each occupation is read from the centre of one window only:
windows of ``width`` states, ``margin`` states at each edge discarded.

**Both sides.** The box is mirror-symmetric: the left side emitting at n_left = n and the
right side emitting at n_left = N - n are two measurements of one rate F(n_side = n) (the
flux out of a compartment of n discs while the other holds N - n). So the windows cover
n_left from N/2 up only: there the left side gives F(n_side >= N/2) and the right side
F(n_side <= N/2), every rate once, for half the work of covering both halves; where the
windows meet at N/2 the two measurements are pooled.

**Errors.** Each window runs in chunks of ``chunk`` time units; the standard error of a
rate is the batch-means error over the chunks (quick back-and-forth recrossings make
attempts correlated, so the Poisson error would be optimistic). A window runs until every
central occupation has ``attempts`` attempts from each side, or until ``t_max``.

**The ensemble method** (``method = "ensemble"``). A held compartment adapts to its
occupation, which a free run only passes through on excursions of a few time units, so
held rates are biased where the free runs spend little time (docs/physics.md,
'Predictive rates'). The ensemble replicas (``analysis.ensemble_tasks``,
``particles.ensemble``) run free walkers resampled in bins of n_left instead; every
block of iterations of every replica is a batch of the error (every replica, when there
are enough of them), and both sides at every occupation measure F(n_side) as above. What a chain predicts from the table gets its
error from a delete-one jackknife over these batches (:func:`jackknife`), since the
rates of one bin's occupations err together. ``ensemble_focus`` gives more replicas to
the heights where a critical height is decided.

Below the smallest measured n_side the flux continues as F ~ n_side^2, the dilute limit of
every column theory (``reduced.theory.models.TabulatedFlux``): a nearly empty compartment emits
too rarely to measure in any budget (F(1) ~ 1e-3 here), and the chain never visits those
states.
"""

from dataclasses import dataclass, field
import math

import numpy as np
import pandas as pd

from reduced.core.estimators import jackknife_error
from reduced.theory.models import TabulatedFlux

from ..ensemble_tasks import ensemble_run
from ..executors import replica_seeds
from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
from ..tasks import window_run
from .discs import disc_settings, run_system

_MIN_ATTEMPTS = 25  # a rate from fewer attempts (relative error > 20%) is interpolated instead
_MIN_BATCHES = 5  # an ensemble rate seen in fewer batches has no error worth the name: interpolated instead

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


def windows(N, width, margin, n_min=1):
    """``[(lo, hi, c_lo, c_hi)]``: the windows and the central occupations read from each,
    covering n_left = N - N // 2 .. N - n_min once. By the mirror symmetry that is every
    n_side once: the left side emits at n_side = n_left >= N/2, the right side at
    n_side = N - n_left <= N/2."""
    step = width - 2 * margin
    out = []
    c = N - N // 2
    while c <= N - n_min:
        c_hi = min(c + step - 1, N - n_min)
        lo = max(0, c - margin)
        hi = min(N, lo + width - 1)
        lo = max(0, min(lo, hi - width + 1))
        out.append((lo, hi, c, c_hi))
        c = c_hi + 1
    return out


def pooled_rates(results, N, target):
    """F(n_side) with its batch-means standard error, from the most central data that
    suffice: for each n_side the measurements (both sides, every window) are taken in
    order of their distance from a window's edge, the farthest first, until they hold
    ``target`` attempts (or all are used). ``edge_distance`` is the smallest distance
    used: 0 means the rate rests on a window's edge, where the reflection perturbs the gas
    near the slit (occupations a window cannot hold from its centre: far downhill of the
    stable states the drift keeps the run at the edge nearer to them)."""
    per = {}
    for res in results:
        lo, hi = res["window"]
        for c in res["chunks"]:
            d = np.minimum(c["n_left"] - lo, hi - c["n_left"])
            for key, n_side in (("left_attempts", c["n_left"]), ("right_attempts", N - c["n_left"])):
                for k in range(n_side.size):
                    if c["time"][k] > 0:
                        per.setdefault(int(n_side[k]), []).append((int(d[k]), c[key][k], c["time"][k]))
    rows = []
    for n in sorted(per):
        data = sorted(per[n], key=lambda x: -x[0])
        levels = sorted({x[0] for x in data}, reverse=True)
        for level in levels:
            use = [x for x in data if x[0] >= level]
            if sum(x[1] for x in use) >= target:
                break
        a = np.array([x[1] for x in use], dtype=float)
        t = np.array([x[2] for x in use], dtype=float)
        if a.sum() == 0.0:
            continue
        F = a.sum() / t.sum()
        m = a.size
        # ratio estimator over batches (chunks): var = m/(m-1) sum (a_i - F t_i)^2 / (sum t)^2
        se = (math.sqrt(np.sum((a - F * t) ** 2) * m / (m - 1)) if m > 1 else math.sqrt(a.sum())) / t.sum()
        rows.append(dict(N_side=n, attempts=int(a.sum()), time=float(t.sum()), F=F, F_err=se,
                         F_err_poisson=math.sqrt(a.sum()) / t.sum(), batches=m, edge_distance=level))
    cols = ["N_side", "attempts", "time", "F", "F_err", "F_err_poisson", "batches", "edge_distance"]
    return pd.DataFrame(rows, columns=cols)


def ensemble_batches(results):
    """(attempts, time), each of shape (batches, N + 1) indexed by n_side, from
    weighted-ensemble replicas; at n_left = n the left side emits with N_side = n (a jump
    down), the right side with N_side = N - n (a jump up), so both measure F(n_side)
    from the same walkers. With at least ``_MIN_BATCHES`` replicas each replica is a
    batch: the blocks of one replica share the lineages of its walkers (at fig3's
    h = 0.75 the spread between 8 replicas is twice what their blocks suggest). With
    fewer, every block of every replica is a batch."""
    a = np.stack([r["blocks"][:, 2, :] + r["blocks"][:, 1, ::-1] for r in results])  # (replicas, blocks, N + 1)
    t = np.stack([r["blocks"][:, 0, :] + r["blocks"][:, 0, ::-1] for r in results])
    if len(results) >= _MIN_BATCHES:
        return a.sum(axis=1), t.sum(axis=1)
    return a.reshape(-1, a.shape[-1]), t.reshape(-1, t.shape[-1])


def ensemble_rates(results, N):
    """F(n_side) with its batch-means standard error from weighted-ensemble replicas
    (:func:`ensemble_batches`, :func:`batch_rates`)."""
    return batch_rates(*ensemble_batches(results), N)


def batch_rates(a, t, N):
    """F(n_side) = attempts / time with its batch-means standard error, from the
    ensemble's batches ``a``, ``t`` (shape (batches, N + 1)). ``attempts`` is the
    effective number (F / F_err)^2 (the weighted counts are fractions of one walker's
    weight). Occupations seen in fewer than ``_MIN_BATCHES`` batches are left out (the
    chain's model interpolates there)."""
    rows = []
    for k in range(N + 1):
        T, A = t[:, k].sum(), a[:, k].sum()
        if T <= 0.0 or A <= 0.0:
            continue
        F = A / T
        used = t[:, k] > 0
        mk = int(used.sum())
        if mk < _MIN_BATCHES:
            continue
        se = math.sqrt(np.sum((a[used, k] - F * t[used, k]) ** 2) * mk / (mk - 1)) / T
        if se <= 0.0:
            continue
        rows.append(dict(N_side=int(k), attempts=int(round((F / se) ** 2)), time=float(T), F=F, F_err=se,
                         F_err_poisson=math.nan, batches=mk, edge_distance=math.nan))
    cols = ["N_side", "attempts", "time", "F", "F_err", "F_err_poisson", "batches", "edge_distance"]
    return pd.DataFrame(rows, columns=cols)


def jackknife(batches, N, statistic):
    """Delete-one jackknife of ``statistic(table)`` (a number or a tuple of numbers) over
    the ensemble's batches: (its value on every batch, its standard error). Unlike the
    per-rate errors it carries the correlation between the rates of neighbouring
    occupations, which the walkers of one bin share with their past.

    Every left-out table keeps the occupations of the whole table and their books
    (``attempts``, ``F_err``, which decide what the chain's model interpolates), and
    only its rates F change: the statistic then varies with the data alone, not with
    which occupations pass the table's thresholds (with exactly ``_MIN_BATCHES``
    batches no occupation would pass them once one batch is out)."""
    a, t = batches
    full = batch_rates(a, t, N)
    value = np.asarray(statistic(full), float)
    k = full.N_side.to_numpy()
    A, T = a[:, k].sum(axis=0), t[:, k].sum(axis=0)
    left_out = []
    for b in range(len(a)):
        rest_a, rest_t = A - a[b, k], T - t[b, k]
        seen = (rest_t > 0.0) & (rest_a > 0.0)
        table = full[seen].copy()
        table["F"] = rest_a[seen] / rest_t[seen]
        left_out.append(statistic(table))
    return value, jackknife_error(left_out)


def resampled(table, rng):
    """A copy of a rate table with every F drawn lognormally with its relative
    standard error (for the errors of what a chain predicts from it)."""
    rel = (table.F_err / table.F).to_numpy()
    out = table.copy()
    out["F"] = table.F.to_numpy() * np.exp(rel * rng.standard_normal(rel.size))
    return out


def windowed_model(table, N):
    """The chain's flux model from the pooled windowed rates (``TabulatedFlux``: monotone
    interpolation of ln F in ln n_side, F ~ n_side^2 below the smallest measured one).
    Occupations above the largest measured n_side (a compartment holding nearly every
    disc, which no window reaches as the drift keeps the run at its lower edge, or which
    no walker of an ensemble reached) continue as F ~ n_side^2 too: a flux that keeps
    growing with the occupation pushes the chain back into the measured range, where a
    line through the last few (noisy, rarely visited) rates could bend down and invent a
    stable state out there."""
    t = table[(table.F > 0) & (table.attempts >= _MIN_ATTEMPTS)]
    n, lF = t.N_side.to_numpy(float), np.log(t.F.to_numpy(float))
    if n.size < 3:
        raise ValueError(f"the windowed rates hold {n.size} measured occupations; at least 3 are needed")
    if n[-1] < N:
        extra = np.arange(n[-1] + 1, N + 1, dtype=float)
        n, lF = np.concatenate([n, extra]), np.concatenate([lF, lF[-1] + 2.0 * np.log(extra / n[-1])])
    return TabulatedFlux(N, n, np.exp(lF))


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
        batches[h] = ensemble_batches(group)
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
