"""Private numba kernels of the splitting estimator (``splitting.dynamics`` validates and
documents): batches of independent trial trajectories, each run from its start state
until the order parameter reaches ``hi`` (code 1), falls to ``lo`` (code 0), or a step
cap is hit (code -1). Plain arrays and bundles in, no validation.

Trials are dealt to a fixed number of *lanes*, lane L running trials L, L+K, L+2K, ...
in order with its own xoshiro256** state (``reduced.core._rng``), so results depend on the
seed only, never on the number of threads, nor on whether the serial or the
``_parallel`` driver ran (lanes over numba threads: worth it only for big batches,
since starting and joining the threads costs ~0.1-5 ms, more on a loaded machine).
Lane states are updated in place and carry over from one batch to the next.

A call runs at most ``budget`` events or steps per lane and returns the number of lanes
with trials left; the lane's current trial (a row of :data:`LANE_INT` or
:data:`LANE_REAL`) is carried to the next call, so a single long trial can be
interrupted (Ctrl-C reaches Python between calls) and chunk boundaries change no number.

The lane loop and its two drivers are written once (:func:`lane`, :func:`serial`,
:func:`parallel`); a dynamics plugs its step into the loop, four inline kernels passed
as arguments (see :func:`lane`; as in ``reduced.chain._gillespie.direct_chunk``, not in
a tuple, through which numba would call rather than inline them), and gets three cached
functions of one line each: its lane, compiled without reference counting (numba's
``_nrt=False``: a lane allocates nothing, its scratch comes in its bundle; with it on, a
lane's arrays were counted at every step), and the serial and parallel drivers over it.
(Numba caches module-level functions, not the closures a factory would make: their
cache key changes from one process to the next.) The steps are the simulations' own:
``_gillespie.ssa_jump`` and ``_langevin.step`` here, the K-compartment chain's in
``reduced.compartments._gillespie``.
"""

from collections import namedtuple

from numba import njit, prange, uint64
import numpy as np

from reduced.chain._gillespie import ssa_jump
from reduced.chain._langevin import increment, step
from reduced.core._rng import uniform


def lane_dtype(order):
    """A lane's current trial: its index, order parameter y (of dtype ``order``), elapsed
    time (kernel units), running maximum of y, and work (events or steps) so far."""
    return np.dtype([("i", np.int64), ("y", order), ("t", np.float64), ("top", order), ("work", np.int64)],
                    align=True)


LANE_INT = lane_dtype(np.int64)  # the chains: y a count (or sum_k w_k N_k)
LANE_REAL = lane_dtype(np.float64)  # the SDE: y = eps

Batch = namedtuple("Batch", "start streams carry lo hi cap budget")
"""A batch dealt to lanes: the trials' start states, the lanes' generator states (one row
per lane) and carried trials, the boundaries, the work cap per trial and the work per
lane and call."""
Ends = namedtuple("Ends", "state t code top work")
"""Per trial: end state, duration (kernel units), code, largest y visited, work."""


def new_carry(dtype, start, n_lanes):
    """Lane rows of ``dtype`` for a batch with start states ``start``: lane L begins
    with trial L (lanes beyond the batch are idle)."""
    c = np.zeros(n_lanes, dtype=dtype)
    c["i"] = np.arange(n_lanes)
    busy = c["i"] < len(start)
    c["y"][busy] = start[c["i"][busy]]
    c["top"] = c["y"]
    return c


@njit(inline="always")
def lane(L, batch, dyn, out, context, begin, advance, put):
    """The trials of lane L, at most ``batch.budget`` events or steps. A trial ends when
    y >= hi or y <= lo, checked before every step (so a start already past a boundary
    ends at once with zero duration), or at the cap. Returns 1 if the lane has trials
    left.

    The dynamics' part, on its bundle ``dyn``: ``context(dyn, L) -> x`` the arrays lane L
    keeps besides y, updated in place (its counts and rates; None for a chain),
    ``begin(dyn, start, i, x) -> y`` trial i set up, ``advance(dyn, y, x, t, work, cap,
    rng) -> (y, t, work, rng)`` one event or step (work = cap: stuck for ever), ``put(dyn,
    out, i, y, x, t, work)`` the end state and duration written. x is not reassigned in
    the loop (its arrays change in place; with reference counting on, a tuple of arrays
    carried through the loop was counted at every step)."""
    n_lanes = batch.streams.shape[0]
    m = batch.start.shape[0]
    c = batch.carry[L]
    i, y, t, top, work = c.i, c.y, c.t, c.top, c.work
    if i >= m:
        return 0
    x = context(dyn, L)
    st = batch.streams
    rng = (st[L, 0], st[L, 1], st[L, 2], st[L, 3])
    lo, hi, cap = batch.lo, batch.hi, batch.cap
    todo = batch.budget
    while i < m:
        code = -1
        paused = False
        while True:
            if y >= hi:
                code = 1
                break
            if y <= lo:
                code = 0
                break
            if work >= cap:
                break
            if todo == 0:
                paused = True
                break
            todo -= 1
            y, t, work, rng = advance(dyn, y, x, t, work, cap, rng)
            if y > top:
                top = y
        if paused:
            break
        put(dyn, out, i, y, x, t, work)
        out.code[i] = code
        out.top[i] = top
        out.work[i] = work
        i += n_lanes
        if i < m:
            y = begin(dyn, batch.start, i, x)
            t = 0.0
            top = y
            work = 0
    c.i, c.y, c.t, c.top, c.work = i, y, t, top, work
    st[L, 0], st[L, 1], st[L, 2], st[L, 3] = rng
    return 1 if i < m else 0


