"""Parameters of the vibrated two-compartment granular gas and what derives from them.

A 2D box of two compartments, each of width ``W``, separated at x = 0 by a wall with a
slit of opening ``S`` at height h. Hard discs of radius ``r``, mass m = 1 and normal
restitution ``e`` fall under gravity ``g``; a sawtooth floor returns a disc hitting it
with ``v_z' = 2 v_b - v_z`` (Eggers, PRL 83, 5322 (1999), "Sand as Maxwell's demon").

Conventions (docs/physics.md, 'Conventions'): ``Nbar = N / W`` is the number of discs
per unit of ONE compartment's width, summed over both sides, ``Nbar = Nbar_l + Nbar_r``
with ``Nbar_side = n_side / W``; ``eps = n_left / N - 1/2``.

Every derived quantity is checked: a combination of valid parameters whose value leaves
double precision (an overflowing T_inf, a critical height that underflows) is refused
with a ``ValueError`` that names the parameters, never returned as inf or 0.
"""

from dataclasses import dataclass, field
import math

import numpy as np

from .validation import array, integer, nonnegative, positive, real

SQRT_PI = math.sqrt(math.pi)


def _evaluate(formula):
    """``formula()``, with Python's float overflow (``x**2`` raises) and a zero divisor
    mapped to inf, for the checks below; ``**`` is kept because ``x**2`` and ``x*x``
    differ in the last bit for some x and the values must not change."""
    try:
        return formula()
    except (OverflowError, ZeroDivisionError):
        return math.inf


def _representable(value, what, given):
    """``value`` if it is a finite nonzero double; else ValueError naming ``given``."""
    if not (math.isfinite(value) and value != 0.0):
        raise ValueError(f"{what} = {value!r} for {given}: beyond double precision")
    return value


@dataclass(frozen=True)
class System:
    """Parameters of the granular Maxwell's demon (m = 1 throughout).

    Parameters
    ----------
    r : float
        Disc radius (paper: 0.01).
    e : float
        Normal coefficient of restitution, in (0, 1] (paper: 0.95).
    v_b : float
        Speed of the sawtooth floor (paper: 0.149).
    g : float
        Acceleration of gravity (paper: 1).
    W : float
        Width of ONE compartment, the paper's "half-width" (paper: 1.6).
    S : float
        Effective opening of the slit: the length over which a disc's centre passes,
        used in the effusion flux ``S n(h) sqrt(T/2 pi)``. The paper gives no value;
        the default 0.1 is five disc diameters, small against the scale height.
    """

    r: float = 0.01
    e: float = 0.95
    v_b: float = 0.149
    g: float = 1.0
    W: float = 1.6
    S: float = 0.1
    kappa: float = field(init=False, repr=False, compare=False)
    D: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "r", positive("r", self.r))
        set_(self, "e", real("e", self.e, lo=0.0, hi=1.0, lo_open=True))
        set_(self, "v_b", positive("v_b", self.v_b))
        set_(self, "g", positive("g", self.g))
        set_(self, "W", positive("W", self.W))
        set_(self, "S", positive("S", self.S))
        # 2D discs (paper, after eq. equ): conductivity kappa T^(1/2), loss D n^2 T^(3/2).
        set_(self, "kappa", _representable(1.0 / (SQRT_PI * self.r), "kappa = 1/(sqrt(pi) r)", f"r = {self.r!r}"))
        set_(self, "D", 4.0 * SQRT_PI * self.r * (1.0 - self.e))
        if self.e < 1.0:
            _representable(self.D, "D = 4 sqrt(pi) r (1-e)", f"r = {self.r!r}, e = {self.e!r}")

    def params(self):
        """The defining parameters as a plain dict (for hashing, tables and reports)."""
        return {k: getattr(self, k) for k in ("r", "e", "v_b", "g", "W", "S")}

    def nbar(self, N):
        """Nbar = N / W for N discs in the box."""
        N = nonnegative("N", N)
        out = N / self.W
        return out if N == 0 else _representable(out, "N / W", f"N = {N!r}, W = {self.W!r}")

    def mu(self, h, nbar):
        """Control parameter of the simplified theory, paper eq. (mu):
        ``mu = 4 pi g h r^2 (1-e)^2 Nbar^2 / v_b^2``."""
        h = nonnegative("h", h)
        nbar = positive("nbar", nbar)
        out = _evaluate(lambda: 4.0 * math.pi * self.g * h * self.r**2 * (1.0 - self.e) ** 2 * nbar**2 / self.v_b**2)
        if not math.isfinite(out):
            raise ValueError(f"mu = {out!r} for h = {h!r}, nbar = {nbar!r}: beyond double precision")
        return out

    def column_parameter(self, nbar):
        """``lambda = D Nbar^2 / kappa = 4 pi r^2 (1-e) Nbar^2`` for a column holding
        ``nbar`` discs per unit width: the one number that fixes the SHAPE of the
        hydrodynamic profile in the mass coordinate (see ``reduced.theory.profile``)."""
        nbar = positive("nbar", nbar)
        out = _evaluate(lambda: self.D * nbar**2 / self.kappa)
        if not math.isfinite(out):
            raise ValueError(f"lambda = D nbar^2 / kappa = {out!r} for nbar = {nbar!r}: beyond double precision")
        return out

    def require_dissipation(self):
        """Refuse e = 1: a driven column of elastic discs has no stationary state."""
        if self.e == 1.0:
            raise ValueError("e must be < 1 here: elastic discs dissipate nothing, so a "
                             "driven column has no stationary state (T grows without bound)")

    def T_inf(self, nbar):
        """Constant-temperature solution, paper eq. (const):
        ``T_inf = (2 v_b / (D Nbar))^2`` for a column of ``nbar`` discs per unit width."""
        nbar = positive("nbar", nbar)
        self.require_dissipation()
        return _representable(_evaluate(lambda: (2.0 * self.v_b / (self.D * nbar)) ** 2),
                              "T_inf = (2 v_b / (D nbar))^2", f"nbar = {nbar!r}")

    @property
    def flux_prefactor(self):
        """``C`` in the constant-temperature (simplified) flux
        ``F(Nbar_side) = C Nbar_side^2 exp(-mu x^2)``,
        ``C = S g D / (2 sqrt(2 pi) v_b)`` (discs per unit time)."""
        self.require_dissipation()
        return _representable(self.S * self.g * self.D / (2.0 * math.sqrt(2.0 * math.pi) * self.v_b),
                              "C = S g D / (2 sqrt(2 pi) v_b)", f"S, g, D, v_b of {self!r}")

    @property
    def F0(self):
        """Rate unit of the simplified model, ``F0 = C / W^2``: with it the simplified
        flux of n discs is ``F0 n^2 exp(-mu (n/N)^2)`` (paper eq. dte)."""
        return _representable(_evaluate(lambda: self.flux_prefactor / self.W**2), "F0 = C / W^2", f"W = {self.W!r}")

    def h_critical_simplified(self, nbar):
        """Height at which mu = 4 (the simplified theory's pitchfork)."""
        nbar = positive("nbar", nbar)
        self.require_dissipation()
        out = _evaluate(lambda: self.v_b**2 / (math.pi * self.g * self.r**2 * (1.0 - self.e) ** 2 * nbar**2))
        return _representable(out, "the simplified critical height", f"nbar = {nbar!r}")


