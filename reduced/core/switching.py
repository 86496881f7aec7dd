"""Switching between the two asymmetric states of the granular Maxwell's demon.

Above the pitchfork (mu > 4 in the simplified model) eps = n_left/N - 1/2 fluctuates
around +eps* or -eps* and now and then switches (paper, Fig. 4). Switching is defined
with hysteresis, so that fluctuations near the saddle eps = 0 are not counted: the
system *enters* the upper state when eps >= +eps_in and the lower one when
eps <= -eps_in, and stays in a state until it enters the other. Thresholds should sit
well past the saddle (the default is half way to the stable state), so that an entry is
followed by a relaxation into the well rather than by a quick recrossing (docs/physics.md,
'Switching').

The words, one per quantity (docs/glossary.md, 'Switching'):

- a *switching entry* is the time the process enters a state (:class:`SwitchingEvents`,
  :func:`switching_entries`);
- a *residence* runs from an entry into one state until the entry into the other; its
  length is a *residence time* (:class:`Residences`, :func:`residences` from a sampled
  trajectory, :func:`residences_of` from recorded entries, :func:`residence_times`).
  The time before the first entry is not a residence; the last one is censored;
- the *mean first-passage time* (MFPT) from one threshold to the other is what the
  mean of completed residence times estimates (:func:`mfpt`, with its standard error):
  a residence in the upper state is a first passage from eps >= +eps_in (entered at the
  threshold) to eps <= -eps_in. The exact chain and Fokker-Planck formulas give it
  (``reduced.chain.exact``); however it was estimated (residence times here, direct runs
  or forward flux sampling in ``reduced.rare``) it is a :class:`FirstPassage`;
- a *switching rate* is a number of switches per unit time (forward flux sampling's
  ``rate = 1 / mfpt``); "switching time" names none of these.

Thresholds are in the units of the trajectory: eps by default, counts n_left where a
name says so (:func:`threshold_counts`; :func:`residences` with ``bounds=(0, N)``).
"""

from dataclasses import dataclass

import numpy as np

from .compat import renamed
from .system import count_at_least
from .validation import array, instance, integer, real

_CHUNK = 1 << 20  # samples classified at a time: bounded scratch memory on 1e7-sample trajectories


@dataclass(frozen=True)
class SwitchingEvents:
    """Entries into the two states, per replica.

    Attributes
    ----------
    eps_in : float
        Hysteresis threshold: eps >= eps_in enters state +1, eps <= -eps_in state -1.
    t : tuple of ndarray
        Per replica, the times of the entries (increasing).
    state : tuple of ndarray
        Per replica, the state entered (+1 or -1) at each time of ``t``; successive
        entries alternate.
    t_end : float
        End of the observation.
    complete : bool
        False when a simulation's event buffer overflowed and later entries are missing
        (the residence times that are present are still correct).
    """

    eps_in: float
    t: tuple
    state: tuple
    t_end: float
    complete: bool = True

    @property
    def count(self):
        """Number of recorded entries per replica."""
        return np.array([len(x) for x in self.t])


def threshold_counts(N, eps_in):
    """The counts of the hysteresis thresholds +-eps_in.

    Parameters
    ----------
    N : int
        Discs, >= 1.
    eps_in : float
        Hysteresis threshold in (0, 1/2).

    Returns
    -------
    n_lo, n_hi : int
        The chain enters the upper state at n_left >= n_hi = the smallest count with
        eps >= eps_in, and the lower one at n_left <= n_lo = N - n_hi: mirror images of
        each other, so that residences in both states are first passages of the same
        length.
    """
    N = integer("N", N, lo=1)
    n_hi = count_at_least(N, real("eps_in", eps_in, lo=0.0, hi=0.5, lo_open=True, hi_open=True))
    return N - n_hi, n_hi


threshold_states = renamed(threshold_counts, "threshold_states")


def _entries(x, lower, upper):
    """Indices into ``x`` (1-D, finite, lower < upper) of its entries into the upper state
    (x >= upper) and the lower one (x <= lower), and the states entered (int8 +-1).

    The state at ``x[0]`` (0 between the thresholds) is held without an entry; an entry
    is a sample at or past a threshold whose state differs from the last one held. O(n),
    in chunks of ``_CHUNK`` samples carrying the state across.
    """
    idx, states = [], []
    held = None
    for a in range(0, x.size, _CHUNK):
        c = x[a:a + _CHUNK]
        mark = (c >= upper).astype(np.int8) - (c <= lower).astype(np.int8)
        if held is None:
            held = mark[0]  # a state held at the start is not an entry (as in the kernels)
        i = np.flatnonzero(mark)
        m = mark[i]
        before = np.empty_like(m)
        before[:1] = held
        before[1:] = m[:-1]
        keep = m != before
        idx.append(i[keep] + a)
        states.append(m[keep])
        if m.size:
            held = m[-1]
    return np.concatenate(idx), np.concatenate(states)


