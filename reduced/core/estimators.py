"""Estimators of the stationary and switching statistics from trajectories, each with
its sampling error.

Estimators (:data:`ESTIMATORS`):

- ``"well_std"``: std of eps within the upper state (runs started there and staying
  there: far from the pitchfork, or N large);
- ``"second_moment"``: the stationary <eps^2> (both states; needs frequent switching);
- ``"mean_abs"``: the stationary <|eps|>;
- ``"mfpt"``: the mean residence time between hysteresis entries, i.e. the mean
  first-passage time from +eps_in to -eps_in (``reduced.core.switching``).

Sampling errors are batch means: the samples of each replica are cut into ``n_batches``
contiguous blocks along time, the estimator is evaluated on each block pooled over
replicas, and the standard error is the blocks' standard deviation over
``sqrt(n_batches)``; blocks much longer than the autocorrelation time make it honest.
A run recorded with ``record="histogram"`` carries exactly these block sums
(``reduced.core.recording``), so :func:`batch_means` gives the same numbers from it. For the
MFPT, residence times are independent and the error is their standard deviation over
the square root of their number.

The exact value each estimator estimates, for the chain or its diffusion, is
``reduced.chain.exact.exact_value``.
"""

from dataclasses import dataclass
import math

import numpy as np

from .recording import Summary
from .switching import SwitchingEvents, mean_first_passage_time, residence_times
from .validation import array, choice, instance, integer, real

ESTIMATORS = ("well_std", "second_moment", "mean_abs", "mfpt")
N_BATCHES = 20  # default batches of the batch-means error


def jackknife_error(left_out):
    """Delete-one jackknife standard error from a statistic's values with each batch
    left out in turn (shape (n,) or (n, k): k statistics at once)."""
    v = np.asarray(left_out, dtype=float)
    n = v.shape[0]
    return np.sqrt((n - 1) / n * np.sum((v - v.mean(axis=0)) ** 2, axis=0))


@dataclass(frozen=True)
class IntegratedTime:
    """Integrated autocorrelation time of a sampled observable.

    Attributes
    ----------
    tau : float
        ``int_0^inf C(t) / C(0) dt`` in the units of ``dt`` (so that the variance of a
        mean over a total time T is 2 tau Var / T).
    rel_se : float
        Its relative standard error, ``sqrt(2 (2 M + 1) / n)`` (Madras and Sokal 1988)
        for a window of M lags and n samples in all.
    window : int
        M, the lags summed.
    converged : bool
        Whether the window reached ``c`` times the estimate (``success``); if not, the
        runs are too short for their correlations and ``tau`` is a lower bound.
    message : str
    """

    tau: float
    rel_se: float
    window: int
    converged: bool
    message: str


def integrated_time(x, dt=1.0, c=5.0):
    """Integrated autocorrelation time with Sokal's self-consistent window.

    The autocovariance is averaged over the replicas about their pooled mean (a replica
    that stays in one of two states then shows its correlation with the other state's
    replicas), computed by FFT, and summed over lags k = 1..M with M the first lag at
    which M >= c tau(M) (A. D. Sokal, "Monte Carlo methods in statistical mechanics",
    1996; N. Madras and A. D. Sokal, J. Stat. Phys. 50, 109 (1988)). For an exponential
    correlation the truncation biases tau by about exp(-c); batch means of B blocks
    give a relative error sqrt(2 / (B - 1)), this about sqrt(2 (2 M + 1) / n), smaller
    where the runs are many correlation times long.

    Parameters
    ----------
    x : array_like, shape (n_replicas, n_samples) or (n_samples,)
        Samples at spacing ``dt``, finite, at least 16 per replica, not all equal.
    dt : float
        Sampling interval (> 0).
    c : float
        Window factor (>= 1).

    Returns
    -------
    IntegratedTime

    Examples
    --------
    An AR(1) sequence x_k = 0.9 x_{k-1} + w_k has tau = (1 + 0.9) / (2 (1 - 0.9)) = 9.5
    samples:

    >>> import numpy as np
    >>> from scipy.signal import lfilter
    >>> x = lfilter([1.0], [1.0, -0.9], np.random.default_rng(0).standard_normal((4, 20000)))
    >>> r = integrated_time(x[:, 1000:])
    >>> r.converged, abs(r.tau - 9.5) < 3 * r.rel_se * r.tau
    (True, True)
    """
    a = np.atleast_2d(array("x", x, ndim_max=2, min_size=16))
    dt = real("dt", dt, lo=0.0, lo_open=True)
    c = real("c", c, lo=1.0)
    if a.shape[1] < 16:
        raise ValueError(f"x: need at least 16 samples per replica, got {a.shape[1]}")
    y = a - a.mean()
    var = float(np.mean(y * y))
    if not var > 0.0:
        raise ValueError("x: the samples are all equal (no variance to correlate)")
    n = y.shape[1]
    f = np.fft.rfft(y, n=2 * n, axis=1)
    acov = np.fft.irfft(f * np.conj(f), n=2 * n, axis=1)[:, :n].sum(axis=0)
    rho = acov / acov[0]
    cum = 0.5 + np.cumsum(rho[1:])          # tau(M) in samples, M = 1..n-1
    M = np.arange(1, n)
    ok = M >= c * cum
    if ok.any():
        m = int(np.argmax(ok)) + 1
        conv, msg = True, f"window {m} lags"
    else:
        m = n - 1
        conv, msg = False, (f"no window M >= {c:g} tau(M) below {n} samples: the runs are too short, "
                            "tau is a lower bound")
    tau = float(cum[m - 1])
    return IntegratedTime(tau=tau * dt, rel_se=math.sqrt(2.0 * (2 * m + 1) / a.size), window=m,
                          converged=conv, message=msg)


