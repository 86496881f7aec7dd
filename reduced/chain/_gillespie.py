"""Private numba kernels for the birth-death chain n = n_left in {0..N} (docs/physics.md,
'The chain'): n -> n-1 at rate F(n), n -> n+1 at rate F(N-n). Plain arrays and bundles
in, no validation (``gillespie.py`` validates and builds the bundles).

Time inside the kernels is in units of 1/R_max (all rates divided by the largest total
rate, a power of two, so the conversion back is exact); ``hold[n]`` is the mean holding
time 1/R(n) in those units, clamped to HOLD_MAX rather than inf (see gillespie.py).

A kernel takes one bundle per concern: the rate tables (:data:`Tables` for the direct
method, :data:`LeapTables` for tau-leaping), the run's :data:`Clock`, the
``_recording.Recording`` its samples go to (all of them, or a histogram and block sums)
and the ``_switching.Switching`` its entries go to.

The kernels run in chunks: a call advances each replica by at most ``budget`` events
(SSA) or loop steps (tau-leap) and returns the number of replicas not yet finished; the
replica's whole state (the row of ``carry``, of dtype :data:`CARRY`, and its generator
state) is carried to the next call, so chunk boundaries do not change any number and
Python gets control (Ctrl-C, progress) between calls.

The direct method's event loop, with its budget checks and the jump it carries across
chunk boundaries, is written once (:func:`direct_chunk`, :func:`resume`); a dynamics
plugs in how it draws a jump, makes it and keeps its samples, three inline kernels
passed as arguments (not in a tuple: numba inlines a function it can trace back to a
global, and only then does the event loop compile as if written out; a plug-in called
through a tuple is a real call, which made the K-compartment lanes a sixth slower). The
chain's are here; ``reduced.compartments._gillespie`` plugs in the K-compartment
chain's, and the two-compartment chain's draw with compositions for samples.
"""

from collections import namedtuple
import math

from numba import njit, prange, uint64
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

Tables = namedtuple("Tables", "p_up inv_up inv_dn hold")
"""The direct method's per-state tables: F(N-n)/R(n), its inverse, 1/(1 - p_up), 1/R(n)."""
LeapTables = namedtuple("LeapTables", "a_dn a_up tau exact p_up hold N")
"""Tau-leaping's: the scaled rates, the leap length and the flag of exact states per
state, the direct method's p_up and hold for those, and N."""
Clock = namedtuple("Clock", "t0 k0 dt_s n_samples budget span")
"""A run's clock and chunks: sample k of the call at ``t0 + (k0 + k) dt_s``
(:func:`sample_time`), ``n_samples`` of them; at most about ``budget`` events per
replica and call, checked every ``span`` units of kernel time (``budget`` over the
largest total rate, which bounds the events in that time). Not called ``sched`` in a
kernel: a prange body's variable of that name is taken for the scheduling array of
numba's parallel loop (numba 0.68)."""
Chain = namedtuple("Chain", "tabs sw")
"""The chain for :func:`direct_chunk`: its :data:`Tables` and where its switching entries
go (a ``Switching``, or None where none are recorded)."""


def new_carry(n0, n_lo, n_hi):
    """Rows of :data:`CARRY` for replicas starting at n0 (time 0, nothing sampled yet)."""
    c = np.zeros(n0.shape[0], dtype=CARRY)
    c["n"] = n0
    c["well"] = initial_states(n0, n_lo, n_hi)
    return c


def run_clock(dt_s, n_samples, budget, t0=0.0, k0=0, max_rate=1):
    """The :data:`Clock` of a run whose total rate is at most ``max_rate`` (kernel
    units: 1 for the chain)."""
    return Clock(float(t0), int(k0), float(dt_s), int(n_samples), int(budget), budget / max_rate)


@njit(inline="always")
def sample_time(clock, k):
    """The time of the call's sample k (``0.0 + k dt_s`` is ``k dt_s`` exactly)."""
    return clock.t0 + (clock.k0 + k) * clock.dt_s


@njit(inline="always")
def ssa_jump(u, t, p_up, inv_up, inv_dn, hold, product):
    """The direct method's jump at time t with one uniform u on (0, 1), given the tables'
    entries at the current state: u < p_up picks the direction (up) and the same u,
    rescaled to (0, 1) within the chosen branch (conditional on the branch it is again
    uniform), gives the exponential holding time -log(u') hold. Returns (time of the
    jump, up).

    Written to compile without branches: the direction is a coin flip that the branch
    predictor loses half the time, so the branch's two arms are chosen by selects
    (``u - 0.0 == u`` exactly, so the numbers are those of the plain two-arm formula).
    The offset is a select, or with ``product`` (a constant of the caller) the product
    p_up * (not up), the same number (p_up is finite and >= 0): in the splitting lanes'
    loop LLVM turned the select into a branch (-30 % events/s), in the SSA's loop it
    makes a mask of it, the faster of the two there. Scalars rather than the tables are
    passed, so that no reference counting on arrays enters the event loop."""
    up = u < p_up
    off = p_up * (not up) if product else (0.0 if up else p_up)
    inv = inv_up if up else inv_dn
    return t - math.log((u - off) * inv) * hold, up


