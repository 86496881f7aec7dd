"""Bifurcation diagrams of K compartments against mu or h, with their saddle-nodes.

A j-peaked stationary state (``reduced.compartments.meanfield``) has j compartments at
x_hi = N_hi/N and K - j at x_lo = N_lo/N with ``j x_hi + (K - j) x_lo = 1`` and
``F(N x_hi) = F(N x_lo)``. Each branch j is parametrised here by
``u = ln(K x_lo)`` in (-inf, 0): u -> 0 is the uniform state, u -> -inf empties the low
compartments (x_hi -> 1/j). Along the branch the control parameter p at which the state
is stationary is a function p_j(u):

- simplified flux in reduced units (paper eqs. (dte), (mu); van der Meer, van der Weele
  and Lohse, PRE 63, 061304 (2001)): ``log g(x) = 2 log x - mu x^2``, so
  ``mu_j(u) = 2 log(x_hi/x_lo) / (x_hi^2 - x_lo^2)``, explicit;
- any flux route against the slit height h (``log F(n, h)`` from a flux table or a
  function): ``h_j(u)`` is the root in h of ``log F(N x_hi, h) = log F(N x_lo, h)``.

A saddle-node is an interior extremum of p_j(u), where two states of branch j are born:
for mu, a root of ``dmu_j/du``, which vanishes with
``(K - j)(1/x_hi - mu x_hi) + j (1/x_lo - mu x_lo)``, i.e. where the Jacobian on
sum dN = 0 is singular; for h, a bounded Brent minimisation of +-h_j(u) bracketed on a
grid. Between saddle-nodes p_j is monotone, so the states at a given p are found on each
monotone piece by a bracketing root solve: none is missed near a fold.

As u -> 0 every branch meets the uniform state at p_c (mu = K^2; for h, where
F'(N/K) = 0): branch j and branch K - j are one curve through it (a transcritical
point; for j = K/2 a pitchfork, the K = 2 demon of the paper). For j < K/2 the branch
first falls below p_c and turns at a saddle-node: the one-peaked states exist from
``saddle_node_mu(K)`` (6.5527 for K = 3) and are stable beyond it, while the uniform
state is still stable up to K^2: the hysteresis that grows with K.
"""

from dataclasses import dataclass
import math
import time

import numpy as np
import pandas as pd
from scipy.optimize import brentq, minimize_scalar

from reduced.core.validation import array, check_work, flag, instance, integer, real
from reduced.theory.models import SimplifiedFlux

from .geometry import Compartments, Geometry
from .meanfield import shared_eigenvalues, state_columns, state_rows

__all__ = ["Bifurcation", "bifurcation_mu", "bifurcation_h", "saddle_node_mu", "branch_mu",
           "table_log_flux", "stationary_states"]

_U_TOP = -1e-9  # u closer to 0 than this is the uniform state itself
# With a numerical log F, log F(N x_hi) - log F(N x_lo) cancels near the uniform state and
# h_j(u) gets noisy: branches against h stop at x_lo = (1 - 1e-4) / K, within ~1e-4 (in
# h, relative) of the uniform state's instability.
_U_TOP_NUMERICAL = -1e-4


@dataclass(frozen=True)
class Bifurcation:
    """A bifurcation diagram of K compartments.

    Attributes
    ----------
    parameter : {"mu", "h"}
    K : int
    ring : bool
    states : pandas.DataFrame
        One row per parameter value, state and arrangement: the parameter, then the
        columns of :func:`reduced.compartments.meanfield.stationary_states`.
    saddle_nodes : pandas.DataFrame
        One row per saddle-node: the parameter, ``peaks`` (j of the branch), ``x_hi``,
        ``x_lo`` (the state born there), ``unstable_outer``, ``unstable_inner`` (unstable
        directions of the two states born, outer = the more clustered one; they are the
        same in every arrangement).
    uniform_instability : float or None
        The parameter where the uniform state loses stability (mu = K^2), or None if it
        does not within the range.
    seconds : float
    """

    parameter: str
    K: int
    ring: bool
    states: pd.DataFrame
    saddle_nodes: pd.DataFrame
    uniform_instability: float
    seconds: float


