"""Asymptotics of the chain and its diffusion: fixed points of the drift, the
linear-noise variance, the WKB and Fokker-Planck barriers, and Kramers' escape time
(docs/physics.md, 'Fluctuations and the variance formula' and 'Switching').
"""

from dataclasses import dataclass
import math

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from ..validation import real
from ._common import (_check_model, _eps_array, _exp_or_raise, _log_F_sides, _log_noise_squared,
                      _log_ratio, _require_finite)
from ._quadrature import _Diffusion


def _dlogF_dx(model, x):
    """ell'(x) = d log F(N x) / dx by a 5-point central difference (step relative to
    the distance from the walls, so it also works a hair away from them)."""
    x = np.asarray(x, dtype=float)
    h = 1e-3 * np.minimum(np.minimum(x, 1.0 - x), 0.5)
    N = model.N
    f = lambda s: model.log_rate(N * (x + s * h))  # noqa: E731
    return (f(-2) - 8 * f(-1) + 8 * f(1) - f(2)) / (12.0 * h)


@dataclass(frozen=True)
class FixedPoint:
    """A zero of the drift. ``stiffness`` = ell'(x_l) + ell'(x_r), ell(x) = log F(N x):
    a'(eps*) = -F(N_l) stiffness / N, so the point is stable iff stiffness > 0 (beyond
    the ~1e-7 relative error of the numerical derivative; marginal points are not)."""

    eps: float
    stable: bool
    stiffness: float


def fixed_points(model):
    """Zeros of the drift a(eps) on [-1/2, 1/2], sorted by eps.

    They are the zeros of u(eps) = log F(N_r) - log F(N_l) (log space, so any model).
    eps = 0 is always one; the others are bracketed by sign changes on a grid that is
    logarithmically refined at 0 and at the walls, then refined by Brent's method, and
    mirrored. For the simplified model they solve x = tanh(mu x / 4), x = 2 eps (from
    2 artanh(2 eps) = mu eps): three for mu > 4, eps* ~ +-sqrt(3 (mu-4)/16) near 4.

    Returns
    -------
    list of FixedPoint
    """
    _check_model(model)
    u = lambda e: float(_log_ratio(model, np.array([e]))[0])  # noqa: E731
    grid = np.unique(np.concatenate([
        0.5 * np.logspace(-9, -1, 300), np.linspace(0.05, 0.45, 401),
        0.5 - 0.5 * np.logspace(-1, -13, 400)]))
    ll, lr = _log_F_sides(model, grid)
    vals = _require_finite("u on the scan grid", lr - ll)
    # u is a difference of two logs: below ~1e-14 of their size its sign is rounding
    # (e.g. at mu = 4, where u ~ eps^3), so such points bracket nothing
    noise = 1e-14 * (np.abs(ll) + np.abs(lr) + 1.0)
    sig = np.flatnonzero(np.abs(vals) > noise)
    roots = [0.0]
    for a, b in zip(sig[:-1], sig[1:]):
        if vals[a] * vals[b] < 0:
            roots.append(brentq(u, grid[a], grid[b], xtol=1e-15, rtol=1e-14))
    out = []
    for r in roots:
        dl, dr = float(_dlogF_dx(model, 0.5 + r)), float(_dlogF_dx(model, 0.5 - r))
        s = dl + dr
        # marginal (|s| at the level of the derivative's error) counts as not stable
        out.append(FixedPoint(r, s > 1e-7 * (abs(dl) + abs(dr)), s))
        if r > 0:
            out.append(FixedPoint(-r, s > 0, s))
    return sorted(out, key=lambda p: p.eps)


def _well_and_saddle(model):
    """The outermost stable fixed point with eps > 0 and the largest unstable one below
    it (eps = 0 for the simplified model); ValueError if the state is not bistable."""
    fps = fixed_points(model)
    wells = [p for p in fps if p.eps > 0 and p.stable]
    if not wells:
        raise ValueError("the drift has no stable asymmetric fixed point (monostable, "
                         "e.g. mu <= 4 for the simplified model): no barrier")
    well = wells[-1]
    saddles = [p for p in fps if 0 <= p.eps < well.eps and not p.stable]
    if not saddles:
        raise ValueError("no unstable fixed point below the well")
    return well, saddles[-1]


def linear_noise_variance(model, eps_star=None):
    """Linear-noise (Gaussian) variance of eps around a stable fixed point.

    ``var = b^2(eps*) / (2 |a'(eps*)|)`` (van Kampen; paper's "Gaussian order"). At a
    fixed point F(N_l) = F(N_r), which cancels: ``var = 1 / (N (ell'(x_l) + ell'(x_r)))``
    with ell(x) = log F(N x), x_l,r = 1/2 +- eps*. Simplified model, ell'(x) = 2/x - 2 mu x:
    below mu = 4 around eps* = 0 it is exactly ``1 / (2 N (4 - mu))``; above, around the
    asymmetric roots, its leading order as mu -> 4+ is ``1 / (4 N (mu - 4))``, the
    paper's std = [4N(mu-4)]^(-1/2) (``leading_order_variance``).

    Parameters
    ----------
    model : FluxModel
    eps_star : float, optional
        A stable fixed point; default the stable one with eps >= 0 (0 if 0 is stable).

    Returns
    -------
    float
    """
    _check_model(model)
    if eps_star is None:
        stable = [p for p in fixed_points(model) if p.stable and p.eps >= 0]
        if not stable:
            raise FloatingPointError("no linearly stable fixed point with eps >= 0: the "
                                     "linear-noise variance diverges (critical point)")
        eps_star = stable[0].eps
    e = float(_eps_array("eps_star", eps_star))
    if abs(float(_log_ratio(model, np.array([e]))[0])) > 1e-8:
        raise ValueError(f"eps_star={eps_star!r} is not a fixed point of the drift")
    dl, dr = _dlogF_dx(model, 0.5 + e), _dlogF_dx(model, 0.5 - e)
    s = float(dl + dr)
    if not s > 1e-7 * float(abs(dl) + abs(dr)):
        raise FloatingPointError(f"eps_star={e!r} is not linearly stable (stiffness {s:.3g}): "
                                 "the linear-noise variance diverges at the critical point")
    return 1.0 / (model.N * s)


