"""Two compartments coupled through the slit: each column feels the other.

A disc leaves a compartment through the slit (opening S at centre height h) at the
effusion rate per unit opening ``n(z) sqrt(T(z) / 2 pi)`` and carries, on average over the
effusing flux of a 2D Maxwellian, the kinetic energy ``3 T / 2`` (``<v_x^2>`` weighted by
``v_x`` is ``2 T``, ``<v_z^2>`` is T). So each side emits

    F_side = int_{h-S/2}^{h+S/2} n sqrt(T / 2 pi) dz,    G_side = int (3 T / 2) n sqrt(T / 2 pi) dz,

(the paper's ``F = S n(h) sqrt(T(h) / 2 pi)``, integrated over the opening), and receives
what the other side emits. Hot discs from the dilute side heat the dilute upper layers of
the dense side, and the dilute side loses that energy: each column gets the net energy
``E_side = (G_other - G_side) / W_c`` per unit width (W_c = W - 2r, the width its centres
reach) and time, put into the strip of its mass coordinate that covers the opening (the
entering discs share their energy within about a mean free path of the slit, which at the
slit's density is comparable to the opening and the compartment's width). The profiles
and fluxes are solved self-consistently by a fixed-point iteration on (E, strip), started
from the isolated columns.

Each column keeps its own number of discs: the quasi-static approximation of the hopping
chain, whose occupation changes on a time scale (1/F ~ 1 per disc) long against the
relaxation of a profile. The exchanged energy is the exact effusive energy flux, so the
pair's total energy balance (floor power of both = dissipation of both) holds exactly; the
particle flux the two columns exchange is F_left - F_right, the drift of the chain.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from reduced.core.system import System
from reduced.core.validation import flag, instance, integer, nonnegative, positive, real

from .column import GranularProfile, GranularProfileError, check_nbar, check_options, solve_column

_GAUSS = np.polynomial.legendre.leggauss(8)
_RELAX = 0.5
_MAX_SINK = 0.9  # largest share of its floor power a column may lose through the slit


def slit_emission(profile, h, S):
    """``(F, G)``: discs and kinetic energy per unit time leaving a column through the
    opening ``|z - h| < S/2`` (effusion, 8-point Gauss over the opening)."""
    x, w = _GAUSS
    z = h + 0.5 * S * x
    n = profile.n(z)
    T = profile.T(z)
    flux = n * np.sqrt(T / (2.0 * math.pi))
    return float(0.5 * S * np.sum(w * flux)), float(0.5 * S * np.sum(w * flux * 1.5 * T))


@dataclass(frozen=True)
class PairSolution:
    """Self-consistent profiles and slit fluxes of two coupled compartments.

    Attributes
    ----------
    n_left, n_right : float
        Discs in each compartment.
    h : float
        Slit centre height.
    left, right : GranularProfile or None
        The columns (None for an empty compartment).
    F_left, F_right : float
        Discs per unit time leaving the left (right) compartment through the slit.
    G_left, G_right : float
        Kinetic energy per unit time they carry.
    E_left, E_right : float
        Net energy per unit (reachable) width and time the slit puts into each column
        (``E_left + E_right = 0``).
    energy_residual : float
        ``|total dissipation - total floor power| / total floor power`` of the pair, the
        dissipation by quadrature of both profiles (the exchange through the slit cancels).
    exchange_residual : float
        Largest difference between the energy a column was solved with and what the final
        fluxes carry, relative to ``G_left + G_right``.
    iterations, converged, message, solve_time
    clamped : bool
        The fixed point would have a column lose more than 0.9 of its floor power through
        the slit (a nearly empty compartment); the solution is held at that bound.
    """

    system: System
    n_left: float
    n_right: float
    h: float
    left: GranularProfile
    right: GranularProfile
    F_left: float
    F_right: float
    G_left: float
    G_right: float
    E_left: float
    E_right: float
    energy_residual: float
    exchange_residual: float
    iterations: int
    converged: bool
    clamped: bool
    message: str
    solve_time: float

    @property
    def log_F_left(self):
        return math.log(self.F_left) if self.F_left > 0 else -math.inf

    @property
    def log_F_right(self):
        return math.log(self.F_right) if self.F_right > 0 else -math.inf


def _strip(profile, h, S, E):
    top = profile.z_range[1]
    if h + 0.5 * S > top:
        raise GranularProfileError(f"slit at h = {h} reaches above the resolved column "
                                   f"(z <= {top:.6g})")
    u_a = float(profile.u_of_z(h + 0.5 * S))
    u_b = float(profile.u_of_z(h - 0.5 * S))
    return (u_a, u_b, E)


def check_h(system, h, z_floor):
    h = positive("h", h)
    if not h - 0.5 * system.S > z_floor:
        raise ValueError(f"h must be > S/2 + z_floor = {0.5 * system.S + z_floor} (the slit above "
                         f"the floor), got {h}")
    return h


def solve_pair(system, n_left, n_right, h, *, coefficients="granular", floor="impulse",
               top="infinity", walls=True, coupled=True, tol=1e-9, max_iter=200, start=None):
    """Profiles and slit fluxes of two compartments holding ``n_left`` and ``n_right`` discs.

    Parameters
    ----------
    system : System
    n_left, n_right : float
        Discs in the left and right compartment (>= 0, real values allowed).
    h : float
        Centre height of the slit (> S/2 + r).
    coefficients, floor, top, walls
        As :func:`reduced.theory.granular.solve_granular_profile` (each column's width is
        ``system.W``).
    coupled : bool
        Exchange energy through the slit (False: two isolated columns, the paper's picture).
    tol : float
        Relative change of both fluxes at which the fixed point is accepted.
    max_iter : int
    start : PairSolution, optional
        A solution at nearby occupations and the same h and options to start from
        (continuation along a flux table); the answer does not depend on it beyond ``tol``.

    Returns
    -------
    PairSolution
    """
    t0 = time.perf_counter()
    nl, nr, h, coupled, tol, max_iter, options = _check_pair(
        system, n_left, n_right, h, coefficients, floor, top, walls, coupled, tol, max_iter)
    cols = _Columns(system, nl, nr, h, options)
    warm = (start is not None and coupled and nl > 0 and nr > 0)
    if warm:
        instance("start", start, PairSolution)
        if start.h != h or start.left is None or start.right is None:
            raise ValueError("start must be a coupled PairSolution at the same h with both "
                             "compartments occupied")
        left, right = start.left, start.right
    else:
        left, right = cols.column(nl), cols.column(nr)
    x = _Iterate(left, right, *cols.emission(left), *cols.emission(right))
    x.converged = not coupled
    if coupled and left is not None and right is not None:
        _iterate_pair(cols, x, tol, max_iter, start if warm else None)
    elif coupled:
        _iterate_one(cols, x, tol, max_iter)
    return _solution(cols, x, coupled, tol, max_iter, t0)


class _Columns:
    """The column solves of one pair: its system, occupations, slit and the options
    ``(coefficients, floor, top, walls, z_floor)`` of ``solve_column``; ``W_c`` is the
    width the centres reach."""

    def __init__(self, system, nl, nr, h, options):
        self.system, self.nl, self.nr, self.h, self.S = system, nl, nr, h, system.S
        self.args = options
        self.W_c = system.W - 2.0 * system.r if options[3] else system.W  # [3]: walls

    def column(self, n, strip=None, guess=None):
        """The column of n discs (None if n <= 0), errors naming the compartment."""
        if n <= 0:
            return None
        try:
            return solve_column(self.system, n / self.system.W, *self.args, strip=strip,
                                theta_guess=guess)
        except GranularProfileError as err:
            name = "n_left" if n is self.nl else "n_right"
            raise GranularProfileError(f"{name} = {n!r} (h = {self.h!r}): {err}") from None

    def emission(self, p):
        """``(F, G)`` of column p through the slit ((0, 0) for an empty compartment)."""
        return (0.0, 0.0) if p is None else slit_emission(p, self.h, self.S)


def _check_pair(system, n_left, n_right, h, coefficients, floor, top, walls, coupled, tol,
                max_iter):
    """:func:`solve_pair`'s arguments, checked: ``(nl, nr, h, coupled, tol, max_iter,
    options)``, the options those of :class:`_Columns`."""
    instance("system", system, System)
    coefficients, floor, top, walls = check_options(system, coefficients, floor, top, walls)
    coupled = flag("coupled", coupled)
    nl = nonnegative("n_left", n_left)
    nr = nonnegative("n_right", n_right)
    h = check_h(system, h, system.r)
    tol = real("tol", tol, lo=1e-14, hi=1e-2)
    max_iter = integer("max_iter", max_iter, lo=1, hi=10000)
    if nl + nr <= 0:
        raise ValueError("n_left + n_right must be > 0")
    for name, n in (("n_left", nl), ("n_right", nr)):
        if n > 0:
            check_nbar(system, name, n / system.W)
    return nl, nr, h, coupled, tol, max_iter, (coefficients, floor, top, walls, system.r)


@dataclass
class _Iterate:
    """The fixed point's current iterate: both columns, what each emits (F, G), the net
    slit energy each was solved with, and how the iteration went."""

    left: object
    right: object
    Fl: float
    Gl: float
    Fr: float
    Gr: float
    El: float = 0.0
    Er: float = 0.0
    it: int = 0
    converged: bool = False
    clamped: bool = False


def _iterate_pair(cols, x, tol, max_iter, start):
    """Both compartments occupied: iterate ``x`` to the fixed point (from ``start``, a
    nearby PairSolution, or None: from the isolated columns).

    One unknown, the energy E the left column receives; its residual
    r(E) = E - (G_right - G_left)/W_c is smooth, so a safeguarded secant converges in a
    few column solves (each new column is solved with its strip placed on the previous
    profile, so the strips settle along with E). A column cannot lose more than its
    floor power: E is kept inside the bounds."""
    nl, nr, h, S, W_c = cols.nl, cols.nr, cols.h, cols.S, cols.W_c
    left, right = x.left, x.right
    Fl, Gl, Fr, Gr = x.Fl, x.Gl, x.Fr, x.Gr
    E_lo, E_hi = -_MAX_SINK * left.Q, _MAX_SINK * right.Q
    if start is not None:
        E_prev, r_prev = None, None
        E = min(E_hi, max(E_lo, start.E_left))
    else:
        E_prev, r_prev = 0.0, -(Gr - Gl) / W_c
        E = min(E_hi, max(E_lo, _RELAX * (Gr - Gl) / W_c))
    Fl_last = Fr_last = math.nan
    while x.it < max_iter:
        x.it += 1
        try:
            left_new = cols.column(nl, _strip(left, h, S, E), math.log(left.A))
            right_new = cols.column(nr, _strip(right, h, S, -E), math.log(right.A))
        except GranularProfileError:
            if x.it >= max_iter or E_prev is None:
                raise
            E = 0.5 * (E + E_prev)  # too far: back off towards the last good E
            continue
        (Fl2, Gl2), (Fr2, Gr2) = cols.emission(left_new), cols.emission(right_new)
        E_lo, E_hi = -_MAX_SINK * left_new.Q, _MAX_SINK * right_new.Q  # this pair's floors
        r = E - (Gr2 - Gl2) / W_c
        change = max(abs(Fl2 - Fl) / Fl2, abs(Fr2 - Fr) / Fr2,
                     abs(r) * W_c / (Gl2 + Gr2))
        left, right = left_new, right_new
        Fl, Gl, Fr, Gr = Fl2, Gl2, Fr2, Gr2
        x.left, x.right, x.Fl, x.Gl, x.Fr, x.Gr = left, right, Fl, Gl, Fr, Gr
        x.El, x.Er = E, -E
        if change < tol:
            x.converged = True
            return
        E_next = _next_E(E, r, E_prev, r_prev, (Gr - Gl) / W_c)
        E_next = min(E_hi, max(E_lo, E_next))
        if E_next == E and E in (E_lo, E_hi) and abs(Fl2 - Fl_last) < tol * Fl2 \
                and abs(Fr2 - Fr_last) < tol * Fr2:
            x.clamped = True  # the fixed point lies beyond the sink bound: stop at the bound
            return
        Fl_last, Fr_last = Fl2, Fr2
        E_prev, r_prev, E = E, r, E_next


def _next_E(E, r, E_prev, r_prev, target):
    """The secant step from (E_prev, r_prev) and (E, r), relaxed towards ``target`` (the
    energy the current fluxes carry) if it wanders."""
    if r_prev is None:          # warm start: one full step, then the secant
        E_next = E - r
    else:
        den = r - r_prev
        E_next = E - r * (E - E_prev) / den if den != 0.0 else E - _RELAX * r
    if not math.isfinite(E_next) or abs(E_next - E) > 2.0 * abs(target - E) + 1e-300:
        E_next = E + _RELAX * (target - E)   # secant wandered: relax instead
    return E_next


def _iterate_one(cols, x, tol, max_iter):
    """One compartment is empty: the other only loses what it emits."""
    W_c = cols.W_c
    x.it = 1
    p = x.left if x.left is not None else x.right
    for _ in range(max_iter):
        F0, G0 = cols.emission(p)
        p = cols.column(cols.nl if x.left is not None else cols.nr,
                        _strip(p, cols.h, cols.S, -G0 / W_c), math.log(p.A))
        F1, G1 = cols.emission(p)
        x.it += 1
        if abs(F1 - F0) < tol * F1 and abs(G1 - G0) < tol * G1:
            x.converged = True
            break
    if x.left is not None:
        x.left, (x.Fl, x.Gl), x.El = p, cols.emission(p), -cols.emission(p)[1] / W_c
    else:
        x.right, (x.Fr, x.Gr), x.Er = p, cols.emission(p), -cols.emission(p)[1] / W_c


def _solution(cols, x, coupled, tol, max_iter, t0):
    """The :class:`PairSolution` of the final iterate ``x``, with its residuals (the
    solve started at ``time.perf_counter() == t0``)."""
    left, right, Gl, Gr, W_c = x.left, x.right, x.Gl, x.Gr, cols.W_c
    # the pair's energy balance by quadrature of both profiles: floor power in = dissipation
    power = sum(p.Q for p in (left, right) if p is not None)
    loss = sum(p.dissipated for p in (left, right) if p is not None)
    resid = abs(loss - power) / power
    # the energy each column was solved with against what the final fluxes carry
    exchange = 0.0
    converged = x.converged
    if coupled:
        for p, carried in ((left, (Gr - Gl) / W_c), (right, (Gl - Gr) / W_c)):
            if p is not None:
                exchange = max(exchange, abs(p.E_slit - carried) * W_c / max(Gl + Gr, 1e-300))
    if coupled and exchange > 10 * tol and not x.clamped:
        converged = False
    msg = "converged" if converged else f"fixed point not reached in {max_iter} iterations"
    if x.clamped:
        msg = (f"stopped at the sink bound: the slit would take more than {_MAX_SINK} of the "
               "dilute column's floor power (a nearly empty compartment, far outside "
               "hydrodynamics)")
    return PairSolution(system=cols.system, n_left=cols.nl, n_right=cols.nr, h=cols.h,
                        left=left, right=right, F_left=x.Fl, F_right=x.Fr, G_left=Gl,
                        G_right=Gr, E_left=x.El, E_right=x.Er, energy_residual=resid,
                        exchange_residual=exchange, iterations=x.it, converged=converged,
                        clamped=x.clamped, message=msg,
                        solve_time=time.perf_counter() - t0)


__all__ = ["solve_pair", "PairSolution", "slit_emission"]
