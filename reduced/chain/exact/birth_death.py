"""The chain's exact results: stationary law, moments, mean first-passage times.

The chain: n = n_left in {0..N}, n -> n-1 at rate W-(n) = F(n), n -> n+1 at rate
W+(n) = F(N-n) (docs/physics.md, 'The chain'). It is a birth-death chain, so detailed
balance gives its stationary law and the standard birth-death sums its mean
first-passage times, both in O(N) and in log space: at large mu the rates span hundreds
of orders of magnitude and mean first-passage times between the states exceed 1e300.

States are counts n_left = 0..N; the mean first-passage times also take eps, as the
Fokker-Planck ones do (``passage_counts``).
"""

from dataclasses import dataclass
import math

import numpy as np
from scipy.special import logsumexp

from reduced.core.compat import renamed_keywords
from reduced.core.system import count_at_least, count_at_most
from reduced.core.validation import choice, integer

from ._common import (blocked_cumsum, check_model, check_state, checked_log_rates, eps_grid, eps_value, exp_or_raise,
                      require_finite)


def _log_pi_unnormalized(model):
    N, ld, lu = checked_log_rates(model)
    # detailed balance: log pi(n+1) - log pi(n) = log W+(n) - log W-(n+1)
    steps = lu[:-1] - ld[1:]
    return N, ld, lu, np.concatenate([[0.0], blocked_cumsum(steps)])


def log_stationary_distribution(model):
    """Logarithm of the chain's stationary distribution over n = 0..N.

    Detailed balance of the birth-death chain (docs/physics.md, 'The chain'),
    ``pi(n+1)/pi(n) = W+(n)/W-(n+1)``, summed in log space and normalized by
    log-sum-exp, so entries far below 1e-308 are still resolved.

    Parameters
    ----------
    model : FluxModel
        Provides ``N`` and ``log_rates()``.

    Returns
    -------
    ndarray, shape (N+1,)
        ``log pi(n)``, all finite.
    """
    _, _, _, lp = _log_pi_unnormalized(model)
    return require_finite("log pi", lp - logsumexp(lp))


def stationary_distribution(model):
    """The chain's stationary distribution ``pi(n)``, n = 0..N (sums to 1).

    Entries below ~1e-308 underflow to 0 here; ``log_stationary_distribution`` keeps them.
    """
    return np.exp(log_stationary_distribution(model))


@dataclass(frozen=True)
class StationaryMoments:
    """Moments of eps over the full stationary distribution.

    Attributes: ``mean_abs`` = <|eps|>, ``second`` = <eps^2>, ``fourth`` = <eps^4>,
    ``binder`` = 1 - <eps^4> / (3 <eps^2>^2) (Binder cumulant; 0 for a Gaussian,
    2/3 for two sharp peaks).
    """

    mean_abs: float
    second: float
    fourth: float
    binder: float


def stationary_moments(model):
    """<|eps|>, <eps^2>, <eps^4> and the Binder cumulant of the exact stationary chain.

    Returns
    -------
    StationaryMoments
    """
    pi = stationary_distribution(model)
    eps = eps_grid(model.N)
    e2 = eps * eps
    m1 = float(pi @ np.abs(eps))
    m2 = float(pi @ e2)
    m4 = float(pi @ (e2 * e2))
    return StationaryMoments(m1, m2, m4, 1.0 - m4 / (3.0 * m2 * m2))


@dataclass(frozen=True)
class WellMoments:
    """Moments of eps conditioned on one well.

    Attributes: ``mean``, ``var``, ``std`` of eps in the well; ``weight`` = stationary
    probability of the well; ``n_wells`` = 1 (unimodal pi: the well is the whole chain)
    or 2.
    """

    mean: float
    var: float
    std: float
    weight: float
    n_wells: int


_TIE = 1e-12  # log pi (and eps) differences below this are rounding, not a second peak


def well_moments(model, side=+1, *, split="auto"):
    """Within-well mean, variance and std of eps under the exact stationary distribution.

    The wells are the halves eps > 0 (``side=+1``) and eps < 0 (``side=-1``), split at
    the symmetric point eps = 0. Since pi(n) = pi(N-n), that point is where a bimodal pi
    has its minimum between the two maxima, so this is also the split at the saddle.
    For even N the central state n = N/2 counts one half in each well.

    Parameters
    ----------
    model : FluxModel
    side : {+1, -1}
    split : {"auto", "halves"}
        ``"auto"``: if pi is unimodal (its maximum at the central state(s); e.g. mu < 4
        for the simplified model, and the critical region at finite N) there is one
        well, the whole chain, and ``side`` is ignored. ``"halves"``: always condition
        on the half.

    Returns
    -------
    WellMoments
    """
    if integer("side", side, lo=-1, hi=1) == 0:
        raise ValueError(f"side must be +1 or -1, got {side!r}")
    side = int(side)
    choice("split", split, ("auto", "halves"))
    N = check_model(model)
    lp = log_stationary_distribution(model)
    eps = eps_grid(N)
    centre = np.abs(eps) <= 0.5 / N + _TIE  # the central state(s)
    bimodal = lp.max() > lp[centre].max() + _TIE
    if split == "auto" and not bimodal:
        w = np.ones(N + 1)
        n_wells = 1
    else:
        w = np.where(side * eps > 0, 1.0, 0.0)
        w[eps == 0.0] = 0.5
        n_wells = 2 if bimodal else 1
    pw = np.exp(lp) * w
    weight = float(pw.sum())
    mean = float(pw @ eps) / weight
    var = float(pw @ (eps - mean) ** 2) / weight
    return WellMoments(mean, var, math.sqrt(var), weight, n_wells)


