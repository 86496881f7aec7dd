"""Asymptotics of the chain and its diffusion: fixed points of the drift, the
linear-noise variance, the WKB and Fokker-Planck barriers, and Kramers' escape time
(docs/physics.md, 'Fluctuations and the variance formula' and 'Switching').
"""

from dataclasses import dataclass
import math

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from reduced.core.validation import choice, flux_model, probability, real

from ._common import check_model, eps_value, exp_or_raise, log_F_sides, log_noise_squared, log_ratio, require_finite
from ._quadrature import Diffusion

# The scan for zeros of u: logarithmic at eps = 0 (down to 5e-10), uniform in the
# middle, logarithmic at the wall down to a gap 1/2 - eps of 5e-14; closer to the wall
# the gap itself is the coordinate (_wall_roots), so a well may sit at any distance.
_SCAN = np.unique(np.concatenate([
    0.5 * np.logspace(-9, -1, 300), np.linspace(0.05, 0.45, 401),
    0.5 - 0.5 * np.logspace(-1, -13, 400)]))
# Closest gap to the wall the wall scan resolves: n = N gap must stay a normal double
# for the model's log_rate. A well closer than this is the wall to double precision.
_MIN_GAP = 1e-300
_WALL_SCAN_POINTS = 700  # about one point per unit of ln(gap) from 5e-14 down to 1e-300
# u is a difference of two logs: below this fraction of their size its sign is rounding
# (e.g. at mu = 4, where u ~ eps^3), so such points bracket nothing
_LOG_ROUNDING = 1e-14
# A stiffness within this fraction of |ell'(x_l)| + |ell'(x_r)| is at the level of the
# error of the 5-point differences: the point is marginal and counts as not stable.
_MARGINAL = 1e-7
# |u| below this at a given eps_star accepts it as a fixed point: F_l and F_r agree to
# 1e-8 (beyond it, _resolution_tolerance decides for wells narrower than a double's ulp)
_BALANCE = 1e-8


def _dlogF_dx(model, x):
    """ell'(x) = d log F(N x) / dx by a 5-point central difference (step relative to
    the distance from the walls, so it also works a hair away from them)."""
    x = np.asarray(x, dtype=float)
    h = 1e-3 * np.minimum(np.minimum(x, 1.0 - x), 0.5)
    N = model.N
    f = lambda s: model.log_rate(N * (x + s * h))  # noqa: E731
    return (f(-2) - 8 * f(-1) + 8 * f(1) - f(2)) / (12.0 * h)


def _dlogF_dx_full_side(model, gap, step=1e-4):
    """ell'(1 - gap) for a gap far below the resolution of 1 - gap: a 5-point backward
    difference from x = 1 - gap (it never asks for n > N)."""
    N = model.N
    x = 1.0 - gap
    f = [float(model.log_rate(np.array([N * (x - k * step)]))[0]) for k in range(5)]
    return (25 * f[0] - 48 * f[1] + 36 * f[2] - 16 * f[3] + 3 * f[4]) / (12.0 * step)


@dataclass(frozen=True)
class FixedPoint:
    """A zero of the drift a(eps).

    Attributes
    ----------
    eps : float
        Where the drift vanishes. A well closer to the wall than double precision
        resolves in eps (``1/2 - |eps*| < 2^-55``) is the wall itself: ``eps = +-1/2``
        exactly and ``at_wall`` is True.
    stable : bool
        ``stiffness > 0`` beyond the ~1e-7 relative error of the numerical derivatives
        (marginal points are not stable); the same rule for a root and its mirror.
    stiffness : float
        ``ell'(x_l) + ell'(x_r)``, ell(x) = log F(N x), x_l,r = 1/2 +- eps*:
        ``a'(eps*) = -F(N_l) stiffness / N``. ``inf`` when the gap to the wall is below
        1e-300 (beyond what the model's ``n = N (1/2 - |eps|)`` resolves).
    log_gap : float
        ``ln(1/2 - |eps*|)``, the distance to the nearest wall in log space: resolved
        where eps is not (``-inf`` when the gap is below 1e-300).
    at_wall : bool
        The well is the wall to double precision (see ``eps``).
    """

    eps: float
    stable: bool
    stiffness: float
    log_gap: float
    at_wall: bool


