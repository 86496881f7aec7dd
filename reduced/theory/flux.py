"""Effusion flux through the slit and flux tables.

A compartment whose column holds ``nbar_side`` discs per unit width emits discs through
a slit of opening S at height h at the rate ``F = S n(h) sqrt(T(h) / 2 pi)`` (paper, text
after eq. const; docs/physics.md, 'The slit flux'), with n and T from the profile of a
theory in ``reduced.theory.registry.THEORIES``. With the constant-temperature profile (theory
``"simplified"``) this is ``F = C nbar_side^2 exp(-mu (nbar_side/Nbar)^2)``,
``C = S g D / (2 sqrt(2 pi) v_b)``, the flux behind the paper's eq. (dte).

Tables of ``log F`` over a grid of ``Nbar_side`` (and of h) are cached on disk by their
inputs and interpolated by cubic splines of ``G = ln F - 2 ln Nbar_side`` against
``Nbar_side``: G tends to a constant for a dilute column (F ~ Nbar_side^2) and is
``const - mu (Nbar_side/Nbar)^2`` at constant temperature, so it is far smoother than
``ln F`` against ``ln Nbar_side``, whose fourth derivative grows like ``|ln F|``.
One profile gives the flux at every height, so a table over h costs no more profiles
than a table at one h.

The flux models of the hopping chain (``FluxModel``, ``SimplifiedFlux``,
``TabulatedFlux`` from ``reduced.theory.models`` and ``HydroFlux`` here) live beside them.
"""

from dataclasses import dataclass, field
import math
import time

import numpy as np
from scipy.interpolate import CubicSpline, RectBivariateSpline

from reduced.core import cache as _disk
from reduced.core.system import System
from reduced.core.validation import array, check_memory, check_work, flag, instance, integer, real

from . import registry as theories
from .models import FluxModel, SimplifiedFlux, TabulatedFlux, check_N
from .profile import ProfileError
from .registry import THEORIES

_TABLE_VERSION = 1  # bump when the profile solver changes its answers
# Work of one profile for validation.check_work, in its units (chain events at ~1e8 per
# second): a profile takes 1..10 ms (its ODE solve needs 1e3..2e4 evaluations)
PROFILE_WORK = 1e5
# HydroFlux tabulates every n up to this many discs, else this many nodes evenly in n
_HYDRO_NODES = 1024
# Midpoints at which HydroFlux measures its interpolation error against exact profiles
_HYDRO_ERROR_PROBES = 6
# A query this close to the ends of a table's nbar_side range (relative) is inside it
_TABLE_EDGE = 1e-12


def _check_theory(theory):
    return theories.get(theory)


def _profile(system, nbar_side, theory, q_second_term):
    try:
        return theories.get(theory).profile(system, nbar_side, q_second_term=q_second_term)
    except ValueError as err:  # the column of this load cannot be solved: name the argument
        raise ProfileError(f"nbar_side = {nbar_side!r}: {err}") from None


def _log_flux_of_profile(system, prof, h, theory="full"):
    emission = theories.get(theory).log_emission
    if emission is not None:
        return emission(system, prof, h)
    if getattr(prof, "lid_mass", 0.0) > 0.0 and np.any(h > prof.z_range[1]):
        raise ValueError(f"h = {float(np.max(h))!r} lies in the cold lid of the column with nbar_side = "
                         f"{getattr(prof, 'nbar', '?')!r} (above z = {prof.z_range[1]:.6g}), which double precision "
                         "does not resolve; see reduced.theory.profile")
    return (math.log(system.S) - 0.5 * math.log(2.0 * math.pi)
            + prof.log_n(h) + 0.5 * np.log(prof.T(h)))


def _broadcast(nb, hh):
    try:
        return np.broadcast_arrays(nb, hh)
    except ValueError:
        raise ValueError(f"nbar_side (shape {nb.shape}) and h (shape {hh.shape}) must broadcast "
                         "against each other") from None