def passage_counts(N, n_start=None, n_target=None, *, eps_start=None, eps_target=None):
    """The counts a first passage of the chain runs between, given as counts or as eps.

    Parameters
    ----------
    N : int
        Discs, >= 1.
    n_start, n_target : int, optional
        n_left in 0..N: returned as given.
    eps_start, eps_target : float, optional
        Instead of the counts: the regions {eps <= eps_start} and {eps >= eps_target}
        (upward, ``eps_target >= eps_start``) or {eps >= eps_start} and
        {eps <= eps_target} (downward), each in [-1/2, 1/2]. The skip-free chain leaves
        the start region from its edge and ends on the target region's edge, so the
        counts are those edges: ``count_at_most(N, eps_start)`` and
        ``count_at_least(N, eps_target)`` upward, ``count_at_least`` and
        ``count_at_most`` downward. With ``eps_start = +-eps_in`` these are the counts of
        ``reduced.core.switching.threshold_counts``.

    Returns
    -------
    n_start, n_target : int
    """
    N = integer("N", N, lo=1)
    counts, eps = (n_start, n_target), (eps_start, eps_target)
    if any(v is not None for v in counts) == any(v is not None for v in eps):
        raise TypeError("give n_start and n_target (counts n_left) or eps_start and eps_target (eps), one pair: "
                        f"got n_start={n_start!r}, n_target={n_target!r}, eps_start={eps_start!r}, "
                        f"eps_target={eps_target!r}")
    if any(v is not None for v in counts):
        return check_state("n_start", n_start, N), check_state("n_target", n_target, N)
    e0, e1 = eps_value("eps_start", eps_start), eps_value("eps_target", eps_target)
    if e1 >= e0:
        return count_at_most(N, e0), count_at_least(N, e1)
    return count_at_least(N, e0), count_at_most(N, e1)


@renamed_keywords({"start": "n_start", "target": "n_target"})
def log_mfpt(model, n_start=None, n_target=None, *, eps_start=None, eps_target=None):
    """Logarithm of the exact mean first-passage time of the chain from n_left =
    ``n_start`` to n_left = ``n_target`` (either direction), or between the regions
    ``eps_start`` and ``eps_target``.

    Standard birth-death sums (docs/physics.md, 'The chain'): upward, the mean time to first go from k to
    k+1 is ``(sum_{l<=k} pi(l)) / (pi(k) W+(k))`` and these add from k = n_start to
    n_target-1; downward, ``(sum_{l>=k} pi(l)) / (pi(k) W-(k))`` from k = n_start down to
    n_target+1. Evaluated with cumulative log-sum-exp in O(N), so values far beyond 1e300
    are exact to ~N ulp.

    Parameters
    ----------
    model : FluxModel
    n_start, n_target : int, optional
        Counts n_left in 0..N (positional, as before; the keywords ``start`` and
        ``target`` are their deprecated names).
    eps_start, eps_target : float, optional
        Instead of the counts, in eps as in ``fp_mfpt``: the passage from the region
        {eps <= eps_start} to {eps >= eps_target} (or downward), between the counts of
        :func:`passage_counts`.

    Returns
    -------
    float
        ``log T`` (time in the model's units); ``-inf`` if the two counts coincide (T = 0).
    """
    N = check_model(model)
    i, j = passage_counts(N, n_start, n_target, eps_start=eps_start, eps_target=eps_target)
    if i == j:
        return -math.inf
    _, ld, lu, lp = _log_pi_unnormalized(model)
    if j > i:
        below = np.logaddexp.accumulate(lp[:j])  # log sum_{l<=k} pi(l), k < j
        terms = below[i:j] - lp[i:j] - lu[i:j]
    else:
        above = np.logaddexp.accumulate(lp[::-1])[::-1]  # log sum_{l>=k} pi(l)
        terms = above[j + 1:i + 1] - lp[j + 1:i + 1] - ld[j + 1:i + 1]
    return float(require_finite("log mfpt", logsumexp(terms)))


@renamed_keywords({"start": "n_start", "target": "n_target"})
def mfpt(model, n_start=None, n_target=None, *, eps_start=None, eps_target=None):
    """Exact mean first-passage time of the chain from n_left = ``n_start`` to
    ``n_target``, or between the regions ``eps_start`` and ``eps_target``; see
    :func:`log_mfpt`.

    Raises ``FloatingPointError`` if it exceeds double precision (use ``log_mfpt``).
    """
    return exp_or_raise("mfpt", log_mfpt(model, n_start, n_target, eps_start=eps_start, eps_target=eps_target))
