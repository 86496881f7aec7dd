"""The emission rates F(N_side) measured in the discs: the flux out of a compartment of
N_side discs through the slit, per unit time, at every occupation, the barrier between
the two states included (docs/physics.md, 'Predictive rates'). Three routes:

**Same-run rates** (:func:`same_run_rates`, :func:`measured_flux_model`): the crossings
of free runs (``Simulation.crossings()``), booked to the emitting side's occupation at
the crossing. Free runs rarely visit the barrier, so these cover the visited states only.

**Windowed rates** (:func:`windows`, :func:`window_chunks`, :func:`pooled_rates`). A run
held in ``lo <= n_left <= hi`` (``Simulation(window=...)``) reflects at the slit every
crossing that would leave the window; every arrival at the slit is an *attempt* of the
emitting side, booked to the occupation at that moment, so ``attempts / time`` at an
occupation is the emission rate there. A reflection keeps a hot disc of the dilute side
on its side, which perturbs the gas near the slit close to a window's edges (the
``particles.simulation`` docstring: a 3-state window makes the dilute side 12-17 %
thinner and 23-27 % hotter; 7 states from the edges a 15-state window agrees with a free
run within 2 SE). So the windows overlap and each occupation is read from the centre of
one window only: windows of ``width`` states, ``margin`` states at each edge discarded.
Each window runs in chunks; the standard error of a rate is the batch-means error over
the chunks (quick back-and-forth recrossings make attempts correlated, so the Poisson
error would be optimistic).

**Ensemble rates** (:func:`ensemble_batches`, :func:`batch_rates`, :func:`jackknife`). A
held compartment adapts to its occupation, which a free run only passes through on
excursions of a few time units, so held rates are biased where the free runs spend
little time. A weighted ensemble of free walkers in bins of n_left
(``particles.ensemble``) measures them without holding; every block of iterations of
every replica is a batch of the error (every replica, when there are enough of them).
What a chain predicts from the table gets its error from a delete-one jackknife over
these batches, since the rates of one bin's occupations err together.

**Both sides.** The box is mirror-symmetric: the left side emitting at n_left = n and the
right side emitting at n_left = N - n are two measurements of one rate F(N_side = n) (the
flux out of a compartment of n discs while the other holds N - n). So windows cover
n_left from N/2 up only: there the left side gives F(N_side >= N/2) and the right side
F(N_side <= N/2), every rate once, for half the work of covering both halves.

Below the smallest measured N_side the flux continues as F ~ N_side^2, the dilute limit of
every column theory (``reduced.theory.models.TabulatedFlux``): a nearly empty compartment
emits too rarely to measure in any budget, and the chain never visits those states.

Every table has the columns ``N_side, attempts, time, F, F_err, F_err_poisson, batches,
edge_distance`` (:data:`COLUMNS`).
"""

import math

import numpy as np
import pandas as pd

from reduced.core.estimators import jackknife_error
from reduced.core.validation import (
    array,
    check_memory,
    check_work,
    instance,
    integer,
    integer_array,
    positive,
)
from reduced.theory.models import TabulatedFlux

MIN_ATTEMPTS = 25  # a rate from fewer attempts (relative error > 20%) is interpolated instead
MIN_BATCHES = 5  # an ensemble rate seen in fewer batches has no error worth the name: interpolated instead
COLUMNS = ["N_side", "attempts", "time", "F", "F_err", "F_err_poisson", "batches", "edge_distance"]


