"""Hydrodynamic profiles of one vibrated column (paper eqs. equ, Q, bound, const).

With m = 1, number density n(z), pressure p = n T and granular temperature T, the
dilute stationary equations of a column holding ``Nbar`` discs per unit width are

    dp/dz = -g n,   q = -kappa T^(1/2) dT/dz,   dq/dz = -D n^2 T^(3/2),

with ``p(0) = g Nbar``, ``q(0) = Q = n(0) [v_b T(0) + sqrt(2/pi) v_b^2 T(0)^(1/2)]`` at
the sawtooth floor and ``q -> 0`` at the top (T tends to a constant).

**Mass coordinate.** Shooting in z towards infinity is exponentially ill-conditioned
(docs/physics.md, 'The column'). Instead we use the fraction of the column's mass above a height,
``s = p / p(0)`` in (0, 1], which maps the infinite column onto a finite interval and
turns the top condition into an initial condition at s = 0. Writing
``T = T_top e^(2L)`` and ``q = D g Nbar^2 T_top^(1/2) e^L s^2 chi``, the equations become,
in ``u = ln s``,

    dchi/du = 1 - 2 chi - (lambda/2) s^2 chi^2,    dL/du = (lambda/2) s^2 chi,

with ``chi -> 1/2``, ``L -> 0`` as s -> 0 and the single shape parameter
``lambda = D Nbar^2 / kappa = 4 pi r^2 (1 - e) Nbar^2``. This is a regular initial-value
problem: no shooting, no bisection. The floor condition then fixes the scale in closed
form: ``w = T(0)^(1/2)`` solves ``D Nbar chi(0) w^2 - v_b w - c v_b^2 = 0`` with
``c = sqrt(2/pi)`` (or 0 without the second term of Q). Heights follow from
``dz/du = -T/g``; as lambda -> 0 the solution is the constant-temperature one (eq. const).

For large lambda (dense, inelastic columns) T falls by a factor ``e^(2 L(0))`` from the
floor to the top and the upper mass sits in a cold lid so thin that its heights cannot be
told apart in double precision. The profile then reports the mass fraction in that lid
(``lid_mass``) and refuses to evaluate n(z) inside it; the dilute theory has long lost its
meaning there anyway (``max_area_fraction`` says how dense the model gas became).
"""

from dataclasses import dataclass, field
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicHermiteSpline

from reduced.core.system import System
from reduced.core.validation import array, flag, instance, positive

from . import registry

SQRT_2_OVER_PI = math.sqrt(2.0 / math.pi)

_RTOL = 1e-11
_ATOL = 1e-13
_MAX_2L = 690.0        # exp(2 L) must stay below the float64 overflow threshold (e^709.8)
_MAX_LAMBDA = 1e6      # 2 L(0) ~ 1.4 sqrt(lambda) = 1400 there: refused without integrating
_MAX_LOG_T = 450.0     # T^(3/2) of the dissipation and T/g must stay below e^709.8
_LID_REL = 1e-9        # node spacing below this (relative to z) is not resolvable
_BALANCE_TOL = 1e-7    # accepted relative residual of the mass and energy balances
_DENSE = 0.5           # area fraction beyond which the message flags a dense column
_S_START = 1e-6        # the ODE starts at s = _S_START / sqrt(lambda), where the series is exact
_NODE_DL = 0.004       # interpolation nodes: L changes by at most this between two ...
_NODE_DU = 0.04        # ... and u = ln s by at most this


class ProfileError(ValueError):
    """The column equations could not be solved accurately for these parameters."""


def _rhs(u, y, lam):
    # y = (chi, L, xi) with xi = e^(-2L) int_-inf^u (e^(2L) - 1) du': the height integral,
    # scaled so that it stays O(1) while T spans hundreds of decades.
    chi, L, xi = y
    a = lam * math.exp(2.0 * u) * chi
    return [1.0 - 2.0 * chi - 0.5 * a * chi, 0.5 * a, -math.expm1(-2.0 * L) - a * xi]


def _series_start(lam, s0):
    """(chi, L, xi) at s = s0 from the small-s series (error O((lam s0^2)^3))."""
    a = lam * s0 * s0
    chi = 0.5 - a / 32.0 + a * a / 768.0
    L = a / 8.0 - a * a / 256.0
    xi = a / 8.0 - a * a / 128.0
    return [chi, L, xi]