def _trajectory_times(t, n, what):
    """``t``: 1-D, finite, one per sample of ``what`` (``n`` of them), strictly increasing."""
    t = array("t", t, ndim=1)
    if t.size != n:
        raise ValueError(f"{what} and t: t must be 1-D with one entry per sample of {what} ({n}), "
                         f"got shape {t.shape}")
    if not np.all(t[1:] > t[:-1]):
        raise ValueError("t must be increasing")
    return t


def switching_entries(eps, t, eps_in):
    """Entries into the states +-1 from sampled trajectories of eps.

    Parameters
    ----------
    eps : array_like, shape (n_samples,) or (n_replicas, n_samples)
        Trajectories of eps (from either model or the disc simulation), in [-1/2, 1/2].
    t : array_like, shape (n_samples,)
        Sampling times, increasing.
    eps_in : float
        Hysteresis threshold in (0, 1/2): eps >= eps_in enters state +1, eps <= -eps_in
        state -1.

    Returns
    -------
    SwitchingEvents
        A state held at the first sample is not an entry. An entry is dated at the first
        sample at or past the threshold; the sampling interval bounds the error of each
        date (a residence time's error is the difference of two such delays, zero on
        average).

    See Also
    --------
    residences : the residences of one trajectory, with thresholds in any units.
    """
    eps_in = real("eps_in", eps_in, lo=0.0, hi=0.5, lo_open=True, hi_open=True)
    eps = np.atleast_2d(array("eps", eps, lo=-0.5, hi=0.5, ndim_max=2, min_size=1))
    t = _trajectory_times(t, eps.shape[1], "eps")
    ts, ss = [], []
    for row in eps:
        idx, states = _entries(row, -eps_in, eps_in)
        ts.append(t[idx])
        ss.append(states)
    return SwitchingEvents(eps_in, tuple(ts), tuple(ss), float(t[-1]))


switching_times = renamed(switching_entries, "switching_times")


@dataclass(frozen=True)
class Residences:
    """Residences in the two states: each runs from an entry into one state (the
    process at or past its threshold after having been at or past the other's) until the
    entry into the other state, or until the end of the observation (censored).

    The time before the first entry is not a residence (its start is unknown); the last
    residence of each replica is censored, its duration a lower bound. Residences are in
    the order they began, replica by replica.

    Attributes
    ----------
    start, end : ndarray
        Entry times, and the entry times into the other state (the end of the
        observation for a censored residence).
    state : ndarray of int8
        +1 for the upper state (x >= upper), -1 for the lower one (x <= lower).
    censored : ndarray of bool
        True where the residence was still running at the end of the observation.
    replica : ndarray of int64
        The replica (trajectory) of each residence; 0 for a single trajectory.
    lower, upper : float
        The thresholds, in the units of the trajectory (eps, or n_left).
    t_end : float
        End of the observation.
    """

    start: np.ndarray
    end: np.ndarray
    state: np.ndarray
    censored: np.ndarray
    replica: np.ndarray
    lower: float
    upper: float
    t_end: float

    @property
    def duration(self):
        """Residence times ``end - start`` (lower bounds where censored)."""
        return self.end - self.start

    def times(self, state=None):
        """Completed (uncensored) residence times, in order, of one state or of both.

        Parameters
        ----------
        state : {None, 1, -1}
            Only residences in that state (None: both, appropriate for a symmetric
            model).

        Returns
        -------
        ndarray
        """
        keep = ~self.censored
        if _state(state) is not None:
            keep &= self.state == state
        return (self.end - self.start)[keep]


def _state(state):
    if not (state is None or (isinstance(state, (int, np.integer)) and not isinstance(state, bool)
                              and state in (1, -1))):
        raise ValueError(f"state must be None, 1 or -1, got {state!r}")
    return state


def _bounds(bounds):
    b = array("bounds", bounds, shape=(2,))
    if not b[0] < b[1]:
        raise ValueError(f"bounds must be (lowest, highest) with lowest < highest, got {tuple(b.tolist())}")
    return float(b[0]), float(b[1])


def _within(name, value, lo, hi):
    value = real(name, value)
    if not lo <= value <= hi:
        raise ValueError(f"{name} must lie within bounds = ({lo:g}, {hi:g}), got {value!r}")
    return value


