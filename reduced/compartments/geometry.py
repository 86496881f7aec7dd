"""K compartments in a row or a ring, the slits that join them and the flux through each.

Compartments k = 0..K-1, each of width W (``System.W``), stand side by side. In a row the
end walls are closed and the K - 1 dividing walls carry one slit each: slit s joins
compartments s and s + 1. In a ring (K >= 3) a K-th wall joins compartment K - 1 to
compartment 0. Each slit sits at a height h (one for all walls, or one per wall).

A compartment holding N_k discs loses discs through each of its slits at the rate
F_s(N_k) of that slit (the effusion flux of the paper's eq. (stat), from any flux route:
``SimplifiedFlux``, ``HydroFlux``, ``TabulatedFlux``), so an inner compartment of a row
emits 2 F(N_k) in all and an end compartment F(N_k). A flux model may instead depend on
the receiving neighbour too (``log_rate_pair(n_from, n_to)``, the coupled columns of the
granular theory); for two compartments ``log_rate(n) == log_rate_pair(n, N - n)``.

Whether the hopping chain on the compositions (N_0, ..., N_{K-1}) has the product-form
law of a zero-range process (``reduced.compartments.law``) depends only on the fluxes:
it has if every slit's F depends on the emitting compartment alone and all slits share
one F up to a constant factor (``Compartments.case == "product"``); otherwise the law
comes from the generator on the composition lattice (``"generator"``).
"""

from dataclasses import dataclass, field
import math

import numpy as np

from reduced.core.system import System
from reduced.core.validation import array, check_memory, flag, flux_model, instance, integer, integer_array, real

__all__ = ["Geometry", "Compartments", "compartments", "CASES"]

CASES = ("product", "generator")
_PRODUCT_TOL = 1e-12  # relative spread of log F_s - log F_0 below which slits share one F