def _wall_u(model, gap):
    """u at eps = 1/2 - gap, evaluated in the gap coordinate (x_r = gap exactly)."""
    N = model.N
    g = np.asarray(gap, dtype=float)
    return model.log_rate(N * g) - model.log_rate(N * (1.0 - g))


def _wall_roots(model, gap_hi):
    """Zeros of u closer to the wall eps = 1/2 than ``gap_hi``, as FixedPoints, found in
    t = ln(gap) (only asked for when the drift still points to the wall at gap_hi)."""
    t = np.linspace(math.log(gap_hi), math.log(_MIN_GAP), _WALL_SCAN_POINTS)
    vals = _wall_u(model, np.exp(t))
    if np.any(np.isnan(vals)):
        raise FloatingPointError("u near the wall is NaN: the model's log_rate failed there")
    out = []
    for k in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
        lt = brentq(lambda x: float(_wall_u(model, np.array([math.exp(x)]))[0]), t[k + 1], t[k],
                    xtol=1e-14)
        out.append(_wall_point(model, math.exp(lt), lt))
    if vals[-1] > 0:  # still pushed to the wall at the smallest gap: the wall, unresolved
        out.append(FixedPoint(0.5, True, math.inf, -math.inf, True))
    return out


def _wall_point(model, gap, log_gap):
    dr = float(_dlogF_dx(model, gap))
    dl = _dlogF_dx_full_side(model, gap)
    s = dl + dr
    eps = 0.5 - gap
    return FixedPoint(eps, bool(s > _MARGINAL * (abs(dl) + abs(dr))), s, log_gap, eps == 0.5)


def fixed_points(model):
    """Zeros of the drift a(eps) on [-1/2, 1/2], sorted by eps.

    They are the zeros of u(eps) = log F(N_r) - log F(N_l) (log space, so any model).
    eps = 0 is always one; the others are bracketed by sign changes on a grid that is
    logarithmically refined at 0 and at the walls, then refined by Brent's method, and
    mirrored. Where the drift still points to the wall at the grid's last point (gap
    1/2 - eps = 5e-14), the search goes on in ln(gap) down to a gap of 1e-300, so a well
    at any distance from the wall is found; one closer than double precision resolves in
    eps is reported as the wall itself (``FixedPoint.at_wall``). For the simplified
    model the zeros solve x = tanh(mu x / 4), x = 2 eps (from 2 artanh(2 eps) = mu eps):
    three for mu > 4, eps* ~ +-sqrt(3 (mu-4)/16) near 4 and 1/2 - eps* ~ exp(-mu/2) for
    large mu (the wall to double precision from mu ~ 76 on).

    Asymmetric zeros closer to eps = 0 than 5e-10 (mu within ~1e-17 of 4 for the
    simplified model) are not resolved: there the symmetric state is marginal.

    Returns
    -------
    list of FixedPoint
    """
    check_model(model)
    u = lambda e: float(log_ratio(model, np.array([e]))[0])  # noqa: E731
    grid = _SCAN
    ll, lr = log_F_sides(model, grid)
    vals = require_finite("u on the scan grid", lr - ll)
    noise = _LOG_ROUNDING * (np.abs(ll) + np.abs(lr) + 1.0)
    sig = np.flatnonzero(np.abs(vals) > noise)
    roots = [0.0]
    for a, b in zip(sig[:-1], sig[1:]):
        if vals[a] * vals[b] < 0:
            roots.append(brentq(u, grid[a], grid[b], xtol=1e-15, rtol=1e-14))
    points = []
    for r in roots:
        dl, dr = float(_dlogF_dx(model, 0.5 + r)), float(_dlogF_dx(model, 0.5 - r))
        s = dl + dr
        points.append(FixedPoint(r, bool(s > _MARGINAL * (abs(dl) + abs(dr))), s, math.log(0.5 - r), False))
    if vals[-1] > noise[-1]:
        points += _wall_roots(model, 0.5 - grid[-1])
    out = []
    for p in points:
        out.append(p)
        if p.eps > 0:
            out.append(FixedPoint(-p.eps, p.stable, p.stiffness, p.log_gap, p.at_wall))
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