def leading_order_variance(N, mu):
    """Leading order of the simplified model's linear-noise variance near mu = 4.

    ``1 / (4 N (mu - 4))`` for mu > 4 (paper, around the asymmetric state; derivation:
    a(eps) = 2N e^{-mu/4} [(mu/4 - 1) eps - (4/3) eps^3 + ...] gives a'(eps*) =
    -N e^{-mu/4} (mu - 4) and b^2 = e^{-mu/4}/2), and ``1 / (2 N (4 - mu))`` for mu < 4
    (around eps = 0, where it is exact: a'(0) = -2N e^{-mu/4} (1 - mu/4)). Diverges at 4.
    """
    N = real("N", N)
    mu = real("mu", mu)
    if N <= 0:
        raise ValueError(f"N must be > 0, got {N!r}")
    if mu == 4.0 or mu < 0:
        raise ValueError(f"mu must be >= 0 and != 4, got {mu!r}")
    return 1.0 / (4.0 * N * (mu - 4.0)) if mu > 4.0 else 1.0 / (2.0 * N * (4.0 - mu))


def paper_std(N, mu):
    """The paper's std(eps) = [4 N (mu - 4)]^(-1/2) (valid for mu > 4 only)."""
    mu = real("mu", mu)
    if mu <= 4.0:
        raise ValueError(f"mu must be > 4 for the paper's formula, got {mu!r}")
    return math.sqrt(leading_order_variance(N, mu))


def _barrier(model, integrand):
    well, saddle = _well_and_saddle(model)
    val, err = quad(integrand, saddle.eps, well.eps, epsabs=1e-14, epsrel=1e-12, limit=200)
    return _require_finite("barrier", val)


def wkb_barrier(model):
    """Master-equation (WKB) barrier per particle, dS = int ln(W+/W-) deps from the saddle
    to the well (= int ln(W-/W+) d(n/N) from the well to the saddle).

    log pi(well) - log pi(saddle) = N dS + O(1), and the chain's switching time grows
    like exp(N dS) (NOTES.md).
    """
    _check_model(model)
    return _barrier(model, lambda e: float(_log_ratio(model, np.array([e]))[0]))


def fp_barrier(model):
    """Fokker-Planck barrier per particle, int 2a/(N b^2) deps = int 2 tanh(u/2) deps from
    the saddle to the well, u = ln(W+/W-): [Phi(well) - Phi(saddle)] / N.

    Since 2 tanh(u/2) < u for u > 0 it is below ``wkb_barrier``; they agree to O(u^3)
    near mu = 4 and the Langevin equation underestimates switching times by
    ~exp(N (dS - dS_FP)) away from it.
    """
    _check_model(model)
    return _barrier(model, lambda e: 2.0 * math.tanh(0.5 * float(_log_ratio(model, np.array([e]))[0])))


def log_kramers_mfpt(model, target="saddle"):
    """Kramers' asymptotic log mean first-passage time of the diffusion out of a well.

    From the stable fixed point eps_m to the saddle eps_s (``target="saddle"``) or far
    past it into the other well (``"other_well"``, twice as long):
    ``T = 2 pi / sqrt(|a'(eps_m)| |a'(eps_s)|) * b(eps_s)/b(eps_m) * exp(Phi_m - Phi_s)``
    for ``"other_well"``, half of it for ``"saddle"`` (the saddle's Gaussian integral is
    cut in half). The b ratio comes from p ~ exp(Phi)/b^2 (multiplicative noise).
    Relative corrections are O(1/N).
    """
    if target not in ("saddle", "other_well"):
        raise ValueError(f"target must be 'saddle' or 'other_well', got {target!r}")
    _check_model(model)
    well, saddle = _well_and_saddle(model)
    N = model.N
    d = _Diffusion(model)
    em, es = np.array([well.eps]), np.array([saddle.eps])
    lb2_m = float(_log_noise_squared(model, em)[0])
    lb2_s = float(_log_noise_squared(model, es)[0])
    # |a'| = F* |stiffness| / N and b^2 = 2 F*/N^2 at a fixed point: log|a'| = log b^2 + log(N |s| / 2)
    la_m = lb2_m + math.log(N * abs(well.stiffness) / 2.0)
    la_s = lb2_s + math.log(N * abs(saddle.stiffness) / 2.0)
    dphi = float(d.phi(em)[0] - d.phi(es)[0])
    out = math.log(2.0 * math.pi) - 0.5 * (la_m + la_s) + 0.5 * (lb2_s - lb2_m) + dphi
    if target == "saddle":
        out -= math.log(2.0)
    return float(_require_finite("log kramers", out))


def kramers_mfpt(model, target="saddle"):
    """Kramers' mean first-passage time; see ``log_kramers_mfpt``."""
    return _exp_or_raise("kramers_mfpt", log_kramers_mfpt(model, target))