@dataclass(frozen=True)
class Geometry:
    """K compartments in a row (closed end walls) or a ring, one slit per dividing wall.

    Parameters
    ----------
    K : int
        Number of compartments, >= 2 (>= 3 for a ring: two compartments in a ring would
        be joined by two walls).
    ring : bool
        Join compartment K - 1 to compartment 0 by a K-th wall.
    h : None, float or sequence of float
        Slit heights: None (the heights live in the flux models, e.g. reduced units),
        one height for every wall, or one per wall (``n_slits`` values), each finite and
        >= 0 (the floor is at z = 0; the box is open upwards).
    system : System, optional
        If given, every slit must lie above the floor as the disc simulation builds it,
        ``h > S/2 + r`` (the slit's lower edge clears a disc resting on the floor).

    Attributes
    ----------
    n_slits : int
        K - 1 in a row, K in a ring.
    slits : ndarray of int, shape (n_slits, 2)
        The two compartments (k, k + 1 mod K) each slit joins.
    """

    K: int
    ring: bool = False
    h: tuple = None
    system: System = None
    n_slits: int = field(init=False, compare=False)
    slits: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        K = integer("K", self.K, lo=2)
        ring = flag("ring", self.ring)
        if ring and K < 3:
            raise ValueError(f"K must be >= 3 for a ring (two compartments in a ring would share two walls), got {K}")
        n_slits = K if ring else K - 1
        check_memory(64.0 * K, "K")
        set_ = object.__setattr__
        set_(self, "K", K)
        set_(self, "ring", ring)
        set_(self, "n_slits", n_slits)
        if self.system is not None:
            instance("system", self.system, System)
        if self.h is not None:
            if np.ndim(self.h) == 0:
                hs = (real("h", self.h, lo=0.0),) * n_slits
            else:
                hs = tuple(float(v) for v in array("h", self.h, lo=0.0, ndim=1, shape=(n_slits,)))
            if self.system is not None:
                floor = self.system.S / 2 + self.system.r
                low = [v for v in hs if not v > floor]
                if low:
                    raise ValueError(f"h must be > S/2 + r = {floor:g} (slit above the floor), got {low[0]!r}")
            set_(self, "h", hs)
        k = np.arange(n_slits)
        slits = np.stack([k, (k + 1) % K], axis=1)
        slits.setflags(write=False)
        set_(self, "slits", slits)

    def laplacian(self, weights=None):
        """Graph Laplacian L (K x K) of the slits, ``L = sum_s c_s (e_a - e_b)(e_a - e_b)^T``
        for slit s joining a and b, with weights c_s (default 1). The mean-field flow of
        one shared flux F is ``dN/dt = -L F(N)``."""
        c = np.ones(self.n_slits) if weights is None else np.asarray(weights, dtype=float)
        check_memory(8.0 * self.K ** 2, "K")
        L = np.zeros((self.K, self.K))
        a, b = self.slits[:, 0], self.slits[:, 1]
        np.add.at(L, (a, a), c)
        np.add.at(L, (b, b), c)
        np.add.at(L, (a, b), -c)
        np.add.at(L, (b, a), -c)
        return L

    def symmetries(self):
        """The permutations of the compartments that map the slits onto themselves (as
        index arrays): identity and mirror for a row; the 2K rotations and reflections
        of a ring."""
        k = np.arange(self.K)
        if not self.ring:
            return [k, k[::-1].copy()]
        rot = [np.roll(k, s) for s in range(self.K)]
        return rot + [r[::-1].copy() for r in rot]

    def counts(self, counts, N, *, name="counts"):
        """Validated occupations: K non-negative integers summing to N, as an int array."""
        c = integer_array(name, counts, lo=0, shape=(self.K,))
        if int(c.sum()) != N:
            raise ValueError(f"{name} must sum to N = {N}, got {c.tolist()} (sum {int(c.sum())})")
        return c

    def occupations(self, n, N, *, name="n"):
        """Validated real occupations (mean-field): K finite values >= 0 summing to N
        (to a relative 1e-9)."""
        x = array(name, n, lo=0.0, shape=(self.K,))
        if abs(float(x.sum()) - N) > 1e-9 * max(1.0, N):
            raise ValueError(f"{name} must sum to N = {N}, got sum {float(x.sum())!r}")
        return x


def _is_pair(model):
    return callable(getattr(model, "log_rate_pair", None))