def log_slit_flux(system, nbar_side, h, *, theory="full", q_second_term=True, nbar_other=None):
    """``ln F`` of :func:`slit_flux`; broadcasts ``nbar_side`` against ``h`` (and
    ``nbar_other``)."""
    instance("system", system, System)
    entry = _check_theory(theory)
    q_second_term = flag("q_second_term", q_second_term)
    nb = array("nbar_side", nbar_side, lo=0.0, lo_open=True, ndim_max=8)
    hh = array("h", h, lo=0.0, ndim_max=8)
    if entry.coupled and nbar_other is not None:
        other = array("nbar_other", nbar_other, lo=0.0, ndim_max=8)
        try:
            nb_b, h_b, o_b = np.broadcast_arrays(nb, hh, other)
        except ValueError:
            raise ValueError(f"nbar_side (shape {nb.shape}), h (shape {hh.shape}) and nbar_other (shape "
                             f"{other.shape}) must broadcast against each other") from None
        check_work(10 * PROFILE_WORK * nb_b.size, "nbar_side, h and nbar_other (one coupled solve each)")
        out = np.array([entry.log_flux_pair(system, float(a), float(c), float(b), q_second_term=q_second_term)
                        for a, b, c in zip(nb_b.ravel(), h_b.ravel(), o_b.ravel())]).reshape(nb_b.shape)
        return out if out.ndim else float(out)
    nb_b, h_b = _broadcast(nb, hh)
    check_memory(16.0 * nb_b.size, "nbar_side and h")
    check_work(PROFILE_WORK * np.unique(nb).size, "nbar_side (one profile per distinct value)")
    out = np.empty(nb_b.shape)
    for value in np.unique(nb_b):
        sel = nb_b == value
        prof = _profile(system, float(value), theory, q_second_term)
        out[sel] = _log_flux_of_profile(system, prof, h_b[sel], theory)
    return out if out.ndim else float(out)


def slit_flux(system, nbar_side, h, *, theory="full", q_second_term=True, nbar_other=None):
    """Discs per unit time leaving a compartment through the slit:
    ``F = S n(h) sqrt(T(h) / 2 pi)``.

    Parameters
    ----------
    system : System
    nbar_side : float or array
        Discs per unit width on the emitting side, ``N_side / W`` (> 0).
    h : float or array
        Height of the slit (>= 0); broadcast against ``nbar_side``.
    theory : str
        A name in ``reduced.theory.registry.THEORIES``: ``"full"`` (the hydrodynamic
        equations), ``"simplified"`` (constant temperature, paper eq. const) or
        ``"granular"`` (granular hydrodynamics, ``reduced.theory.granular``).
    q_second_term : bool
        Keep the second term of the energy input Q (full theory only).
    nbar_other : float or array, optional
        Discs per unit width of the receiving compartment. A coupled theory
        (``"granular"``) needs it for the flux in the box, which depends on both loads;
        without it, it gives the flux of an isolated column. One-sided theories do not
        depend on it.
    """
    return _exp_flux(log_slit_flux(system, nbar_side, h, theory=theory, q_second_term=q_second_term,
                                   nbar_other=nbar_other))


def _exp_flux(log_f):
    if np.any(log_f > _LOG_MAX):
        raise ValueError("the flux for these nbar_side and h exceeds double precision (ln F = "
                         f"{float(np.max(log_f)):.6g}); use the log")
    return np.exp(log_f)


_LOG_MAX = math.log(np.finfo(float).max)  # exp beyond this overflows


@dataclass(frozen=True)
class FluxTable:
    """``ln F`` on a grid of ``nbar_side`` x ``h`` with a smooth interpolant.

    Attributes
    ----------
    nbar_side : ndarray, shape (m,)
    h : ndarray, shape (k,)
    log_flux : ndarray, shape (m, k)
    key : str
        Hash of the inputs (the cache key).
    from_cache : bool
    solve_time : float
        Seconds spent solving profiles (0 when loaded from the cache).
    """

    system: System
    nbar_side: np.ndarray
    h: np.ndarray
    log_flux: np.ndarray
    theory: str
    q_second_term: bool
    key: str
    from_cache: bool
    solve_time: float
    _spline: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        x = self.nbar_side
        G = self.log_flux - 2.0 * np.log(x)[:, None]
        if self.h.size == 1:
            spl = CubicSpline(x, G[:, 0])
        else:
            spl = RectBivariateSpline(x, self.h, G, kx=3, ky=min(3, self.h.size - 1), s=0)
        object.__setattr__(self, "_spline", spl)

    def at_height(self, j):
        """The one-height table of column ``j`` (exact there; no profile is solved)."""
        j = integer("j", j, lo=0, hi=self.h.size - 1)
        return FluxTable(self.system, self.nbar_side, self.h[j:j + 1], self.log_flux[:, j:j + 1],
                         self.theory, self.q_second_term, f"{self.key}/{j}", self.from_cache, 0.0)

    def _args(self, nbar_side, h):
        nb = array("nbar_side", nbar_side, lo=0.0, lo_open=True, ndim_max=8)
        lo, hi = self.nbar_side[0], self.nbar_side[-1]
        if np.any((nb < lo * (1 - _TABLE_EDGE)) | (nb > hi * (1 + _TABLE_EDGE))):
            raise ValueError(f"nbar_side must lie in the table's range [{lo!r}, {hi!r}]")
        x = np.clip(nb, lo, hi)
        if self.h.size == 1:
            if h is not None:
                hh = array("h", h, lo=0.0, ndim_max=8)
                if not np.allclose(hh, self.h[0], rtol=1e-14, atol=0):
                    raise ValueError(f"h must be {self.h[0]!r}, the table's only height")
            return x, None
        if h is None:
            raise ValueError("h is required: the table spans several heights")
        hh = array("h", h, lo=0.0, ndim_max=8)
        if np.any((hh < self.h[0]) | (hh > self.h[-1])):
            raise ValueError(f"h must lie in the table's range [{self.h[0]!r}, {self.h[-1]!r}]")
        return _broadcast(x, hh)

    def _eval(self, nbar_side, h, dx):
        args = self._args(nbar_side, h)
        if self.h.size == 1:
            x = args[0]
            return x, self._spline(x, dx)
        x, hh = args
        return x, self._spline.ev(x, hh, dx=dx)

    def log(self, nbar_side, h=None):
        """Interpolated ``ln F``."""
        x, G = self._eval(nbar_side, h, 0)
        return G + 2.0 * np.log(x)

    def __call__(self, nbar_side, h=None):
        """Interpolated ``F``."""
        return _exp_flux(self.log(nbar_side, h))

    def dlog(self, nbar_side, h=None):
        """``d ln F / d ln Nbar_side``."""
        x, dG = self._eval(nbar_side, h, 1)
        return 2.0 + x * dG

    def derivative(self, nbar_side, h=None):
        """``dF / dNbar_side``."""
        nb = array("nbar_side", nbar_side, lo=0.0, lo_open=True, ndim_max=8)
        return self(nb, h) * self.dlog(nb, h) / nb


