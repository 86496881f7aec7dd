"""The chain's diffusion approximation (the Langevin equation, paper eqs. dte, xi):
drift, noise intensity, the Fokker-Planck stationary density and mean first-passage
times by quadrature (docs/physics.md, 'The Langevin equation').

The diffusion functions evaluate ``log_rate`` at real n all the way down to n -> 0 (the
reflecting walls eps = +-1/2); a model must be defined there.
"""

import math

import numpy as np

from ._common import check_model, eps_array, eps_value, exp_or_raise, log_F_sides, log_noise_squared, require_finite
from ._quadrature import Diffusion, log_fp_mfpt_up, log_normalization


def drift(model, eps):
    """Ito drift ``a(eps) = [F(N_r) - F(N_l)] / N`` (docs/physics.md, 'The Langevin equation'; paper eq. dte)."""
    check_model(model)
    e = eps_array("eps", eps)
    ll, lr = log_F_sides(model, e)
    return require_finite("drift", (np.exp(lr) - np.exp(ll)) / model.N)


def noise_squared(model, eps):
    """Ito noise intensity ``b^2(eps) = [F(N_l) + F(N_r)] / N^2`` (paper eq. xi)."""
    check_model(model)
    e = eps_array("eps", eps)
    return require_finite("b^2", np.exp(log_noise_squared(model, e)))


# Gauss-Legendre rule on [-1, 1] and its spectral integration matrix:


def fp_log_stationary_density(model, eps_grid):
    """log of the Fokker-Planck stationary density of eps on [-1/2, 1/2].

    Reflecting walls, zero probability current: ``p(eps) = exp(Phi(eps)) / (Z b^2(eps))``
    with ``Phi = int_0^eps 2a/b^2`` (docs/physics.md, 'The Langevin equation'; Ito convention). Phi' = 2N tanh(u/2),
    u = log F(N_r) - log F(N_l), is integrated by 16-point Gauss-Legendre on 256 panels
    clustered at the walls; Z by composite Gauss-Legendre in log space on panels across
    which Phi changes by <= 4.

    Differs from the chain's ``N pi(n)`` in the tails: its log-density slope is
    2 tanh(u/2) per unit N where the chain has u, so the two agree only where u is
    small (near eps = 0 close to mu = 4) and the diffusion overweights the
    low-probability regions (the saddle, the walls) by ~exp(N (dS - dS_FP)).

    Parameters
    ----------
    model : FluxModel
    eps_grid : array_like
        Points in [-1/2, 1/2].

    Returns
    -------
    ndarray
        log p at ``eps_grid`` (density per unit eps).
    """
    check_model(model)
    e = eps_array("eps_grid", eps_grid)
    d = Diffusion(model)
    out = d.phi(e) - log_noise_squared(model, e) - log_normalization(d)
    return require_finite("log p", out)


def fp_stationary_density(model, eps_grid):
    """Fokker-Planck stationary density p(eps); see ``fp_log_stationary_density``."""
    return np.exp(fp_log_stationary_density(model, eps_grid))


def log_fp_mfpt(model, eps_start, eps_target):
    """log of the Fokker-Planck mean first-passage time from eps_start to eps_target.

    Double-integral formula for a diffusion on [-1/2, 1/2] with reflecting walls
    (docs/physics.md, 'The Langevin equation'), upward (target > start, reflection at -1/2):
    ``T = int_{x0}^{y} dz exp(-Phi(z)) int_{-1/2}^{z} 2 exp(Phi(w)) / b^2(w) dw``.
    Downward passages use the mirror symmetry a(-eps) = -a(eps), b^2(-eps) = b^2(eps).
    Quadrature: composite 16-point Gauss-Legendre in log space on panels across which
    Phi changes by <= 4; the inner integral up to the nodes by spectral integration.
    Agrees with a DOP853 integration of the same double integral to ~1e-13 (tests), and
    is unchanged by finer panels up to N = 1e6.

    Parameters
    ----------
    model : FluxModel
    eps_start, eps_target : float
        In [-1/2, 1/2].

    Returns
    -------
    float
        ``log T``; ``-inf`` if start == target.
    """
    check_model(model)
    x0 = eps_value("eps_start", eps_start)
    y = eps_value("eps_target", eps_target)
    if x0 == y:
        return -math.inf
    if y < x0:
        x0, y = -x0, -y
    out = log_fp_mfpt_up(Diffusion(model), x0, y)
    return float(require_finite("log fp_mfpt", out))


def fp_mfpt(model, eps_start, eps_target):
    """Fokker-Planck mean first-passage time; see ``log_fp_mfpt``."""
    return exp_or_raise("fp_mfpt", log_fp_mfpt(model, eps_start, eps_target))
