"""Exact integrated autocorrelation times of observables of a stationary birth-death
chain, and the variance of its increments over a time lag (docs/physics.md, 'The
chain')."""

import math

import numpy as np
from scipy.linalg import eigh_tridiagonal
from scipy.special import logsumexp

from reduced.core.validation import array, check_memory, choice

from ._common import check_model, checked_log_rates, eps_grid
from .birth_death import log_stationary_distribution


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
    N = check_model(model)
    _, _, lu = checked_log_rates(model)
    eps = eps_grid(N)
    return birth_death_autocorrelation_time(log_stationary_distribution(model), lu,
                                            eps if observable == "eps" else np.abs(eps))


def increment_variance_ratio(model, dt):
    """Exact ``R(dt) = Var[n(t + dt) - n(t)] / (nu dt)`` of the stationary chain, nu the
    mean jump rate ``sum_n pi(n) (W+(n) + W-(n))``.

    R -> 1 as dt -> 0 (jumps of +-1 at total rate nu) and falls as the drift pulls the
    increments back (for a linear drift of rate gamma, R = (1 - exp(-gamma dt)) /
    (gamma dt)). Measured on a process whose jumps are not Markov in n (a disc that has
    just crossed a slit is likelier to cross back than the occupations alone say), R
    falls below the chain's with the same mean rates: the test of the Markov assumption
    at lags shorter than the relaxation time.

    Computed from the spectrum of the generator made symmetric by detailed balance,
    ``Var = 2 sum_k c_k^2 (1 - exp(lambda_k dt))`` with ``expm1`` (no cancellation at
    small dt, nor for a slow switching mode of large weight).

    Parameters
    ----------
    model : flux model
        Any model of the two-compartment chain (``N``, ``log_rates``).
    dt : float or array of float
        Lags > 0 in the model's time unit.

    Returns
    -------
    ndarray of the shape of ``dt``
    """
    N, ld, lu = checked_log_rates(model)
    dts = array("dt", dt, lo=0.0, lo_open=True, ndim_max=1)
    check_memory(8.0 * (N + 1.0) ** 2, "model.N (eigenvectors over n = 0..N)")
    lp = log_stationary_distribution(model)
    p = np.exp(lp - logsumexp(lp))
    n = np.arange(N + 1.0)
    with np.errstate(under="ignore"):
        w_up = np.concatenate([np.exp(lu[:-1]), [0.0]])
        w_dn = np.concatenate([[0.0], np.exp(ld[1:])])
        off = np.exp(0.5 * (lu[:-1] + ld[1:]))  # sqrt(W+(n) W-(n+1)), the symmetric generator
    lam, phi = eigh_tridiagonal(-(w_up + w_dn), off)
    c = phi.T @ (np.sqrt(p) * (n - p @ n))
    nu = float(p @ (w_up + w_dn))
    lam = np.minimum(lam, 0.0)  # the stationary mode's rounding to a positive value
    var = 2.0 * (c * c) @ -np.expm1(np.multiply.outer(lam, dts.ravel()))
    out = var / (nu * dts.ravel())
    if not np.all(np.isfinite(out)):
        raise FloatingPointError("the increment variance overflowed (rates beyond double precision)")
    return out.reshape(dts.shape)
