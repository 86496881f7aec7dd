"""Exact and asymptotic references for the two-compartment birth-death chain and its
Ito diffusion (Eggers, PRL 83, 5322 (1999); conventions of ``shared/NOTES.md``).

The chain: n = N_l in {0..N}, n -> n-1 at rate W-(n) = F(n), n -> n+1 at rate
W+(n) = F(N-n), with ``eps = n/N - 1/2``. Only the flux-model interface is used
(``model.N``, ``model.log_rate``, ``model.log_rates``), so any model works.

Everything is computed in log space: at large mu the rates span hundreds of orders of
magnitude and switching times exceed 1e300. Functions returning a plain value raise
``FloatingPointError`` rather than return ``inf``; use the ``log_`` twin then.

The diffusion functions evaluate ``log_rate`` at real n all the way down to n -> 0 (the
reflecting walls eps = +-1/2); a model must be defined there (``TabulatedFlux`` data
starting at n = 1 is not: its chain functions work, its continuum functions raise).

Symmetry used throughout: W+(n) = W-(N-n) for every model, so pi(n) = pi(N-n), the
drift a(eps) is odd, b^2(eps) is even, and the saddle of the bistable state is eps = 0.

Contents
--------
Chain (exact): ``log_stationary_distribution``, ``stationary_distribution``,
``stationary_moments``, ``well_moments``, ``log_mfpt``, ``mfpt``.
Diffusion (Fokker-Planck, by quadrature): ``drift``, ``noise_squared``,
``fp_log_stationary_density``, ``fp_stationary_density``, ``log_fp_mfpt``, ``fp_mfpt``.
Asymptotics: ``fixed_points``, ``linear_noise_variance``, ``leading_order_variance``,
``paper_std``, ``wkb_barrier``, ``fp_barrier``, ``log_kramers_mfpt``, ``kramers_mfpt``.
"""

from dataclasses import dataclass
import math
import operator

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import logsumexp

from .validation import array, real

__all__ = [
    "log_stationary_distribution", "stationary_distribution", "StationaryMoments",
    "stationary_moments", "WellMoments", "well_moments", "log_mfpt", "mfpt",
    "drift", "noise_squared", "fp_log_stationary_density", "fp_stationary_density",
    "log_fp_mfpt", "fp_mfpt", "FixedPoint", "fixed_points", "linear_noise_variance",
    "leading_order_variance", "paper_std", "wkb_barrier", "fp_barrier",
    "log_kramers_mfpt", "kramers_mfpt",
]


# ----------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------

def _check_model(model):
    N = getattr(model, "N", None)
    if N is None or not callable(getattr(model, "log_rate", None)):
        raise ValueError("model must provide .N and .log_rate(n) (reduced.models.FluxModel)")
    return int(N)


def _state(name, value, N):
    """An integer particle number in 0..N."""
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be an integer in 0..N={N}, got {value!r}")
    try:
        k = operator.index(value)
    except TypeError:
        if isinstance(value, (float, np.floating)) and float(value).is_integer():
            k = int(value)
        else:
            raise ValueError(f"{name} must be an integer in 0..N={N}, got {value!r}") from None
    if not 0 <= k <= N:
        raise ValueError(f"{name} must lie in 0..N={N}, got {value!r}")
    return k


def _checked_log_rates(model):
    """(log W-, log W+) over n = 0..N, checked: the chain must be irreducible, so W-(n)
    for n >= 1 and W+(n) for n <= N-1 must be finite (a -inf there would be an
    underflow in the model, not physics)."""
    N = _check_model(model)
    ld, lu = (np.asarray(a, dtype=float) for a in model.log_rates())
    if ld.shape != (N + 1,) or lu.shape != (N + 1,):
        raise ValueError("model.log_rates() must return two arrays of length N+1")
    if not (np.all(np.isfinite(ld[1:])) and np.all(np.isfinite(lu[:-1]))):
        raise FloatingPointError("log rates are not finite where the chain needs them "
                                 "(NaN, +inf, or -inf at n > 0): the model underflowed")
    return N, ld, lu


def _blocked_cumsum(x, block=1024):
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


def _require_finite(name, value):
    if not np.all(np.isfinite(value)):
        raise FloatingPointError(f"{name} is not finite: {value!r}")
    return value


def _exp_or_raise(name, logvalue):
    if logvalue > 709.0:
        raise FloatingPointError(f"{name} = exp({logvalue:.6g}) overflows double "
                                 f"precision; use log_{name}")
    return math.exp(logvalue)


# ----------------------------------------------------------------------------------
# chain: stationary distribution and moments
# ----------------------------------------------------------------------------------