def levels(K, j, u):
    """(x_hi, x_lo) on branch j at u = ln(K x_lo)."""
    x_lo = np.exp(u) / K
    return (1.0 - (K - j) * x_lo) / j, x_lo


def branch_mu(K, j, u):
    """mu at which the j-peaked state at ``u = ln(K x_lo)`` (< 0) is stationary, for the
    simplified flux in reduced units: ``2 log(x_hi/x_lo) / (x_hi^2 - x_lo^2)``."""
    u = np.asarray(u, dtype=float)
    a, b = levels(K, j, u)
    d = -np.expm1(u) / j  # x_hi - x_lo, without cancellation near u = 0
    with np.errstate(over="ignore"):
        near = u > -1.0
        ratio = np.where(near, d / np.where(near, b, 1.0), 0.0)
    L = np.where(near, np.log1p(ratio), np.log(a) - (u - math.log(K)))
    return 2.0 * L / (d * (a + b))


def _mu_fold_condition(K, j, u):
    """Zero where dmu_j/du = 0 (and where the Jacobian on sum dN = 0 is singular)."""
    a, b = levels(K, j, u)
    mu = branch_mu(K, j, u)
    return (K - j) * (1.0 / a - mu * a) + j * (1.0 / b - mu * b)


def _u_grid(u_min, n, u_top=_U_TOP):
    return np.sort(-np.exp(np.linspace(math.log(-u_top), math.log(-u_min), n)))


def _sign_changes(v):
    ok = np.isfinite(v[:-1]) & np.isfinite(v[1:])
    return np.nonzero(ok & (np.sign(v[:-1]) * np.sign(v[1:]) < 0))[0]


def mu_folds(K, j, n_grid=2000):
    """Interior saddle-nodes of branch j: list of u."""
    u = _u_grid(-60.0, n_grid)
    c = _mu_fold_condition(K, j, u)
    out = []
    for i in _sign_changes(c):
        out.append(brentq(lambda t: float(_mu_fold_condition(K, j, t)), u[i], u[i + 1], xtol=1e-15, rtol=1e-15))
    # drop the trivial zero at the uniform end (c -> 0 as u -> 0)
    return [t for t in out if t < -1e-6]


def saddle_node_mu(K):
    """The smallest mu at which a one-peaked stationary state exists, for the simplified
    flux in reduced units (F(n) = N^2 g(n/N), g(x) = x^2 exp(-mu x^2)).

    It is the minimum of mu_1(u) along the one-peaked branch: an interior saddle-node for
    K >= 3 (6.55270 for K = 3, 7.81679 for K = 4, 8.64882 for K = 5), and the branch's
    end at the uniform state, the pitchfork mu = 4, for K = 2.

    Parameters
    ----------
    K : int
        In [2, 10**12] (beyond, x_lo at the fold leaves the double range).

    Returns
    -------
    float
    """
    K = integer("K", K, lo=2, hi=10**12)
    folds = mu_folds(K, 1)
    vals = [float(branch_mu(K, 1, t)) for t in folds]
    return min(vals) if vals else float(K * K)


def _pieces(u_lo, folds, u_hi):
    edges = [u_lo] + sorted(folds) + [u_hi]
    return list(zip(edges[:-1], edges[1:]))


def _mu_states(K, j, mus):
    """For each mu, the list of u on branch j where it is stationary."""
    mu_max = float(np.max(mus)) if len(mus) else 0.0
    u_lo = math.log(K / j) - mu_max / (2.0 * j * j) - 10.0
    while branch_mu(K, j, u_lo) <= mu_max:
        u_lo *= 2.0
    folds = mu_folds(K, j)
    out = []
    pieces = _pieces(u_lo, folds, _U_TOP)
    ends = [(float(branch_mu(K, j, a)), float(branch_mu(K, j, b))) for a, b in pieces]
    for mu in mus:
        us = []
        for (a, b), (ma, mb) in zip(pieces, ends):
            if min(ma, mb) < mu < max(ma, mb):
                us.append(brentq(lambda t: float(branch_mu(K, j, t)) - mu, a, b, xtol=1e-15, rtol=1e-15))
            elif mu == ma:
                us.append(a)
        out.append(us)
    return out, folds


