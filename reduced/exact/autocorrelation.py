"""Exact integrated autocorrelation times of observables of a stationary birth-death
chain (docs/physics.md, 'The chain')."""

import math

import numpy as np
from scipy.special import logsumexp

from ..validation import array, choice

from ._common import _check_model, _checked_log_rates, _eps_grid
from .chain import log_stationary_distribution


def birth_death_autocorrelation_time(log_pi, log_up, f):
    """Integrated autocorrelation time ``int_0^inf C(t) dt / C(0)`` of an observable
    ``f(n)`` of a stationary birth-death chain on consecutive states, exactly.

    With ``S(n) = sum_{k<=n} pi(k) (f(k) - <f>)``, summation by parts on the Poisson
    equation ``-L g = f - <f>`` and detailed balance give
    ``tau = sum_n S(n)^2 / (pi(n) W+(n)) / Var f`` (O(n), no eigenvalues).

    Since ``sum_k pi(k) (f(k) - <f>) = 0``, S(n) is also ``-sum_{k>n} pi(k) (f(k) - <f>)``;
    each S(n) is taken from the side whose partial sum of |pi (f - <f>)| is smaller, so it
    is accurate to its own size. (A cumulative sum from the bottom alone leaves a rounding
    residue of ~1e-17 where the true S(n) vanishes like pi(n), and divided by a tail
    weight pi(n) ~ 1e-35 that residue dominated tau.)

    Parameters
    ----------
    log_pi : array, shape (m,)
        log of the stationary weights (any normalization).
    log_up : array, shape (m,)
        log W+(n), the rate from state n to n+1 (the last entry is not used).
    f : array, shape (m,)
    """
    lp = array("log_pi", log_pi, ndim=1, min_size=2)
    if isinstance(log_up, (str, bytes)) or np.ndim(log_up) != 1 or np.shape(log_up) != lp.shape:
        raise ValueError(f"log_up must be an array of the shape of log_pi {lp.shape}, got {log_up!r:.60}")
    # its last entry (the rate out of the top state) is not used and may be -inf
    lu = np.concatenate([array("log_up", np.asarray(log_up)[:-1]), [0.0]])
    f = array("f", f, shape=lp.shape)
    p = np.exp(lp - logsumexp(lp))
    fc = f - p @ f
    var = float(p @ fc**2)
    if not var > 0:
        raise ValueError("f has zero variance under the weights log_pi: no autocorrelation time")
    x = p * fc
    low = np.cumsum(x)[:-1]                  # sum over k <= n
    high = -np.cumsum(x[::-1])[::-1][1:]     # -sum over k > n
    a = np.abs(x)
    S = np.where(np.cumsum(a)[:-1] <= np.cumsum(a[::-1])[::-1][1:], low, high)
    with np.errstate(over="ignore", invalid="ignore"):
        terms = S * S * np.exp(-(lp[:-1] - logsumexp(lp)) - lu[:-1])
        tau = float(terms.sum()) / var
    if not math.isfinite(tau):
        raise ValueError(f"the autocorrelation time for these log_pi, log_up and f is {tau!r}: beyond double "
                         "precision (a rate exp(log_up) or a weight exp(log_pi) under- or overflows)")
    return tau


def integrated_autocorrelation_time(model, observable="eps"):
    """Exact integrated autocorrelation time of ``eps`` or ``|eps|`` for the chain
    (:func:`birth_death_autocorrelation_time`)."""
    choice("observable", observable, ("eps", "abs_eps"))
    N = _check_model(model)
    _, _, lu = _checked_log_rates(model)
    eps = _eps_grid(N)
    return birth_death_autocorrelation_time(log_stationary_distribution(model), lu,
                                            eps if observable == "eps" else np.abs(eps))
