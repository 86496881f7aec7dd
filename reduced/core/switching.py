"""Switching between the two asymmetric states of the granular Maxwell's demon.

Above the pitchfork (mu > 4 in the simplified model) eps = n_left/N - 1/2 fluctuates
around +eps* or -eps* and now and then switches (paper, Fig. 4). Switching is defined
with hysteresis, so that fluctuations near the saddle eps = 0 are not counted: the
system *enters* the upper state when eps >= +eps_in and the lower one when
eps <= -eps_in, and stays in a state until it enters the other. A residence time is the
time between two successive entries, i.e. the first-passage time from +eps_in to
-eps_in (or back), whose mean the exact chain and Fokker-Planck formulas give
(``reduced.chain.exact``). Thresholds should sit well past the saddle (the default is half
way to the stable state), so that an entry is followed by a relaxation into the well
rather than by a quick recrossing (docs/physics.md, 'Switching').

A mean first-passage time, however it was estimated (residence times here, direct runs
or forward flux sampling in ``reduced.rare``), is a :class:`FirstPassage`.
"""

from dataclasses import dataclass

import numpy as np

from .system import count_at_least
from .validation import array, instance, integer, real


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


def threshold_states(N, eps_in):
    """(n_lo, n_hi): the chain enters the upper state at n_left >= n_hi and the lower one
    at n_left <= n_lo = N - n_hi: the counts of the hysteresis thresholds +-eps_in, mirror
    images of each other so that residences in both states are first passages of the
    same length."""
    N = integer("N", N, lo=1)
    n_hi = count_at_least(N, real("eps_in", eps_in, lo=0.0, hi=0.5, lo_open=True, hi_open=True))
    return N - n_hi, n_hi


def switching_times(eps, t, eps_in):
    """Entries into the states +-1 from sampled trajectories of eps.

    Parameters
    ----------
    eps : array_like, shape (n_samples,) or (n_replicas, n_samples)
        Trajectories of eps (from either model or the disc simulation), in [-1/2, 1/2].
    t : array_like, shape (n_samples,)
        Sampling times, increasing.
    eps_in : float
        Hysteresis threshold in (0, 1/2).

    Returns
    -------
    SwitchingEvents
        A state held at the first sample is not an entry. An entry is dated at the first
        sample at or past the threshold; the sampling interval bounds the error of each
        date (a residence time's error is the difference of two such delays, zero on
        average).
    """
    eps_in = real("eps_in", eps_in, lo=0.0, hi=0.5, lo_open=True, hi_open=True)
    eps = array("eps", eps, lo=-0.5, hi=0.5, ndim_max=2, min_size=1)
    eps = np.atleast_2d(eps)
    t = array("t", t, ndim=1)
    if t.size != eps.shape[1]:
        raise ValueError(f"eps and t: t must be 1-D with one entry per sample of eps ({eps.shape[1]}), "
                         f"got shape {t.shape}")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be increasing")
    ts, ss = [], []
    for row in eps:
        mark = np.where(row >= eps_in, 1, np.where(row <= -eps_in, -1, 0))
        idx = np.nonzero(mark)[0]
        m = mark[idx]
        # keep the first mark and every mark that differs from the previous one
        keep = np.ones(m.size, dtype=bool)
        keep[1:] = m[1:] != m[:-1]
        if idx.size and idx[0] == 0:
            keep[0] = False  # a state held at the start is not an entry (as in the kernels)
        ts.append(t[idx[keep]])
        ss.append(m[keep].astype(np.int8))
    return SwitchingEvents(eps_in, tuple(ts), tuple(ss), float(t[-1]))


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
        The residence times; the time before the first entry and after the last one
        are censored and left out.
    """
    instance("events", events, SwitchingEvents)
    if not (state is None or (isinstance(state, (int, np.integer)) and not isinstance(state, bool)
                              and state in (1, -1))):
        raise ValueError(f"state must be None, 1 or -1, got {state!r}")
    out = []
    for t, s in zip(events.t, events.state):
        d = np.diff(t)
        if state is not None:
            d = d[s[:-1] == state]
        out.append(d)
    return np.concatenate(out) if out else np.empty(0)


@dataclass(frozen=True, kw_only=True)
class FirstPassage:
    """A mean first-passage time estimate, whatever the method; method-specific results
    (``splitting.SplittingResult``, ``splitting.DirectResult``) add their own fields.

    Attributes
    ----------
    mfpt : float
        The mean first-passage time (``inf`` beyond double precision; splitting results
        carry its log).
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


def survival_function(times):
    """Empirical survival P(T > t) of first-passage times (at least one, >= 0):
    (sorted t, P). Kramers escape makes it close to exponential, exp(-t / MFPT)."""
    x = np.sort(array("times", times, lo=0.0, min_size=1).ravel())
    return x, 1.0 - np.arange(1, x.size + 1) / x.size