def _per_block(name, x):
    if name == "well_std":
        return float(x.std())
    if name == "second_moment":
        return float(np.mean(x * x))
    return float(np.mean(np.abs(x)))


def _of_moments(name, m):
    """The estimator from pooled moments (``Summary.pooled``)."""
    if name == "well_std":
        return np.sqrt(m["var"])
    return m["second"] if name == "second_moment" else m["mean_abs"]


def batch_means(eps, name, n_batches=None, discard=None):
    """(estimate, standard error) of a stationary estimator.

    Parameters
    ----------
    eps : array_like, shape (n_replicas, n_samples) or (n_samples,), or recording.Summary
        Samples of eps, or the summary of a run recorded with ``record="histogram"``.
    name : {"well_std", "second_moment", "mean_abs"}
    n_batches : int, optional
        Batches along time (>= 2; default 20, or the summary's ``n_blocks``, which it
        must equal if given).
    discard : int, optional
        Samples dropped at the start of each replica (>= 0; default 0, or the summary's
        ``discard``, which it must equal if given).

    Returns
    -------
    (float, float)
    """
    name = choice("name", name, ESTIMATORS)
    if name == "mfpt":
        raise ValueError("name: use mfpt_estimate for the mfpt estimator")
    if isinstance(eps, Summary):
        return _summary_batch_means(eps, name, n_batches, discard)
    n_batches = N_BATCHES if n_batches is None else integer("n_batches", n_batches, lo=2)
    discard = 0 if discard is None else integer("discard", discard, lo=0)
    x = np.atleast_2d(array("eps", eps, ndim_max=2, min_size=1))[:, discard:]
    if x.shape[1] < 2 * n_batches:
        raise ValueError(f"eps: need at least 2 n_batches = {2 * n_batches} samples per replica after "
                         f"discard = {discard}, got {x.shape[1]}")
    blocks = np.array([_per_block(name, b) for b in np.array_split(x, n_batches, axis=1)])
    return _per_block(name, x), float(blocks.std(ddof=1) / math.sqrt(n_batches))


def _summary_batch_means(s, name, n_batches, discard):
    for what, given, recorded in (("n_batches", n_batches, s.n_blocks), ("discard", discard, s.discard)):
        if given is not None and integer(what, given, lo=0) != recorded:
            raise ValueError(f"{what} = {given} differs from the summary's {recorded} (set when recording)")
    blocks = _of_moments(name, s.pooled(per_block=True))
    total = float(_of_moments(name, s.pooled()))
    return total, float(blocks.std(ddof=1) / math.sqrt(s.n_blocks))


def mfpt_estimate(switching):
    """The mean residence time between entries into the states, pooled over both states
    and the replicas of a result's ``switching`` events.

    Parameters
    ----------
    switching : SwitchingEvents

    Returns
    -------
    switching.FirstPassage
    """
    instance("switching", switching, SwitchingEvents, "switching events (a result's .switching)")
    times = np.concatenate([residence_times(switching, state=s) for s in (1, -1)])
    return mean_first_passage_time(times)


INCREMENT_PIECES = 5  # pieces per path for the error of the increment-variance ratio


def increment_ratio(paths, dt, nu, lags, pieces=INCREMENT_PIECES):
    """The normalised increment variance ``R(lag dt) = Var[n(t + lag dt) - n(t)] /
    (nu lag dt)`` of sampled occupations, with its standard error: 1 at every lag for
    uncorrelated jumps of a birth-death chain at short lags, below 1 where successive
    jumps are anticorrelated (a disc that crossed crosses back). The measured twin of
    ``reduced.chain.exact.increment_variance_ratio``.

    Parameters
    ----------
    paths : sequence of 1-D arrays
        Occupations n(t) (e.g. n_left), each sampled every ``dt[i]``.
    dt, nu : sequence of float
        Per path: the sampling interval and the jumps (slit passages) per unit time.
    lags : sequence of int
        Lags in samples (>= 1).
    pieces : int
        Each path is cut into this many pieces; the error is the spread over all pieces.

    Returns
    -------
    (ndarray, ndarray)
        R and its standard error, over ``lags``.
    """
    vals = []
    for n, step, rate in zip(paths, dt, nu):
        for piece in np.array_split(np.asarray(n), pieces):
            vals.append([np.var(piece[lag:] - piece[:-lag]) / (rate * lag * step) for lag in lags])
    vals = np.array(vals)
    return vals.mean(axis=0), vals.std(axis=0, ddof=1) / math.sqrt(len(vals))


__all__ = ["ESTIMATORS", "batch_means", "mfpt_estimate", "integrated_time", "IntegratedTime", "jackknife_error",
           "increment_ratio"]