def same_run_rates(crossings, min_crossings=20):
    """F(N_side) pooled over free runs (both sides), with Poisson errors, at the
    occupations with at least ``min_crossings`` crossings; ``crossings`` is a list of
    ``Simulation.crossings()`` tables. Columns ``N_side, crossings, time, F, F_err``."""
    if isinstance(crossings, pd.DataFrame) or not isinstance(crossings, (list, tuple)) or not crossings:
        raise ValueError(f"crossings must be a non-empty list of Simulation.crossings() tables, got {crossings!r:.60}")
    for i, c in enumerate(crossings):
        _table(f"crossings[{i}]", c, ("side", "N_side", "crossings", "time"))
    min_crossings = integer("min_crossings", min_crossings, lo=1)
    df = pd.concat(crossings)
    df = df[df.side == "both"].groupby("N_side", as_index=False)[["crossings", "time"]].sum()
    df = df[df.crossings >= min_crossings]
    df["F"] = df.crossings / df.time
    df["F_err"] = np.sqrt(df.crossings) / df.time
    return df


def passage_rate(crossings):
    """The slit passages per unit time nu of a free two-compartment run, both directions
    together: the jump rate of n_left, the nu of ``R(dt) = Var[n_left(t + dt) -
    n_left(t)] / (nu dt)`` (``reduced.core.estimators.increment_ratio``,
    ``reduced.core.estimators.slow_dynamics``). For a run of the chain the same number is
    ``result.events / t_end``.

    Parameters
    ----------
    crossings : pandas.DataFrame
        A ``Simulation.crossings()`` table of two compartments (rows of sides "left",
        "right" and "both"), since the last reset.

    Returns
    -------
    float
        The crossings of both sides over the time measured (the left side's times add up
        to it).
    """
    _table("crossings", crossings, ("side", "crossings", "time"))
    left = crossings[crossings.side == "left"]
    T = float(left.time.sum())
    if not T > 0:
        raise ValueError("crossings: no measured time on the left side (a two-compartment run's table, after a run)")
    return float(crossings[crossings.side.isin(("left", "right"))].crossings.sum()) / T


def measured_flux_model(crossings, N):
    """(``TabulatedFlux``, the rows used) from one ``Simulation.crossings()`` table (the
    pooled "both" rows with at least one crossing). Occupations the run never emitted
    from are filled by linear extrapolation of ln F in N_side from the nearest three
    measured points: the chain needs a rate in every state, and unvisited states carry no
    weight in the passage."""
    _table("crossings", crossings, ("side", "N_side", "crossings", "F"))
    N = integer("N", N, lo=1)
    check_memory(32.0 * (N + 1), f"N = {N} (a rate at every n_side = 1..N)")
    b = crossings[(crossings.side == "both") & (crossings.crossings > 0)]
    n = integer_array("crossings.N_side", b.N_side.to_numpy(), lo=1, hi=N).astype(float)
    lF = np.log(array("crossings.F", b.F.to_numpy(float), lo=0.0, lo_open=True))
    if n.size < 3:
        raise ValueError(f"crossings: {n.size} occupations with crossings; a flux table needs at least 3")
    if n.max() < N:
        k = np.polyfit(n[-3:], lF[-3:], 1)
        extra = np.arange(n.max() + 1, N + 1, dtype=float)
        n, lF = np.concatenate([n, extra]), np.concatenate([lF, np.polyval(k, extra)])
    return TabulatedFlux(N, n, np.exp(lF)), b