def _g_prime(x, mu):
    """g'(x) for g(x) = x^2 exp(-mu x^2)."""
    return 2.0 * x * (1.0 - mu * x * x) * np.exp(-mu * x * x)


def _saddle_row(geom, weights, j, u, p, d_of_x, name):
    """The saddle-node row: the state and the unstable directions of its two partners."""
    K = geom.K
    a, b = levels(K, j, u)
    counts = []
    for du in (-1e-4, 1e-4):  # outer (smaller x_lo), inner
        uu = u * (1.0 - du)
        ah, bl = levels(K, j, uu)
        ev = shared_eigenvalues(geom, weights, np.where(np.arange(K) < j, d_of_x(ah), d_of_x(bl)))
        counts.append(int(np.sum(ev > 0.0)))
    return {name: float(p), "peaks": j, "x_hi": float(a), "x_lo": float(b), "unstable_outer": counts[0],
            "unstable_inner": counts[1]}


_SADDLE_COLUMNS = ["peaks", "x_hi", "x_lo", "unstable_outer", "unstable_inner"]


def _geometry(K, ring):
    return Geometry(integer("K", K, lo=2), flag("ring", ring))


def bifurcation_mu(K, mus, *, ring=False):
    """Bifurcation diagram of the simplified flux in reduced units against mu.

    Every stationary state (uniform, one-peaked, multi-peaked, each arrangement) at each
    mu, exact (module docstring), with its stability; and every saddle-node, located by
    a root solve of ``dmu_j/du = 0`` (to ~1e-15).

    Parameters
    ----------
    K : int
        >= 2.
    mus : array_like
        Values of mu (>= 0).
    ring : bool

    Returns
    -------
    Bifurcation
        Eigenvalues are those of ``dx_k/dtau = sum over slits [g(x_j) - g(x_k)]``
        (x = N_k/N, tau = N F0 t; multiply by N for the rate units of
        ``SimplifiedFlux``).
    """
    t0 = time.perf_counter()
    geom = _geometry(K, ring)
    K = geom.K
    mus = np.atleast_1d(array("mus", mus, lo=0.0, ndim_max=1))
    check_work(100.0 * K ** 4 * (1 + mus.size), "K and mus", hint="each branch's states and saddle-nodes")
    w = np.ones(geom.n_slits)
    rows = []
    for mu in mus:
        d = float(_g_prime(1.0 / K, mu))
        rows += state_rows(geom, w, 0, 1.0 / K, 1.0 / K, d, d, {"mu": float(mu)})
    saddles = []
    for j in range(1, K):
        us_per_mu, folds = _mu_states(K, j, mus)
        for mu, us in zip(mus, us_per_mu):
            for u in us:
                a, b = levels(K, j, u)
                rows += state_rows(geom, w, j, a, b, float(_g_prime(a, mu)), float(_g_prime(b, mu)), {"mu": float(mu)})
        for u in folds:
            mu_f = float(branch_mu(K, j, u))
            saddles.append(_saddle_row(geom, w, j, u, mu_f, lambda x, m=mu_f: _g_prime(x, m), "mu"))
    states = pd.DataFrame(rows, columns=state_columns(K, ["mu"]))
    states = states.sort_values(["mu", "peaks", "x_lo"], ignore_index=True)
    sn = pd.DataFrame(saddles, columns=["mu"] + _SADDLE_COLUMNS).sort_values("mu", ignore_index=True)
    return Bifurcation("mu", K, geom.ring, states, sn, float(K * K), time.perf_counter() - t0)


# -- any flux route against h ------------------------------------------------------------------