@dataclass(frozen=True)
class Profile:
    """Stationary density and temperature of one column (solution of eqs. equ-bound).

    Callables take heights ``z >= 0`` (scalar or array, same units as ``g`` and ``T``)
    and return arrays of the same shape: ``n(z)`` discs per unit area (so that
    ``int_0^inf n dz = nbar``), ``T(z)``, ``p(z) = n T`` and the heat flux ``q(z)``.
    Above ``z_range[1]`` the column is isothermal at ``T_top`` to relative accuracy
    1e-12 and the callables use that exact tail.

    Attributes
    ----------
    nbar, T0, T_top, n0, Q : float
        Discs per unit width, floor and asymptotic temperature, floor density, energy
        input per unit width and time (paper eq. Q).
    lam : float
        Shape parameter ``4 pi r^2 (1-e) Nbar^2``.
    z_range : (float, float)
        Heights covered by the computed (non-asymptotic) solution.
    lid_mass : float
        Fraction of the mass above the highest resolvable height (0 normally).
    max_area_fraction : float
        ``pi r^2 max n``: the dilute theory needs it well below 1.
    success, message : bool, str
    mass_residual, energy_residual : float
        Relative residuals of ``int n dz = Nbar`` and ``int D n^2 T^(3/2) dz = Q``, both
        evaluated by quadrature in z of the callables' representation.
    nfev : int
        Right-hand-side evaluations of the ODE solver.
    """

    system: System
    nbar: float
    q_second_term: bool
    lam: float
    T0: float
    T_top: float
    n0: float
    Q: float
    z_range: tuple
    lid_mass: float
    max_area_fraction: float
    success: bool
    message: str
    mass_residual: float
    energy_residual: float
    nfev: int
    _spline: CubicHermiteSpline = field(repr=False, compare=False)  # z -> (u, L, chi)
    _top: tuple = field(repr=False, compare=False)                  # (u, L, chi) at z_top

    # -- representation --------------------------------------------------------------
    def _state(self, z):
        z = array("z", z, lo=0.0, ndim_max=8)
        z_top = self.z_range[1]
        if self.lid_mass > 0.0 and np.any(z > z_top):
            raise ValueError(
                f"z must be <= {z_top!r} for this profile: above it lies a cold lid holding "
                f"{self.lid_mass:.3g} of the mass, thinner than double precision resolves "
                f"(lambda = {self.lam:.3g}); see reduced.theory.profile")
        flat = z.ravel()
        u = np.empty_like(flat)
        L = np.empty_like(flat)
        chi = np.empty_like(flat)
        inside = flat <= z_top
        if np.any(inside):
            v = self._spline(flat[inside])
            u[inside], L[inside], chi[inside] = v[:, 0], v[:, 1], v[:, 2]
        out = ~inside
        if np.any(out):
            u_top, L_top, chi_top = self._top
            u[out] = u_top - self.system.g * (flat[out] - z_top) / (self.T_top * math.exp(2.0 * L_top))
            L[out], chi[out] = L_top, chi_top
        return z.shape, u, L, chi

    def _T_from_L(self, L):
        return self.T_top * np.exp(2.0 * L)

    def T(self, z):
        """Granular temperature ``T = <v^2>/2`` at heights ``z``."""
        shape, _, L, _ = self._state(z)
        return self._T_from_L(L).reshape(shape)

    def p(self, z):
        """Pressure ``p = n T = g x (mass per unit width above z)``."""
        shape, u, _, _ = self._state(z)
        return (self.system.g * self.nbar * np.exp(u)).reshape(shape)

    def n(self, z):
        """Number density (discs per unit area) at heights ``z``."""
        shape, u, L, _ = self._state(z)
        return np.exp(math.log(self.system.g * self.nbar / self.T_top) + u - 2.0 * L).reshape(shape)

    def log_n(self, z):
        """``ln n(z)``, finite far above the point where n itself underflows."""
        shape, u, L, _ = self._state(z)
        return (math.log(self.system.g * self.nbar / self.T_top) + u - 2.0 * L).reshape(shape)

    def q(self, z):
        """Upward heat flux ``q = -kappa T^(1/2) dT/dz``."""
        shape, u, L, chi = self._state(z)
        s = self.system
        scale = s.D * s.g * self.nbar**2 * math.sqrt(self.T_top)
        return (scale * np.exp(L + 2.0 * u) * chi).reshape(shape)


