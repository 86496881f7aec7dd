"""Private numba kernels for the birth-death chain n = n_left in {0..N} (docs/physics.md,
'The chain'): n -> n-1 at rate F(n), n -> n+1 at rate F(N-n). Plain arrays in, no
validation (``gillespie.py`` validates).

Time inside the kernels is in units of 1/R_max (all rates divided by the largest total
rate, a power of two, so the conversion back is exact); ``hold[n]`` is the mean holding
time 1/R(n) in those units, clamped to HOLD_MAX rather than inf (see gillespie.py).

The kernels run in chunks: a call advances each replica by at most ``budget`` events
(SSA) or loop steps (tau-leap) and returns the number of replicas not yet finished; the
replica's whole state (the row of ``carry``, of dtype :data:`CARRY`, and its generator
state) is carried to the next call, so chunk boundaries do not change any number and
Python gets control (Ctrl-C, progress) between calls.

Samples go through ``_recording.keep`` (all of them, or a histogram and block sums);
switching entries through ``_switching.enter``.
"""

import math

from numba import njit, prange
import numpy as np

from reduced.core._recording import HISTOGRAM, SAMPLES, keep
from reduced.core._rng import poisson, uniform
from reduced.core._switching import enter, initial_states

HOLD_MAX = 1e300

# what a replica carries from one kernel call to the next
CARRY = np.dtype([("n", np.int64), ("t", np.float64), ("k", np.int64), ("well", np.int64),
                  ("switches", np.int64), ("events", np.int64), ("leaps", np.int64),
                  ("clipped", np.int64), ("block", np.int64), ("pending", np.bool_),
                  ("t_next", np.float64), ("up_next", np.int64)], align=True)


def new_carry(n0, n_lo, n_hi):
    """Rows of :data:`CARRY` for replicas starting at n0 (time 0, nothing sampled yet)."""
    c = np.zeros(n0.shape[0], dtype=CARRY)
    c["n"] = n0
    c["well"] = initial_states(n0, n_lo, n_hi)
    return c


@njit(inline="always")
def ssa_jump(u, t, p_up, inv_up, inv_dn, hold):
    """The direct method's jump at time t with one uniform u on (0, 1), given the tables'
    entries at the current state: u < p_up picks the direction (up) and the same u,
    rescaled to (0, 1) within the chosen branch (conditional on the branch it is again
    uniform), gives the exponential holding time -log(u') hold. Returns (time of the
    jump, up).

    Written to compile without branches: the direction is a coin flip that the branch
    predictor loses half the time, so the branch's two arms are chosen by selects
    (``u - 0.0 == u`` exactly, so the numbers are those of the plain two-arm formula).
    Scalars rather than the tables are passed, so that no reference counting on arrays
    enters the event loop."""
    up = u < p_up
    off = 0.0 if up else p_up
    inv = inv_up if up else inv_dn
    return t - math.log((u - off) * inv) * hold, up


@njit(cache=True, parallel=True)
def ssa(carry, state, p_up, inv_up, inv_dn, hold, dt_s, n_samples, n_lo, n_hi, budget,
        mode, out, hist, mom, bounds, shift, mid, sw_t, sw_w):
    """Direct-method SSA (:func:`ssa_jump`), one uniform per event, about ``budget``
    events per replica and call (:func:`_ssa_chunk`). Sample k is n(k dt_s)."""
    left = 0
    for r in prange(carry.shape[0]):
        if mode == SAMPLES:
            left += _ssa_samples(r, carry, state, p_up, inv_up, inv_dn, hold, dt_s, n_samples, n_lo, n_hi, budget,
                                 out, hist, mom, bounds, shift, mid, sw_t, sw_w)
        else:
            left += _ssa_histogram(r, carry, state, p_up, inv_up, inv_dn, hold, dt_s, n_samples, n_lo, n_hi,
                                   budget, out, hist, mom, bounds, shift, mid, sw_t, sw_w)
    return left