def table_log_flux(table, *, name="table"):
    """``log F(n, h)`` of a ``reduced.theory.flux.FluxTable`` spanning several heights, for n
    discs in a compartment of width ``table.system.W``; below the table's smallest
    ``nbar_side`` continued as F ~ n^2 (the dilute limit, as ``HydroFlux`` does)."""
    from reduced.theory.flux import FluxTable
    tab = instance(name, table, FluxTable)
    if tab.h.size < 2:
        raise ValueError(f"{name} must span several heights (a flux table over a grid of h)")
    W = tab.system.W
    lo = float(tab.nbar_side[0]) * W

    def log_flux(n, h):
        n = np.asarray(n, dtype=float)
        m = np.maximum(n, lo)
        with np.errstate(divide="ignore"):
            return tab.log(m / W, h) + 2.0 * np.log(n / m)

    log_flux.h_range = (float(tab.h[0]), float(tab.h[-1]))
    log_flux.n_max = float(tab.nbar_side[-1]) * W
    return log_flux


class _HFamily:
    """Branches of log F(n, h) = log F(n', h) against h in [h_lo, h_hi]."""

    def __init__(self, log_flux, N, K, h_lo, h_hi, n_h=65):
        self.lf, self.N, self.K = log_flux, N, K
        self.h_lo, self.h_hi = h_lo, h_hi
        self.hgrid = np.linspace(h_lo, h_hi, n_h)

    def phi(self, j, u, h):
        a, b = levels(self.K, j, u)
        N = self.N
        h = np.asarray(h, dtype=float)
        n = np.broadcast_to(np.array([N * a, N * b], dtype=float).reshape((2,) + (1,) * h.ndim),
                            (2,) + h.shape)
        v = np.asarray(self.lf(n, np.broadcast_to(h, n.shape)), dtype=float)
        out = v[0] - v[1]
        if np.any(np.isnan(out)):
            raise FloatingPointError("log_flux produced NaN")
        return out

    def p(self, j, u):
        """h at which branch point u is stationary, or nan if none in [h_lo, h_hi]."""
        v = self.phi(j, u, self.hgrid)
        idx = _sign_changes(v)
        exact = np.nonzero(v == 0.0)[0]
        if idx.size + exact.size == 0:
            return math.nan
        if idx.size + exact.size > 1:
            raise ValueError(f"log_flux balances at several heights for one state (branch {j}, "
                             f"x_lo = {math.exp(u) / self.K:.4g}); narrow h_range")
        if exact.size:
            return float(self.hgrid[exact[0]])
        i = idx[0]
        return brentq(lambda h: float(self.phi(j, u, h)), self.hgrid[i], self.hgrid[i + 1],
                      xtol=1e-14 * max(1.0, abs(self.h_hi)), rtol=1e-15)

    def dlog(self, n, h):
        """d log F / dn at (n, h): fourth-order central difference, one-sided second
        order within a step of 0 or N."""
        N = self.N
        e = 1e-3 * max(min(n, N - n), 1e-3 * N)
        f = lambda t: float(np.asarray(self.lf(np.array([t]), np.array([h])), dtype=float)[0])  # noqa: E731
        if n - 2 * e > 0 and n + 2 * e <= N:
            return (8.0 * (f(n + e) - f(n - e)) - (f(n + 2 * e) - f(n - 2 * e))) / (12.0 * e)
        if n + 2 * e <= N:
            return (-3.0 * f(n) + 4.0 * f(n + e) - f(n + 2 * e)) / (2.0 * e)
        return (3.0 * f(n) - 4.0 * f(n - e) + f(n - 2 * e)) / (2.0 * e)

    def F_prime(self, n, h):
        return math.exp(float(np.asarray(self.lf(np.array([n]), np.array([h])))[0])) * self.dlog(n, h)


def _runs(valid):
    out, start = [], None
    for i, v in enumerate(valid):
        if v and start is None:
            start = i
        if not v and start is not None:
            out.append((start, i - 1))
            start = None
    if start is not None:
        out.append((start, len(valid) - 1))
    return out


