"""One vibrated column of inelastic hard discs in granular Navier-Stokes hydrodynamics.

Equations (m = 1, T = <v^2>/2, phi = pi r^2 n; coefficients in ``transport.py``):

    p = n T p*(phi)                        Enskog pressure, Henderson's chi (eos.py)
    dp/dz = -g n                           momentum balance
    q = -kappa dT/dz - mu dn/dz            heat flux at Navier-Stokes order
    dq/dz = -n T zeta + sigma(z)           energy balance; sigma: energy put in by a slit

**Floor.** The sawtooth floor returns a disc with ``v_z' = 2 v_b - v_z``: it gives the
disc the impulse ``2 (v_b - v_z)`` and the energy ``2 v_b (v_b - v_z)``, i.e. v_b times
the impulse. In a stationary state the floor's impulse per unit time is the weight, so its
power per unit width is exactly

    Q = v_b g nbar                          (floor="impulse", default)

whatever the velocity distribution of the discs hitting it (the disc simulation's ledger
confirms it to 1e-3). The paper's eq. (Q) evaluates the same power for a Maxwellian at
T(0) and gets ``n(0) [v_b T(0) + sqrt(2/pi) v_b^2 T(0)^(1/2)]`` (floor="maxwellian"): the
second term over-counts, because a Maxwellian at the floor does not carry the weight
(its momentum flux misses the ``2 v_b j`` of the reflected discs). The impulse form is
the one consistent with ``p(0) = g nbar``; the non-Maxwellian floor distribution the paper
names as its weakest point then only matters through the Knudsen layer it leaves in n and
T near the floor, which Navier-Stokes hydrodynamics does not describe (measured in
``tests/theory/granular/test_column.py`` and the report).

**Top.** q -> 0 as the mass above vanishes (J. J. Brey and M. J. Ruiz-Montero, EPL 66, 805
(2004): the hydrodynamic heat flux vanishes at infinite height). With mu > 0 this no longer
means dT/dz -> 0: the dilute gas at the top has ``q = kappa0 [mu* g + (kappa* - mu*) T d ln T
/ d(ln s)]`` per the equations above, so q -> 0 forces ``T ~ A s^(-beta)``,
``beta = mu*/(kappa* - mu*)``: T grows linearly, ``dT/dz -> g beta``, and goes through a
minimum below (beta = 0.084 at e = 0.95). This is the solution the column is integrated
along from its top (``top="infinity"``, the default). Real columns are collisionless above
their exobase, where the mean free path exceeds the scale height (mass above
``1/(2 sqrt(2) r)`` per unit width, :func:`exobase_mass`); a collisionless gas filtered by
gravity stays isothermal, and ``top="exobase"`` models that lid: isothermal above the
exobase (dissipating what its collisions take), Navier-Stokes below.

**Validity.** Navier-Stokes hydrodynamics needs the mean free path small against the
scale height. At the floor this Knudsen number is about ``1 / (2 sqrt(2) r nbar)``
(0.18 for the paper's Nbar = 200, 0.7 at Nbar = 50), whatever T is; the discs' floor layer
(depleted, with ``<v_z^2> > <v_x^2>``) and the rarefied top are finite-Knudsen effects that
this theory does not contain. ``tests/theory/granular/test_column.py`` measures them: the
residual against the discs shrinks in proportion to the Knudsen number.

**Numerics.** In the mass coordinate ``u = ln s``, ``s = p / p(0)`` (the fraction of the
mass above), the infinite column maps onto u in (-inf, 0] and the top condition becomes an
initial condition (same idea as ``reduced.theory.profile``): the scaled state
``(ln n, X = q / (g nbar^2 s^2 T^(1/2)), height integral)`` is integrated from the dilute top
series at s = s0 down to the floor by a numba Dormand-Prince 5(4) kernel (``_column.py``).
Without the Enskog density dependence the solution's shape is independent of the
temperature scale A (exactly as in the paper's theory); the density terms break that
scaling weakly, and the floor condition ``q(0) = Q`` fixes ln A by a secant iteration that
starts from the exact dilute step: a one-parameter root in a monotone, well-conditioned
function, integrated in the stable direction (no shooting towards the top).

Heights are disc-CENTRE heights, as in ``particles.Simulation`` and for the slit height h:
the floor acts at ``z_floor = r`` (pass ``z_floor=0`` for the paper's convention). With
``walls=True`` (a compartment of width W between hard walls) centres are confined to a width
``W - 2 r``, so the local density is ``nbar W/(W - 2 r)`` per unit of that width; the
profile's ``n`` is that local density of centres (the one effusion sees).
"""