def _column_solution(lam):
    """Integrate the scaled column equations for shape parameter ``lam``."""
    s0 = min(_S_START, _S_START / math.sqrt(lam)) if lam > 0 else _S_START
    u0 = math.log(s0)
    sol = solve_ivp(_rhs, (u0, 0.0), _series_start(lam, s0), method="DOP853", args=(lam,),
                    rtol=_RTOL, atol=_ATOL, dense_output=True)
    if not sol.success:  # pragma: no cover - DOP853 on this smooth system
        raise ProfileError(f"column integration failed for lambda = {lam:.6g}: {sol.message}")
    if sol.y[1, -1] * 2.0 > _MAX_2L:
        raise ProfileError(
            f"lambda = {lam:.6g} makes T(0)/T_top = exp({2 * sol.y[1, -1]:.4g}), beyond double "
            "precision: the column is far too dense and inelastic for the dilute theory "
            "(lower nbar or raise e)")
    return sol


def _nodes(sol):
    """Dense-output nodes fine enough for cubic Hermite interpolation in z."""
    t = sol.t
    L = sol.y[1]
    pieces = [t[:1]]
    for a, b, la, lb in zip(t[:-1], t[1:], L[:-1], L[1:]):
        k = int(math.ceil(max(abs(lb - la) / _NODE_DL, (b - a) / _NODE_DU, 1.0)))
        pieces.append(np.linspace(a, b, k + 1)[1:])
    u = np.concatenate(pieces)
    return u, sol.sol(u)


def _gauss_integral(spline, z_lo, z_hi, f):
    """Integrate ``f(state)`` over [z_lo, z_hi] node by node with 5-point Gauss-Legendre."""
    x, w = np.polynomial.legendre.leggauss(5)
    nodes = spline.x
    a, b = nodes[:-1], nodes[1:]
    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    zz = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    vals = f(spline(zz)).reshape(a.size, x.size)
    return float(np.sum(vals @ w * half))


def _check_resolvable(system, nbar, lam):
    """Refuse, before any work, a column whose numbers leave double precision: a shape
    parameter so large that T(0)/T_top overflows (2 L(0) ~ 1.4 sqrt(lambda), beyond
    _MAX_2L from lambda ~ 2.4e5; above _MAX_LAMBDA the integration would also take
    unbounded time), or a floor temperature so high that T^(3/2) or the heights T/g
    overflow (a very dilute column: T(0) ~ (v_b / (D nbar chi))^2, chi <= 1/2)."""
    if not lam <= _MAX_LAMBDA:
        raise ProfileError(
            f"lambda = 4 pi r^2 (1-e) nbar^2 = {lam:.6g} (nbar = {nbar!r}) makes T(0)/T_top = "
            f"exp(~{1.4 * math.sqrt(lam):.4g}), beyond double precision: the column is far too dense and inelastic for the dilute theory "
            "(lower nbar or raise e)")
    log_T0 = 2.0 * (math.log(system.v_b) - math.log(system.D) - math.log(nbar) - math.log(0.5))
    if log_T0 > _MAX_LOG_T or log_T0 - math.log(system.g) > _MAX_LOG_T:
        raise ProfileError(
            f"nbar = {nbar!r} makes the floor temperature T(0) >= exp({log_T0:.4g}) (T ~ (v_b / (D nbar))^2, "
            f"scale height T/g), beyond what double precision resolves in T^(3/2) and in z: the column is "
            "too dilute (raise nbar)")


def _floor_scales(system, nbar, chi1, L1, q_second_term):
    """The floor condition (eq. bound) in closed form for w = sqrt(T(0)):
    ``D nbar chi(0) w^2 - v_b w - c v_b^2 = 0``. Returns (T0, T_top, n0, Q)."""
    v_b = system.v_b
    a = system.D * nbar * chi1
    c = SQRT_2_OVER_PI * v_b**2 if q_second_term else 0.0
    w = (v_b + math.sqrt(v_b * v_b + 4.0 * a * c)) / (2.0 * a)
    T0 = w * w
    T_top = T0 * math.exp(-2.0 * L1)
    n0 = system.g * nbar / T0
    Q = n0 * (v_b * T0 + c * w)
    return T0, T_top, n0, Q


