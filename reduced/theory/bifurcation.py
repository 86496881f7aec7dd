"""Stationary states of the two compartments and their stability (paper eqs. stat, dte, mu).

A state ``eps = N_l/N - 1/2`` is stationary when the fluxes balance (eq. stat),
``F(Nbar_l) = F(Nbar_r)`` with ``Nbar_l = Nbar (1/2 + eps)``, ``Nbar_r = Nbar (1/2 - eps)``.
Since ``d eps/dt = [F(Nbar_r) - F(Nbar_l)] / N``, a balanced state is stable when

    Delta'(eps) > 0,   Delta(eps) = ln F(Nbar_l) - ln F(Nbar_r),

i.e. when ``F'(Nbar_l) + F'(Nbar_r) > 0``; for the symmetric state, when
``dF/dNbar_side > 0`` at ``Nbar/2``. The symmetric state always balances.

Theories (by name, from ``reduced.theory.registry.THEORIES``):

- ``"simplified"``: the constant-temperature flux, whose balance is the vanishing of the
  bracket of eq. (dte). Its roots are exact: with ``x = 2 eps`` the bracket vanishes when
  ``artanh(x) = mu x / 4``, i.e. ``x = tanh(mu x / 4)``; the pitchfork is at mu = 4 and
  ``eps_leading_order(mu) = sqrt(3 (mu - 4) / 16)`` is only its leading order;
- ``"full"`` and any other registered one-sided theory: F from that theory's profiles
  through a cached flux table, roots by bracketing and Brent's method, polished on the
  exact profiles;
- a coupled theory (``"granular"``), whose flux out of a compartment depends on both
  loads: ``Delta(eps) = ln F(N_l, N_r) - ln F(N_r, N_l)`` from the theory's flux model of
  the N = Nbar W discs at each height (one coupled table per height), roots polished on
  exact coupled solves; stable when ``Delta'(eps) > 0`` as above.
"""

import math

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from reduced.core.cache import cache_dir
from reduced.core.system import System
from reduced.core.validation import array, check_work, flag, instance, integer, positive, real

from . import registry as theories
from .flux import PROFILE_WORK, flux_table, log_slit_flux
from .profile import ProfileError
from .registry import THEORIES

COLUMNS = ["h", "mu", "eps", "stable", "branch", "slope", "residual"]
_SIDE_MIN = 1e-4      # smallest Nbar_side / Nbar of the flux table (and 1/2 - eps of the scan)
_EPS_NODES = 2001     # scan of Delta(eps)/eps on [0, 1/2 - _SIDE_MIN] for sign changes
_POLISH_STEPS = 4     # Newton steps on the exact profiles ...
_POLISH_TOL = 1e-12   # ... until |ln F_l - ln F_r| is below this
_DIFF_STEP = 1e-3     # relative step of the Richardson differences of critical_height
_H_SEARCH = 1e3       # critical_height looks up to this many simplified critical heights


def _check_theory(theory):
    return theories.get(theory)


def _discs(system, nbar):
    """N = nbar W, which a coupled theory needs as a whole number of discs."""
    N = nbar * system.W
    if abs(N - round(N)) > 1e-9 * max(1.0, N):
        raise ValueError(f"nbar = {nbar!r} times W = {system.W!r} must be a whole number of discs for a coupled "
                         f"theory, got {N!r}")
    return integer("nbar * W", round(N), lo=4)


def eps_leading_order(mu):
    """Leading order of the asymmetric root near the pitchfork, ``sqrt(3 (mu-4) / 16)``
    (paper, after eq. mu). Valid only as mu -> 4+; requires mu >= 4."""
    m = array("mu", mu, ndim_max=8)
    if np.any(m < 4.0):
        raise ValueError("mu must be >= 4 for the leading-order asymmetric root")
    out = np.sqrt(3.0 * (m - 4.0) / 16.0)
    return out if out.ndim else float(out)