from dataclasses import dataclass, field
import math
import time

import numpy as np
from scipy.interpolate import CubicHermiteSpline, PPoly
from scipy.optimize import brentq

from reduced.core.system import System
from reduced.core.validation import array, choice, flag, instance, positive, real
from reduced.theory.profile import ProfileError

from . import _column as K
from .eos import MAX_AREA_FRACTION, pstar
from .transport import D, kappa_star, mu_star, zeta_star

COEFFICIENTS = {"granular": K.MODE_GRANULAR, "dilute": K.MODE_DILUTE, "paper": K.MODE_PAPER}
FLOORS = ("impulse", "maxwellian")
TOPS = ("exobase", "infinity")
E_MIN = 0.5  # below, the first Sonine coefficients are known to fail (the Sonine series of
             # the heat flux coefficients diverges from simulation at strong dissipation)
SQRT_2_OVER_PI = math.sqrt(2.0 / math.pi)
_RTOL = 1e-11
_H_OUT = 0.02          # largest u-step of the stored nodes (cubic Hermite error ~1e-10)
_MAX_NODES = 200000
_BALANCE_TOL = 1e-6


class GranularProfileError(ProfileError):
    """The granular column could not be solved, or lies outside the theory's validity."""


def exobase_mass(system):
    """Discs per unit width above the exobase of a dilute column, ``1 / (2 sqrt(2) r)``:
    where the mean free path ``1 / (2 sqrt(2) r n)`` equals the scale height ``T/g`` of a
    barometric layer, whose mass above is ``n T / g``.

    Parameters
    ----------
    system : System

    Returns
    -------
    float
    """
    instance("system", system, System, "a reduced.System")
    return 1.0 / (2.0 * math.sqrt(2.0) * system.r)


def _prm(system, nbar_local, mode, u_a=0.0, u_b=0.0, E=0.0, u_e=-math.inf):
    prm = np.zeros(K.N_PRM)
    prm[[K.ALPHA, K.R, K.G, K.NBAR, K.MODE, K.U_A, K.U_B, K.E_SRC, K.U_E]] = (
        system.e, system.r, system.g, nbar_local, mode, u_a, u_b, E, max(u_e, -1e300))
    return prm


def _top_coefficients(system, mode):
    """(kappa*, mu*, zeta*) of the dilute top."""
    if mode == K.MODE_PAPER:
        return 1.0, 0.0, 1.0 - system.e
    return kappa_star(0.0, system.e, D), mu_star(0.0, system.e, D), zeta_star(0.0, system.e, D)


@dataclass(frozen=True)
class _Run:
    theta: float
    y: np.ndarray
    nfev: int
    q0: float
    Q: float
    n0: float
    T0: float