def residences(x, t, lower, upper, *, bounds=(-0.5, 0.5)):
    """The residences of one sampled trajectory in its two states: x <= lower and
    x >= upper.

    A residence counts from entering a state's threshold region until entering the
    other one's; the time before the first entry is not a residence, and the last one is
    censored (docs/glossary.md, 'Switching'). A completed residence in the upper state is
    a first passage from x >= upper to x <= lower, one in the lower state from
    x <= lower to x >= upper; :func:`mfpt` averages them.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
        The trajectory: eps(t) (the default ``bounds``) or n_left(t) (with
        ``bounds=(0, N)``), finite, within ``bounds``.
    t : array_like, shape (n_samples,)
        Sampling times, strictly increasing.
    lower, upper : float
        The thresholds, in the units of ``x``: ``bounds[0] <= lower < upper <= bounds[1]``.
    bounds : (float, float), optional
        The range of ``x``: (-1/2, 1/2) for eps, (0, N) for counts.

    Returns
    -------
    Residences
        An entry is dated at the first sample at or past its threshold (a state held at
        the first sample is not an entry): late by up to a sampling interval, or more
        when the first visits past the threshold fall between samples. The durations
        add up to the time from the first entry to the last sample.

    See Also
    --------
    residences_of : the same from the entries a simulation recorded at every event.
    switching_entries : the entries of trajectories of eps with symmetric thresholds.

    Notes
    -----
    O(n) time and memory: the samples are classified in chunks of 2**20 (a few MB of
    scratch beyond the float copies of ``x`` and ``t`` the checks make). For the chain, thresholds on counts compare exactly:
    ``residences(result.n[0], result.t, n_lo, n_hi, bounds=(0, N))`` with the counts of
    :func:`threshold_counts`.

    Examples
    --------
    >>> from reduced.core.switching import residences
    >>> r = residences([0.0, 0.3, 0.1, -0.3, -0.1, 0.3], [0, 1, 2, 3, 4, 5], -0.2, 0.2)
    >>> r.start, r.duration, r.state, r.censored
    (array([1., 3., 5.]), array([2., 2., 0.]), array([ 1, -1,  1], dtype=int8), array([False, False,  True]))
    """
    lo, hi = _bounds(bounds)
    lower, upper = _within("lower", lower, lo, hi), _within("upper", upper, lo, hi)
    if not lower < upper:
        raise ValueError(f"lower and upper: lower must lie below upper, got lower = {lower!r}, upper = {upper!r}")
    x = array("x", x, ndim=1, min_size=1)
    if not (x.min() >= lo and x.max() <= hi):
        raise ValueError(f"x must lie within bounds = ({lo:g}, {hi:g}), got values from {x.min():g} to {x.max():g}")
    t = _trajectory_times(t, x.size, "x")
    idx, state = _entries(x, lower, upper)
    start = t[idx]
    end = np.append(start[1:], t[-1])[:start.size]  # no entry: no residence
    censored = np.arange(start.size) == start.size - 1
    return Residences(start, end, state, censored, np.zeros(start.size, dtype=np.int64), lower, upper,
                      float(t[-1]))


def residences_of(events):
    """The residences between recorded switching entries, pooled over replicas.

    Parameters
    ----------
    events : SwitchingEvents
        E.g. a simulation result's ``.switching``: entries dated at the event or step
        that made them (thresholds ``lower = -eps_in``, ``upper = +eps_in``).

    Returns
    -------
    Residences
        Replica by replica; each replica's last residence is censored at ``t_end``.
        When the entry buffer overflowed (``events.complete`` False) the censored ones
        are left out, since an entry that ended them may have been lost; the completed
        residences are still exact.
    """
    instance("events", events, SwitchingEvents)
    if not events.t:
        raise ValueError("events must hold the entries of at least one replica")
    parts = []
    for r, (t, s) in enumerate(zip(events.t, events.state)):
        k = t.size if events.complete else max(t.size - 1, 0)
        end = np.append(t[1:], events.t_end)
        last = np.arange(t.size) == t.size - 1
        parts.append((t[:k], end[:k], s[:k], last[:k], np.full(k, r, dtype=np.int64)))
    start, end, state, censored, replica = (np.concatenate(c) for c in zip(*parts))
    return Residences(start, end, state, censored, replica, -events.eps_in, events.eps_in, float(events.t_end))


def residence_times(events, state=None):
    """Completed residence times: the time from each entry to the next (first passage
    from one threshold to the other), pooled over replicas.

    Parameters
    ----------
    events : SwitchingEvents
    state : {None, 1, -1}
        Only residences in that state (None: both, appropriate for a symmetric model).

    Returns
    -------
    ndarray
        The residence times, replica by replica in the order they began; the time
        before the first entry and after the last one are censored and left out
        (``residences_of(events).times(state)``).
    """
    instance("events", events, SwitchingEvents)
    return residences_of(events).times(_state(state))


