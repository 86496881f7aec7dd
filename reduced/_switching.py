"""Private numba helpers: the hysteresis bookkeeping of switching entries, shared by the
chain and Langevin kernels (``reduced.switching`` defines the entries; docs/physics.md,
'Switching').

The process is in state +1 once x >= hi, in state -1 once x <= lo, and keeps its state in
between; an entry is recorded when a move changes the state. Buffers ``sw_t``, ``sw_w``
hold ``sw_t.shape[1]`` entries per replica; the count keeps going past them, so a caller
can tell that the buffer overflowed. x is n (chain, integer thresholds) or eps
(Langevin, float thresholds); numba compiles one version for each.
"""

from numba import njit


@njit(inline="always")
def initial_state(x, lo, hi):
    """The state a start at x is in: +1, -1, or 0 (between the thresholds; not an entry)."""
    if x >= hi:
        return 1
    if x <= lo:
        return -1
    return 0


@njit(inline="always")
def enter(x, lo, hi, w, nsw, t, r, sw_t, sw_w):
    """After a move to x at time t: record an entry of replica r if x enters the other
    state. Returns the new (state, number of entries)."""
    if x >= hi or x <= lo:
        w2 = 1 if x >= hi else -1
        if w2 != w:
            if nsw < sw_t.shape[1]:
                sw_t[r, nsw] = t
                sw_w[r, nsw] = w2
            nsw += 1
            w = w2
    return w, nsw