class _Column:
    """Everything fixed for one column solve: parameters, top series, floor law."""

    def __init__(self, system, nbar_local, mode, floor, top, u_a=0.0, u_b=0.0, E=0.0):
        self.system, self.nbar, self.mode, self.floor = system, nbar_local, mode, floor
        self.E = E
        u_e = math.log(min(1.0, exobase_mass(system) / nbar_local)) if top == "exobase" else -math.inf
        self.u_e = u_e
        self.prm = _prm(system, nbar_local, mode, u_a, u_b, E, u_e)
        ks, ms, zs = _top_coefficients(system, mode)
        # NS to infinity: T ~ A s^-beta at the top; an isothermal lid: beta = 0
        self.beta = ms / (ks - ms) if top == "infinity" else 0.0
        self.X_top = 4.0 * system.r * math.sqrt(math.pi) * zs / (2.0 - 0.5 * self.beta)
        lam = system.r * math.sqrt(math.pi) * nbar_local**2 * self.X_top
        self.s0 = min(1e-6, 1e-6 / math.sqrt(lam)) if lam > 0 else 1e-6
        self.u0 = math.log(self.s0)
        breaks = [self.u0, 0.0]
        if E != 0.0:
            if not self.u0 < u_a < u_b <= 0.0:
                raise GranularProfileError(f"slit strip [{u_a:.6g}, {u_b:.6g}] in ln(mass above) "
                                           f"lies outside the column")
            breaks = [self.u0, u_a, u_b, 0.0]
        if self.u0 < u_e < 0.0:
            breaks.append(u_e)
        self.breaks = np.array(sorted(set(breaks)))
        self.scale = np.array([1.0, abs(self.X_top), 1.0])

    def y0(self, theta):
        s = self.system
        # T = A s^-beta at the top, n = g nbar s / (T p*) with p* = 1 to O(phi ~ 1e-9)
        ln_n = math.log(s.g * self.nbar) + self.u0 - theta + self.beta * self.u0
        return np.array([ln_n, self.X_top, 0.0])

    def run(self, theta, store=False):
        if store:
            U = np.empty(_MAX_NODES)
            Y = np.empty((_MAX_NODES, 3))
            DY = np.empty((_MAX_NODES, 3))
            h_max = _H_OUT
        else:
            U = np.empty(1)
            Y = np.empty((1, 3))
            DY = np.empty((1, 3))
            h_max = 1.0
        scale = self.scale.copy()
        scale[2] = math.exp(theta) / self.system.g
        status, m, nfev, y = K.integrate(self.breaks, self.y0(theta), self.prm, _RTOL, scale,
                                         h_max, store, U, Y, DY, _MAX_NODES)
        if status != 0:
            raise GranularProfileError(
                {1: "too many steps", 2: "the state left double precision",
                 3: "too many nodes"}[status]
                + f" integrating the column (nbar = {self.nbar:.6g}, e = {self.system.e}): "
                "the column is too dense or too inelastic for the granular theory")
        s = self.system
        n0 = math.exp(y[0])
        ps0 = self.pstar(np.array([n0]))[0]
        T0 = s.g * self.nbar / (n0 * ps0)
        q0 = y[1] * s.g * self.nbar**2 * math.sqrt(T0)
        if self.floor == "impulse":
            Q = s.v_b * s.g * self.nbar
        else:  # paper eq. (Q) with the floor's own n(0), T(0)
            Q = n0 * (s.v_b * T0 + SQRT_2_OVER_PI * s.v_b**2 * math.sqrt(T0))
        run = _Run(theta, y, nfev, q0, Q, n0, T0)
        return (run, (U[:m], Y[:m], DY[:m])) if store else run

    def pstar(self, n):
        if self.mode != K.MODE_GRANULAR:
            return np.ones_like(n)
        return pstar(math.pi * self.system.r**2 * n, self.system.e)

    def solve(self, theta_guess=None):
        """ln A such that q(floor) = Q.

        ``f(ln A) = ln(q(floor) / Q)`` increases monotonically with the temperature scale
        (a hotter column dissipates more; in the dilute limit ``f = ln A / 2 + const``
        exactly). The dilute step ``-2 f`` brackets the root in one or two tries, then
        Brent's method finishes it."""
        s = self.system
        if theta_guess is None:
            theta_guess = math.log(s.T_inf(self.nbar))
        count = [0, 0]
        best = {}

        def f(theta):
            r = self.run(theta)
            count[0] += 1
            count[1] += r.nfev
            val = math.log(r.q0 / r.Q) if r.q0 > 0 else -math.inf
            best[theta] = (abs(val), r)
            return val

        a = theta_guess
        fa = f(a)
        if fa == 0.0:
            return best[a][1], count[0], count[1]
        step = -2.0 * fa if math.isfinite(fa) else 1.0
        step = math.copysign(max(min(abs(step) * 1.05, 5.0), 1e-6), step)
        b, fb = a, fa
        for _ in range(60):
            b = a + step
            if abs(b) > 700.0:
                break
            fb = f(b)
            if fb == 0.0 or (math.isfinite(fb) and math.isfinite(fa) and (fa < 0) != (fb < 0)) \
                    or (not math.isfinite(fa) and fb > 0):
                break
            a, fa = b, fb
            step *= 2.0
        else:
            b = math.inf
        if not (math.isfinite(b) and abs(b) <= 700.0) or (fb != 0.0 and (fa < 0) == (fb < 0)):
            raise GranularProfileError(
                f"no floor temperature makes the column carry Q (nbar = {self.nbar:.6g}"
                + (f", slit energy {self.E:.4g} per unit width against Q" if self.E else "")
                + "): the slit's energy sink exceeds the floor power, or the column is beyond "
                "double precision")
        if fb == 0.0:
            return best[b][1], count[0], count[1]
        lo, hi = (a, b) if a < b else (b, a)
        root = brentq(lambda t: max(f(t), -1e300), lo, hi, xtol=1e-14, rtol=1e-15, maxiter=200)
        run = best.get(root, (None, None))[1] or self.run(root)
        return run, count[0], count[1]