def _representation(sol, lam, g, T0, T_top, xi1):
    """The solution as a cubic Hermite spline of (u, L, chi) against z, up to the
    highest height double precision separates from its neighbours.

    Returns (spline, top, lid_mass, log_n_peak): ``top`` = (u, L, chi) at the highest
    kept height, ``lid_mass`` the fraction of the mass above it (0 when resolved to the
    top), ``log_n_peak`` the largest ``u - 2 L`` (ln n up to a constant) on the nodes."""
    u, (chi, L, xi) = _nodes(sol)
    # z = (1/g) int_u^0 T du' (dz/du = -T/g), from the scaled integral xi.
    z = (T0 * xi1 - T_top * np.exp(2.0 * L) * xi - T_top * u) / g
    z[-1] = 0.0
    # Heights must be strictly increasing in double precision; a lid that is thinner
    # than that cannot be represented as a function of z.
    z_rev, u_rev, L_rev, chi_rev = z[::-1], u[::-1], L[::-1], chi[::-1]
    spacing_ok = np.diff(z_rev) > _LID_REL * z_rev[1:]
    n_keep = z_rev.size if spacing_ok.all() else int(np.argmin(spacing_ok)) + 1
    keep = np.arange(n_keep)
    z_k, u_k, L_k, chi_k = z_rev[keep], u_rev[keep], L_rev[keep], chi_rev[keep]
    T_k = T_top * np.exp(2.0 * L_k)
    dudz = -g / T_k
    s2 = np.exp(2.0 * u_k)
    y = np.column_stack([u_k, L_k, chi_k])
    dy = np.column_stack([dudz, 0.5 * lam * s2 * chi_k * dudz,
                          (1.0 - 2.0 * chi_k - 0.5 * lam * s2 * chi_k**2) * dudz])
    spline = CubicHermiteSpline(z_k, y, dy, extrapolate=False)
    resolved_to_top = keep[-1] == z_rev.size - 1
    lid_mass = 0.0 if resolved_to_top else float(math.exp(u_k[-1]))
    top = (float(u_k[-1]), float(L_k[-1]), float(chi_k[-1]))
    return spline, top, lid_mass, float(np.max(u_k - 2.0 * L_k))


def _balances(system, nbar, spline, top, lid_mass, T_top, Q):
    """Relative residuals of the mass and energy balances, ``int n dz = Nbar`` and
    ``int D n^2 T^(3/2) dz = Q``, by quadrature in z of the representation (independent
    of the u-ODE), with the isothermal tail or the lid added in closed form."""
    g, D = system.g, system.D
    z_top = float(spline.x[-1])
    ln_n0 = math.log(g * nbar / T_top)
    mass = _gauss_integral(spline, 0.0, z_top, lambda v: np.exp(ln_n0 + v[:, 0] - 2.0 * v[:, 1]))
    n_top = math.exp(ln_n0 + top[0] - 2.0 * top[1])
    T_end = T_top * math.exp(2.0 * top[1])
    mass += n_top * T_end / g if lid_mass == 0.0 else lid_mass * nbar

    def dissipation(v):
        return D * np.exp(2.0 * (ln_n0 + v[:, 0] - 2.0 * v[:, 1])) * (T_top * np.exp(2.0 * v[:, 1])) ** 1.5

    loss = _gauss_integral(spline, 0.0, z_top, dissipation)
    if lid_mass == 0.0:
        loss += D * n_top**2 * T_end**1.5 * T_end / (2.0 * g)
    else:  # heat still carried into the lid is dissipated there
        loss += D * g * nbar**2 * math.sqrt(T_top) * math.exp(top[1] + 2.0 * top[0]) * top[2]
    return abs(mass - nbar) / nbar, abs(loss - Q) / Q


