"""Exact integrated autocorrelation times of observables of a stationary birth-death
chain (docs/physics.md, 'The chain')."""

import numpy as np
from scipy.special import logsumexp

from ._common import _check_model, _checked_log_rates, _eps_grid, _require_finite
from .chain import log_stationary_distribution


def birth_death_autocorrelation_time(log_pi, log_up, f):
    """Integrated autocorrelation time ``int_0^inf C(t) dt / C(0)`` of an observable
    ``f(n)`` of a stationary birth-death chain on consecutive states, exactly.

    With ``S(n) = sum_{k<=n} pi(k) (f(k) - <f>)``, summation by parts on the Poisson
    equation ``-L g = f - <f>`` and detailed balance give
    ``tau = sum_n S(n)^2 / (pi(n) W+(n)) / Var f`` (O(n), no eigenvalues).

    Parameters
    ----------
    log_pi : array, shape (m,)
        log of the stationary weights (any normalization).
    log_up : array, shape (m,)
        log W+(n), the rate from state n to n+1 (the last entry is not used).
    f : array, shape (m,)
    """
    lp = np.asarray(log_pi, dtype=float)
    lu = np.asarray(log_up, dtype=float)
    f = np.asarray(f, dtype=float)
    p = np.exp(lp - logsumexp(lp))
    fc = f - p @ f
    var = float(p @ fc**2)
    if not var > 0:
        raise FloatingPointError("the observable has zero variance")
    S = np.cumsum(p * fc)[:-1]
    with np.errstate(over="ignore"):
        terms = S * S * np.exp(-(lp[:-1] - logsumexp(lp)) - lu[:-1])
    return _require_finite("autocorrelation time", float(terms.sum()) / var)


def integrated_autocorrelation_time(model, observable="eps"):
    """Exact integrated autocorrelation time of ``eps`` or ``|eps|`` for the chain
    (:func:`birth_death_autocorrelation_time`)."""
    if observable not in ("eps", "abs_eps"):
        raise ValueError(f"observable must be 'eps' or 'abs_eps', got {observable!r}")
    N = _check_model(model)
    _, _, lu = _checked_log_rates(model)
    eps = _eps_grid(N)
    return birth_death_autocorrelation_time(log_stationary_distribution(model), lu,
                                            eps if observable == "eps" else np.abs(eps))