def flux_table(system, nbar_side, h, *, theory="full", q_second_term=True, cache=True, progress=False):
    """Tabulate ``ln F(nbar_side, h)`` (solving one profile per ``nbar_side``); for a
    coupled theory (``"granular"``), of isolated columns (the flux in the box, which
    depends on both loads, is its flux model's: ``HydroFlux(..., theory=...)``).

    Parameters
    ----------
    system : System
    nbar_side : array, shape (m,)
        Strictly increasing grid, m >= 4, all > 0.
    h : float or array, shape (k,)
        One height or a strictly increasing grid of heights (>= 0).
    cache : bool or path
        Look up / store the table in the disk cache (``$SANDDEMON_CACHE``,
        ``~/.cache/sanddemon``, or the given folder). ``False`` always solves.
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    FluxTable
    """
    instance("system", system, System)
    _check_theory(theory)
    q_second_term = flag("q_second_term", q_second_term)
    progress = flag("progress", progress)
    if cache is not False and cache is not True:
        _disk.cache_dir(cache)  # a path, or ValueError naming cache
    nb = array("nbar_side", nbar_side, lo=0.0, lo_open=True, ndim_max=1)
    hh = np.atleast_1d(array("h", h, lo=0.0, ndim_max=1))
    if nb.ndim != 1 or nb.size < 4 or np.any(np.diff(nb) <= 0):
        raise ValueError("nbar_side must be a strictly increasing 1-D grid of at least 4 values")
    if hh.size < 1 or hh.size > 1 and np.any(np.diff(hh) <= 0):
        raise ValueError("h must be one height or a strictly increasing grid (not empty)")
    check_memory(8.0 * 3 * nb.size * hh.size, "nbar_side and h (the table)")
    check_work(PROFILE_WORK * nb.size, "nbar_side (one profile per value)")
    desc = {"version": _TABLE_VERSION, "system": system.params(), "nbar_side": nb, "h": hh,
            "theory": theory, "q_second_term": bool(q_second_term)}
    key = _disk.make_key(desc)
    if cache is not False:
        hit = _disk.load("flux", key, cache)
        if hit is not None:
            return FluxTable(system, nb, hh, hit["log_flux"], theory, bool(q_second_term), key, True, 0.0)
        writable, reason = _disk.usable("flux", cache)
        if not writable:  # say so now, before the work, and keep the result uncached
            _disk.warn_unusable(reason)
            cache = False
    t0 = time.perf_counter()
    out = np.empty((nb.size, hh.size))
    # the extremes first: a load beyond the theory's range fails before the work
    order = [nb.size - 1, 0] + list(range(1, nb.size - 1))
    it = order
    if progress:
        from tqdm.auto import tqdm
        it = tqdm(order, desc="flux table", unit="profile")
    for i in it:
        prof = _profile(system, float(nb[i]), theory, q_second_term)
        out[i] = _log_flux_of_profile(system, prof, hh, theory)
    elapsed = time.perf_counter() - t0
    if cache is not False:
        _disk.save("flux", key, {"log_flux": out}, cache)
    return FluxTable(system, nb, hh, out, theory, bool(q_second_term), key, False, elapsed)