@dataclass(frozen=True, kw_only=True)
class FirstPassage:
    """A mean first-passage time estimate, whatever the method; method-specific results
    (:class:`ResidenceMFPT`, ``reduced.rare.SplittingResult``, ``reduced.rare.DirectResult``)
    add their own fields, among them the start and the target of the passage.

    Attributes
    ----------
    mfpt : float
        The mean first-passage time from the start to the target (``inf`` beyond double
        precision; splitting results carry its log).
    stderr : float
        Its standard error.
    count : int
        The independent samples the error rests on: residence times or runs (sd /
        sqrt(count)), or splitting replicas (jackknife).
    method : str
        How it was estimated: "residence times", "direct" or "splitting".
    work : int
        Events or time steps simulated (0 when estimated from given times).
    cpu_time, wall_time : float
        Process CPU time (all threads) and wall time, seconds (0 from given times).
    seed : SeedInfo or None
        Where the random streams came from (None from given times).
    """

    mfpt: float
    stderr: float
    count: int
    method: str = "residence times"
    work: int = 0
    cpu_time: float = 0.0
    wall_time: float = 0.0
    seed: object = None

    @property
    def rel_stderr(self):
        """Relative standard error of the MFPT."""
        return self.stderr / self.mfpt


def mean_first_passage_time(times):
    """Mean of first-passage (residence) times with its standard error (sd / sqrt(count)):
    successive residences of a Markov process are independent.

    Parameters
    ----------
    times : array_like
        At least 2 times >= 0, e.g. from :func:`residence_times`.

    Returns
    -------
    FirstPassage
    """
    x = array("times", times, lo=0.0).ravel()
    if x.size < 2:
        raise ValueError(f"times must hold at least 2 residence times, got {x.size}")
    return FirstPassage(mfpt=float(x.mean()), stderr=float(x.std(ddof=1) / np.sqrt(x.size)), count=int(x.size))


@dataclass(frozen=True, kw_only=True)
class ResidenceMFPT(FirstPassage):
    """The mean first-passage time between two thresholds estimated from completed
    residences (``method = "residence times"``; ``count`` is their number): for the
    upper state the passage from x >= upper to x <= lower, for the lower state back.
    It has the fields of :class:`FirstPassage` (``mfpt``, ``stderr``, ``count``, ...) and
    these:

    Attributes
    ----------
    lower, upper : float
        The thresholds, in the units of the trajectory (eps, or n_left).
    state : {None, 1, -1}
        The state whose residences were averaged (None: both, pooled).
    censored : int
        Censored residences left out (their durations are only lower bounds).
    probabilities, quantiles : ndarray
        Quantiles of the residence-time distribution at these probabilities (linear
        interpolation between order statistics, ``numpy.quantile``).
    """

    lower: float
    upper: float
    state: object
    censored: int
    probabilities: np.ndarray
    quantiles: np.ndarray


def mfpt(residences, state=None, *, probabilities=(0.1, 0.25, 0.5, 0.75, 0.9)):
    """The mean first-passage time between the two thresholds from completed residence
    times, with its standard error and the quantiles of their distribution.

    Parameters
    ----------
    residences : Residences or SwitchingEvents
        From :func:`residences` or :func:`residences_of` (recorded entries are turned
        into residences first).
    state : {None, 1, -1}
        Residences in the upper state (+1: first passages from x >= upper to x <= lower),
        in the lower one (-1: back), or both pooled (None: a symmetric model, whose two
        passages have one law).
    probabilities : sequence of float, optional
        Where to evaluate the quantiles, each in [0, 1].

    Returns
    -------
    ResidenceMFPT
        ``mfpt`` is the mean of the completed residence times (censored ones are left
        out), ``stderr`` their standard deviation over sqrt(count): successive
        residences of a Markov process are independent. A residence includes the
        relaxation into the well after the entry, so for switching that is not rare
        its law is not exponential.

    Raises
    ------
    ValueError
        With fewer than 2 completed residences (in ``state``).
    """
    if isinstance(residences, SwitchingEvents):
        residences = residences_of(residences)
    instance("residences", residences, Residences, "a Residences (from residences or residences_of) or "
             "SwitchingEvents")
    times = residences.times(_state(state))
    p = array("probabilities", probabilities, lo=0.0, hi=1.0, ndim=1, min_size=1)
    if times.size < 2:
        raise ValueError(f"residences must hold at least 2 completed residence times"
                         f"{'' if state is None else f' in state {state}'}, got {times.size}")
    fp = mean_first_passage_time(times)
    keep = residences.censored if state is None else residences.censored & (residences.state == state)
    return ResidenceMFPT(mfpt=fp.mfpt, stderr=fp.stderr, count=fp.count, lower=residences.lower,
                         upper=residences.upper, state=state, censored=int(keep.sum()), probabilities=p,
                         quantiles=np.quantile(times, p))


def survival_function(times):
    """Empirical survival P(T > t) of first-passage times (at least one, >= 0):
    (sorted t, P). Kramers escape makes it close to exponential, exp(-t / MFPT)."""
    x = np.sort(array("times", times, lo=0.0, min_size=1).ravel())
    return x, 1.0 - np.arange(1, x.size + 1) / x.size