@dataclass(frozen=True)
class Compartments:
    """A geometry and the flux through each of its slits: the hopping chain on the
    compositions (N_0, ..., N_{K-1}) and its mean-field flow.

    Parameters
    ----------
    geometry : Geometry
    flux : FluxModel or sequence of FluxModel
        One model for every slit, or one per slit (``geometry.n_slits`` models), all with
        the same ``N``. A model with ``log_rate_pair(n_from, n_to)`` gives the flux out of
        a compartment holding n_from into a neighbour holding n_to; otherwise the flux
        depends on the emitting compartment alone (``log_rate``). Where the geometry has
        heights and a model has an attribute ``h``, they must agree; where the geometry
        has none, they are taken from the models (if every model has one).

    Attributes
    ----------
    N : int
        Total number of discs.
    case : {"product", "generator"}
        ``"product"`` when the stationary law has the product form of a zero-range
        process: no model depends on the receiver and all slits share one F up to a
        constant factor (their ``log F`` differ by constants to a relative 1e-12).
        ``"generator"`` otherwise.
    weights : ndarray, shape (n_slits,)
        Product case: the factors c_s with F_s = c_s F_0 (c_0 = 1); ones otherwise.
    """

    geometry: Geometry
    flux: tuple
    N: int = field(init=False)
    case: str = field(init=False)
    weights: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        geom = instance("geometry", self.geometry, Geometry)
        models = tuple(self.flux) if isinstance(self.flux, (list, tuple)) else (self.flux,) * geom.n_slits
        if len(models) != geom.n_slits:
            raise ValueError(f"flux must be one model or {geom.n_slits} models (one per slit), got {len(models)}")
        Ns = {flux_model("flux", m) for m in models}
        if len(Ns) != 1:
            raise ValueError(f"flux models must share one N, got {sorted(Ns)}")
        N = Ns.pop()
        heights = [getattr(m, "h", None) for m in models]
        if geom.h is not None:
            for s, (hm, hg) in enumerate(zip(heights, geom.h)):
                if isinstance(hm, (int, float)) and not math.isclose(hm, hg, rel_tol=1e-12, abs_tol=1e-12):
                    raise ValueError(f"flux[{s}].h = {hm!r} differs from the geometry's slit height h[{s}] = {hg!r}")
        elif all(isinstance(hm, (int, float)) and not isinstance(hm, bool) for hm in heights):
            geom = Geometry(geom.K, geom.ring, tuple(float(v) for v in heights), geom.system)
        set_ = object.__setattr__
        set_(self, "geometry", geom)
        set_(self, "flux", models)
        set_(self, "N", N)
        case, weights = self._classify()
        weights.setflags(write=False)
        set_(self, "case", case)
        set_(self, "weights", weights)

    def _classify(self):
        ones = np.ones(self.geometry.n_slits)
        if any(_is_pair(m) for m in self.flux):
            return "generator", ones
        first = self.flux[0]
        if all(m is first for m in self.flux):
            return "product", ones
        l0 = self.log_rates(0)[1:]
        logc = []
        for s in range(self.geometry.n_slits):
            d = self.log_rates(s)[1:] - l0
            scale = 1.0 + max(np.max(np.abs(l0)), np.max(np.abs(d)))
            if np.ptp(d) > _PRODUCT_TOL * scale:
                return "generator", ones
            logc.append(float(np.mean(d)))
        return "product", np.exp(np.array(logc))

    # -- convenience: the geometry's K, ring, n_slits and slits ------------------------
    K = property(lambda self: self.geometry.K)
    ring = property(lambda self: self.geometry.ring)
    n_slits = property(lambda self: self.geometry.n_slits)
    slits = property(lambda self: self.geometry.slits)

    @property
    def pair(self):
        """True if some slit's flux depends on the receiving neighbour."""
        return any(_is_pair(m) for m in self.flux)

    def log_rates(self, s):
        """log F_s(n), n = 0..N, of slit s's model (emitter-only models), checked finite
        for n >= 1 (a -inf there is an underflow of the model, not physics)."""
        m = self.flux[s]
        lr = np.asarray(m.log_rate(np.arange(self.N + 1, dtype=float)), dtype=float)
        if lr.shape != (self.N + 1,) or not np.all(np.isfinite(lr[1:])):
            raise FloatingPointError(f"flux[{s}].log_rate is not finite for some n >= 1 (the model underflowed)")
        return lr

    def log_rate_pairs(self, s, n_from, n_to):
        """log of slit s's flux out of a compartment holding ``n_from`` into one holding
        ``n_to`` (arrays of equal shape; emitter-only models ignore ``n_to``)."""
        m = self.flux[s]
        n_from = np.asarray(n_from, dtype=float)
        if _is_pair(m):
            out = np.asarray(m.log_rate_pair(n_from, np.asarray(n_to, dtype=float)), dtype=float)
        else:
            out = np.asarray(m.log_rate(n_from), dtype=float)
        if np.any(np.isnan(out)) or np.any(np.isinf(out) & (n_from > 0)):
            raise FloatingPointError(f"flux[{s}] gave a non-finite log rate out of an occupied compartment")
        return out

    def shared_flux(self):
        """The one emitter-only F shared by every slit (up to the factors ``weights``), or
        None: the mean-field stationary states are enumerated for this case."""
        return self.flux[0] if self.case == "product" else None


def compartments(K, flux, *, ring=False, h=None, system=None):
    """``Compartments(Geometry(K, ring, h, system), flux)``: K compartments with the given
    flux model(s) (one for every slit, or one per slit)."""
    return Compartments(Geometry(K, ring, h, system), flux)
