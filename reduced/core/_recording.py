"""Private numba helpers: what the simulation kernels keep of each sample (``reduced.core.recording``
documents the two modes).

A kernel gets one :data:`Recording`, built by the public wrapper. ``SAMPLES``: the
value itself, ``out[r, k] = x``. ``HISTOGRAM``: samples from ``bounds[0]`` on (the
first ``discard`` are left out) count in the histogram ``hist[r, i_bin]`` and in the
running sums of their block ``b`` (``bounds[b] <= k < bounds[b + 1]``): ``mom[r, b] +=
(1, x - shift, (x - shift)^2, |x - mid|)``. ``edges`` are the histogram's bin edges
for a real x (:func:`column`); the chain's bins are its counts and ignore them.
"""

from collections import namedtuple

from numba import njit
import numpy as np

SAMPLES, HISTOGRAM = 0, 1

Recording = namedtuple("Recording", "mode out hist mom bounds shift mid edges")
"""What a kernel keeps of its samples: the mode and its arrays (the other mode's are
1-element placeholders), the block sums' shift and the centre ``mid`` of |x - mid|."""


@njit(inline="always")
def keep(mode, r, k, x, i_bin, rec, b):
    """Keep sample k (value x, histogram column i_bin) of replica r; returns the block it
    fell in (the caller carries it to the next sample). ``mode`` is passed apart from
    ``rec`` so that a caller can make it a compile-time constant."""
    if mode == SAMPLES:
        rec.out[r, k] = x
        return b
    return tally(r, k, x, i_bin, rec, b)


@njit(inline="always")
def tally(r, k, x, i_bin, rec, b):
    """The ``HISTOGRAM`` half of :func:`keep` (for kernels that keep other samples than
    x: the compartments' compositions)."""
    if k >= rec.bounds[0]:
        while k >= rec.bounds[b + 1]:
            b += 1
        rec.hist[r, i_bin] += 1
        d = float(x - rec.shift)
        mom = rec.mom
        mom[r, b, 0] += 1.0
        mom[r, b, 1] += d
        mom[r, b, 2] += d * d
        mom[r, b, 3] += abs(x - rec.mid)
    return b


@njit(inline="always")
def column(edges, x):
    """Histogram column of a real x: 0 below edges[0], i + 1 in bin i (edges[i] <= x <
    edges[i+1], the last bin closed), n_bins + 1 above edges[-1]."""
    m = edges.shape[0] - 1
    if x == edges[m]:
        return m
    return np.searchsorted(edges, x, side="right")