@dataclass(frozen=True)
class HydroFlux(FluxModel):
    """Hydrodynamic flux model: ``F(n) = slit_flux(Nbar_side = n / W, h)`` in physical
    time units, from a cached flux table over n = 1..N (every integer for N <= 1024,
    else 1024 points evenly spaced in n, interpolated as in :class:`FluxTable`), for
    any theory of ``reduced.theory.registry.THEORIES``. For a coupled theory (``"granular"``)
    the flux out of a compartment holding n discs is taken while the other holds N - n,
    from the theory's own flux model, which also gives ``log_rate_pair(n_from, n_to)``.

    Attributes
    ----------
    table : FluxTable or None
        (None for a coupled theory: see ``coupled_model``.)
    coupled_model : FluxModel or None
        The coupled theory's two-compartment flux model.
    interpolation_error : float
        Largest error of ``ln F`` between table nodes relative to ``max(1, |ln F|)``,
        measured against exact profiles at a few midpoints (0 when every integer n is
        a node). Deep in the clustered regime ``ln F`` falls doubly exponentially with n
        and this error grows; it is reported, not hidden.
    """

    system: System
    N: int
    h: float
    q_second_term: bool = True
    theory: str = "full"
    cache: object = True
    table: FluxTable = field(init=False, repr=False, compare=False)
    coupled_model: object = field(init=False, repr=False, compare=False)
    interpolation_error: float = field(init=False, compare=False)

    def __post_init__(self):
        instance("system", self.system, System)
        N = check_N(self.N)
        if N < 4:
            raise ValueError(f"N must be >= 4 for a hydrodynamic flux table, got {N}")
        object.__setattr__(self, "N", N)
        object.__setattr__(self, "h", real("h", self.h, lo=0.0))
        object.__setattr__(self, "q_second_term", flag("q_second_term", self.q_second_term))
        entry = _check_theory(self.theory)
        if self.cache is not False and self.cache is not True:
            _disk.cache_dir(self.cache)  # a path, or ValueError naming cache
        object.__setattr__(self, "coupled_model", None)
        if entry.coupled:
            object.__setattr__(self, "table", None)
            object.__setattr__(self, "coupled_model", entry.flux_model(self.system, N, self.h, cache=self.cache))
            object.__setattr__(self, "interpolation_error", 0.0)
            return
        W = self.system.W
        n_nodes = np.arange(1, N + 1, dtype=float) if N <= _HYDRO_NODES else np.linspace(1.0, N, _HYDRO_NODES)
        try:
            tab = flux_table(self.system, n_nodes / W, self.h, theory=self.theory,
                             q_second_term=self.q_second_term, cache=self.cache)
        except ValueError as err:  # name what the user chose: N, h and the system
            raise ValueError(f"N = {N} discs (nbar_side up to N / W = {N / W:.6g}) at h = {self.h!r} has no "
                             f"profile for every occupation: {err}") from None
        object.__setattr__(self, "table", tab)
        err = 0.0
        if N > _HYDRO_NODES:
            mids = 0.5 * (n_nodes[:-1] + n_nodes[1:])[:: max(1, (n_nodes.size - 1) // _HYDRO_ERROR_PROBES)]
            exact = log_slit_flux(self.system, mids / W, self.h, theory=self.theory,
                                  q_second_term=self.q_second_term)
            err = float(np.max(np.abs(tab.log(mids / W) - exact) / np.maximum(1.0, np.abs(exact))))
        object.__setattr__(self, "interpolation_error", err)

    @property
    def log_rate_pair(self):
        """``log_rate_pair(n_from, n_to)`` of a coupled theory's model (an
        AttributeError for a one-sided theory, whose flux ignores the receiver)."""
        if self.coupled_model is None:
            raise AttributeError(f"theory {self.theory!r} is one-sided: its flux does not depend on the receiver")
        return self.coupled_model.log_rate_pair

    def _log_rate(self, n):
        if self.coupled_model is not None:
            return self.coupled_model.log_rate(n)
        # Below one disc the flux continues as F ~ n^2, the exact dilute limit (a hot,
        # thin column: T ~ Nbar_side^-2, so F = S g Nbar_side / sqrt(2 pi T)); the
        # continuum functions of reduced.chain.exact need F down to n -> 0.
        lo = self.table.nbar_side[0] * self.system.W
        m = np.maximum(n, lo)
        out = self.table.log(m / self.system.W)
        return out + 2.0 * np.log(n / m)


__all__ = ["slit_flux", "log_slit_flux", "FluxTable", "flux_table", "HydroFlux", "FluxModel",
           "SimplifiedFlux", "TabulatedFlux", "THEORIES"]
