"""Private numba kernels of the splitting estimator (``splitting.dynamics`` validates and
documents): batches of independent trial trajectories, each run from its start state
until the order parameter reaches ``hi`` (code 1), falls to ``lo`` (code 0), or a step
cap is hit (code -1). Plain arrays in, no validation.

Trials are dealt to a fixed number of *lanes*, lane L running trials L, L+K, L+2K, ...
in order with its own xoshiro256** state (``reduced.core._rng``), so results depend on the
seed only, never on the number of threads, nor on whether the serial or the
``_parallel`` driver ran (lanes over numba threads: worth it only for big batches,
since starting and joining the threads costs ~0.1-5 ms, more on a loaded machine).
Lane states are updated in place and carry over from one batch to the next.

A call runs at most ``budget`` events or steps per lane and returns the number of lanes
with trials left; the lane's current trial (a row of :data:`CHAIN_CARRY` or
:data:`SDE_CARRY`) is carried to the next call, so a single long trial can be
interrupted (Ctrl-C reaches Python between calls) and chunk boundaries change no number.
The steps are the simulations' own: ``_gillespie.ssa_jump`` and ``_langevin.step``.
"""

import math

from numba import njit, prange
import numpy as np

from reduced.chain._gillespie import ssa_jump
from reduced.chain._langevin import increment, step
from reduced.core._rng import uniform

# a lane's current trial: its index, state, elapsed time (kernel units), running
# maximum and events (chain) or steps (SDE) so far
CHAIN_CARRY = np.dtype([("i", np.int64), ("n", np.int64), ("t", np.float64), ("top", np.int64),
                        ("events", np.int64)], align=True)
SDE_CARRY = np.dtype([("i", np.int64), ("x", np.float64), ("top", np.float64), ("steps", np.int64)],
                     align=True)


def new_carry(dtype, start, n_lanes):
    """Lane rows of ``dtype`` for a batch with start states ``start``: lane L begins
    with trial L (lanes beyond the batch are idle)."""
    c = np.zeros(n_lanes, dtype=dtype)
    c["i"] = np.arange(n_lanes)
    busy = c["i"] < len(start)
    x = "n" if "n" in dtype.names else "x"
    c[x][busy] = start[c["i"][busy]]
    c["top"] = c[x]
    return c


@njit(cache=True)
def _chain_lane(L, n0, lanes, carry, p_up, inv_up, inv_dn, hold, lo, hi, max_events, budget,
                n_out, t_out, code_out, max_out, ev_out):
    """Exact SSA of the birth-death chain for the trials of lane L, at most ``budget``
    events. A trial ends when n >= hi or n <= lo (checked before every jump, so a start
    already past a boundary ends at once with zero duration). Times in kernel units
    (1/R_max); ``max_out`` is the largest n visited. Returns 1 if the lane has trials left."""
    K = lanes.shape[0]
    m = n0.shape[0]
    c = carry[L]
    i, n, t, nmax, ev = c.i, c.n, c.t, c.top, c.events
    if i >= m:
        return 0
    s0, s1, s2, s3 = lanes[L, 0], lanes[L, 1], lanes[L, 2], lanes[L, 3]
    todo = budget
    while i < m:
        code = -1
        paused = False
        while True:
            if n >= hi:
                code = 1
                break
            if n <= lo:
                code = 0
                break
            if ev >= max_events:
                break
            if todo == 0:
                paused = True
                break
            todo -= 1
            u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            t, up = ssa_jump(u, t, p_up[n], inv_up[n], inv_dn[n], hold[n])
            n += 2 * up - 1
            ev += 1
            if n > nmax:
                nmax = n
        if paused:
            break
        n_out[i] = n
        t_out[i] = t
        code_out[i] = code
        max_out[i] = nmax
        ev_out[i] = ev
        i += K
        if i < m:
            n = n0[i]
            t = 0.0
            nmax = n
            ev = 0
    c.i, c.n, c.t, c.top, c.events = i, n, t, nmax, ev
    lanes[L, 0], lanes[L, 1], lanes[L, 2], lanes[L, 3] = s0, s1, s2, s3
    return 1 if i < m else 0