# -- counts and the asymmetry (eps = n_left / N - 1/2) ------------------------------------
# An eps written in decimal (a threshold, an interface) sits a rounding error off the
# grid n / N - 1/2; this tolerance keeps such a value on its grid point.
_ON_GRID = 1e-9


def eps_of_count(n_left, N):
    """``eps = n_left / N - 1/2`` (``n_left`` a number or an array of counts in 0..N)."""
    N = integer("N", N, lo=1)
    if isinstance(n_left, (list, tuple, np.ndarray)) and np.ndim(n_left) > 0:
        return array("n_left", n_left, lo=0.0, hi=N) / N - 0.5
    return real("n_left", n_left, lo=0.0, hi=N) / N - 0.5


def nearest_count(N, eps):
    """The count n_left nearest to ``eps`` (halves round to even), in 0..N."""
    N = integer("N", N, lo=1)
    return int(round(N * (0.5 + real("eps", eps, lo=-0.5, hi=0.5))))


def _eps_bound(N, eps, infinite):
    N = integer("N", N, lo=1)
    if eps == infinite and not isinstance(eps, bool):
        return N, None
    return N, real("eps", eps)


def count_at_least(N, eps):
    """The smallest n_left with ``n_left / N - 1/2 >= eps`` (up to :data:`_ON_GRID`),
    clipped to ``N + 1`` (no count reaches it) and ``0``; ``N + 1`` for ``eps = inf``."""
    N, eps = _eps_bound(N, eps, math.inf)
    if eps is None:
        return N + 1
    return min(N + 1, max(0, math.ceil(N * (0.5 + max(-1.0, min(1.0, eps))) - _ON_GRID)))


def count_at_most(N, eps):
    """The largest n_left with ``n_left / N - 1/2 <= eps`` (up to :data:`_ON_GRID`),
    clipped to ``-1`` (no count reaches it) and ``N``; ``-1`` for ``eps = -inf``."""
    N, eps = _eps_bound(N, eps, -math.inf)
    if eps is None:
        return -1
    return max(-1, min(N, math.floor(N * (0.5 + max(-1.0, min(1.0, eps))) + _ON_GRID)))


__all__ = ["System", "eps_of_count", "nearest_count", "count_at_least", "count_at_most"]