def _log_pi_unnormalized(model):
    N, ld, lu = _checked_log_rates(model)
    # detailed balance: log pi(n+1) - log pi(n) = log W+(n) - log W-(n+1)
    steps = lu[:-1] - ld[1:]
    return N, ld, lu, np.concatenate([[0.0], _blocked_cumsum(steps)])


def log_stationary_distribution(model):
    """Logarithm of the chain's stationary distribution over n = 0..N.

    Detailed balance of the birth-death chain (NOTES.md, "Exact results"),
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
    return _require_finite("log pi", lp - logsumexp(lp))


def stationary_distribution(model):
    """The chain's stationary distribution ``pi(n)``, n = 0..N (sums to 1).

    Entries below ~1e-308 underflow to 0 here; ``log_stationary_distribution`` keeps them.
    """
    return np.exp(log_stationary_distribution(model))


def _eps_grid(N):
    return np.arange(N + 1) / N - 0.5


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
    eps = _eps_grid(model.N)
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
    if side not in (1, -1) or isinstance(side, bool):
        raise ValueError(f"side must be +1 or -1, got {side!r}")
    if split not in ("auto", "halves"):
        raise ValueError(f"split must be 'auto' or 'halves', got {split!r}")
    N = _check_model(model)
    lp = log_stationary_distribution(model)
    eps = _eps_grid(N)
    centre = np.abs(eps) <= 0.5 / N + 1e-12  # the central state(s)
    bimodal = lp.max() > lp[centre].max() + 1e-12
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


# ----------------------------------------------------------------------------------
# chain: mean first-passage times
# ----------------------------------------------------------------------------------

def log_mfpt(model, start, target):
    """Logarithm of the exact mean first-passage time of the chain from ``start`` to
    ``target`` (particle numbers on the left, either direction).

    Standard birth-death sums (NOTES.md): upward, the mean time to first go from k to
    k+1 is ``(sum_{l<=k} pi(l)) / (pi(k) W+(k))`` and these add from k = start to
    target-1; downward, ``(sum_{l>=k} pi(l)) / (pi(k) W-(k))`` from k = start down to
    target+1. Evaluated with cumulative log-sum-exp in O(N), so values far beyond 1e300
    are exact to ~N ulp.

    Parameters
    ----------
    model : FluxModel
    start, target : int
        In 0..N.

    Returns
    -------
    float
        ``log T`` (time in the model's units); ``-inf`` if ``start == target`` (T = 0).
    """
    N = _check_model(model)
    i = _state("start", start, N)
    j = _state("target", target, N)
    if i == j:
        return -math.inf
    _, ld, lu, lp = _log_pi_unnormalized(model)
    if j > i:
        below = np.logaddexp.accumulate(lp[:j])  # log sum_{l<=k} pi(l), k < j
        terms = below[i:j] - lp[i:j] - lu[i:j]
    else:
        above = np.logaddexp.accumulate(lp[::-1])[::-1]  # log sum_{l>=k} pi(l)
        terms = above[j + 1:i + 1] - lp[j + 1:i + 1] - ld[j + 1:i + 1]
    return float(_require_finite("log mfpt", logsumexp(terms)))


def mfpt(model, start, target):
    """Exact mean first-passage time from ``start`` to ``target``; see ``log_mfpt``.

    Raises ``FloatingPointError`` if it exceeds double precision (use ``log_mfpt``).
    """
    return _exp_or_raise("mfpt", log_mfpt(model, start, target))


# ----------------------------------------------------------------------------------
# diffusion: drift, noise, potential
# ----------------------------------------------------------------------------------

def _eps_array(name, eps):
    e = array(name, eps, ndim_max=8)
    if np.any(np.abs(e) > 0.5):
        raise ValueError(f"{name} must lie in [-1/2, 1/2], got {e[np.abs(e) > 0.5].ravel()[:3]!r}")
    return e


def _log_F_sides(model, eps):
    """(log F(N_l), log F(N_r)) with N_l = N (1/2 + eps), N_r = N (1/2 - eps)."""
    N = model.N
    nl = np.clip(N * (0.5 + eps), 0.0, N)
    nr = np.clip(N * (0.5 - eps), 0.0, N)
    return model.log_rate(nl), model.log_rate(nr)


def _log_ratio(model, eps):
    """u(eps) = ln(W+/W-) = log F(N_r) - log F(N_l): positive where the drift is > 0."""
    ll, lr = _log_F_sides(model, eps)
    return lr - ll


def drift(model, eps):
    """Ito drift ``a(eps) = [F(N_r) - F(N_l)] / N`` (NOTES.md; paper eq. dte)."""
    _check_model(model)
    e = _eps_array("eps", eps)
    ll, lr = _log_F_sides(model, e)
    return _require_finite("drift", (np.exp(lr) - np.exp(ll)) / model.N)


def _log_noise_squared(model, eps):
    ll, lr = _log_F_sides(model, eps)
    return np.logaddexp(ll, lr) - 2.0 * math.log(model.N)


def noise_squared(model, eps):
    """Ito noise intensity ``b^2(eps) = [F(N_l) + F(N_r)] / N^2`` (paper eq. xi)."""
    _check_model(model)
    e = _eps_array("eps", eps)
    return _require_finite("b^2", np.exp(_log_noise_squared(model, e)))


# Gauss-Legendre rule on [-1, 1] and its spectral integration matrix:
# S[j, i] = integral from -1 to t_j of the i-th Lagrange polynomial on the nodes.
_Q = 16
_GL_T, _GL_W = np.polynomial.legendre.leggauss(_Q)


def _spectral_integration_matrix():
    from numpy.polynomial import legendre as L
    coef = np.linalg.inv(L.legvander(_GL_T, _Q - 1))  # column i: Legendre coeffs of l_i
    S = np.empty((_Q, _Q))
    for i in range(_Q):
        S[:, i] = L.legval(_GL_T, L.legint(coef[:, i], lbnd=-1))
    return S


_GL_S = _spectral_integration_matrix()

# Base panels for the potential: Chebyshev-clustered towards the walls, where at large
# mu the drift changes on a scale ~exp(-mu/2); eps = 0 is an edge.
_P0 = 256
_BASE_EDGES = -0.5 * np.cos(np.pi * np.arange(_P0 + 1) / _P0)
_BASE_EDGES[_P0 // 2] = 0.0


class _Diffusion:
    """The Fokker-Planck problem of one model: potential Phi(eps) = int_0^eps 2a/b^2
    (so that p ~ exp(Phi)/b^2) and log-space composite Gauss-Legendre quadrature."""

    def __init__(self, model):
        self.model = model
        self.N = _check_model(model)
        e = _BASE_EDGES
        nodes, w = self._nodes(e)
        panel = (w * self.dphi(nodes)).sum(axis=1)
        # Phi at the base edges, Phi(0) = 0
        cum = np.concatenate([[0.0], np.cumsum(panel)])
        self._edge_phi = cum - cum[_P0 // 2]

    @staticmethod
    def _nodes(edges):
        a, b = edges[:-1, None], edges[1:, None]
        half = 0.5 * (b - a)
        return a + half * (_GL_T + 1.0), half * _GL_W

    def dphi(self, eps):
        """Phi' = 2a/b^2 = 2N tanh(u/2): bounded by 2N, free of under/overflow."""
        return 2.0 * self.N * np.tanh(0.5 * _log_ratio(self.model, eps))

    def phi(self, eps):
        eps = np.asarray(eps, dtype=float)
        flat = eps.ravel()
        k = np.clip(np.searchsorted(_BASE_EDGES, flat, side="right") - 1, 0, _P0 - 1)
        a = _BASE_EDGES[k]
        half = 0.5 * (flat - a)
        sub = a[:, None] + half[:, None] * (_GL_T + 1.0)
        part = (half[:, None] * _GL_W * self.dphi(sub)).sum(axis=1)
        return (self._edge_phi[k] + part).reshape(eps.shape)

    def log_m(self, eps, phi=None):
        """log of the speed density m = 2 exp(Phi) / b^2 (= 2 x unnormalized p)."""
        if phi is None:
            phi = self.phi(eps)
        return math.log(2.0) + phi - _log_noise_squared(self.model, eps)

    def panels(self, forced, relevant, max_dphi=4.0, max_panels=400_000):
        """Edges of composite panels: the base panels split at the ``forced`` points,
        then each panel that ``relevant(edges, phi, log_m)`` marks (phi, log_m at its
        edges and nodes, one row per panel) is cut into equal parts across which Phi
        changes by at most ``max_dphi``: exp(Phi) then varies by <= e^4 on a panel and
        the 16-point rule and the spectral integration are accurate to ~1e-13. Panels
        that cannot contribute (log-integrand > 80 below the dominant part) stay whole,
        which keeps the cost ~independent of N."""
        edges = np.unique(np.concatenate([_BASE_EDGES, np.asarray(forced, float)]))
        nodes, w = self._nodes(edges)
        pts = np.concatenate([edges[:-1, None], nodes, edges[1:, None]], axis=1)
        ph = self.phi(pts)
        lm = self.log_m(pts, ph)
        keep = relevant(edges, ph, lm)
        span = ph.max(axis=1) - ph.min(axis=1)
        parts = np.where(keep, np.maximum(1, np.ceil(span / max_dphi)), 1).astype(np.int64)
        if parts.sum() > max_panels:
            raise ValueError(f"Fokker-Planck quadrature needs {parts.sum()} panels "
                             f"(> {max_panels}); N times the barrier is too large")
        a, b = edges[:-1], edges[1:]
        k = np.repeat(np.arange(a.size), parts)
        j = np.arange(k.size) - np.repeat(np.cumsum(parts) - parts, parts) + 1
        inner = a[k] + (b[k] - a[k]) * (j / parts[k])
        inner[j == parts[k]] = b[k][j == parts[k]]  # keep the edges exact
        return np.concatenate([edges[:1], inner])

    def quadrature(self, edges):
        """Nodes, weights, Phi and log m on the composite panels."""
        x, w = self._nodes(edges)
        ph = self.phi(x)
        return x, w, ph, self.log_m(x, ph)


_CUTOFF = 80.0  # contributions below exp(-80) of the dominant one are irrelevant


def _log_normalization(d, max_dphi=4.0, cutoff=_CUTOFF):
    def relevant(edges, ph, lm):
        return lm.max(axis=1) > lm.max() - cutoff
    edges = d.panels([], relevant, max_dphi)
    x, w, ph, lm = d.quadrature(edges)
    return float(logsumexp(lm + np.log(w))) - math.log(2.0)  # Z = int exp(Phi)/b^2


def fp_log_stationary_density(model, eps_grid):
    """log of the Fokker-Planck stationary density of eps on [-1/2, 1/2].

    Reflecting walls, zero probability current: ``p(eps) = exp(Phi(eps)) / (Z b^2(eps))``
    with ``Phi = int_0^eps 2a/b^2`` (NOTES.md; Ito convention). Phi' = 2N tanh(u/2),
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
    _check_model(model)
    e = _eps_array("eps_grid", eps_grid)
    d = _Diffusion(model)
    out = d.phi(e) - _log_noise_squared(model, e) - _log_normalization(d)
    return _require_finite("log p", out)


def fp_stationary_density(model, eps_grid):
    """Fokker-Planck stationary density p(eps); see ``fp_log_stationary_density``."""
    return np.exp(fp_log_stationary_density(model, eps_grid))


def _log_fp_mfpt_up(d, x0, y, max_dphi=4.0, cutoff=_CUTOFF):
    """log T for x0 < y with reflection at -1/2:
    T = int_{x0}^{y} dz exp(-Phi(z)) M(z),  M(z) = int_{-1/2}^{z} m(w) dw."""

    def relevant(edges, ph, lm):
        inner = lm.max(axis=1) > np.maximum.accumulate(lm.max(axis=1)) - cutoff
        inside = (edges[:-1] >= x0) & (edges[1:] <= y)
        # log M(z) is about the running maximum of log m (up to log widths)
        g = -ph + np.maximum.accumulate(lm.max(axis=1))[:, None]
        gmax = g.max(axis=1)
        outer = inside & (gmax > gmax[inside].max() - cutoff - 40.0)
        return inner | outer

    edges = d.panels([x0, y], relevant, max_dphi)
    edges = edges[edges <= y]
    x, w, ph, lm = d.quadrature(edges)
    # M at the panel edges (cumulative), then inside each panel by spectral integration
    lpanel = logsumexp(lm + np.log(w), axis=1)
    ledge = np.concatenate([[-np.inf], np.logaddexp.accumulate(lpanel)[:-1]])
    c = lm.max(axis=1, keepdims=True)
    half = w.sum(axis=1, keepdims=True) / 2.0  # = half-width of the panel
    part = half * (np.exp(lm - c) @ _GL_S.T)
    with np.errstate(divide="ignore"):
        lpart = np.log(np.maximum(part, 0.0)) + c
    logM = np.logaddexp(ledge[:, None], lpart)
    outer = edges[:-1] >= x0
    vals = (np.log(w) - ph + logM)[outer]
    return float(logsumexp(vals))


def log_fp_mfpt(model, eps_start, eps_target):
    """log of the Fokker-Planck mean first-passage time from eps_start to eps_target.

    Double-integral formula for a diffusion on [-1/2, 1/2] with reflecting walls
    (NOTES.md), upward (target > start, reflection at -1/2):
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
    _check_model(model)
    x0 = float(_eps_array("eps_start", eps_start))
    y = float(_eps_array("eps_target", eps_target))
    if x0 == y:
        return -math.inf
    if y < x0:
        x0, y = -x0, -y
    out = _log_fp_mfpt_up(_Diffusion(model), x0, y)
    return float(_require_finite("log fp_mfpt", out))


def fp_mfpt(model, eps_start, eps_target):
    """Fokker-Planck mean first-passage time; see ``log_fp_mfpt``."""
    return _exp_or_raise("fp_mfpt", log_fp_mfpt(model, eps_start, eps_target))


# ----------------------------------------------------------------------------------
# asymptotics: fixed points, linear noise, barriers, Kramers
# ----------------------------------------------------------------------------------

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


# ----------------------------------------------------------------------------------
# dynamics: integrated autocorrelation time
# ----------------------------------------------------------------------------------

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