def _resolution_tolerance(model, eps, stiffness):
    """How far from 0 ``u(eps) = ln(W+/W-)`` may be at a double ``eps`` next to a true
    zero: the rounding of the two logs plus |u'| = |stiffness| times two ulps of eps."""
    e = np.array([eps])
    ll, lr = log_F_sides(model, e)
    return float(_LOG_ROUNDING * (abs(ll[0]) + abs(lr[0]) + 1.0) + abs(stiffness) * 2.0 * np.spacing(abs(eps)))


def _no_stable_state_reason(fps):
    centre = min(fps, key=lambda p: abs(p.eps))
    return (f"no stable state with eps >= 0: the symmetric state is unstable or marginal (stiffness "
            f"{centre.stiffness:.3g}) and no stable asymmetric zero of the drift lies between eps = 5e-10 and "
            "the wall, so the model sits at or just above its critical point (mu = 4 for the simplified "
            "model), where the linear-noise variance diverges")


def _fixed_point_at(model, eps_star):
    """The FixedPoint at a given eps_star, or a ValueError that says why it is none."""
    e = eps_value("eps_star", eps_star)
    fps = fixed_points(model)
    if abs(e) == 0.5:  # u = -inf at the wall itself: decided by the search in ln(gap)
        walls = [p for p in fps if p.at_wall and p.eps == e]
        if walls:
            return walls[0]
        raise ValueError(f"eps_star={eps_star!r} is the wall, where the drift is -F(N)/N, not zero, and no stable "
                         "state lies within double precision of it (fixed points: "
                         f"{[round(p.eps, 12) for p in fps]})")
    u = float(log_ratio(model, np.array([e]))[0])
    dl, dr = float(_dlogF_dx(model, 0.5 + e)), float(_dlogF_dx(model, 0.5 - e))
    s = dl + dr
    tol = _resolution_tolerance(model, e, s)
    if abs(u) > max(_BALANCE, tol):
        raise ValueError(f"eps_star={eps_star!r} is not a fixed point of the drift: ln(W+/W-) = {u:.3g} there, "
                         f"while rounding eps to double precision allows {max(_BALANCE, tol):.2g} (fixed points: "
                         f"{[round(p.eps, 12) for p in fps]})")
    return FixedPoint(e, bool(s > _MARGINAL * (abs(dl) + abs(dr))), s, math.log(0.5 - abs(e)), False)


class NotStableError(FloatingPointError, ValueError):
    """The given eps_star is a fixed point, but not a stable one: the linear-noise
    variance diverges there. A ValueError (the argument is unsuitable) and, as before,
    a FloatingPointError (the value does not exist)."""


