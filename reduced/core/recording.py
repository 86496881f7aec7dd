"""What a long simulation keeps of its trajectories: every sample, or a summary whose
size does not grow with the run.

``record="samples"`` (the default of ``gillespie.simulate`` and ``langevin.simulate``)
keeps eps at every sampling time: n_replicas x n_samples values of 8 bytes (800 MB for
one replica of t_end = 1e6 at dt_sample = 0.01). ``record="histogram"``, or a
:class:`Histogram` to choose its settings, reduces the samples as they are drawn, per
replica, to

- a histogram of eps (the chain: one bin per count n_left = 0..N; the Langevin
  equation: ``bins``), and
- on ``n_blocks`` contiguous blocks of samples along time, their number, sum, sum of
  squares and sum of |eps|: what ``reduced.core.estimators.batch_means`` needs for the
  estimates (``"well_std"``, ``"second_moment"``, ``"mean_abs"``) and their batch-means
  standard errors.

The first ``discard`` samples (the relaxation from the start) are left out of both. The
blocks are the ones ``batch_means`` cuts from the full samples (``numpy.array_split`` of
the samples after the first ``discard``), so a summary gives the estimates and errors of
the full samples of the same run with ``n_batches = n_blocks`` (the same random
streams; equal to rounding, the histogram counts exactly). The sums are taken about a
fixed ``shift`` (the first replica's start) so that a narrow well far from eps = 0 loses
no digits to cancellation in the variance.
"""

from dataclasses import dataclass

import numpy as np

from .validation import array, choice, instance, integer

RECORDS = ("samples", "histogram")
DEFAULT_BINS = 1024  # equal bins on [-1/2, 1/2] for the Langevin equation's histogram


@dataclass(frozen=True)
class Histogram:
    """Settings of ``record="histogram"``.

    Parameters
    ----------
    n_blocks : int
        Blocks of the batch means (>= 2); the run needs at least ``2 n_blocks`` samples
        after ``discard``.
    discard : int
        Samples at the start left out of the histogram and the blocks (>= 0).
    bins : int or array_like
        The Langevin equation's histogram: a number of equal bins on [-1/2, 1/2], or
        increasing bin edges (samples outside them are counted in ``Summary.below`` and
        ``Summary.above``). The chain always has one bin per count.
    """

    n_blocks: int = 20
    discard: int = 0
    bins: object = DEFAULT_BINS

    def __post_init__(self):
        object.__setattr__(self, "n_blocks", integer("n_blocks", self.n_blocks, lo=2))
        object.__setattr__(self, "discard", integer("discard", self.discard, lo=0))
        if isinstance(self.bins, (int, np.integer, float)) and not isinstance(self.bins, bool):
            bins = integer("bins", self.bins, lo=1, hi=2**26)
        else:
            bins = array("bins", self.bins, ndim=1, min_size=2)
            if np.any(np.diff(bins) <= 0):
                raise ValueError("bins must be increasing bin edges")
            bins.flags.writeable = False
        object.__setattr__(self, "bins", bins)

    def edges(self):
        """The Langevin histogram's bin edges."""
        if isinstance(self.bins, int):
            return np.linspace(-0.5, 0.5, self.bins + 1)
        return np.array(self.bins)


def spec(record):
    """None for ``"samples"``, else the :class:`Histogram` settings ``record`` stands for."""
    if isinstance(record, Histogram):
        return record
    if not isinstance(record, str):
        instance("record", record, (str, Histogram), "'samples', 'histogram' or a recording.Histogram")
    return None if choice("record", record, RECORDS) == "samples" else Histogram()


def block_bounds(n_samples, hist):
    """Sample index where each block starts, and the end: the sections of
    ``numpy.array_split`` of samples ``discard..n_samples-1`` into ``n_blocks``."""
    n = n_samples - hist.discard
    if n < 2 * hist.n_blocks:
        raise ValueError(f"record: the run has {n_samples} samples (t_end / dt_sample + 1), {n} after discard = "
                         f"{hist.discard}; n_blocks = {hist.n_blocks} needs at least {2 * hist.n_blocks}")
    each, extra = divmod(n, hist.n_blocks)
    sizes = np.array([each + 1] * extra + [each] * (hist.n_blocks - extra), dtype=np.int64)
    return hist.discard + np.concatenate([[0], np.cumsum(sizes)])


def summary_bytes(n_replicas, n_columns, n_blocks):
    """Memory of a summary: histogram columns and four sums per block, per replica."""
    return 8.0 * n_replicas * (n_columns + 4 * n_blocks)