def simplified_root(mu):
    """The asymmetric root ``eps* > 0`` of the bracket of eq. (dte) for ``mu > 4``
    (exact: ``2 eps*`` solves ``x = tanh(mu x / 4)``); 0 for ``mu <= 4``."""
    mu = real("mu", mu, lo=0.0)
    if mu <= 4.0:
        return 0.0

    # artanh(x)/x rises monotonically from 1 at x = 0 to infinity at x = 1; below 1e-4
    # its series 1 + x^2/3 is exact to double precision.
    def f(x):
        return (1.0 + x * x / 3.0 if x < 1e-4 else math.atanh(x) / x) - mu / 4.0

    hi = 1.0 - 1e-16  # the largest x whose artanh is finite, to a factor 2
    if f(hi) <= 0.0:  # mu so large that 1 - x* is below double resolution
        return 0.5 * hi
    return 0.5 * brentq(f, 0.0, hi, xtol=1e-15, rtol=1e-15)


def _mu_of_heights(system, nbar, hs):
    """mu at the highest slit, refused by name (hs, nbar) if it leaves double precision."""
    try:
        return system.mu(float(np.max(hs)), nbar)
    except ValueError as err:
        raise ValueError(f"hs up to {float(np.max(hs))!r} with nbar = {nbar!r}: {err}") from None


def _simplified_rows(system, nbar, hs):
    rows = []
    for h in hs:
        mu = system.mu(h, nbar)
        # Delta'(eps) for ln F = 2 ln x - mu x^2 (x = Nbar_side/Nbar): 8/(1 - 4 eps^2) - 2 mu.
        rows.append(dict(h=h, mu=mu, eps=0.0, stable=bool(mu <= 4.0), branch="symmetric",
                         slope=2.0 * (4.0 - mu), residual=0.0))
        e = simplified_root(mu)
        if e > 0.0:
            slope = 2.0 * (4.0 / (1.0 - 4.0 * e * e) - mu)
            x = 2.0 * e
            res = abs(2.0 * math.log((1 + x) / (1 - x)) - mu * x)
            for sign in (1.0, -1.0):
                rows.append(dict(h=h, mu=mu, eps=sign * e, stable=bool(slope > 0), branch="asymmetric",
                                 slope=slope, residual=res))
    return rows