@dataclass(frozen=True)
class GranularProfile:
    """Stationary column of the granular theory; the interface of
    :class:`reduced.theory.profile.Profile` (callables of the disc-centre height z, z >= z_floor).

    ``n(z)`` is the local density of disc centres (per unit area they can reach; with
    ``walls`` its integral is ``nbar_local = nbar W / (W - 2r)``), ``T(z)`` the granular
    temperature, ``p(z)`` the pressure ``g x (mass per unit width above z)``, ``q(z)`` the
    upward heat flux, ``log_n`` = ln n, ``phi(z) = pi r^2 n``. Above ``z_range[1]`` the
    exact dilute top tail ``T = A s^-beta`` is used.

    Attributes
    ----------
    nbar : float
        Discs per unit width of the compartment (as given).
    nbar_local : float
        Discs per unit of the width reachable by centres (the column's mass).
    T0, n0 : float
        Temperature and density at the floor (z = z_floor).
    T_top : float
        Temperature at ``z_range[1]`` (it keeps growing above: ``dT/dz -> g beta``).
    T_min, z_min : float
        Temperature minimum and its height (``z_min = z_range[1]`` if T has none below).
    A, beta : float
        Top asymptote ``T ~ A s^-beta`` (beta = mu*/(kappa* - mu*) of the dilute gas).
    Q : float
        Floor power per unit width (``v_b g nbar_local`` for ``floor="impulse"``).
    E_slit : float
        Energy put in per unit width and time by the slit strip (0 for an isolated column).
    max_area_fraction, knudsen_floor : float
        ``pi r^2 max n``; mean free path at the floor over the scale height T(0)/g.
    dissipated : float
        Energy lost in collisions per unit width and time (quadrature of ``dissipation``).
    success, message, mass_residual, energy_residual, nfev, runs, solve_time
        Balances are ``int n dz`` against nbar_local and ``int n T zeta dz`` against
        ``Q + E_slit``, by quadrature in z of the callables' representation.
    """

    system: System
    nbar: float
    nbar_local: float
    coefficients: str
    floor: str
    z_floor: float
    walls: bool
    T0: float
    n0: float
    T_top: float
    T_min: float
    z_min: float
    A: float
    beta: float
    Q: float
    E_slit: float
    z_range: tuple
    max_area_fraction: float
    knudsen_floor: float
    success: bool
    message: str
    mass_residual: float
    energy_residual: float
    nfev: int
    runs: int
    solve_time: float
    lid_mass: float = 0.0
    dissipated: float = 0.0
    top: str = "exobase"
    z_exobase: float = math.inf
    _spline: PPoly = field(default=None, repr=False, compare=False)
    _top: tuple = field(default=None, repr=False, compare=False)

    # -- representation ----------------------------------------------------------------
    @property
    def lam(self):
        """The paper's shape parameter ``4 pi r^2 (1 - e) nbar_local^2``."""
        return self.system.column_parameter(self.nbar_local)

    @property
    def q_second_term(self):
        """True for the paper's floor law (eq. Q with its second term)."""
        return self.floor == "maxwellian"

    def _state(self, z):
        z = array("z", z, ndim_max=8)
        if z.size and z.min() < self.z_floor:
            raise ValueError(f"z must be >= z_floor = {self.z_floor:g} (disc-centre heights of the column start at "
                             f"the floor), got {float(z.min())!r}")
        flat = z.ravel()
        u = np.empty_like(flat)
        ln_n = np.empty_like(flat)
        X = np.empty_like(flat)
        z_top = self.z_range[1]
        inside = flat <= z_top
        if np.any(inside):
            v = self._spline(flat[inside])
            u[inside], ln_n[inside], X[inside] = v[:, 0], v[:, 1], v[:, 2]
        out = ~inside
        if np.any(out):
            u_top, ln_n_top, X_top = self._top
            g = self.system.g
            if self.beta > 0:
                w = np.exp(-self.beta * u_top) + g * self.beta * (flat[out] - z_top) / self.A
                u[out] = -np.log(w) / self.beta
            else:
                u[out] = u_top - g * (flat[out] - z_top) / self.A
            ln_n[out] = ln_n_top + (1.0 + self.beta) * (u[out] - u_top)
            X[out] = X_top
        return z.shape, u, ln_n, X

    def _T(self, u, ln_n):
        # in logs: far up n underflows long before T does
        ps = self.pstar(np.exp(ln_n))
        return np.exp(math.log(self.system.g * self.nbar_local) + u - ln_n) / ps

    def pstar(self, n):
        if self.coefficients != "granular":
            return np.ones_like(n)
        return pstar(math.pi * self.system.r**2 * n, self.system.e)

    def n(self, z):
        """Density of disc centres at heights z."""
        shape, _, ln_n, _ = self._state(z)
        return np.exp(ln_n).reshape(shape)

    def log_n(self, z):
        """ln n(z)."""
        shape, _, ln_n, _ = self._state(z)
        return ln_n.reshape(shape)

    def phi(self, z):
        """Area fraction ``pi r^2 n``."""
        return math.pi * self.system.r**2 * self.n(z)

    def T(self, z):
        """Granular temperature ``<v^2>/2``."""
        shape, u, ln_n, _ = self._state(z)
        return self._T(u, ln_n).reshape(shape)

    def p(self, z):
        """Pressure ``n T p* = g x mass per unit (reachable) width above z``."""
        shape, u, _, _ = self._state(z)
        return (self.system.g * self.nbar_local * np.exp(u)).reshape(shape)

    def q(self, z):
        """Upward heat flux ``-kappa dT/dz - mu dn/dz``."""
        shape, u, ln_n, X = self._state(z)
        T = self._T(u, ln_n)
        return (X * self.system.g * self.nbar_local**2 * np.exp(2.0 * u) * np.sqrt(T)).reshape(shape)

    def mass_above(self, z):
        """Fraction of the column's discs above z (``s = p / p(z_floor)``)."""
        shape, u, _, _ = self._state(z)
        return np.exp(u).reshape(shape)

    def _z_of_u(self, u):
        sp = self._spline
        if u <= self._top[0]:
            return self.z_range[1]
        if u >= 0.0:
            return self.z_floor
        return brentq(lambda z: float(sp(z)[0]) - u, self.z_floor, self.z_range[1], xtol=1e-14)

    def u_of_z(self, z):
        """``ln s`` at height z (the mass coordinate)."""
        shape, u, _, _ = self._state(z)
        return u.reshape(shape)

    def dissipation(self, z):
        """Energy lost in collisions per unit area and time, ``n T zeta``."""
        shape, u, ln_n, _ = self._state(z)
        n = np.exp(ln_n).reshape(shape)
        T = self._T(u, ln_n).reshape(shape)
        r, e = self.system.r, self.system.e
        if self.coefficients == "paper":
            zs = (1.0 - e) * np.ones_like(n)
        else:
            phi = math.pi * r * r * n if self.coefficients == "granular" else 0.0 * n
            zs = zeta_star(phi, e, D)
        with np.errstate(over="ignore", invalid="ignore"):
            out = 4.0 * r * math.sqrt(math.pi) * n * n * T**1.5 * zs
        far = ~np.isfinite(np.ravel(out))  # far up n underflows and T overflows: n^2 T^1.5 in logs
        if not np.any(far):
            return out
        ln_T = math.log(self.system.g * self.nbar_local) + u - ln_n - np.log(self.pstar(np.exp(ln_n)))
        flat = np.array(out, dtype=float).ravel()
        flat[far] = 4.0 * r * math.sqrt(math.pi) * np.ravel(zs)[far] * np.exp(2.0 * ln_n[far] + 1.5 * ln_T[far])
        return flat.reshape(shape) if shape else flat[0]


