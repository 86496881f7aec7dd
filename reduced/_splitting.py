"""Private numba kernels of the splitting estimator (``splitting.py`` validates and
documents): batches of independent trial trajectories, each run from its start state
until the order parameter reaches ``hi`` (code 1), falls to ``lo`` (code 0), or a step
cap is hit (code -1). Plain arrays in, no validation.

Trials are dealt to a fixed number of *lanes*, lane L running trials L, L+K, L+2K, ...
in order with its own xoshiro256** state (``_rng``), so results depend on the seed only,
never on the number of threads, nor on whether the serial or the ``_parallel`` driver
ran (lanes over numba threads: worth it only for big batches, since starting and
joining the threads costs ~0.1-5 ms, more on a loaded machine). Lane states are
updated in place and carry over from one batch to the next.
"""

import math

from numba import njit, prange

from ._gillespie import ssa_jump
from ._langevin import increment, step
from ._rng import uniform


@njit(cache=True)
def _chain_lane(L, n0, lanes, p_up, inv_up, inv_dn, hold, lo, hi, max_events,
                n_out, t_out, code_out, max_out, ev_out):
    """Exact SSA of the birth-death chain (``_gillespie.ssa_jump``) for the trials of
    lane L. A trial ends when n >= hi or n <= lo (checked before
    every jump, so a start already past a boundary ends at once with zero duration).
    Times in kernel units (1/R_max); ``max_out`` is the largest n visited."""
    K = lanes.shape[0]
    s0, s1, s2, s3 = lanes[L, 0], lanes[L, 1], lanes[L, 2], lanes[L, 3]
    for i in range(L, n0.shape[0], K):
        n = n0[i]
        t = 0.0
        nmax = n
        ev = 0
        code = -1
        while True:
            if n >= hi:
                code = 1
                break
            if n <= lo:
                code = 0
                break
            if ev >= max_events:
                break
            u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            t, up = ssa_jump(u, t, p_up[n], inv_up[n], inv_dn[n], hold[n])
            n += 2 * up - 1
            ev += 1
            if n > nmax:
                nmax = n
        n_out[i] = n
        t_out[i] = t
        code_out[i] = code
        max_out[i] = nmax
        ev_out[i] = ev
    lanes[L, 0], lanes[L, 1], lanes[L, 2], lanes[L, 3] = s0, s1, s2, s3


@njit(cache=True)
def chain_trials(n0, lanes, p_up, inv_up, inv_dn, hold, lo, hi, max_events,
                 n_out, t_out, code_out, max_out, ev_out):
    """All lanes in this thread (small batches: no thread start-up and join)."""
    for L in range(lanes.shape[0]):
        _chain_lane(L, n0, lanes, p_up, inv_up, inv_dn, hold, lo, hi, max_events,
                    n_out, t_out, code_out, max_out, ev_out)


@njit(cache=True, parallel=True)
def chain_trials_parallel(n0, lanes, p_up, inv_up, inv_dn, hold, lo, hi, max_events,
                          n_out, t_out, code_out, max_out, ev_out):
    """Lanes over the numba threads; the same numbers as :func:`chain_trials`."""
    for L in prange(lanes.shape[0]):
        _chain_lane(L, n0, lanes, p_up, inv_up, inv_dn, hold, lo, hi, max_events,
                    n_out, t_out, code_out, max_out, ev_out)


@njit(cache=True)
def _sde_lane(L, x0, lanes, tab, dt, scheme, lo, hi, max_steps,
              x_out, t_out, code_out, max_out, steps_out):
    """Trials of lane L of the Ito SDE on the packed table ``tab`` (``SDETable.packed``),
    ending when x >= hi or x <= lo, checked after every step (and before the first).
    The end state is the first sampled point past the boundary (it overshoots by
    O(b sqrt(dt)))."""
    K = lanes.shape[0]
    G = tab.shape[0] - 1
    sq = math.sqrt(dt)
    sq3 = math.sqrt(3.0 * dt)
    s0, s1, s2, s3 = lanes[L, 0], lanes[L, 1], lanes[L, 2], lanes[L, 3]
    for i in range(L, x0.shape[0], K):
        x = x0[i]
        xmax = x
        k = 0
        code = -1
        while True:
            if x >= hi:
                code = 1
                break
            if x <= lo:
                code = 0
                break
            if k >= max_steps:
                break
            z, s0, s1, s2, s3 = increment(scheme, sq, sq3, s0, s1, s2, s3)
            x, _ = step(tab, G, x, z, dt, sq, scheme)
            k += 1
            if x > xmax:
                xmax = x
        x_out[i] = x
        t_out[i] = k * dt
        code_out[i] = code
        max_out[i] = xmax
        steps_out[i] = k
    lanes[L, 0], lanes[L, 1], lanes[L, 2], lanes[L, 3] = s0, s1, s2, s3


@njit(cache=True)
def sde_trials(x0, lanes, tab, dt, scheme, lo, hi, max_steps,
               x_out, t_out, code_out, max_out, steps_out):
    """All lanes in this thread."""
    for L in range(lanes.shape[0]):
        _sde_lane(L, x0, lanes, tab, dt, scheme, lo, hi, max_steps,
                  x_out, t_out, code_out, max_out, steps_out)


@njit(cache=True, parallel=True)
def sde_trials_parallel(x0, lanes, tab, dt, scheme, lo, hi, max_steps,
                        x_out, t_out, code_out, max_out, steps_out):
    """Lanes over the numba threads; the same numbers as :func:`sde_trials`."""
    for L in prange(lanes.shape[0]):
        _sde_lane(L, x0, lanes, tab, dt, scheme, lo, hi, max_steps,
                  x_out, t_out, code_out, max_out, steps_out)