@njit(cache=True)
def chain_trials(n0, lanes, carry, p_up, inv_up, inv_dn, hold, lo, hi, max_events, budget,
                 n_out, t_out, code_out, max_out, ev_out):
    """All lanes in this thread (small batches: no thread start-up and join)."""
    left = 0
    for L in range(lanes.shape[0]):
        left += _chain_lane(L, n0, lanes, carry, p_up, inv_up, inv_dn, hold, lo, hi, max_events, budget,
                            n_out, t_out, code_out, max_out, ev_out)
    return left


@njit(cache=True, parallel=True)
def chain_trials_parallel(n0, lanes, carry, p_up, inv_up, inv_dn, hold, lo, hi, max_events, budget,
                          n_out, t_out, code_out, max_out, ev_out):
    """Lanes over the numba threads; the same numbers as :func:`chain_trials`."""
    left = 0
    for L in prange(lanes.shape[0]):
        left += _chain_lane(L, n0, lanes, carry, p_up, inv_up, inv_dn, hold, lo, hi, max_events, budget,
                            n_out, t_out, code_out, max_out, ev_out)
    return left


@njit(cache=True)
def _sde_lane(L, x0, lanes, carry, tab, dt, scheme, lo, hi, max_steps, budget,
              x_out, t_out, code_out, max_out, steps_out):
    """Trials of lane L of the Ito SDE on the packed table ``tab`` (``SDETable.packed``),
    at most ``budget`` steps, ending when x >= hi or x <= lo, checked after every step
    (and before the first). The end state is the first sampled point past the boundary
    (it overshoots by O(b sqrt(dt))). Returns 1 if the lane has trials left."""
    K = lanes.shape[0]
    m = x0.shape[0]
    G = tab.shape[0] - 1
    sq = math.sqrt(dt)
    sq3 = math.sqrt(3.0 * dt)
    c = carry[L]
    i, x, xmax, k = c.i, c.x, c.top, c.steps
    if i >= m:
        return 0
    s0, s1, s2, s3 = lanes[L, 0], lanes[L, 1], lanes[L, 2], lanes[L, 3]
    todo = budget
    while i < m:
        code = -1
        paused = False
        while True:
            if x >= hi:
                code = 1
                break
            if x <= lo:
                code = 0
                break
            if k >= max_steps:
                break
            if todo == 0:
                paused = True
                break
            todo -= 1
            z, s0, s1, s2, s3 = increment(scheme, sq, sq3, s0, s1, s2, s3)
            x, _ = step(tab, G, x, z, dt, sq, scheme)
            k += 1
            if x > xmax:
                xmax = x
        if paused:
            break
        x_out[i] = x
        t_out[i] = k * dt
        code_out[i] = code
        max_out[i] = xmax
        steps_out[i] = k
        i += K
        if i < m:
            x = x0[i]
            xmax = x
            k = 0
    c.i, c.x, c.top, c.steps = i, x, xmax, k
    lanes[L, 0], lanes[L, 1], lanes[L, 2], lanes[L, 3] = s0, s1, s2, s3
    return 1 if i < m else 0


@njit(cache=True)
def sde_trials(x0, lanes, carry, tab, dt, scheme, lo, hi, max_steps, budget,
               x_out, t_out, code_out, max_out, steps_out):
    """All lanes in this thread."""
    left = 0
    for L in range(lanes.shape[0]):
        left += _sde_lane(L, x0, lanes, carry, tab, dt, scheme, lo, hi, max_steps, budget,
                          x_out, t_out, code_out, max_out, steps_out)
    return left


@njit(cache=True, parallel=True)
def sde_trials_parallel(x0, lanes, carry, tab, dt, scheme, lo, hi, max_steps, budget,
                        x_out, t_out, code_out, max_out, steps_out):
    """Lanes over the numba threads; the same numbers as :func:`sde_trials`."""
    left = 0
    for L in prange(lanes.shape[0]):
        left += _sde_lane(L, x0, lanes, carry, tab, dt, scheme, lo, hi, max_steps, budget,
                          x_out, t_out, code_out, max_out, steps_out)
    return left
