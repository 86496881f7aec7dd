"""Estimators of the stationary and switching statistics from trajectories, each with
its sampling error.

Estimators (:data:`ESTIMATORS`):

- ``"well_std"``: std of eps within a state, both states folded onto one: the std of
  |eps|, so runs that switch, or replicas in different states, give the within-state
  spread (by the mirror symmetry the law of |eps| is that of eps in the upper half,
  ``reduced.chain.exact.well_moments(split="halves")``);
- ``"std"``: std of eps over both states (the width of a one-peaked law);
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
import warnings

import numpy as np

from .recording import Summary
from .switching import Residences, SwitchingEvents, mean_first_passage_time, mfpt, residence_times, residences
from .validation import array, choice, instance, integer, integer_array, real

ESTIMATORS = ("well_std", "std", "second_moment", "mean_abs", "mfpt")
N_BATCHES = 20  # default batches of the batch-means error


def jackknife_error(left_out):
    """Delete-one jackknife standard error from a statistic's values with each batch
    left out in turn.

    Parameters
    ----------
    left_out : array_like, shape (n,) or (n, k)
        The statistic (or k statistics at once) with batch i left out, for n >= 2
        batches: with one batch there is nothing to leave out.

    Returns
    -------
    float or ndarray, shape (k,)
    """
    v = array("left_out", left_out, ndim_max=2)
    if v.ndim == 0 or v.shape[0] < 2:
        got = "a single number" if v.ndim == 0 else f"{v.shape[0]} along its first axis"
        raise ValueError(f"left_out must hold the statistic with each of n >= 2 batches left out, got {got}")
    n = v.shape[0]
    d = v - v.mean(axis=0)
    with np.errstate(over="ignore"):
        out = np.sqrt((n - 1) / n * np.sum(d**2, axis=0))
    if not np.all(np.isfinite(out)):  # values near the float range: the squares overflow, the error need not
        scale = np.max(np.abs(d), axis=0)
        out = scale * np.sqrt((n - 1) / n * np.sum((d / np.where(scale > 0, scale, 1.0)) ** 2, axis=0))
    return float(out) if v.ndim == 1 else out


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
        runs are too short for their correlations (or ``c`` too large for them) and
        ``tau`` is the largest partial sum tau(M), a lower bound.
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
    which tau(M) > 0 and M >= c tau(M) (A. D. Sokal, "Monte Carlo methods in statistical
    mechanics", 1996; N. Madras and A. D. Sokal, J. Stat. Phys. 50, 109 (1988)). For an
    exponential correlation the truncation biases tau by about exp(-c); batch means of
    B blocks give a relative error sqrt(2 / (B - 1)), this about sqrt(2 (2 M + 1) / n),
    smaller where the runs are many correlation times long. Where a partial sum tau(M)
    falls to 0 before the window (anticorrelated samples, whose tau is below 1/2
    sample), the window does not resolve tau: a ``RuntimeWarning`` says so.

    Parameters
    ----------
    x : array_like, shape (n_replicas, n_samples) or (n_samples,)
        Samples at spacing ``dt``, finite, at least 16 per replica, not all equal.
    dt : float
        Sampling interval (> 0).
    c : float
        Window factor (finite, >= 1); a window longer than the runs is not converged.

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
    # a window needs a time, tau(M) > 0: where the first lags are anticorrelated the
    # partial sums dip below 0, and any window would pass M >= c tau(M) there
    with np.errstate(over="ignore"):  # c tau(M) beyond the float range is no window
        ok = (cum > 0.0) & (M >= c * cum)
    if ok.any():
        m = int(np.argmax(ok)) + 1
        conv, msg = True, f"window {m} lags"
        if np.any(cum[:m] <= 0.0):
            k = int(np.argmax(cum <= 0.0)) + 1
            msg += f"; tau(M) <= 0 at lag {k}: anticorrelated samples"
            warnings.warn(f"integrated_time: the partial sum tau(M) is <= 0 at lag {k} (anticorrelated samples, "
                          f"or too few of them): the window does not resolve tau = {cum[m - 1]:.3g} samples "
                          "below about 1/2", RuntimeWarning, stacklevel=2)
    else:
        # the full sum of a replica's correlations about its own mean vanishes: the
        # largest partial sum is the bound the runs give
        m = int(np.argmax(cum)) + 1
        conv, msg = False, (f"no window M >= {c:g} tau(M) below {n} samples: the runs are too short (or c too "
                            "large), tau is a lower bound")
    tau = max(float(cum[m - 1]), 0.0)
    return IntegratedTime(tau=tau * dt, rel_se=math.sqrt(2.0 * (2 * m + 1) / a.size), window=m,
                          converged=conv, message=msg)


def _per_block(name, x):
    if name == "well_std":  # both states folded onto one: |eps| - <|eps|> is the deviation within a state
        return float(np.abs(x).std())
    if name == "std":
        return float(x.std())
    if name == "second_moment":
        return float(np.mean(x * x))
    return float(np.mean(np.abs(x)))


def _of_moments(name, m):
    """The estimator from pooled moments (``Summary.pooled``)."""
    if name in ("well_std", "std"):
        return np.sqrt(m["var_abs" if name == "well_std" else "var"])
    return m["second"] if name == "second_moment" else m["mean_abs"]


def batch_means(eps, name, n_batches=None, discard=None):
    """(estimate, standard error) of a stationary estimator.

    Parameters
    ----------
    eps : array_like, shape (n_replicas, n_samples) or (n_samples,), or recording.Summary
        Samples of eps, or the summary of a run recorded with ``record="histogram"``.
    name : {"well_std", "std", "second_moment", "mean_abs"}
        ``"well_std"`` is the std of |eps|: the spread within a state whether or not
        the runs switch between the two.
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
    paths : sequence of 1-D arrays, or a 2-D array (one path per row)
        Occupations n(t) (e.g. n_left), each sampled every ``dt[i]``.
    dt, nu : sequence of float
        Per path: the sampling interval and the jumps (slit passages) per unit time.
    lags : sequence of int
        Lags in samples (>= 1), each shorter than a piece of every path.
    pieces : int
        Each path is cut into this many pieces (>= 1; at least 2 in all); the error is
        the spread over all pieces.

    Returns
    -------
    (ndarray, ndarray)
        R and its standard error, over ``lags``.
    """
    paths, dt, nu, lags, pieces = _increment_arguments(paths, dt, nu, lags, pieces)
    vals = []
    for n, step, rate in zip(paths, dt, nu):
        for piece in np.array_split(np.asarray(n), pieces):
            vals.append([np.var(piece[lag:] - piece[:-lag]) / (rate * lag * step) for lag in lags])
    vals = np.array(vals)
    return vals.mean(axis=0), vals.std(axis=0, ddof=1) / math.sqrt(len(vals))


def _increment_arguments(paths, dt, nu, lags, pieces):
    """:func:`increment_ratio`'s arguments checked: every piece of every path longer
    than the longest lag, at least two pieces in all for the spread."""
    if isinstance(paths, np.ndarray) and paths.ndim == 2:  # one path per row
        paths = list(paths)
    if isinstance(paths, (str, bytes, np.ndarray)) or not hasattr(paths, "__len__") or len(paths) < 1:
        raise ValueError(f"paths must be a non-empty sequence of 1-D arrays of occupations, got {paths!r:.60}")
    paths = [array(f"paths[{i}]", p, ndim=1) for i, p in enumerate(paths)]
    per_path = []
    for name, value in (("dt", dt), ("nu", nu)):
        a = array(name, value, lo=0.0, lo_open=True, ndim=1)
        if a.size != len(paths):
            raise ValueError(f"{name} must hold one value per path of paths ({len(paths)}), got {a.size}")
        per_path.append(a)
    lags = integer_array("lags", lags, lo=1)
    if lags.ndim != 1 or lags.size < 1:
        raise ValueError(f"lags must be a non-empty 1-D sequence of integers >= 1, got shape {lags.shape}")
    pieces = integer("pieces", pieces, lo=1)
    if pieces * len(paths) < 2:
        raise ValueError(f"pieces must make at least 2 pieces in all for the error, got {pieces} of {len(paths)} path(s)")
    longest = int(lags.max())
    for i, p in enumerate(paths):
        if p.size // pieces <= longest:
            raise ValueError(f"paths[{i}] has {p.size} samples: cut into pieces = {pieces} pieces, each needs more "
                             f"than max(lags) = {longest}, so at least {pieces * (longest + 1)}")
    dt, nu = per_path
    return paths, dt, nu, lags, pieces


LAG_TIMES = (2.0, 8.0, 32.0, 128.0)  # the lags of R(dt) in the and the scene's tables


@dataclass(frozen=True)
class SlowDynamics:
    """The slow dynamics of occupations n_left(t), on one definition for disc and chain
    runs alike (:func:`slow_dynamics`).

    Attributes
    ----------
    lag_times : ndarray
        The lags dt of R, in time units.
    R, R_se : ndarray
        ``R(dt) = Var[n(t + dt) - n(t)] / (nu dt)`` and its standard error
        (:func:`increment_ratio`).
    tau_int, tau_int_se : float
        The integrated autocorrelation time of eps = n / N - 1/2 and its standard error
        (:func:`integrated_time`).
    tau_int_converged : bool
        Whether Sokal's window converged (else tau_int is a lower bound).
    passage : ResidenceMFPT
        The MFPT between the thresholds, both states pooled, with its error, the number
        of completed residences and their quantiles (``reduced.core.switching.mfpt``).
    """

    lag_times: np.ndarray
    R: np.ndarray
    R_se: np.ndarray
    tau_int: float
    tau_int_se: float
    tau_int_converged: bool
    passage: object


def slow_dynamics(paths, dt, nu, N, lower, upper, lag_times=LAG_TIMES, *, probabilities=(0.1, 0.25, 0.5, 0.75, 0.9)):
    """R(dt), the integrated autocorrelation time of eps and the MFPT between two
    thresholds of the same occupations: the three measures of the slow dynamics,
    computed alike from disc runs and from chain runs so that they compare on one
    definition.

    Parameters
    ----------
    paths : sequence of 1-D arrays, or a 2-D array (one path per row)
        Occupations n_left(t) in 0..N of independent stationary runs, sampled every ``dt``
        from time 0 of each (warm-up already dropped).
    dt : float
        The sampling interval of every path (> 0).
    nu : float or sequence of float
        Jumps of n_left per unit time, one for all paths or one per path (> 0): for disc
        runs the slit passages (``particles.rates.passage_rate``), for the chain
        ``result.events / t_end``.
    N : int
        Discs in all (>= 2), the range of n_left.
    lower, upper : float
        Thresholds in counts, ``0 <= lower < upper <= N``: the states n_left <= lower and
        n_left >= upper (``reduced.core.switching.residences``).
    lag_times : sequence of float
        The lags of R, in time units, each a whole number of ``dt``.
    probabilities : sequence of float
        Where the quantiles of the residence times are evaluated, each in [0, 1].

    Returns
    -------
    SlowDynamics
        tau_int is computed over the paths cut to the length of the shortest; R over
        :data:`INCREMENT_PIECES` pieces of each path; the MFPT over the completed
        residences of all paths (at least 2 of them).
    """
    dt = real("dt", dt, lo=0.0, lo_open=True)
    N = integer("N", N, lo=2)
    if isinstance(paths, np.ndarray) and paths.ndim == 2:
        paths = list(paths)
    if isinstance(paths, (str, bytes, np.ndarray)) or not hasattr(paths, "__len__") or len(paths) < 1:
        raise ValueError(f"paths must be a non-empty sequence of 1-D arrays of occupations, got {paths!r:.60}")
    paths = [array(f"paths[{i}]", p, lo=0.0, hi=float(N), ndim=1, min_size=2) for i, p in enumerate(paths)]
    nu = array("nu", nu, lo=0.0, lo_open=True, ndim_max=1)
    if nu.ndim == 1 and nu.size != len(paths):
        raise ValueError(f"nu must be one value or one per path of paths ({len(paths)}), got {nu.size}")
    lt = array("lag_times", lag_times, lo=0.0, lo_open=True, ndim=1, min_size=1)
    lags = np.rint(lt / dt)
    n_min = min(p.size for p in paths)
    if np.any(lags < 1) or np.any(np.abs(lags * dt - lt) > 1e-9 * lt):
        raise ValueError(f"lag_times must be whole multiples (>= 1) of dt = {dt:g}, got {lt.tolist()!r:.60}")
    if lags.max() >= n_min // INCREMENT_PIECES:
        raise ValueError(f"lag_times: the longest, {lt.max():g} = {lags.max():.0f} dt at dt = {dt:g}, must be shorter "
                         f"than a {INCREMENT_PIECES}th of the shortest path of paths ({n_min} samples)")
    R, R_se = increment_ratio(paths, np.full(len(paths), dt), np.broadcast_to(nu, (len(paths),)), lags.astype(int))
    try:  # tau of eps = n / N - 1/2 is that of n
        tau = integrated_time(np.array([p[:n_min] for p in paths]), dt=dt)
    except ValueError as err:
        raise ValueError(f"paths: {err}") from None
    parts = [residences(p, dt * np.arange(p.size), lower, upper, bounds=(0, N)) for p in paths]
    pooled = Residences(*(np.concatenate([getattr(r, f) for r in parts]) for f in ("start", "end", "state",
                                                                                    "censored")),
                        np.concatenate([np.full(r.start.size, i, dtype=np.int64) for i, r in enumerate(parts)]),
                        parts[0].lower, parts[0].upper, max(r.t_end for r in parts))
    return SlowDynamics(lag_times=lt, R=R, R_se=R_se, tau_int=tau.tau, tau_int_se=tau.rel_se * tau.tau,
                        tau_int_converged=tau.converged, passage=mfpt(pooled, probabilities=probabilities))


__all__ = ["ESTIMATORS", "batch_means", "mfpt_estimate", "integrated_time", "IntegratedTime", "jackknife_error",
           "increment_ratio", "LAG_TIMES", "SlowDynamics", "slow_dynamics"]
