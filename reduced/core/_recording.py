"""Private numba helpers: what the simulation kernels keep of each sample (``reduced.core.recording``
documents the two modes).

``SAMPLES``: the value itself, ``out[r, k] = x``. ``HISTOGRAM``: samples from
``bounds[0]`` on (the first ``discard`` are left out) count in the histogram
``hist[r, i_bin]`` and in the running sums of their block ``b`` (``bounds[b] <= k <
bounds[b + 1]``): ``mom[r, b] += (1, x - shift, (x - shift)^2, |x - mid|)``.
"""

from numba import njit
import numpy as np

SAMPLES, HISTOGRAM = 0, 1


@njit(inline="always")
def keep(mode, r, k, x, i_bin, out, hist, mom, bounds, b, shift, mid):
    """Keep sample k (value x, histogram column i_bin) of replica r; returns the block it
    fell in (the caller carries it to the next sample)."""
    if mode == SAMPLES:
        out[r, k] = x
        return b
    if k >= bounds[0]:
        while k >= bounds[b + 1]:
            b += 1
        hist[r, i_bin] += 1
        d = float(x - shift)
        mom[r, b, 0] += 1.0
        mom[r, b, 1] += d
        mom[r, b, 2] += d * d
        mom[r, b, 3] += abs(x - mid)
    return b


@njit(inline="always")
def column(edges, x):
    """Histogram column of a real x: 0 below edges[0], i + 1 in bin i (edges[i] <= x <
    edges[i+1], the last bin closed), n_bins + 1 above edges[-1]."""
    m = edges.shape[0] - 1
    if x == edges[m]:
        return m
    return np.searchsorted(edges, x, side="right")