def _h_branch(fam, j, u_grid):
    """Monotone pieces [(u_a, u_b, h_a, h_b)] and folds [(u, h)] of branch j."""
    ps = np.array([fam.p(j, u) for u in u_grid])
    pieces, folds = [], []
    for i0, i1 in _runs(np.isfinite(ps)):
        lo_u, hi_u = u_grid[i0], u_grid[i1]
        lo_p, hi_p = ps[i0], ps[i1]
        # extend the run to where h_j(u) reaches the edge of the range
        for side in (0, 1):
            k_in, k_out = (i0, i0 - 1) if side == 0 else (i1, i1 + 1)
            if 0 <= k_out < len(u_grid):
                for edge in (fam.h_lo, fam.h_hi):
                    fa = float(fam.phi(j, u_grid[k_in], edge))
                    fb = float(fam.phi(j, u_grid[k_out], edge))
                    if fa * fb < 0:
                        ue = brentq(lambda t: float(fam.phi(j, t, edge)), u_grid[k_in], u_grid[k_out], xtol=1e-14)
                        if side == 0:
                            lo_u, lo_p = ue, edge
                        else:
                            hi_u, hi_p = ue, edge
                        break
        us = [lo_u] + list(u_grid[i0 + 1:i1]) + [hi_u] if i1 > i0 else [lo_u, hi_u]
        pv = [lo_p] + list(ps[i0 + 1:i1]) + [hi_p] if i1 > i0 else [lo_p, hi_p]
        edges_u, edges_p = [us[0]], [pv[0]]
        for k in range(1, len(us) - 1):
            if (pv[k] - pv[k - 1]) * (pv[k + 1] - pv[k]) < 0:  # an extremum near us[k]
                sign = 1.0 if pv[k] < pv[k - 1] else -1.0
                res = minimize_scalar(lambda t: sign * fam.p(j, t), bounds=(us[k - 1], us[k + 1]),
                                      method="bounded", options={"xatol": 1e-12})
                uf, pf = float(res.x), float(fam.p(j, float(res.x)))
                if math.isfinite(pf):
                    folds.append((uf, pf))
                    edges_u.append(uf)
                    edges_p.append(pf)
        edges_u.append(us[-1])
        edges_p.append(pv[-1])
        for k in range(len(edges_u) - 1):
            pieces.append((edges_u[k], edges_u[k + 1], edges_p[k], edges_p[k + 1]))
    return pieces, folds


def _h_states(fam, j, pieces, h):
    """The u on branch j where the state is stationary at height h: one per monotone
    piece whose range of h_j holds h."""
    us = []
    tol = 1e-12 * max(1.0, abs(fam.h_hi))
    for ua, ub, pa, pb in pieces:
        if not (min(pa, pb) - tol <= h <= max(pa, pb) + tol) or pa == pb:
            continue
        if abs(h - pa) <= tol:  # at a piece's end (a fold, or where h_j leaves the range)
            u = ua
        elif abs(h - pb) <= tol:
            u = ub
        else:
            fa, fb = float(fam.phi(j, ua, h)), float(fam.phi(j, ub, h))
            if fa * fb < 0:
                u = brentq(lambda t: float(fam.phi(j, t, h)), ua, ub, xtol=1e-14)
            else:  # log F(N x_hi) - log F(N x_lo) changes sign in h along the piece
                u = brentq(lambda t: fam.p(j, t) - h, ua, ub, xtol=1e-14)
        if not any(abs(u - v) < 1e-9 for v in us):
            us.append(u)
    return us