def windows(N, width, margin, n_min=1):
    """``[(lo, hi, c_lo, c_hi)]``: the windows and the central occupations read from each,
    covering n_left = N - N // 2 .. N - n_min once. By the mirror symmetry that is every
    n_side once: the left side emits at n_side = n_left >= N/2, the right side at
    n_side = N - n_left <= N/2.

    Parameters
    ----------
    N : int
        Discs (>= 2).
    width : int
        States of n_left per window, in [2 margin + 1, N + 1].
    margin : int
        States at each edge whose rates are not read (>= 0).
    n_min : int
        Smallest n_side covered, in [0, N // 2].
    """
    N = integer("N", N, lo=2)
    margin = integer("margin", margin, lo=0)
    if margin > N // 2:
        raise ValueError(f"margin must be an integer in [0, N // 2] = [0, {N // 2}] (N = {N}), got {margin}")
    width = integer("width", width)
    if not 2 * margin + 1 <= width <= N + 1:  # else no centre is left, or the window leaves the box
        raise ValueError(f"width must be an integer in [2 margin + 1, N + 1] = [{2 * margin + 1}, {N + 1}] "
                         f"(margin = {margin} states off each edge leave a centre; n_left = 0..N = {N}), got {width}")
    n_min = integer("n_min", n_min, lo=0)
    if n_min > N // 2:
        raise ValueError(f"n_min must be an integer in [0, N // 2] = [0, {N // 2}] (N = {N}), got {n_min}")
    step = width - 2 * margin
    count = (N // 2 - n_min) / step + 1.0
    check_memory(200.0 * count, f"N = {N} in windows of width = {width} with margin = {margin}: {count:.3g} windows")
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


def window_chunks(sim, window, centre, target, chunk, t_max):
    """Measure a run held in ``window = (lo, hi)`` (``sim``, a two-compartment
    :class:`particles.Simulation` held there) in chunks of ``chunk`` time units, until
    the occupations of ``centre = (c_lo, c_hi)`` have ``target`` attempts from both sides
    or the chunks reach ``t_max``. Returns per chunk, over n_left = lo..hi, the attempts
    of each side (``left_attempts`` at N_side = n_left, ``right_attempts`` at
    N_side = N - n_left) and the time spent there (``time``)."""
    from .simulation import Simulation

    instance("sim", sim, Simulation, "a particles.Simulation of two compartments")
    if sim.mode != "two-compartment":
        raise ValueError(f"sim must be a Simulation of two compartments (a window holds n_left), got mode {sim.mode!r}")
    N = sim.N
    lo, hi = _pair("window", window, 0, N)
    c_lo, c_hi = _pair("centre", centre, lo, hi)
    target = integer("target", target, lo=1)
    chunk = positive("chunk", chunk)
    t_max = positive("t_max", t_max)
    n_chunks = t_max / chunk + 1.0  # may exceed every int
    # the events of the run, and per chunk a crossings table of the N + 1 occupations
    check_work(max(t_max, chunk) * sim.events_per_time() + n_chunks * (N + 1.0),
               f"t_max = {t_max:g} in chunks of chunk = {chunk:g} ({n_chunks:.3g} chunks)", "lower t_max or raise chunk")
    check_memory(32.0 * n_chunks * (hi - lo + 1), f"t_max / chunk = {n_chunks:.3g} chunks of the window's "
                 f"{hi - lo + 1} occupations", "raise chunk")
    states = np.arange(lo, hi + 1)
    central = (states >= c_lo) & (states <= c_hi)
    chunks = []
    while True:
        sim.reset_averages()
        sim.run(t=chunk, progress=False)
        x = sim.crossings()
        left = x[x.side == "left"].set_index("N_side")
        right = x[x.side == "right"].set_index("N_side")
        # at occupation n_left the left emits with N_side = n_left, the right with N - n_left
        chunks.append({"n_left": states,
                       "left_attempts": left.attempts.reindex(states, fill_value=0).to_numpy(),
                       "right_attempts": right.attempts.reindex(N - states, fill_value=0).to_numpy(),
                       "time": left.time.reindex(states, fill_value=0.0).to_numpy()})
        low = min(sum(c[k] for c in chunks)[central].min() for k in ("left_attempts", "right_attempts"))
        if low >= target or len(chunks) * chunk >= t_max:
            return chunks


def pooled_rates(results, N, target):
    """F(n_side) with its batch-means standard error from windowed runs (``results``: one
    ``{"window": (lo, hi), "chunks": window_chunks(...)}`` per window), from the most central data that
    suffice: for each n_side the measurements (both sides, every window) are taken in
    order of their distance from a window's edge, the farthest first, until they hold
    ``target`` attempts (or all are used). ``edge_distance`` is the smallest distance
    used: 0 means the rate rests on a window's edge, where the reflection perturbs the gas
    near the slit (occupations a window cannot hold from its centre: far downhill of the
    stable states the drift keeps the run at the edge nearer to them)."""
    N = integer("N", N, lo=1)
    target = positive("target", target)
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
    return pd.DataFrame(rows, columns=COLUMNS)


def ensemble_batches(blocks):
    """(attempts, time), each of shape (batches, N + 1) indexed by n_side, from the
    ``blocks`` of weighted-ensemble replicas (one ``particles.ensemble.weighted_ensemble``
    result's ``.blocks`` per replica, shape (blocks, 3, N + 1)); at n_left = n the left side emits with N_side = n (a jump
    down), the right side with N_side = N - n (a jump up), so both measure F(n_side)
    from the same walkers. With at least ``MIN_BATCHES`` replicas each replica is a
    batch: the blocks of one replica share the lineages of its walkers (at fig3's
    h = 0.75 the spread between 8 replicas is twice what their blocks suggest). With
    fewer, every block of every replica is a batch."""
    blocks = _blocks(blocks)
    a = np.stack([b[:, 2, :] + b[:, 1, ::-1] for b in blocks])  # (replicas, blocks, N + 1)
    t = np.stack([b[:, 0, :] + b[:, 0, ::-1] for b in blocks])
    if len(blocks) >= MIN_BATCHES:
        return a.sum(axis=1), t.sum(axis=1)
    return a.reshape(-1, a.shape[-1]), t.reshape(-1, t.shape[-1])


def ensemble_rates(blocks, N):
    """F(n_side) with its batch-means standard error from the ``blocks`` of
    weighted-ensemble replicas (:func:`ensemble_batches`, :func:`batch_rates`)."""
    N = integer("N", N, lo=1)
    blocks = _blocks(blocks)
    if blocks[0].shape[2] != N + 1:
        raise ValueError(f"blocks must be indexed by n_left = 0..N = {N} (last axis N + 1 = {N + 1}), got shape "
                         f"{blocks[0].shape}")
    return batch_rates(*ensemble_batches(blocks), N)


def batch_rates(a, t, N):
    """F(n_side) = attempts / time with its batch-means standard error, from the
    ensemble's batches ``a``, ``t`` (shape (batches, N + 1)). ``attempts`` is the
    effective number (F / F_err)^2 (the weighted counts are fractions of one walker's
    weight). Occupations seen in fewer than ``MIN_BATCHES`` batches are left out (the
    chain's model interpolates there)."""
    a, t, N = _batches(a, t, N)
    rows = []
    for k in range(N + 1):
        T, A = t[:, k].sum(), a[:, k].sum()
        if T <= 0.0 or A <= 0.0:
            continue
        F = A / T
        used = t[:, k] > 0
        mk = int(used.sum())
        if mk < MIN_BATCHES:
            continue
        se = math.sqrt(np.sum((a[used, k] - F * t[used, k]) ** 2) * mk / (mk - 1)) / T
        if se <= 0.0:
            continue
        rows.append(dict(N_side=int(k), attempts=int(round((F / se) ** 2)), time=float(T), F=F, F_err=se,
                         F_err_poisson=math.nan, batches=mk, edge_distance=math.nan))
    return pd.DataFrame(rows, columns=COLUMNS)


def jackknife(batches, N, statistic):
    """Delete-one jackknife of ``statistic(table)`` (a number or a tuple of numbers) over
    the ensemble's batches: (its value on every batch, its standard error). Unlike the
    per-rate errors it carries the correlation between the rates of neighbouring
    occupations, which the walkers of one bin share with their past.

    Every left-out table keeps the occupations of the whole table and their books
    (``attempts``, ``F_err``, which decide what the chain's model interpolates), and
    only its rates F change: the statistic then varies with the data alone, not with
    which occupations pass the table's thresholds (with exactly ``MIN_BATCHES``
    batches no occupation would pass them once one batch is out)."""
    if isinstance(batches, (str, bytes)) or not hasattr(batches, "__len__") or len(batches) != 2:
        raise ValueError(f"batches must be the pair (attempts, time) of ensemble_batches, got {batches!r:.60}")
    a, t, N = _batches(*batches, N, names=("batches[0] (attempts)", "batches[1] (time)"))
    if a.shape[0] < 2:
        raise ValueError(f"batches must hold at least 2 batches (one is left out at a time), got {a.shape[0]}")
    if not callable(statistic):
        raise TypeError(f"statistic must be a callable of a rate table, got {statistic!r:.60}")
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
    _table("table", table, ("F", "F_err"))
    array("table.F", table.F.to_numpy(float), lo=0.0, lo_open=True)
    array("table.F_err", table.F_err.to_numpy(float), lo=0.0)
    instance("rng", rng, np.random.Generator, "a numpy.random.Generator")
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
    N = integer("N", N, lo=1)
    check_memory(32.0 * (N + 1), f"N = {N} (a rate at every n_side = 1..N)")
    _table("table", table, ("N_side", "F", "attempts"))
    integer_array("table.N_side", table.N_side.to_numpy(), lo=1, hi=N)  # a compartment holds at most N discs
    array("table.F", table.F.to_numpy(float), lo=0.0)
    t = table[(table.F > 0) & (table.attempts >= MIN_ATTEMPTS)]
    n, lF = t.N_side.to_numpy(float), np.log(t.F.to_numpy(float))
    if n.size < 3:
        raise ValueError(f"the windowed rates hold {n.size} measured occupations; at least 3 are needed")
    if n[-1] < N:
        extra = np.arange(n[-1] + 1, N + 1, dtype=float)
        n, lF = np.concatenate([n, extra]), np.concatenate([lF, lF[-1] + 2.0 * np.log(extra / n[-1])])
    return TabulatedFlux(N, n, np.exp(lF))


def _table(name, table, columns):
    """A DataFrame holding ``columns``."""
    instance(name, table, pd.DataFrame, "a pandas.DataFrame")
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ValueError(f"{name} must have the columns {', '.join(columns)}; missing {', '.join(missing)}")
    return table


def _pair(name, value, lo, hi):
    """(a, b), integers with lo <= a <= b <= hi."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ValueError(f"{name} must be a pair (lo, hi) of counts, got {value!r:.60}")
    a = integer(f"{name}[0]", value[0], lo=lo, hi=hi)
    return a, integer(f"{name}[1]", value[1], lo=a, hi=hi)


def _blocks(blocks):
    """The replicas' blocks, each (blocks, 3, N + 1) of the same shape, as arrays."""
    if isinstance(blocks, (str, bytes)) or not hasattr(blocks, "__len__") or len(blocks) < 1:
        raise ValueError(f"blocks must be a non-empty list of the replicas' .blocks, got {blocks!r:.60}")
    out = [array(f"blocks[{i}]", b, lo=0.0, ndim=3) for i, b in enumerate(blocks)]
    for i, b in enumerate(out):
        if b.shape[1] != 3 or b.shape[2] < 2 or b.shape != out[0].shape:
            raise ValueError(f"blocks[{i}] must have the shape (blocks, 3, N + 1) of blocks[0] = {out[0].shape}, "
                             f"got {b.shape}")
    return out


def _batches(a, t, N, names=("a", "t")):
    """The ensemble's batches (attempts, time), each (batches, N + 1), checked."""
    N = integer("N", N, lo=1)
    a = array(names[0], a, lo=0.0, ndim=2)
    if a.shape[1] != N + 1:
        raise ValueError(f"{names[0]} must have shape (batches, N + 1) = (batches, {N + 1}): one column per "
                         f"n_side = 0..N, got {a.shape}")
    return a, array(names[1], t, lo=0.0, shape=a.shape), N


__all__ = ["same_run_rates", "measured_flux_model", "windows", "window_chunks", "pooled_rates", "ensemble_batches",
           "ensemble_rates", "batch_rates", "jackknife", "resampled", "windowed_model", "COLUMNS", "MIN_ATTEMPTS",
           "MIN_BATCHES"]
