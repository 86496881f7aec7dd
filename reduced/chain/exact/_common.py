"""Shared helpers of ``reduced.chain.exact``: model checks, log-space guards and the two
compartments' fluxes at a given eps.

The chain lives on n = n_left in {0..N}, eps = n/N - 1/2; at eps the left side holds
N (1/2 + eps) discs and the right side N (1/2 - eps), and ``u(eps) = log F(N_r) - log F(N_l)
= ln(W+/W-)`` is positive where the drift pushes eps up (docs/physics.md, 'The chain').
"""

import math

import numpy as np

from reduced.core.validation import array, check_memory, flux_model, integer, real


def check_model(model):
    """``model.N`` of a flux model (``reduced.core.validation.flux_model``)."""
    return flux_model("model", model)


def check_state(name, value, N):
    """An integer particle number in 0..N."""
    return integer(name, value, lo=0, hi=N)


def checked_log_rates(model):
    """(log W-, log W+) over n = 0..N, checked: the chain must be irreducible, so W-(n)
    for n >= 1 and W+(n) for n <= N-1 must be finite (a -inf there would be an
    underflow in the model, not physics)."""
    N = check_model(model)
    check_memory(8.0 * 8 * (N + 1), "model.N (arrays over n = 0..N)")
    ld, lu = (np.asarray(a, dtype=float) for a in model.log_rates())
    if ld.shape != (N + 1,) or lu.shape != (N + 1,):
        raise ValueError("model.log_rates() must return two arrays of length N+1")
    if not (np.all(np.isfinite(ld[1:])) and np.all(np.isfinite(lu[:-1]))):
        raise FloatingPointError("log rates are not finite where the chain needs them "
                                 "(NaN, +inf, or -inf at n > 0): the model underflowed")
    return N, ld, lu


def blocked_cumsum(x, block=1024):  # block ~ sqrt(N) at N ~ 1e6 minimizes the error
    """Cumulative sum with rounding error ~ (block + len/block) ulp instead of ~ len ulp:
    cumsum within blocks, then of the block totals (matters at N ~ 1e6)."""
    n = x.size
    if n <= block:
        return np.cumsum(x)
    m = -(-n // block)
    pad = np.zeros(m * block)
    pad[:n] = x
    inner = np.cumsum(pad.reshape(m, block), axis=1)
    offsets = np.concatenate([[0.0], np.cumsum(inner[:, -1])[:-1]])
    return (inner + offsets[:, None]).ravel()[:n]


def require_finite(name, value):
    if not np.all(np.isfinite(value)):
        raise FloatingPointError(f"{name} is not finite: {value!r}")
    return value


# exp of more than this overflows double precision (ln of the largest double, 709.78)
LOG_FLOAT_MAX = math.log(np.finfo(float).max)


def exp_or_raise(name, logvalue):
    if logvalue > LOG_FLOAT_MAX:
        raise FloatingPointError(f"{name} = exp({logvalue:.6g}) overflows double "
                                 f"precision; use log_{name}")
    return math.exp(logvalue)


def eps_grid(N):
    return np.arange(N + 1) / N - 0.5


def eps_array(name, eps):
    return array(name, eps, lo=-0.5, hi=0.5, ndim_max=8)


def eps_value(name, eps):
    return real(name, eps, lo=-0.5, hi=0.5)


def log_F_sides(model, eps):
    """(log F(N_l), log F(N_r)) with N_l = N (1/2 + eps), N_r = N (1/2 - eps)."""
    N = model.N
    nl = np.clip(N * (0.5 + eps), 0.0, N)
    nr = np.clip(N * (0.5 - eps), 0.0, N)
    return model.log_rate(nl), model.log_rate(nr)


def log_ratio(model, eps):
    """u(eps) = ln(W+/W-) = log F(N_r) - log F(N_l): positive where the drift is > 0."""
    ll, lr = log_F_sides(model, eps)
    return lr - ll


def log_noise_squared(model, eps):
    ll, lr = log_F_sides(model, eps)
    return np.logaddexp(ll, lr) - 2.0 * math.log(model.N)