def linear_noise_variance(model, eps_star=None):
    """Linear-noise (Gaussian) variance of eps around a stable fixed point.

    ``var = b^2(eps*) / (2 |a'(eps*)|)`` (van Kampen; paper's "Gaussian order"). At a
    fixed point F(N_l) = F(N_r), which cancels: ``var = 1 / (N (ell'(x_l) + ell'(x_r)))``
    with ell(x) = log F(N x), x_l,r = 1/2 +- eps*. Simplified model, ell'(x) = 2/x - 2 mu x:
    below mu = 4 around eps* = 0 it is exactly ``1 / (2 N (4 - mu))``; above, around the
    asymmetric roots, its leading order as mu -> 4+ is ``1 / (4 N (mu - 4))``, the
    paper's std = [4N(mu-4)]^(-1/2) (``leading_order_variance``).

    The Gaussian approximation needs its std far below the gap to the wall,
    ``sqrt(var) << 1/2 - |eps*|``; for the simplified model at large mu that gap is
    ~exp(-mu/2), so there the exact ``well_moments`` describe the chain and this is
    only the formula's value (docs/physics.md, 'Fluctuations and the variance formula').

    Parameters
    ----------
    model : FluxModel
    eps_star : float or FixedPoint, optional
        A stable fixed point; default the stable one with eps >= 0 (0 if 0 is stable).
        A float is accepted where ``|u(eps_star)|`` is below 1e-8 or below what rounding
        eps to double precision implies there (a well narrower than an ulp of eps);
        ``+-1/2`` names a well at the wall.

    Returns
    -------
    float
        0.0 for a well at the wall closer than 1e-300 (its stiffness is infinite).

    Raises
    ------
    ValueError
        ``eps_star`` is not a fixed point (the message gives the residual and the fixed
        points), or it is one but not stable (``NotStableError``, also a
        FloatingPointError).
    FloatingPointError
        The model has no stable state with eps >= 0 (marginal or just past a critical
        point): the variance diverges.
    """
    N = check_model(model)
    if isinstance(eps_star, FixedPoint):
        p = eps_star
    elif eps_star is None:
        fps = fixed_points(model)
        stable = [q for q in fps if q.stable and q.eps >= 0]
        if not stable:
            raise FloatingPointError(_no_stable_state_reason(fps))
        p = stable[0]
    else:
        p = _fixed_point_at(model, eps_star)
    if not p.stable:
        raise NotStableError(f"eps_star={p.eps!r} is not linearly stable (stiffness {p.stiffness:.3g}): "
                             "the linear-noise variance diverges there (a critical point if the "
                             "stiffness is ~0, a saddle if it is negative)")
    return 1.0 / (N * p.stiffness)


def leading_order_variance(N, mu):
    """Leading order of the simplified model's linear-noise variance near mu = 4.

    ``1 / (4 N (mu - 4))`` for mu > 4 (paper, around the asymmetric state; derivation:
    a(eps) = 2N e^{-mu/4} [(mu/4 - 1) eps - (4/3) eps^3 + ...] gives a'(eps*) =
    -N e^{-mu/4} (mu - 4) and b^2 = e^{-mu/4}/2), and ``1 / (2 N (4 - mu))`` for mu < 4
    (around eps = 0, where it is exact: a'(0) = -2N e^{-mu/4} (1 - mu/4)). Diverges at 4.
    """
    N = real("N", N, lo=0.0, lo_open=True)
    mu = real("mu", mu, lo=0.0)
    if mu == 4.0:
        raise ValueError(f"mu must be >= 0 and != 4, got {mu!r}")
    out = 1.0 / (4.0 * N * (mu - 4.0)) if mu > 4.0 else 1.0 / (2.0 * N * (4.0 - mu))
    if not (math.isfinite(out) and out > 0.0):
        raise ValueError(f"the variance for N = {N!r}, mu = {mu!r} is {out!r}: beyond double precision")
    return out


def paper_std(N, mu):
    """The paper's std(eps) = [4 N (mu - 4)]^(-1/2) (valid for mu > 4 only)."""
    mu = real("mu", mu)
    if mu <= 4.0:
        raise ValueError(f"mu must be > 4 for the paper's formula, got {mu!r}")
    return math.sqrt(leading_order_variance(N, mu))


def _barrier(model, integrand):
    well, saddle = _well_and_saddle(model)
    val, err = quad(integrand, saddle.eps, well.eps, epsabs=1e-14, epsrel=1e-12, limit=200)
    return require_finite("barrier", val)


def wkb_barrier(model):
    """Master-equation (WKB) barrier per particle, dS = int ln(W+/W-) deps from the saddle
    to the well (= int ln(W-/W+) d(n/N) from the well to the saddle).

    log pi(well) - log pi(saddle) = N dS + O(1), and the chain's MFPT from one well to the
    other grows like exp(N dS) (docs/physics.md, 'Switching').
    """
    check_model(model)
    return _barrier(model, lambda e: float(log_ratio(model, np.array([e]))[0]))