_LEGGAUSS5 = np.polynomial.legendre.leggauss(5)


def _gauss(spline, z_lo, z_hi, f):
    """``int f(z) dz`` over [z_lo, z_hi] node by node (5-point Gauss-Legendre)."""
    x, w = _LEGGAUSS5
    nodes = spline.x
    nodes = nodes[(nodes > z_lo) & (nodes < z_hi)]
    edges = np.concatenate([[z_lo], nodes, [z_hi]])
    a, b = edges[:-1], edges[1:]
    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    zz = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    return float(np.sum(f(zz).reshape(a.size, x.size) @ w * half))


def check_system(system, coefficients):
    """Refuse what is not a System, e = 1, and e below E_MIN for the granular coefficients."""
    instance("system", system, System)
    system.require_dissipation()
    if coefficients != "paper" and system.e < E_MIN:
        raise ValueError(f"system.e must be >= {E_MIN} for the granular theory, got {system.e}: "
                         "the first Sonine heat-flux coefficients fail at strong dissipation")


def check_options(system, coefficients, floor, top, walls):
    """The column's options, checked against their choices and against ``system``:
    ``(coefficients, floor, top, walls)``."""
    coefficients = choice("coefficients", coefficients, tuple(COEFFICIENTS))
    floor = choice("floor", floor, FLOORS)
    top = choice("top", top, TOPS)
    walls = flag("walls", walls)
    check_system(system, coefficients)
    return coefficients, floor, top, walls