@njit(inline="always")
def serial(batch, dyn, out, one_lane):
    """All lanes in this thread (small batches: no thread start-up and join);
    ``one_lane(L, batch, dyn, out)`` is the dynamics' compiled :func:`lane`."""
    left = 0
    for L in range(batch.streams.shape[0]):
        left += one_lane(L, batch, dyn, out)
    return left


@njit(inline="always")
def parallel(batch, dyn, out, one_lane):
    """Lanes over the numba threads; the same numbers as :func:`serial`."""
    left = 0
    for L in prange(batch.streams.shape[0]):
        left += one_lane(L, batch, dyn, out)
    return left


@njit(inline="always")
def no_context(dyn, L):
    """A chain's lane keeps nothing besides y."""
    return None


@njit(inline="always")
def begin_at(dyn, start, i, x):
    """Trial i starts at y = start[i]."""
    return start[i]


@njit(inline="always")
def _chain_advance(tabs, n, x, t, ev, cap, rng):
    """One exact SSA jump of the birth-death chain (times in kernel units, 1/R_max)."""
    i = uint64(n)  # n >= 0: an unsigned index spares numba's negative-index wraparound
    u, s0, s1, s2, s3 = uniform(rng[0], rng[1], rng[2], rng[3])
    t, up = ssa_jump(u, t, tabs.p_up[i], tabs.inv_up[i], tabs.inv_dn[i], tabs.hold[i], True)
    return n + 2 * up - 1, t, ev + 1, (s0, s1, s2, s3)


@njit(inline="always")
def _chain_put(tabs, out, i, n, x, t, ev):
    out.state[i] = n
    out.t[i] = t


@njit(inline="always")
def _sde_advance(sde, y, x, t, k, cap, rng):
    """One step of the Ito SDE on the packed table (``SDETable.packed``). The end state is
    the first sampled point past the boundary (it overshoots by O(b sqrt(dt)))."""
    z, s0, s1, s2, s3 = increment(sde, rng[0], rng[1], rng[2], rng[3])
    y, _ = step(sde, y, z)
    return y, t, k + 1, (s0, s1, s2, s3)


@njit(inline="always")
def _sde_put(sde, out, i, y, x, t, k):
    out.state[i] = y
    out.t[i] = k * sde.dt


@njit(cache=True, _nrt=False)
def _chain_lane(L, batch, tabs, out):
    return lane(L, batch, tabs, out, no_context, begin_at, _chain_advance, _chain_put)


@njit(cache=True)
def chain_trials(batch, tabs, out):
    """Exact SSA of the birth-death chain (``reduced.chain._gillespie.Tables``), all lanes
    in this thread."""
    return serial(batch, tabs, out, _chain_lane)


@njit(cache=True, parallel=True)
def chain_trials_parallel(batch, tabs, out):
    """:func:`chain_trials` with the lanes over the numba threads (the same numbers)."""
    return parallel(batch, tabs, out, _chain_lane)


@njit(cache=True, _nrt=False)
def _sde_lane(L, batch, sde, out):
    return lane(L, batch, sde, out, no_context, begin_at, _sde_advance, _sde_put)


@njit(cache=True)
def sde_trials(batch, sde, out):
    """The Ito SDE (a ``reduced.chain._langevin.Sde``), all lanes in this thread;
    durations are steps times dt."""
    return serial(batch, sde, out, _sde_lane)


@njit(cache=True, parallel=True)
def sde_trials_parallel(batch, sde, out):
    """:func:`sde_trials` with the lanes over the numba threads (the same numbers)."""
    return parallel(batch, sde, out, _sde_lane)