def bifurcation_h(K, flux, N, hs, *, ring=False, h_range=None, x_lo_min=1e-9, n_grid=300):
    """Bifurcation diagram against the slit height h for any flux route.

    Parameters
    ----------
    K : int
        >= 2.
    flux : FluxTable or callable
        A ``reduced.theory.flux.FluxTable`` over several heights (``reduced.theory.flux.flux_table``;
        its system's W converts n to Nbar_side), or a vectorised ``log_flux(n, h)``
        giving log F for n discs in a compartment (n in (0, N], any h in ``h_range``).
    N : int
        Total number of discs.
    hs : array_like
        Heights at which to list the states.
    ring : bool
    h_range : (float, float), optional
        Range searched for saddle-nodes and for the uniform instability (default: the
        table's heights, or [min hs, max hs]).
    x_lo_min : float
        Branches are followed from the uniform state (to within x_lo = (1 - 1e-4)/K)
        down to x_lo = N_lo/N = x_lo_min: a clustered state whose low compartments hold
        fewer than ``x_lo_min N`` discs each is not listed (with a flux table, log F
        there is the F ~ n^2 continuation below the table's smallest Nbar_side).
    n_grid : int
        Points along each branch that bracket its folds and pieces.

    Returns
    -------
    Bifurcation
        Eigenvalues in the flux's inverse time units.
    """
    t0 = time.perf_counter()
    geom = _geometry(K, ring)
    K = geom.K
    N = integer("N", N, lo=1)
    hs = np.atleast_1d(array("hs", hs, ndim_max=1, min_size=1))
    if hasattr(flux, "nbar_side") and hasattr(flux, "system"):
        flux = table_log_flux(flux, name="flux")
    elif not callable(flux):
        raise ValueError(f"flux must be a reduced.theory.flux.FluxTable or a function log_flux(n, h), got {flux!r:.60}")
    if getattr(flux, "n_max", math.inf) < N * (1.0 - 1e-12):
        raise ValueError(f"flux must reach n = N = {N} discs (its table ends at n = {flux.n_max:g})")
    if h_range is None:
        h_range = getattr(flux, "h_range", (float(hs.min()), float(hs.max())))
    h_lo, h_hi = (float(v) for v in array("h_range", h_range, shape=(2,)))
    if not h_lo < h_hi:
        raise ValueError(f"h_range must be (lo, hi) with lo < hi, got {h_range!r}")
    if np.any((hs < h_lo) | (hs > h_hi)):
        raise ValueError(f"hs must lie in h_range = [{h_lo:g}, {h_hi:g}]")
    x_lo_min = real("x_lo_min", x_lo_min, lo=0.0, hi=1.0 / K, lo_open=True, hi_open=True)
    n_grid = integer("n_grid", n_grid, lo=10, hi=100_000)
    # ~80 Python-level evaluations of log_flux per branch point, counted as 100 steps each
    check_work(100.0 * (80.0 * K * n_grid + K ** 4 * (1 + hs.size)), "K, hs and n_grid")
    fam = _HFamily(flux, N, K, h_lo, h_hi)
    w = np.ones(geom.n_slits)
    rows = []
    for h in hs:
        d = fam.F_prime(N / K, h)
        rows += state_rows(geom, w, 0, 1.0 / K, 1.0 / K, d, d, {"h": float(h)})
    u_grid = _u_grid(math.log(K * x_lo_min), n_grid, _U_TOP_NUMERICAL)
    saddles = []
    for j in range(1, K):
        pieces, folds = _h_branch(fam, j, u_grid)
        for h in hs:
            for u in _h_states(fam, j, pieces, h):
                a, b = levels(K, j, u)
                rows += state_rows(geom, w, j, a, b, fam.F_prime(N * a, h), fam.F_prime(N * b, h), {"h": float(h)})
        for u, hf in folds:
            saddles.append(_saddle_row(geom, w, j, u, hf, lambda x, hh=hf: np.array(
                [fam.F_prime(N * float(v), hh) for v in np.atleast_1d(x)]), "h"))
    uniform = None
    s_lo, s_hi = fam.dlog(N / K, h_lo), fam.dlog(N / K, h_hi)
    if s_lo * s_hi < 0:
        uniform = brentq(lambda h: fam.dlog(N / K, h), h_lo, h_hi, xtol=1e-12 * max(1.0, h_hi))
    states = pd.DataFrame(rows, columns=state_columns(K, ["h"])).sort_values(["h", "peaks", "x_lo"], ignore_index=True)
    sn = pd.DataFrame(saddles, columns=["h"] + _SADDLE_COLUMNS).sort_values("h", ignore_index=True)
    return Bifurcation("h", K, geom.ring, states, sn, uniform, time.perf_counter() - t0)


