"""Private numba helpers: the hysteresis bookkeeping of switching entries, shared by the
chain and Langevin kernels (``reduced.core.switching`` defines the entries; docs/physics.md,
'Switching').

The process is in state +1 once x >= hi, in state -1 once x <= lo, and keeps its state in
between; an entry is recorded when a move changes the state. A kernel gets one
:data:`Switching`: the thresholds and the buffers ``t``, ``w``, which hold ``t.shape[1]``
entries per replica; the count keeps going past them, so a caller can tell that the
buffer overflowed. x is n (chain, integer thresholds) or eps (Langevin, float
thresholds); numba compiles one version for each.
"""

from collections import namedtuple

from numba import njit
import numpy as np

Switching = namedtuple("Switching", "lo hi t w")
"""The thresholds and the entry buffers (times ``t``, states ``w``, one row per replica)."""


def initial_states(x, lo, hi):
    """The states starts at x (an array) are in: +1, -1, or 0 between the thresholds. A
    state held at the start is not an entry."""
    return np.where(x >= hi, 1, np.where(x <= lo, -1, 0))


@njit(inline="always")
def enter(x, sw, w, nsw, t, r):
    """After a move to x at time t: record an entry of replica r if x enters the other
    state. Returns the new (state, number of entries)."""
    if x >= sw.hi or x <= sw.lo:
        w2 = 1 if x >= sw.hi else -1
        if w2 != w:
            if nsw < sw.t.shape[1]:
                sw.t[r, nsw] = t
                sw.w[r, nsw] = w2
            nsw += 1
            w = w2
    return w, nsw