def _side_grid(n_grid):
    a = np.geomspace(_SIDE_MIN, 0.5, n_grid // 2)
    return np.unique(np.concatenate([a, 1.0 - a]))


def _table_rows(system, nbar, hs, theory, q_second_term, n_grid, cache, polish):
    x = _side_grid(n_grid)
    hs_sorted = np.unique(hs)
    tab = flux_table(system, nbar * x, hs_sorted, theory=theory, q_second_term=q_second_term, cache=cache)
    eps_f = np.linspace(0.0, 0.5 - _SIDE_MIN, _EPS_NODES)[1:]
    rows = []
    for j, h in enumerate(hs_sorted):
        col = tab.at_height(j)

        def delta(e):
            return col.log(nbar * (0.5 + e)) - col.log(nbar * (0.5 - e))

        def slope(e):  # Delta'(eps) = Nbar [ (ln F)'(Nbar_l) + (ln F)'(Nbar_r) ]
            return col.dlog(nbar * (0.5 + e)) / (0.5 + e) + col.dlog(nbar * (0.5 - e)) / (0.5 - e)

        mu = system.mu(h, nbar)
        s0 = float(slope(0.0))
        rows.append(dict(h=h, mu=mu, eps=0.0, stable=bool(s0 > 0), branch="symmetric", slope=s0, residual=0.0))
        # Roots of Delta(eps)/eps, which is smooth through eps = 0 (where it equals Delta'(0)).
        r = np.concatenate([[s0], delta(eps_f) / eps_f])
        e_all = np.concatenate([[0.0], eps_f])
        for k in np.nonzero(np.sign(r[:-1]) * np.sign(r[1:]) < 0)[0]:
            lo, hi = e_all[k], e_all[k + 1]
            e = brentq(lambda t: float(delta(t) / t) if t > 0 else s0, lo, hi, xtol=1e-14)
            res = float(delta(e))
            if polish:  # Newton on the exact profiles, with the spline's slope
                for _ in range(_POLISH_STEPS):
                    lf = log_slit_flux(system, nbar * np.array([0.5 + e, 0.5 - e]), h, theory=theory,
                                       q_second_term=q_second_term)
                    res = float(lf[0] - lf[1])
                    if abs(res) < _POLISH_TOL:
                        break
                    e -= res / float(slope(e))
            sl = float(slope(e))
            for sign in (1.0, -1.0):
                rows.append(dict(h=h, mu=mu, eps=sign * e, stable=bool(sl > 0), branch="asymmetric",
                                 slope=sl, residual=abs(res)))
    return rows


def _coupled_rows(system, nbar, hs, entry, q_second_term, cache, polish):
    N = _discs(system, nbar)
    eps_f = np.linspace(0.0, 0.5 - 1.0 / N, _EPS_NODES)[1:]
    d_eps = 1e-4
    rows = []
    for h in np.unique(hs):
        model = entry.flux_model(system, N, h, cache=cache)

        def delta(e):
            return model.log_rate(N * (0.5 + e)) - model.log_rate(N * (0.5 - e))

        def slope(e):
            return float((delta(e + d_eps) - delta(e - d_eps)) / (2.0 * d_eps))

        mu = system.mu(h, nbar)
        s0 = slope(0.0)
        rows.append(dict(h=h, mu=mu, eps=0.0, stable=bool(s0 > 0), branch="symmetric", slope=s0, residual=0.0))
        r = np.concatenate([[s0], delta(eps_f) / eps_f])
        e_all = np.concatenate([[0.0], eps_f])
        for k in np.nonzero(np.sign(r[:-1]) * np.sign(r[1:]) < 0)[0]:
            e = brentq(lambda t: float(delta(t) / t) if t > 0 else s0, e_all[k], e_all[k + 1], xtol=1e-14)
            res = float(delta(e))
            if polish:  # Newton on exact coupled solves, with the table's slope
                for _ in range(_POLISH_STEPS):
                    nl, nr = nbar * (0.5 + e), nbar * (0.5 - e)
                    res = float(entry.log_flux_pair(system, nl, nr, h, q_second_term=q_second_term)
                                - entry.log_flux_pair(system, nr, nl, h, q_second_term=q_second_term))
                    if abs(res) < _POLISH_TOL:
                        break
                    e -= res / slope(e)
            sl = slope(e)
            for sign in (1.0, -1.0):
                rows.append(dict(h=h, mu=mu, eps=sign * e, stable=bool(sl > 0), branch="asymmetric",
                                 slope=sl, residual=abs(res)))
    return rows


def bifurcation_diagram(system, nbar, hs, *, theory="full", q_second_term=True, n_grid=400,
                        cache=True, polish=True):
    """All stationary states ``eps`` at each slit height (paper Fig. 3).

    Parameters
    ----------
    system : System
    nbar : float
        ``N / W`` (> 0): discs per unit width of one compartment, both sides together.
    hs : array_like
        Slit heights (>= 0).
    theory : str
        A name in ``reduced.theory.registry.THEORIES`` (``"full"``, ``"simplified"``, ...).
    q_second_term : bool
        Profile theories: keep the second term of Q.
    n_grid : int
        Profile theories: number of ``Nbar_side`` nodes of the flux table (cached on
        disk).
    polish : bool
        Profile theories: refine each root with exact profiles so that the flux balance
        holds to ~1e-12 in ``ln F``.

    Returns
    -------
    pandas.DataFrame
        One row per stationary state: ``h, mu, eps, stable, branch`` ("symmetric" or
        "asymmetric"; both signs of eps are listed), ``slope`` (``Delta'(eps)``, > 0 when
        stable) and ``residual`` (``|ln F_l - ln F_r|`` at the returned eps).
    """
    instance("system", system, System)
    entry = _check_theory(theory)
    nbar = positive("nbar", nbar)
    hs = np.atleast_1d(array("hs", hs, lo=0.0, ndim_max=1, min_size=1))
    q_second_term = flag("q_second_term", q_second_term)
    polish = flag("polish", polish)
    n_grid = integer("n_grid", n_grid, lo=8)
    if cache is not False and cache is not True:
        cache_dir(cache)  # a path, or ValueError naming cache
    _mu_of_heights(system, nbar, hs)
    if theory == "simplified":
        rows = _simplified_rows(system, nbar, hs)
    elif entry.coupled:
        rows = _coupled_rows(system, nbar, hs, entry, q_second_term, cache, polish)
    else:
        check_work(PROFILE_WORK * n_grid, "n_grid (one profile per node of the flux table)")
        try:
            rows = _table_rows(system, nbar, hs, theory, q_second_term, n_grid, cache, polish)
        except ProfileError as err:  # the columns are nbar_side = nbar (1/2 +- eps)
            raise ProfileError(f"nbar = {nbar!r} (its columns hold up to nbar_side = nbar): {err}") from None
    df = pd.DataFrame(rows, columns=COLUMNS)
    df.insert(0, "theory", theory)
    return df.sort_values(["h", "eps"], ignore_index=True)


def _symmetric_slope(system, nbar, theory, q_second_term):
    """``h -> d ln F / d ln Nbar_side`` at ``Nbar/2``, by Richardson-extrapolated central
    differences of exact profiles (error ~1e-9); for a coupled theory along
    ``N_l + N_r = N``, i.e. of ``ln F(Nbar/2 (1 + d), Nbar/2 (1 - d))``."""
    half = 0.5 * nbar
    d = _DIFF_STEP
    entry = theories.get(theory)
    if entry.coupled:
        def lf(k, h):
            return entry.log_flux_pair(system, half * (1.0 + k * d), half * (1.0 - k * d), h,
                                       q_second_term=q_second_term)
    else:
        profs = {k: entry.profile(system, half * (1.0 + k * d), q_second_term=q_second_term)
                 for k in (-1.0, -0.5, 0.5, 1.0)}

        def lf(k, h):
            p = profs[k]
            return p.log_n(h) + 0.5 * math.log(float(p.T(h)))

    def g(h):
        c1 = (lf(1.0, h) - lf(-1.0, h)) / (math.log1p(d) - math.log1p(-d))
        c2 = (lf(0.5, h) - lf(-0.5, h)) / (math.log1p(d / 2) - math.log1p(-d / 2))
        return float((4.0 * c2 - c1) / 3.0)

    return g


def critical_height(system, nbar, *, theory="full", q_second_term=True):
    """Slit height at which the symmetric state loses stability.

    It is the root in h of ``d ln F / d ln Nbar_side`` at ``Nbar/2`` (for the simplified
    theory, ``2 - mu(h)/2``, i.e. mu = 4; for a coupled theory the derivative is taken
    with the other compartment holding the rest, ``Nbar - Nbar_side``, and the search
    starts above the slit's lowest height S/2 + r).

    Raises
    ------
    ValueError
        If no change of stability is found below 1e3 times the simplified value.
    """
    instance("system", system, System)
    _check_theory(theory)
    nbar = positive("nbar", nbar)
    q_second_term = flag("q_second_term", q_second_term)
    h_s = system.h_critical_simplified(nbar)
    if theory == "simplified":
        def g(h):
            return 2.0 - system.mu(h, nbar) / 2.0
    else:
        g = _symmetric_slope(system, nbar, theory, q_second_term)
    coupled = theories.get(theory).coupled
    lo = system.S / 2 + system.r * 1.0001 if coupled else 0.0  # a coupled slit must clear the floor
    if g(lo) <= 0.0:
        raise ValueError(f"the symmetric state is unstable already at h = {lo!r}")
    hi = max(0.5 * h_s, 2.0 * lo)
    while g(hi) > 0.0:
        hi *= 2.0
        if hi > _H_SEARCH * h_s:
            raise ValueError(f"no critical height below h = {hi!r}")
    tol = 1e-9 if coupled else 1e-13  # coupled solves converge to ~1e-9
    return brentq(g, lo, hi, xtol=tol * hi, rtol=max(tol, 4e-16))


__all__ = ["bifurcation_diagram", "critical_height", "simplified_root", "eps_leading_order", "THEORIES"]