def check_nbar(system, name, nbar):
    """Refuse a column beyond double precision or the theory, naming the parameter."""
    coef = 4.0 * math.pi * system.r**2 * (1.0 - system.e)
    if nbar > math.sqrt(1e4 / coef):
        lam = coef * nbar * nbar if nbar < 1e150 else math.inf
        raise ValueError(
            f"{name} = {nbar:.6g} discs per unit width gives lambda = 4 pi r^2 (1-e) nbar^2 = "
            f"{lam:.3g} > 1e4: the column would be a cold lid far denser than a fluid of discs")
    if nbar < 2.0 * system.v_b / (system.D * 1e3):   # T_inf = (2 v_b / (D nbar))^2 > 1e6
        raise ValueError(f"{name} = {nbar:.6g} discs per unit width is too few: the column would "
                         "be a ballistic gas a million times hotter than v_b^2, whose heights "
                         "double precision cannot resolve at the floor")
    return nbar


def _local_nbar(system, nbar, walls):
    if not walls:
        return nbar
    if system.W <= 2.0 * system.r:
        raise ValueError(f"system.W must exceed 2 r = {2 * system.r} for walls=True")
    return nbar * system.W / (system.W - 2.0 * system.r)


def _build(col, run, nodes, z_floor, nbar, coefficients, floor, walls, runs, nfev, t0, check):
    system = col.system
    U, Y, DY = nodes
    if U.size < 2:
        raise GranularProfileError("the column integration stored no nodes")
    z = z_floor + Y[-1, 2] - Y[:, 2]
    z[-1] = z_floor
    zr, Ur, Yr, DYr = z[::-1], U[::-1], Y[::-1], DY[::-1]
    dzdu = -DYr[:, 2]
    vals = np.column_stack([Ur, Yr[:, 0], Yr[:, 1]])
    der = np.column_stack([1.0 / dzdu, DYr[:, 0] / dzdu, DYr[:, 1] / dzdu])
    # segments between breaks (a break is stored twice, once with each side's slope)
    cuts = np.flatnonzero(np.diff(Ur) == 0.0) + 1
    starts = np.concatenate([[0], cuts])
    ends = np.concatenate([cuts, [Ur.size]])
    xs, cs = [], []
    for a, b in zip(starts, ends):
        za = zr[a:b]
        if za.size < 2 or np.any(np.diff(za) <= 1e-12 * np.maximum(za[1:], 1.0)):
            raise GranularProfileError(
                f"heights of the column (nbar = {nbar:.6g}, e = {system.e}) are not resolvable "
                "in double precision (a cold, dense lid): far outside the granular theory")
        piece = CubicHermiteSpline(za, vals[a:b], der[a:b], extrapolate=False)
        xs.append(piece.x if not xs else piece.x[1:])
        cs.append(piece.c)
    spline = PPoly(np.concatenate(cs, axis=1), np.concatenate(xs), extrapolate=False)
    keep = np.concatenate([[True], np.diff(Ur) != 0.0])
    zr, Ur, Yr = zr[keep], Ur[keep], Yr[keep]
    top = (float(Ur[-1]), float(Yr[-1, 0]), float(Yr[-1, 1]))
    A = math.exp(run.theta)
    nb = col.nbar
    prof = GranularProfile(
        system=system, nbar=nbar, nbar_local=nb, coefficients=coefficients, floor=floor,
        z_floor=z_floor, walls=walls, T0=run.T0, n0=run.n0, T_top=0.0, T_min=0.0, z_min=0.0,
        A=A, beta=col.beta, Q=run.Q, E_slit=col.E, z_range=(z_floor, float(zr[-1])),
        max_area_fraction=0.0, knudsen_floor=0.0, success=True, message="", mass_residual=0.0,
        energy_residual=0.0, nfev=nfev, runs=runs, solve_time=0.0, _spline=spline, _top=top)
    T_nodes = prof._T(Ur, Yr[:, 0])
    k = int(np.argmin(T_nodes))
    n_max = float(np.exp(np.max(Yr[:, 0])))
    area = math.pi * system.r**2 * n_max
    # balances by quadrature in z (independent of the u-integration)
    z_top = float(zr[-1])
    mass = _gauss(spline, z_floor, z_top, prof.n) + math.exp(top[0]) * nb
    q_top = float(prof.q(z_top))  # heat entering the dilute tail is dissipated there
    loss = _gauss(spline, z_floor, z_top, prof.dissipation) + q_top
    mass_res = abs(mass - nb) / nb
    energy_res = abs(loss - run.Q - col.E) / (run.Q + abs(col.E))
    ok = mass_res < _BALANCE_TOL and energy_res < _BALANCE_TOL
    msg = "converged" if ok else (f"balance residuals too large: mass {mass_res:.2e}, "
                                  f"energy {energy_res:.2e}")
    chi0 = (1 - 7 * area / 16) / (1 - area) ** 2 if coefficients == "granular" else 1.0
    mfp = 1.0 / (2.0 * math.sqrt(2.0) * system.r * run.n0 * chi0)
    object.__setattr__(prof, "T_top", float(T_nodes[-1]))
    object.__setattr__(prof, "T_min", float(T_nodes[k]))
    object.__setattr__(prof, "z_min", float(zr[k]))
    object.__setattr__(prof, "max_area_fraction", area)
    object.__setattr__(prof, "knudsen_floor", mfp * system.g / run.T0)
    object.__setattr__(prof, "success", bool(ok))
    object.__setattr__(prof, "message", msg)
    object.__setattr__(prof, "mass_residual", mass_res)
    object.__setattr__(prof, "energy_residual", energy_res)
    object.__setattr__(prof, "dissipated", loss)
    object.__setattr__(prof, "solve_time", time.perf_counter() - t0)
    if coefficients == "granular" and area > MAX_AREA_FRACTION:
        raise GranularProfileError(
            f"the column (nbar = {nbar:.6g}) reaches area fraction {area:.3g} > "
            f"{MAX_AREA_FRACTION} at its floor: beyond the hard-disc fluid the Enskog theory and "
            "Henderson's chi describe (lower nbar)")
    if check and not ok:
        raise GranularProfileError(f"granular profile for nbar = {nbar!r}: {msg}")
    return prof