def solve_profile(system, nbar, *, theory="full", q_second_term=True, check=True):
    """Solve the hydrodynamic equations of one column (paper eqs. equ, Q, bound).

    Parameters
    ----------
    system : System
    nbar : float
        Discs per unit width of this column (> 0).
    theory : str
        ``"full"`` (these equations) or another name of ``reduced.theory.registry.THEORIES``
        (``"simplified"``: eq. const; ``"granular"``: ``reduced.theory.granular``, an isolated
        column), whose profile is returned instead.
    q_second_term : bool
        Keep the second term ``sqrt(2/pi) v_b^2 T(0)^(1/2)`` of the energy input Q.
    check : bool
        Raise :class:`ProfileError` if the mass or energy balance fails by more than
        1e-7 (relative). With ``check=False`` such a profile is returned with
        ``success=False``.

    Returns
    -------
    Profile

    Raises
    ------
    ValueError
        For an invalid argument, or ``e = 1`` (no stationary state without dissipation).
    ProfileError
        If the column is beyond double precision (so dense and inelastic that T(0)/T_top
        overflows, or so dilute that T(0) does), or fails its balance checks.
    """
    instance("system", system, System)
    nbar = positive("nbar", nbar)
    q_second_term = flag("q_second_term", q_second_term)
    check = flag("check", check)
    if theory != "full":
        return registry.get(theory).profile(system, nbar, q_second_term=q_second_term)
    system.require_dissipation()
    lam = system.column_parameter(nbar)
    _check_resolvable(system, nbar, lam)
    sol = _column_solution(lam)
    chi1, L1, xi1 = sol.y[:, -1]
    T0, T_top, n0, Q = _floor_scales(system, nbar, chi1, L1, q_second_term)
    spline, top, lid_mass, log_n_peak = _representation(sol, lam, system.g, T0, T_top, xi1)
    z_top = float(spline.x[-1])
    mass_res, energy_res = _balances(system, nbar, spline, top, lid_mass, T_top, Q)
    n_max = math.exp(math.log(system.g * nbar / T_top) + log_n_peak)
    area = math.pi * system.r**2 * n_max

    ok = mass_res < _BALANCE_TOL and energy_res < _BALANCE_TOL and np.isfinite([T0, T_top, n0]).all()
    msg = "converged" if ok else (f"balance residuals too large: mass {mass_res:.2e}, "
                                  f"energy {energy_res:.2e}")
    if lid_mass > 0:
        msg += f"; cold lid with {lid_mass:.3g} of the mass above z = {z_top:.6g} not resolved in z"
    if area > _DENSE:
        msg += f"; dense: area fraction up to {area:.3g}, outside the dilute theory"
    prof = Profile(system=system, nbar=nbar, q_second_term=q_second_term, lam=lam, T0=T0,
                   T_top=T_top, n0=n0, Q=Q, z_range=(0.0, z_top), lid_mass=lid_mass,
                   max_area_fraction=area, success=bool(ok), message=msg,
                   mass_residual=mass_res, energy_residual=energy_res, nfev=int(sol.nfev),
                   _spline=spline, _top=top)
    if check and not ok:
        raise ProfileError(f"profile for nbar = {nbar!r}, lambda = {lam:.6g}: {msg}")
    return prof


@dataclass(frozen=True)
class ConstantTemperatureProfile:
    """The constant-temperature column of paper eq. (const), the e -> 1 limit:
    ``n(z) = g Nbar / T_inf exp(-g z / T_inf)``, ``T_inf = (2 v_b / (D Nbar))^2``
    (first term of Q only). ``q(z) = Q exp(-2 g z / T_inf)`` is the heat flux that the
    dissipation above z consumes. Same interface as :class:`Profile`."""

    system: System
    nbar: float

    def __post_init__(self):
        instance("system", self.system, System)
        object.__setattr__(self, "nbar", positive("nbar", self.nbar))
        self.system.require_dissipation()
        n0 = self.n0  # g Nbar / T_inf: refused where it under- or overflows
        if not (n0 > 0.0 and math.isfinite(n0) and math.isfinite(self.Q)):
            kind = "dilute, too hot" if n0 == 0.0 else "dense, too cold"
            raise ProfileError(f"nbar = {self.nbar!r} makes n(0) = {n0!r} and Q = {self.Q!r}: beyond double "
                               f"precision (a column this {kind} to represent)")

    @property
    def T0(self):
        return self.system.T_inf(self.nbar)

    T_top = T0

    @property
    def n0(self):
        return self.system.g * self.nbar / self.T0

    @property
    def Q(self):
        return self.n0 * self.system.v_b * self.T0

    z_range = (0.0, math.inf)
    lid_mass = 0.0
    success = True
    message = "closed form (paper eq. const)"

    def _z(self, z):
        return array("z", z, lo=0.0, ndim_max=8)

    def log_n(self, z):
        return math.log(self.n0) - self.system.g * self._z(z) / self.T0

    def n(self, z):
        return np.exp(self.log_n(z))

    def T(self, z):
        return np.full(np.shape(self._z(z)), self.T0)

    def p(self, z):
        return self.n(z) * self.T0

    def q(self, z):
        return self.Q * np.exp(-2.0 * self.system.g * self._z(z) / self.T0)


def constant_temperature_profile(system, nbar):
    """Paper eq. (const): the isothermal column, exact as e -> 1."""
    return ConstantTemperatureProfile(system, nbar)


def _full(system, nbar_side, *, q_second_term=True):
    return solve_profile(system, nbar_side, q_second_term=q_second_term)


def _simplified(system, nbar_side, *, q_second_term=True):
    return constant_temperature_profile(system, nbar_side)  # first term of Q only (eq. const)


registry.register(registry.Theory("full", _full, "hydrodynamic column, paper eqs. (equ), (Q), (bound)"))
registry.register(registry.Theory("simplified", _simplified,
                                  "constant-temperature column, paper eq. (const); mu of eq. (mu)"))

__all__ = ["Profile", "ProfileError", "solve_profile", "ConstantTemperatureProfile",
           "constant_temperature_profile"]
