"""Private numba helpers: the hysteresis bookkeeping of switching entries, shared by the
chain and Langevin kernels (``reduced.core.switching`` defines the entries; docs/physics.md,
'Switching').

The process is in state +1 once x >= hi, in state -1 once x <= lo, and keeps its state in
between; an entry is recorded when a move changes the state. Buffers ``sw_t``, ``sw_w``
hold ``sw_t.shape[1]`` entries per replica; the count keeps going past them, so a caller
can tell that the buffer overflowed. x is n (chain, integer thresholds) or eps
(Langevin, float thresholds); numba compiles one version for each.
"""

from numba import njit
import numpy as np


def initial_states(x, lo, hi):
    """The states starts at x (an array) are in: +1, -1, or 0 between the thresholds. A
    state held at the start is not an entry."""
    return np.where(x >= hi, 1, np.where(x <= lo, -1, 0))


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