def solve_column(system, nbar, coefficients, floor, top, walls, z_floor, strip=None, theta_guess=None,
           check=True):
    """Solve one column; ``strip = (u_a, u_b, E)`` puts energy E per unit (reachable) width
    and time into the mass-coordinate interval [u_a, u_b]."""
    t0 = time.perf_counter()
    nb = _local_nbar(system, nbar, walls)
    u_a, u_b, E = strip if strip is not None else (0.0, 0.0, 0.0)
    col = _Column(system, nb, COEFFICIENTS[coefficients], floor, top, u_a, u_b, E)
    run, runs, nfev = col.solve(theta_guess)
    run, nodes = col.run(run.theta, store=True)
    prof = _build(col, run, nodes, z_floor, nbar, coefficients, floor, walls, runs + 1,
                  nfev + run.nfev, t0, check)
    object.__setattr__(prof, "top", top)
    object.__setattr__(prof, "z_exobase", float(prof._z_of_u(col.u_e)) if top == "exobase" else math.inf)
    return prof


def solve_granular_profile(system, nbar, *, coefficients="granular", floor="impulse",
                           top="infinity", walls=True, z_floor=None, check=True):
    """Stationary profile of one vibrated column in granular hydrodynamics.

    Parameters
    ----------
    system : System
        ``e`` must be in [0.5, 1) for the granular coefficients (first Sonine validity).
    nbar : float
        Discs per unit width of the column (> 0), ``N_side / W``.
    coefficients : {"granular", "dilute", "paper"}
        ``"granular"``: Enskog coefficients with Henderson's chi (module docstring);
        ``"dilute"``: the same at phi = 0 (BDKS) with p = n T; ``"paper"``: the paper's
        kappa, D and p = n T (eq. equ), mu = 0.
    floor : {"impulse", "maxwellian"}
        Floor power ``Q = v_b g nbar`` (exact) or the paper's eq. (Q), evaluated with the
        column's own n(0), T(0) (meant for the paper's p = n T; with the Enskog pressure it
        under-counts the floor power by the factor p*(0)).
    walls : bool
        The column is a compartment of width ``system.W`` between hard walls (centres reach
        ``W - 2 r``); False for a laterally unbounded column.
    z_floor : float, optional
        Centre height at which the floor acts, in [0, r] (default ``system.r``, where disc
        centres touch it; 0 is the paper's convention).
    check : bool
        Raise if the mass or energy balance fails by more than 1e-6 (relative).

    Returns
    -------
    GranularProfile

    Raises
    ------
    ValueError
        Invalid arguments; e = 1 (no stationary state); e < 0.5 with granular coefficients.
    GranularProfileError
        A column beyond the theory (area fraction above 0.5) or beyond double precision.

    Notes
    -----
    With ``coefficients="paper", floor="maxwellian", walls=False, z_floor=0`` this is the
    paper's theory and agrees with :func:`reduced.theory.profile.solve_profile` to 1e-9.
    """
    coefficients, floor, top, walls = check_options(system, coefficients, floor, top, walls)
    check = flag("check", check)
    nbar = positive("nbar", nbar)
    z_floor = system.r if z_floor is None else real("z_floor", z_floor, lo=0.0, hi=system.r)
    check_nbar(system, "nbar", nbar)
    return solve_column(system, nbar, coefficients, floor, top, walls, z_floor, check=check)


__all__ = ["solve_granular_profile", "GranularProfile", "GranularProfileError",
           "COEFFICIENTS", "FLOORS"]