# One compiled replica loop per recording mode, without reference counting (numba's
# _nrt=False: a chunk allocates nothing; with it on, SSA lost ~25 % per event): the mode is
# then a constant, and the other mode's code and arrays leave the event loop (with the
# mode a variable, the loop took 141 instead of 125 instructions per event, measured with
# cachegrind; a called helper for the samples instead cost a fifth of the speed when
# samples are dense).
@njit(cache=True, _nrt=False)
def _ssa_samples(r, carry, state, p_up, inv_up, inv_dn, hold, dt_s, n_samples, n_lo, n_hi, budget,
                 out, hist, mom, bounds, shift, mid, sw_t, sw_w):
    return _ssa_chunk(r, SAMPLES, carry, state, p_up, inv_up, inv_dn, hold, dt_s, n_samples, n_lo, n_hi, budget,
                      out, hist, mom, bounds, shift, mid, sw_t, sw_w)


@njit(cache=True, _nrt=False)
def _ssa_histogram(r, carry, state, p_up, inv_up, inv_dn, hold, dt_s, n_samples, n_lo, n_hi, budget,
                   out, hist, mom, bounds, shift, mid, sw_t, sw_w):
    return _ssa_chunk(r, HISTOGRAM, carry, state, p_up, inv_up, inv_dn, hold, dt_s, n_samples, n_lo, n_hi, budget,
                      out, hist, mom, bounds, shift, mid, sw_t, sw_w)


@njit(inline="always")
def _ssa_chunk(r, mode, carry, state, p_up, inv_up, inv_dn, hold, dt_s, n_samples, n_lo, n_hi, budget,
               out, hist, mom, bounds, shift, mid, sw_t, sw_w):
    """One replica's chunk; returns 1 if it is not finished.

    The event loop has a single comparison per event, of the jump time with the next
    "look" tb = min(next sampling time, next budget check) (a counter of its own cost
    ~10 % of the instructions per event: 141 against 129). Budget checks come every
    ``budget`` units of kernel time, in which at most about ``budget`` events happen,
    since every scaled rate is <= 1. A chunk that ends there has drawn its next jump and
    not made it: the jump is carried (``pending``) and made first in the next call, so
    chunk boundaries change no number."""
    c = carry[r]
    n, t, k, w, nsw, ev, b = c.n, c.t, c.k, c.well, c.switches, c.events, c.block
    if k >= n_samples:
        return 0
    s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
    if c.pending:  # the jump the last chunk drew and did not make
        t = c.t_next
        n += 2 * c.up_next - 1
        ev += 1
        w, nsw = enter(n, n_lo, n_hi, w, nsw, t, r, sw_t, sw_w)
        c.pending = False
    ts = k * dt_s  # the next sampling time
    ev_stop = ev + budget
    t_check = t + budget  # the next budget check, in kernel time
    tb = min(ts, t_check)
    while True:
        u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
        t_new, up = ssa_jump(u, t, p_up[n], inv_up[n], inv_dn[n], hold[n])
        if t_new > tb:  # past a sampling time or a budget check: rare
            while k < n_samples and ts < t_new:
                b = keep(mode, r, k, n, n, out, hist, mom, bounds, b, shift, mid)
                k += 1
                ts = k * dt_s
            if k >= n_samples:
                break
            if t_new > t_check:
                if ev >= ev_stop:
                    c.pending, c.t_next, c.up_next = True, t_new, up
                    break
                t_check = t_new + budget
            tb = min(ts, t_check)
        t = t_new
        n += 2 * up - 1
        ev += 1
        w, nsw = enter(n, n_lo, n_hi, w, nsw, t, r, sw_t, sw_w)
    c.n, c.t, c.k, c.well, c.switches, c.events, c.block = n, t, k, w, nsw, ev, b
    state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3
    return 1 if k < n_samples else 0