@njit(inline="always")
def resume(r, mode, c, x, held, dyn, clock, rec, make, until):
    """The jump the last call drew and did not make (``c.pending``: at ``c.t_next``, move
    ``held``), made first, after the samples due before it (a chunk that stopped at a
    budget check has kept them; one that stopped at the run's end has not), unless those
    end the run. ``make`` and ``until`` as in :func:`direct_chunk`. Returns (x, t, k,
    events, block, done)."""
    t, k, ev, b = c.t, c.k, c.events, c.block
    if c.pending:
        k, _, b = until(mode, r, k, sample_time(clock, k), x, c.t_next, dyn, clock, rec, b)
        if k >= clock.n_samples:
            return x, t, k, ev, b, True
        t = c.t_next
        x = make(dyn, x, held, t, r)
        ev += 1
        c.pending = False
    return x, t, k, ev, b, False


@njit(inline="always")
def direct_chunk(r, mode, c, x, held, rng, dyn, clock, rec, draw, make, until):
    """One replica's chunk of a direct-method SSA: from state x (carry row c, generator
    state rng, ``held`` the move of a pending jump) until the run's last sample or about
    ``clock.budget`` events. Writes t, k, events, block and the pending jump's time to
    c; returns (x, the pending jump's move, rng). The dynamics' part, on its bundle
    ``dyn``: ``draw(dyn, x, t, rng) -> (t_new, move, rng)`` the next jump from x at time
    t, ``make(dyn, x, move, t, r) -> x`` the jump made (t the new time), and
    ``until(mode, r, k, ts, x, t_new, dyn, clock, rec, b) -> (k, ts, b)`` the samples due
    before t_new kept (ts: the time of sample k, before and after).

    The event loop has a single comparison per event, of the jump time with the next
    "look" tb = min(next sampling time, next budget check) (a counter of its own cost
    ~10 % of the chain's instructions per event: 141 against 129). Budget checks come
    every ``clock.span`` units of kernel time, in which at most about ``budget`` events
    happen. A chunk that ends there, or at the run's last sample, has drawn its next jump
    and not made it: the jump is carried (``pending``) and made first by the next call
    (:func:`resume`), so chunk boundaries change no number, and a run continued with the
    same model is the one long run."""
    x, t, k, ev, b, done = resume(r, mode, c, x, held, dyn, clock, rec, make, until)
    if done:
        c.k, c.block = k, b
        return x, held, rng
    ts = sample_time(clock, k)
    ev_stop = ev + clock.budget
    t_check = t + clock.span  # the next budget check, in kernel time
    tb = min(ts, t_check)
    while True:
        t_new, move, rng = draw(dyn, x, t, rng)
        if t_new > tb:  # past a sampling time or a budget check: rare
            k, ts, b = until(mode, r, k, ts, x, t_new, dyn, clock, rec, b)
            if k >= clock.n_samples:
                c.pending, c.t_next, held = True, t_new, move
                break
            if t_new > t_check:
                if ev >= ev_stop:
                    c.pending, c.t_next, held = True, t_new, move
                    break
                t_check = t_new + clock.span
            tb = min(ts, t_check)
        t = t_new
        x = make(dyn, x, move, t, r)
        ev += 1
    c.t, c.k, c.events, c.block = t, k, ev, b
    return x, held, rng


@njit(inline="always")
def draw(dyn, x, t, rng):
    """The chain's next jump from n = x[0] (:func:`ssa_jump` on ``dyn.tabs``): (time,
    up, generator state). The two-compartment kernel of ``reduced.compartments`` draws
    with it too."""
    tabs = dyn.tabs
    n = uint64(x[0])  # n >= 0: an unsigned index spares numba's negative-index wraparound
    u, s0, s1, s2, s3 = uniform(rng[0], rng[1], rng[2], rng[3])
    t_new, up = ssa_jump(u, t, tabs.p_up[n], tabs.inv_up[n], tabs.inv_dn[n], tabs.hold[n], False)
    return t_new, up, (s0, s1, s2, s3)


@njit(inline="always")
def _make(dyn, x, up, t, r):
    """The jump made: x = (n, state, entries so far), an entry recorded if n enters the
    other state."""
    n, w, nsw = x
    n += 2 * up - 1
    w, nsw = enter(n, dyn.sw, w, nsw, t, r)
    return n, w, nsw


@njit(inline="always")
def _until(mode, r, k, ts, x, t_new, dyn, clock, rec, b):
    """n at every sampling time before t_new, kept inline (a called helper cost a fifth
    of the speed when samples are dense)."""
    while k < clock.n_samples and ts < t_new:
        b = keep(mode, r, k, x[0], x[0], rec, b)
        k += 1
        ts = sample_time(clock, k)
    return k, ts, b


@njit(cache=True, parallel=True)
def ssa(carry, state, tabs, clock, rec, sw):
    """Direct-method SSA (:func:`ssa_jump`), one uniform per event, about
    ``clock.budget`` events per replica and call (:func:`direct_chunk`). Sample k is
    n(k dt_s)."""
    left = 0
    for r in prange(carry.shape[0]):
        if rec.mode == SAMPLES:
            left += _ssa_samples(r, carry, state, tabs, clock, rec, sw)
        else:
            left += _ssa_histogram(r, carry, state, tabs, clock, rec, sw)
    return left


