"""Private numba kernels for the birth-death chain n = N_l in {0..N}
(``shared/NOTES.md``, "The two-compartment reduced model"): n -> n-1 at rate F(n),
n -> n+1 at rate F(N-n). Plain arrays in, no validation (``gillespie.py`` validates).

Time inside the kernels is in units of 1/R_max (all rates divided by the largest total
rate, a power of two, so the conversion back is exact); ``hold[n]`` is the mean holding
time 1/R(n) in those units, clamped to HOLD_MAX rather than inf (see gillespie.py).

Switching events are recorded on the fly with hysteresis: the chain enters the upper
state when n >= n_hi and the lower when n <= n_lo; an entry is recorded only when it
changes the state. Buffers hold ``cap`` entries per replica; the count keeps going.
"""

import math

from numba import njit, prange

from ._rng import poisson, uniform
from ._switching import enter, initial_state

HOLD_MAX = 1e300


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
def ssa(n0, state, p_up, inv_up, inv_dn, hold, dt_s, n_samples, n_lo, n_hi,
        out_n, sw_t, sw_w, sw_count, events):
    """Direct-method SSA (:func:`ssa_jump`), one uniform per event. Samples
    out_n[r, k] = n(k dt_s)."""
    for r in prange(n0.shape[0]):
        s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
        n = n0[r]
        w = initial_state(n, n_lo, n_hi)
        t = 0.0
        k = 0
        ts = 0.0  # next sampling time, k * dt_s
        nsw = 0
        ev = 0
        while True:
            u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            t_new, up = ssa_jump(u, t, p_up[n], inv_up[n], inv_dn[n], hold[n])
            if t_new > ts:  # the jump happens after one or more sampling times
                while k < n_samples and ts < t_new:
                    out_n[r, k] = n
                    k += 1
                    ts = k * dt_s
                if k >= n_samples:
                    break
            t = t_new
            n += 2 * up - 1
            ev += 1
            w, nsw = enter(n, n_lo, n_hi, w, nsw, t, r, sw_t, sw_w)
        sw_count[r] = nsw
        events[r] = ev
        state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3


@njit(cache=True, parallel=True)
def tau_leap(n0, state, a_dn, a_up, tau, exact, p_up, hold, N, dt_s, n_samples,
             n_lo, n_hi, out_n, sw_t, sw_w, sw_count, events, leaps, clipped):
    """Tau-leaping with a per-state leap length tau[n] (gillespie.py chooses it); in the
    states flagged ``exact`` (few events per leap) it takes single SSA steps instead.
    A leap never straddles a sampling time: it is shortened to end on it, so samples are
    the state at k dt_s exactly. Poisson increments that would leave [0, N] are clipped
    (counted in ``clipped``)."""
    for r in prange(n0.shape[0]):
        s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
        n = n0[r]
        w = initial_state(n, n_lo, n_hi)
        t = 0.0
        out_n[r, 0] = n
        k = 1
        ts = dt_s
        nsw = 0
        ev = 0
        nl = 0
        nc = 0
        while k < n_samples:
            if exact[n]:
                u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
                v, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
                t_new = t - math.log(v) * hold[n]
                while k < n_samples and ts < t_new:
                    out_n[r, k] = n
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
                nl += 1
                n += ku - kd
                if n < 0 or n > N:
                    nc += 1
                    n = 0 if n < 0 else N
                if land:
                    t = ts
                    out_n[r, k] = n
                    k += 1
                    ts = k * dt_s
                else:
                    t += h
            w, nsw = enter(n, n_lo, n_hi, w, nsw, t, r, sw_t, sw_w)
        sw_count[r] = nsw
        events[r] = ev
        leaps[r] = nl
        clipped[r] = nc
        state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3