@dataclass(frozen=True)
class Summary:
    """The reduced record of a run (``record="histogram"``), per replica.

    Attributes
    ----------
    edges : ndarray, shape (n_bins + 1,)
        Bin edges in eps (the chain: edges half way between the counts' eps).
    counts : ndarray of int, shape (n_replicas, n_bins)
        Samples per bin (after ``discard``).
    below, above : ndarray of int, shape (n_replicas,)
        Samples below the first edge and above the last (zero for the chain).
    block_start : ndarray of int, shape (n_blocks + 1,)
        Index of each block's first sample, then n_samples.
    block_count : ndarray of int, shape (n_replicas, n_blocks)
        Samples per block.
    block_sum, block_sum_sq : ndarray, shape (n_replicas, n_blocks)
        Sums of (eps - shift) and (eps - shift)^2 over each block's samples.
    block_sum_abs : ndarray, shape (n_replicas, n_blocks)
        Sums of |eps|.
    shift : float
        The eps the sums are taken about.
    dt_sample : float
        Sampling interval.
    n_samples : int
        Samples per replica, discarded ones included.
    discard : int
        Samples left out at the start.
    """

    edges: np.ndarray
    counts: np.ndarray
    below: np.ndarray
    above: np.ndarray
    block_start: np.ndarray
    block_count: np.ndarray
    block_sum: np.ndarray
    block_sum_sq: np.ndarray
    block_sum_abs: np.ndarray
    shift: float
    dt_sample: float
    n_samples: int
    discard: int

    @property
    def n_blocks(self):
        return self.block_count.shape[1]

    def pooled(self, per_block=False):
        """Moments of eps pooled over the replicas, per block (arrays of length n_blocks)
        or over all blocks: a dict with ``count``, ``mean``, ``var`` (population
        variance, ddof = 0), ``second`` (<eps^2>), ``mean_abs`` (<|eps|>) and ``var_abs``
        (the population variance of |eps|: the within-well variance, both wells folded
        onto one)."""
        axis = 0 if per_block else None
        c = self.block_count.sum(axis=axis).astype(float)
        m1 = self.block_sum.sum(axis=axis) / c
        m2 = self.block_sum_sq.sum(axis=axis) / c
        var = np.maximum(m2 - m1 * m1, 0.0)
        mean = self.shift + m1
        return {"count": c, "mean": mean, "var": var, "second": var + mean * mean,
                "mean_abs": self.block_sum_abs.sum(axis=axis) / c, "var_abs": self._var_abs(axis)}

    def _one_signed(self):
        """Per replica: +1 if the histogram shows all its samples at eps >= 0, -1 if all at
        eps <= 0, 0 if some bin on each side of 0 (or one across it) holds samples."""
        lower, upper = self.edges[:-1], self.edges[1:]
        # outside the edges the sign is known only beyond 0
        neg = self.counts[:, lower < 0.0].sum(axis=1) + self.below + (self.above if self.edges[-1] < 0.0 else 0)
        pos = self.counts[:, upper > 0.0].sum(axis=1) + self.above + (self.below if self.edges[0] > 0.0 else 0)
        return np.where(neg == 0, 1, np.where(pos == 0, -1, 0))

    def _var_abs(self, axis):
        """The variance of |eps| pooled over replicas (and blocks unless ``axis == 0``),
        by the law of total variance over the (replica, block) cells. A replica on one
        side of 0 has |eps| = +-eps, so its cells' spread comes from the sums about
        ``shift`` without cancellation; one on both sides from <eps^2> - <|eps|>^2."""
        c = self.block_count.astype(float)
        s1, s2 = self.block_sum, self.block_sum_sq
        mean_abs = self.block_sum_abs / c
        spread = s2 - s1 * s1 / c  # sum of (eps - cell mean)^2: that of |eps| on one side of 0
        sq = s2 + 2.0 * self.shift * s1 + c * self.shift**2  # sum of eps^2
        mixed = self._one_signed() == 0
        spread[mixed] = sq[mixed] - c[mixed] * mean_abs[mixed] ** 2
        spread = np.maximum(spread, 0.0)
        total = c.sum(axis=axis)
        centre = (c * mean_abs).sum(axis=axis) / total
        between = (c * (mean_abs - centre) ** 2).sum(axis=axis)
        return (spread.sum(axis=axis) + between) / total


def summary_from_kernel(hist, mom, bounds, *, edges, scale, shift, mid, dt_sample, n_samples, discard,
                        outside):
    """A :class:`Summary` from the kernels' arrays: ``hist`` (n_replicas, columns) with an
    under- and overflow column first and last when ``outside``; ``mom`` (n_replicas,
    n_blocks, 4) sums of (1, x - shift, (x - shift)^2, |x - mid|) in the kernel's unit x
    = mid + scale * eps (the chain: x = n_left, mid = N/2, scale = N)."""
    if outside:
        counts, below, above = hist[:, 1:-1].copy(), hist[:, 0].copy(), hist[:, -1].copy()
    else:
        counts, below, above = hist, np.zeros(hist.shape[0], np.int64), np.zeros(hist.shape[0], np.int64)
    return Summary(edges=edges, counts=counts, below=below, above=above, block_start=bounds,
                   block_count=np.rint(mom[:, :, 0]).astype(np.int64),
                   block_sum=mom[:, :, 1] / scale, block_sum_sq=mom[:, :, 2] / (scale * scale),
                   block_sum_abs=mom[:, :, 3] / scale, shift=float((shift - mid) / scale),
                   dt_sample=float(dt_sample), n_samples=int(n_samples), discard=int(discard))
