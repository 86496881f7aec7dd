"""Switching between the two asymmetric states of the granular Maxwell's demon.

Above the pitchfork (mu > 4 in the simplified model) eps = N_l/N - 1/2 fluctuates
around +eps* or -eps* and now and then switches (paper, Fig. 4). Switching is defined
with hysteresis, so that fluctuations near the saddle eps = 0 are not counted: the
system *enters* the upper state when eps >= +eps_in and the lower one when
eps <= -eps_in, and stays in a state until it enters the other. A residence time is the
time between two successive entries, i.e. the first-passage time from +eps_in to
-eps_in (or back), whose mean the exact chain and Fokker-Planck formulas give
(``reduced.exact``). Thresholds should sit well past the saddle (the default is half
way to the stable state), so that an entry is followed by a relaxation into the well
rather than by a quick recrossing.
"""

from dataclasses import dataclass
import math

import numpy as np

from .validation import real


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


def stable_asymmetry(model):
    """The outermost stable asymmetric state eps* > 0 of the deterministic drift
    ``F(N_r) - F(N_l)`` (docs/physics.md, 'Bifurcation'), or None if there is none.

    It is the exact zero from ``reduced.exact.fixed_points`` (not the leading order
    sqrt(3(mu-4)/16)), found in log space for any mu: a well closer to the wall than
    double precision resolves in eps (the simplified model from mu ~ 76 on, where
    1/2 - eps* ~ exp(-mu/2)) is the wall itself, and 0.5 is returned.
    """
    from .exact import fixed_points  # exact imports nothing from here; keep import time low

    wells = [p.eps for p in fixed_points(model) if p.eps > 0 and p.stable]
    return wells[-1] if wells else None


def hysteresis_threshold(model, fraction=0.5):
    """Default threshold ``eps_in = fraction * eps*`` (None below the bifurcation)."""
    fraction = real("fraction", fraction)
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"fraction must lie in (0, 1), got {fraction!r}")
    e = stable_asymmetry(model)
    return None if e is None else fraction * e


def threshold_states(N, eps_in):
    """(n_lo, n_hi): the chain enters the upper state at n >= n_hi and the lower one at
    n <= n_lo = N - n_hi, the particle numbers of the hysteresis thresholds +-eps_in."""
    n_hi = int(math.ceil(N * (0.5 + eps_in) - 1e-9))
    return N - n_hi, n_hi


def _switch_capacity(max_switches, n_replicas):
    """Per-replica size of the simulations' entry buffers (validated)."""
    if max_switches is None:
        return max(64, min(100_000, 2**22 // n_replicas))
    if isinstance(max_switches, bool) or int(max_switches) != max_switches or max_switches < 1:
        raise ValueError(f"max_switches must be None or an integer >= 1, got {max_switches!r}")
    return int(max_switches)


def _check_eps_in(eps_in):
    eps_in = real("eps_in", eps_in)
    if not 0.0 < eps_in < 0.5:
        raise ValueError(f"eps_in must lie in (0, 1/2), got {eps_in!r}")
    return eps_in


def switching_times(eps, t, eps_in):
    """Entries into the states +-1 from sampled trajectories of eps.

    Parameters
    ----------
    eps : array_like, shape (n_samples,) or (n_replicas, n_samples)
        Trajectories of eps (from either model or the disc simulation).
    t : array_like, shape (n_samples,)
        Sampling times, increasing.
    eps_in : float
        Hysteresis threshold in (0, 1/2).

    Returns
    -------
    SwitchingEvents
        A state held at the first sample is not an entry. An entry is dated at the first sample at or past the threshold; the sampling
        interval bounds the error of each date (a residence time's error is the
        difference of two such delays, zero on average).
    """
    eps_in = _check_eps_in(eps_in)
    eps = np.atleast_2d(np.asarray(eps, dtype=float))
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size != eps.shape[1]:
        raise ValueError(f"t must be 1-D with one entry per sample ({eps.shape[1]}), got shape {t.shape}")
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
    if state not in (None, 1, -1):
        raise ValueError(f"state must be None, 1 or -1, got {state!r}")
    out = []
    for t, s in zip(events.t, events.state):
        d = np.diff(t)
        if state is not None:
            d = d[s[:-1] == state]
        out.append(d)
    return np.concatenate(out) if out else np.empty(0)


@dataclass(frozen=True)
class FirstPassage:
    """Mean first-passage time estimate: ``mean`` with standard error ``stderr`` from
    ``count`` independent residence times (successive residences of a Markov process
    are independent, so the plain standard error applies)."""

    mean: float
    stderr: float
    count: int


def mean_first_passage_time(times):
    """Mean of residence times with its standard error (sd / sqrt(count)).

    Parameters
    ----------
    times : array_like
        Residence times, e.g. from :func:`residence_times`.
    """
    x = np.asarray(times, dtype=float).ravel()
    if x.size < 2:
        raise ValueError(f"times must hold at least 2 residence times, got {x.size}")
    return FirstPassage(float(x.mean()), float(x.std(ddof=1) / np.sqrt(x.size)), int(x.size))


def survival_function(times):
    """Empirical survival P(T > t) of the residence times: (sorted t, P).
    Kramers escape makes it close to exponential, exp(-t / MFPT)."""
    x = np.sort(np.asarray(times, dtype=float).ravel())
    return x, 1.0 - np.arange(1, x.size + 1) / x.size