@njit(cache=True, parallel=True)
def tau_leap(carry, state, a_dn, a_up, tau, exact, p_up, hold, N, dt_s, n_samples,
             n_lo, n_hi, budget, mode, out, hist, mom, bounds, shift, mid, sw_t, sw_w):
    """Tau-leaping with a per-state leap length tau[n] (gillespie.py chooses it), up to
    ``budget`` leaps or exact steps per replica; in the states flagged ``exact`` (few
    events per leap) it takes single SSA steps instead (two uniforms: direction and
    holding time). A leap never straddles a sampling time: it is shortened to end on it,
    so samples are the state at k dt_s exactly. Poisson increments that would leave
    [0, N] are clipped (counted in ``clipped``)."""
    left = 0
    for r in prange(carry.shape[0]):
        if mode == SAMPLES:
            left += _tau_samples(r, carry, state, a_dn, a_up, tau, exact, p_up, hold, N, dt_s, n_samples, n_lo, n_hi,
                                 budget, out, hist, mom, bounds, shift, mid, sw_t, sw_w)
        else:
            left += _tau_histogram(r, carry, state, a_dn, a_up, tau, exact, p_up, hold, N, dt_s, n_samples, n_lo,
                                   n_hi, budget, out, hist, mom, bounds, shift, mid, sw_t, sw_w)
    return left


@njit(cache=True, _nrt=False)
def _tau_samples(r, carry, state, a_dn, a_up, tau, exact, p_up, hold, N, dt_s, n_samples, n_lo, n_hi, budget,
                 out, hist, mom, bounds, shift, mid, sw_t, sw_w):
    return _tau_chunk(r, SAMPLES, carry, state, a_dn, a_up, tau, exact, p_up, hold, N, dt_s, n_samples, n_lo, n_hi,
                      budget, out, hist, mom, bounds, shift, mid, sw_t, sw_w)


@njit(cache=True, _nrt=False)
def _tau_histogram(r, carry, state, a_dn, a_up, tau, exact, p_up, hold, N, dt_s, n_samples, n_lo, n_hi, budget,
                   out, hist, mom, bounds, shift, mid, sw_t, sw_w):
    return _tau_chunk(r, HISTOGRAM, carry, state, a_dn, a_up, tau, exact, p_up, hold, N, dt_s, n_samples, n_lo,
                      n_hi, budget, out, hist, mom, bounds, shift, mid, sw_t, sw_w)


@njit(inline="always")
def _tau_chunk(r, mode, carry, state, a_dn, a_up, tau, exact, p_up, hold, N, dt_s, n_samples, n_lo, n_hi, budget,
               out, hist, mom, bounds, shift, mid, sw_t, sw_w):
    """One replica's chunk of :func:`tau_leap`; returns 1 if it is not finished."""
    c = carry[r]
    n, t, k, w, nsw, b = c.n, c.t, c.k, c.well, c.switches, c.block
    ev, n_leaps, n_clipped = c.events, c.leaps, c.clipped
    if k >= n_samples:
        return 0
    s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
    if k == 0:
        b = keep(mode, r, 0, n, n, out, hist, mom, bounds, b, shift, mid)
        k = 1
    ts = k * dt_s
    todo = budget
    while k < n_samples and todo > 0:
        todo -= 1
        if exact[n]:
            u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            v, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            t_new = t - math.log(v) * hold[n]
            while k < n_samples and ts < t_new:
                b = keep(mode, r, k, n, n, out, hist, mom, bounds, b, shift, mid)
                k += 1
                ts = k * dt_s
            if k >= n_samples:
                break
            n += 1 if u < p_up[n] else -1
            ev += 1
            t = t_new
        else:
            h = tau[n]
            land = False
            if t + h >= ts:
                h = ts - t
                land = True
            ku, s0, s1, s2, s3 = poisson(a_up[n] * h, s0, s1, s2, s3)
            kd, s0, s1, s2, s3 = poisson(a_dn[n] * h, s0, s1, s2, s3)
            ev += ku + kd
            n_leaps += 1
            n += ku - kd
            if n < 0 or n > N:
                n_clipped += 1
                n = 0 if n < 0 else N
            if land:
                t = ts
                b = keep(mode, r, k, n, n, out, hist, mom, bounds, b, shift, mid)
                k += 1
                ts = k * dt_s
            else:
                t += h
        w, nsw = enter(n, n_lo, n_hi, w, nsw, t, r, sw_t, sw_w)
    c.n, c.t, c.k, c.well, c.switches, c.block = n, t, k, w, nsw, b
    c.events, c.leaps, c.clipped = ev, n_leaps, n_clipped
    state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3
    return 1 if k < n_samples else 0