# -- stationary states of one model (meanfield.stationary_states) ------------------------------

def _simplified_states(comp, model):
    """Exact states of a SimplifiedFlux, in its rate units (F'(n) = N g'(n/N))."""
    K, N, mu = comp.K, model.N, model.mu
    rows = []
    d = N * float(_g_prime(1.0 / K, mu))
    rows += state_rows(comp.geometry, comp.weights, 0, 1.0 / K, 1.0 / K, d, d)
    for j in range(1, K):
        (us,), _ = _mu_states(K, j, np.array([mu]))
        for u in us:
            a, b = levels(K, j, u)
            rows += state_rows(comp.geometry, comp.weights, j, a, b, N * float(_g_prime(a, mu)),
                                N * float(_g_prime(b, mu)))
    return pd.DataFrame(rows, columns=state_columns(K)).sort_values(["peaks", "x_lo"], ignore_index=True)


def _model_states(comp, model, n_grid):
    K, N = comp.K, comp.N

    def lf(n, h=None):
        return np.asarray(model.log_rate(np.clip(np.asarray(n, dtype=float), 0.0, N)), dtype=float)

    lf.n_max = N
    fam = _HFamily(lf, N, K, 0.0, 1.0)
    rows = []
    d = fam.F_prime(N / K, 0.0)
    rows += state_rows(comp.geometry, comp.weights, 0, 1.0 / K, 1.0 / K, d, d)
    # the smallest x_lo the model can show: a compartment with 1e-6 discs
    u_grid = _u_grid(math.log(K * max(1e-12, 1e-6 / N)), n_grid, _U_TOP_NUMERICAL)
    for j in range(1, K):
        v = np.array([float(fam.phi(j, u, 0.0)) for u in u_grid])
        for i in _sign_changes(v):
            u = brentq(lambda t: float(fam.phi(j, t, 0.0)), u_grid[i], u_grid[i + 1], xtol=1e-14)
            a, b = levels(K, j, u)
            rows += state_rows(comp.geometry, comp.weights, j, a, b, fam.F_prime(N * a, 0.0), fam.F_prime(N * b, 0.0))
    return pd.DataFrame(rows, columns=state_columns(K)).sort_values(["peaks", "x_lo"], ignore_index=True)


def stationary_states(compartments, *, n_grid=400):
    """All stationary states of the mean-field flow for one flux F shared by every slit.

    The uniform state, and for j = 1..K-1 the roots N_hi of
    ``log F(N_hi) = log F(N_lo)``, ``N_lo = (N - j N_hi)/(K - j)``, each in every
    arrangement. For ``SimplifiedFlux`` the roots come from the exact branch of
    :func:`bifurcation_mu` (complete); for other models
    from a scan of ``n_grid`` points refined by Brent's method (two roots closer than the
    grid, i.e. a state within ~1/n_grid of a saddle-node, can be missed).

    Parameters
    ----------
    compartments : Compartments
        Of case ``"product"`` (one emitter-only F, up to constant factors per slit).
    n_grid : int

    Returns
    -------
    pandas.DataFrame
        One row per state and arrangement: ``peaks`` (j), ``type`` ("uniform",
        "one-peaked", "multi-peaked"), ``arrangement`` ("1" marks a high compartment),
        ``multiplicity`` (arrangements equivalent to it by symmetry), ``x0..x{K-1}``
        (N_k / N), ``x_hi``, ``x_lo``, ``stable``, ``unstable_directions``,
        ``max_eigenvalue``, ``eigenvalues`` (tuple, K - 1 of them, decreasing; in the
        flux model's inverse time units).
    """
    comp = instance("compartments", compartments, Compartments)
    n_grid = integer("n_grid", n_grid, lo=10, hi=100_000)
    if comp.case != "product":
        raise ValueError("compartments must share one flux F between all slits (case 'product') for the "
                         "stationary states to be enumerated; use flow/eigenvalues with a root solver otherwise")
    model = comp.flux[0]
    if type(model) is SimplifiedFlux:
        return _simplified_states(comp, model)
    return _model_states(comp, model, n_grid)
