"""The coupled granular flux as a flux model of the hopping chain: F(N_l, N_r).

The flux out of a compartment depends on both occupations (:mod:`.coupled`), but in the
two-compartment box ``N_r = N - N_l``, so the chain stays one-dimensional:
``log_rate(n) = log F(n, N - n)`` and ``log_rate_pair(n_from, n_to)`` for any pair. One
coupled solve gives both directions, so a table over n = 0..N costs about N/2 solves; it
is cached on disk by its inputs (``reduced.core.cache``).
"""

from dataclasses import dataclass, field
import time

import numpy as np
from scipy.interpolate import CubicSpline

from reduced.core import cache as _cache
from reduced.core.system import System
from reduced.core.validation import array, check_work, choice, flag, instance, integer, positive
from reduced.theory.models import FluxModel

from .column import COEFFICIENTS, FLOORS, TOPS, check_system
from .coupled import check_h, solve_pair

_TABLE_VERSION = 1  # bump when the granular solver changes its answers
_TABLE_TOL = 1e-8


def granular_flux_table(system, N, h, *, coefficients="granular", floor="impulse",
                        top="infinity", walls=True, cache=True, progress=False):
    """``ln F(n, N - n)`` for n = 0..N (``-inf`` at n = 0) and the solve time.

    Returns
    -------
    log_flux : ndarray, shape (N + 1,)
    info : dict
        ``key``, ``from_cache``, ``solve_time`` (s), ``pairs`` (coupled solves),
        ``max_iterations``, ``clamped`` (pairs held at the sink bound, see
        :class:`PairSolution`; only nearly empty compartments).
    """
    instance("system", system, System)
    N = integer("N", N, lo=4)
    # about 2e5 right-hand-side evaluations per coupled solve, N/2 + 1 solves
    check_work(2e5 * (N // 2 + 1), f"N = {N} (a granular flux table of N/2 + 1 coupled solves)")
    h = check_h(system, h, system.r)
    coefficients = choice("coefficients", coefficients, tuple(COEFFICIENTS))
    floor = choice("floor", floor, FLOORS)
    top = choice("top", top, TOPS)
    walls = flag("walls", walls)
    check_system(system, coefficients)
    desc = {"version": _TABLE_VERSION, "system": system.params(), "N": N, "h": h,
            "coefficients": coefficients, "floor": floor, "top": top, "walls": walls}
    key = _cache.make_key(desc)
    if cache is not False:
        hit = _cache.load("granular_flux", key, cache)
        if hit is not None:
            return hit["log_flux"], {"key": key, "from_cache": True, "solve_time": 0.0,
                                     "pairs": 0, "max_iterations": 0}
    t0 = time.perf_counter()
    out = np.full(N + 1, -np.inf)
    ns = range(1, N // 2 + 1)
    if progress:
        from tqdm.auto import tqdm
        ns = tqdm(ns, desc="granular flux table", unit="pair")
    pairs = 0
    max_it = 0
    clamped = 0
    prev = None
    for n in ns:
        # continuation: start each pair from its neighbour (the cold start from isolated
        # columns is kept for the nearly empty compartments, where the sink bound may act)
        sol = solve_pair(system, n, N - n, h, coefficients=coefficients, floor=floor, top=top,
                         walls=walls, tol=_TABLE_TOL,
                         start=prev if prev is not None and not prev.clamped else None)
        prev = sol
        clamped += sol.clamped
        if not (sol.converged or sol.clamped):
            raise RuntimeError(f"coupled columns did not converge at n = {n}, N = {N}: {sol.message}")
        out[n], out[N - n] = sol.log_F_left, sol.log_F_right
        pairs += 1
        max_it = max(max_it, sol.iterations)
    sol = solve_pair(system, N, 0, h, coefficients=coefficients, floor=floor, top=top,
                     walls=walls, tol=_TABLE_TOL)
    out[N] = sol.log_F_left
    pairs += 1
    if not np.all(np.isfinite(out[1:])):
        raise FloatingPointError("granular flux table holds a non-finite log flux")
    elapsed = time.perf_counter() - t0
    if cache is not False:
        _cache.save("granular_flux", key, {"log_flux": out}, cache)
    return out, {"key": key, "from_cache": False, "solve_time": elapsed, "pairs": pairs,
                 "max_iterations": max_it, "clamped": clamped}


@dataclass(frozen=True)
class GranularFlux(FluxModel):
    """Flux model of the coupled granular hydrodynamics: ``log_rate(n)`` is the flux out
    of a compartment holding n discs while the other holds N - n (physical time units).

    Between the integer nodes ``G = ln F - 2 ln n`` is interpolated by a cubic spline (as
    :class:`reduced.theory.flux.HydroFlux` does); below one disc F continues as n^2.
    ``log_rate_pair(n_from, n_to)`` solves the coupled columns for any pair (exact at
    ``n_from + n_to = N`` integer pairs from the table).

    Attributes
    ----------
    log_flux : ndarray, shape (N + 1,)
        ``ln F(n, N - n)`` at n = 0..N.
    info : dict
        Cache key, whether it came from the cache, solve time.
    """

    system: System
    N: int
    h: float
    coefficients: str = "granular"
    floor: str = "impulse"
    top: str = "infinity"
    walls: bool = True
    cache: object = True
    progress: bool = False
    log_flux: np.ndarray = field(init=False, repr=False, compare=False)
    info: dict = field(init=False, repr=False, compare=False)
    _spline: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "N", integer("N", self.N, lo=4))
        N = self.N
        object.__setattr__(self, "h", positive("h", self.h))
        lf, info = granular_flux_table(self.system, N, self.h, coefficients=self.coefficients,
                                       floor=self.floor, top=self.top, walls=self.walls,
                                       cache=self.cache, progress=self.progress)
        object.__setattr__(self, "log_flux", lf)
        object.__setattr__(self, "info", info)
        n = np.arange(1, N + 1, dtype=float)
        object.__setattr__(self, "_spline", CubicSpline(n, lf[1:] - 2.0 * np.log(n)))

    def _log_rate(self, n):
        m = np.maximum(n, 1.0)
        return self._spline(m) + 2.0 * np.log(n)

    def log_rate_pair(self, n_from, n_to):
        """``ln F`` out of a compartment with ``n_from`` discs towards one with ``n_to``
        (arrays broadcast; -inf where ``n_from = 0``)."""
        a = array("n_from", n_from, lo=0.0, ndim_max=8)
        b = array("n_to", n_to, lo=0.0, ndim_max=8)
        a, b = np.broadcast_arrays(a, b)
        out = np.full(a.shape, -np.inf)
        for idx in np.ndindex(a.shape):
            nf, nt = float(a[idx]), float(b[idx])
            if nf == 0.0:
                continue
            if nf + nt == self.N and nf == int(nf):
                out[idx] = self.log_flux[int(nf)]
                continue
            sol = solve_pair(self.system, nf, nt, self.h, coefficients=self.coefficients,
                             floor=self.floor, top=self.top, walls=self.walls, tol=_TABLE_TOL)
            out[idx] = sol.log_F_left
        return out if out.ndim else float(out)


def time_flux_table(system, N, h, **kwargs):
    """Seconds to build one granular flux table over n = 0..N from scratch (no cache);
    for the benchmark."""
    t0 = time.perf_counter()
    granular_flux_table(system, N, h, cache=False, **kwargs)
    return time.perf_counter() - t0


__all__ = ["GranularFlux", "granular_flux_table", "time_flux_table"]