# One compiled replica loop per recording mode, without reference counting (numba's
# _nrt=False: a chunk allocates nothing; with it on, SSA lost ~25 % per event): the mode is
# then a constant, and the other mode's code and arrays leave the event loop (with the
# mode a variable, the loop took 141 instead of 125 instructions per event, measured with
# cachegrind).
@njit(cache=True, _nrt=False)
def _ssa_samples(r, carry, state, tabs, clock, rec, sw):
    return _ssa_chunk(r, SAMPLES, carry, state, tabs, clock, rec, sw)


@njit(cache=True, _nrt=False)
def _ssa_histogram(r, carry, state, tabs, clock, rec, sw):
    return _ssa_chunk(r, HISTOGRAM, carry, state, tabs, clock, rec, sw)


@njit(inline="always")
def _ssa_chunk(r, mode, carry, state, tabs, clock, rec, sw):
    """One replica's chunk of :func:`ssa`; returns 1 if it is not finished."""
    c = carry[r]
    if c.k >= clock.n_samples:
        return 0
    rng = (state[r, 0], state[r, 1], state[r, 2], state[r, 3])
    x, up, rng = direct_chunk(r, mode, c, (c.n, c.well, c.switches), c.up_next, rng, Chain(tabs, sw), clock,
                              rec, draw, _make, _until)
    c.n, c.well, c.switches = x
    c.up_next = up
    state[r, 0], state[r, 1], state[r, 2], state[r, 3] = rng
    return 1 if c.k < clock.n_samples else 0


@njit(cache=True, parallel=True)
def tau_leap(carry, state, leap, clock, rec, sw):
    """Tau-leaping with a per-state leap length tau[n] (gillespie.py chooses it), up to
    ``budget`` leaps or exact steps per replica; in the states flagged ``exact`` (few
    events per leap) it takes single SSA steps instead (two uniforms: direction and
    holding time). A leap never straddles a sampling time: it is shortened to end on it,
    so samples are the state at k dt_s exactly. Poisson increments that would leave
    [0, N] are clipped (counted in ``clipped``)."""
    left = 0
    for r in prange(carry.shape[0]):
        if rec.mode == SAMPLES:
            left += _tau_samples(r, carry, state, leap, clock, rec, sw)
        else:
            left += _tau_histogram(r, carry, state, leap, clock, rec, sw)
    return left


@njit(cache=True, _nrt=False)
def _tau_samples(r, carry, state, leap, clock, rec, sw):
    return _tau_chunk(r, SAMPLES, carry, state, leap, clock, rec, sw)


@njit(cache=True, _nrt=False)
def _tau_histogram(r, carry, state, leap, clock, rec, sw):
    return _tau_chunk(r, HISTOGRAM, carry, state, leap, clock, rec, sw)


@njit(inline="always")
def _tau_chunk(r, mode, carry, state, leap, clock, rec, sw):
    """One replica's chunk of :func:`tau_leap`; returns 1 if it is not finished."""
    c = carry[r]
    n, t, k, w, nsw, b = c.n, c.t, c.k, c.well, c.switches, c.block
    ev, n_leaps, n_clipped = c.events, c.leaps, c.clipped
    n_samples, N = clock.n_samples, leap.N
    if k >= n_samples:
        return 0
    s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
    if k == 0:
        b = keep(mode, r, 0, n, n, rec, b)
        k = 1
    ts = sample_time(clock, k)
    todo = clock.budget
    while k < n_samples and todo > 0:
        todo -= 1
        if leap.exact[n]:
            u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            v, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            t_new = t - math.log(v) * leap.hold[n]
            while k < n_samples and ts < t_new:
                b = keep(mode, r, k, n, n, rec, b)
                k += 1
                ts = sample_time(clock, k)
            if k >= n_samples:
                break
            n += 1 if u < leap.p_up[n] else -1
            ev += 1
            t = t_new
        else:
            h = leap.tau[n]
            land = False
            if t + h >= ts:
                h = ts - t
                land = True
            ku, s0, s1, s2, s3 = poisson(leap.a_up[n] * h, s0, s1, s2, s3)
            kd, s0, s1, s2, s3 = poisson(leap.a_dn[n] * h, s0, s1, s2, s3)
            ev += ku + kd
            n_leaps += 1
            n += ku - kd
            if n < 0 or n > N:
                n_clipped += 1
                n = 0 if n < 0 else N
            if land:
                t = ts
                b = keep(mode, r, k, n, n, rec, b)
                k += 1
                ts = sample_time(clock, k)
            else:
                t += h
        w, nsw = enter(n, sw, w, nsw, t, r)
    c.n, c.t, c.k, c.well, c.switches, c.block = n, t, k, w, nsw, b
    c.events, c.leaps, c.clipped = ev, n_leaps, n_clipped
    state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3
    return 1 if k < n_samples else 0