def fp_barrier(model):
    """Fokker-Planck barrier per particle, int 2a/(N b^2) deps = int 2 tanh(u/2) deps from
    the saddle to the well, u = ln(W+/W-): [Phi(well) - Phi(saddle)] / N.

    Since 2 tanh(u/2) < u for u > 0 it is below ``wkb_barrier``; they agree to O(u^3)
    near mu = 4 and the Langevin equation underestimates the MFPT between the wells by
    ~exp(N (dS - dS_FP)) away from it.
    """
    check_model(model)
    return _barrier(model, lambda e: 2.0 * math.tanh(0.5 * float(log_ratio(model, np.array([e]))[0])))


def log_kramers_mfpt(model, target="saddle"):
    """Kramers' asymptotic log mean first-passage time of the diffusion out of a well.

    From the stable fixed point eps_m to the saddle eps_s (``target="saddle"``) or far
    past it into the other well (``"other_well"``, twice as long):
    ``T = 2 pi / sqrt(|a'(eps_m)| |a'(eps_s)|) * b(eps_s)/b(eps_m) * exp(Phi_m - Phi_s)``
    for ``"other_well"``, half of it for ``"saddle"`` (the saddle's Gaussian integral is
    cut in half). The b ratio comes from p ~ exp(Phi)/b^2 (multiplicative noise).
    Relative corrections are O(1/N).
    """
    choice("target", target, ("saddle", "other_well"))
    check_model(model)
    well, saddle = _well_and_saddle(model)
    if not math.isfinite(well.stiffness):
        raise ValueError(f"the well sits at the wall, closer than {_MIN_GAP:g} (log gap {well.log_gap}): its "
                         "curvature is beyond double precision and Kramers' quadratic well does not exist")
    N = model.N
    d = Diffusion(model)
    em, es = np.array([well.eps]), np.array([saddle.eps])
    lb2_m = float(log_noise_squared(model, em)[0])
    lb2_s = float(log_noise_squared(model, es)[0])
    # |a'| = F* |stiffness| / N and b^2 = 2 F*/N^2 at a fixed point: log|a'| = log b^2 + log(N |s| / 2)
    la_m = lb2_m + math.log(N * abs(well.stiffness) / 2.0)
    la_s = lb2_s + math.log(N * abs(saddle.stiffness) / 2.0)
    dphi = float(d.phi(em)[0] - d.phi(es)[0])
    out = math.log(2.0 * math.pi) - 0.5 * (la_m + la_s) + 0.5 * (lb2_s - lb2_m) + dphi
    if target == "saddle":
        out -= math.log(2.0)
    return float(require_finite("log kramers", out))


def kramers_mfpt(model, target="saddle"):
    """Kramers' mean first-passage time; see ``log_kramers_mfpt``."""
    return exp_or_raise("kramers_mfpt", log_kramers_mfpt(model, target))


def stable_asymmetry(model):
    """The outermost stable asymmetric state eps* > 0 of the deterministic drift
    ``F(N_r) - F(N_l)`` (docs/physics.md, 'Bifurcation'), or None if there is none.

    It is the exact zero from ``fixed_points`` (not the leading order
    sqrt(3(mu-4)/16)), found in log space for any mu: a well closer to the wall than
    double precision resolves in eps (the simplified model from mu ~ 76 on, where
    1/2 - eps* ~ exp(-mu/2)) is the wall itself, and 0.5 is returned.
    """
    wells = [p.eps for p in fixed_points(model) if p.eps > 0 and p.stable]
    return wells[-1] if wells else None


def hysteresis_threshold(model, fraction=0.5):
    """Default threshold ``eps_in = fraction * eps*`` (None below the bifurcation);
    ``fraction`` in (0, 1)."""
    flux_model("model", model)
    fraction = probability("fraction", fraction)
    e = stable_asymmetry(model)
    return None if e is None else fraction * e
