"""Parameters of the vibrated two-compartment granular gas and what derives from them.

A 2D box of two compartments, each of width ``W``, separated at x = 0 by a wall with a
slit of opening ``S`` at height h. Hard discs of radius ``r``, mass m = 1 and normal
restitution ``e`` fall under gravity ``g``; a sawtooth floor returns a disc hitting it
with ``v_z' = 2 v_b - v_z`` (Eggers, PRL 83, 5322 (1999), "Sand as Maxwell's demon").

Conventions (``shared/NOTES.md``): ``Nbar = N / W`` is the number of discs per unit of
ONE compartment's width, summed over both sides, ``Nbar = Nbar_l + Nbar_r`` with
``Nbar_side = N_side / W``; ``eps = N_l / N - 1/2``.
"""

from dataclasses import dataclass, field
import math

from .validation import nonnegative, positive, real

SQRT_PI = math.sqrt(math.pi)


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
        set_(self, "kappa", 1.0 / (SQRT_PI * self.r))
        set_(self, "D", 4.0 * SQRT_PI * self.r * (1.0 - self.e))

    def params(self):
        """The defining parameters as a plain dict (for hashing, tables and reports)."""
        return {k: getattr(self, k) for k in ("r", "e", "v_b", "g", "W", "S")}

    def nbar(self, N):
        """Nbar = N / W for N discs in the box."""
        return nonnegative("N", N) / self.W

    def mu(self, h, nbar):
        """Control parameter of the simplified theory, paper eq. (mu):
        ``mu = 4 pi g h r^2 (1-e)^2 Nbar^2 / v_b^2``."""
        h = nonnegative("h", h)
        nbar = positive("nbar", nbar)
        return 4.0 * math.pi * self.g * h * self.r**2 * (1.0 - self.e) ** 2 * nbar**2 / self.v_b**2

    def column_parameter(self, nbar):
        """``lambda = D Nbar^2 / kappa = 4 pi r^2 (1-e) Nbar^2`` for a column holding
        ``nbar`` discs per unit width: the one number that fixes the SHAPE of the
        hydrodynamic profile in the mass coordinate (see ``reduced.hydro``)."""
        nbar = positive("nbar", nbar)
        return self.D * nbar**2 / self.kappa

    def _require_dissipation(self):
        if self.e == 1.0:
            raise ValueError("e must be < 1 here: elastic discs dissipate nothing, so a "
                             "driven column has no stationary state (T grows without bound)")

    def T_inf(self, nbar):
        """Constant-temperature solution, paper eq. (const):
        ``T_inf = (2 v_b / (D Nbar))^2`` for a column of ``nbar`` discs per unit width."""
        nbar = positive("nbar", nbar)
        self._require_dissipation()
        return (2.0 * self.v_b / (self.D * nbar)) ** 2

    @property
    def flux_prefactor(self):
        """``C`` in the constant-temperature (simplified) flux
        ``F(Nbar_side) = C Nbar_side^2 exp(-mu x^2)``,
        ``C = S g D / (2 sqrt(2 pi) v_b)`` (discs per unit time)."""
        self._require_dissipation()
        return self.S * self.g * self.D / (2.0 * math.sqrt(2.0 * math.pi) * self.v_b)

    @property
    def F0(self):
        """Rate unit of the simplified model, ``F0 = C / W^2``: with it the simplified
        flux of n discs is ``F0 n^2 exp(-mu (n/N)^2)`` (paper eq. dte)."""
        return self.flux_prefactor / self.W**2

    def h_critical_simplified(self, nbar):
        """Height at which mu = 4 (the simplified theory's pitchfork)."""
        nbar = positive("nbar", nbar)
        self._require_dissipation()
        return self.v_b**2 / (math.pi * self.g * self.r**2 * (1.0 - self.e) ** 2 * nbar**2)


# -- counts and the asymmetry (eps = n_left / N - 1/2) ------------------------------------
# An eps written in decimal (a threshold, an interface) sits a rounding error off the
# grid n / N - 1/2; this tolerance keeps such a value on its grid point.
_ON_GRID = 1e-9


def eps_of_count(n_left, N):
    """``eps = n_left / N - 1/2``."""
    return n_left / N - 0.5


def nearest_count(N, eps):
    """The count n_left nearest to ``eps`` (halves round to even)."""
    return int(round(N * (0.5 + eps)))


def count_at_least(N, eps):
    """The smallest n_left with ``n_left / N - 1/2 >= eps`` (up to :data:`_ON_GRID`),
    clipped to ``N + 1`` (no count reaches it) and ``0``; ``N + 1`` for ``eps = inf``."""
    if eps == math.inf:
        return N + 1
    return min(N + 1, max(0, math.ceil(N * (0.5 + eps) - _ON_GRID)))


def count_at_most(N, eps):
    """The largest n_left with ``n_left / N - 1/2 <= eps`` (up to :data:`_ON_GRID`),
    clipped to ``-1`` (no count reaches it) and ``N``; ``-1`` for ``eps = -inf``."""
    if eps == -math.inf:
        return -1
    return max(-1, min(N, math.floor(N * (0.5 + eps) + _ON_GRID)))


__all__ = ["System", "eps_of_count", "nearest_count", "count_at_least", "count_at_most"]
