"""Flux models: the rate F(n) at which a compartment holding n discs emits one through
the slit, for the two-compartment birth-death chain on n = N_l in {0..N}.

The chain jumps n -> n-1 at rate F(n) (the left side emits) and n -> n+1 at rate
F(N-n) (the right side emits); docs/physics.md, 'The chain'. Every model gives ``log F`` because
at large mu the rates span hundreds of orders of magnitude; ``F(0) = 0`` exactly, so
``log_rate(0) = -inf`` (an empty side emits nothing; this is not an underflow).

Models accept real-valued n as well, for the Langevin equation in eps = n/N - 1/2.
"""

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator

from reduced.core.validation import array, check_memory, integer, real

# A value this close to the largest tabulated n (relative) counts as inside the data
_DATA_EDGE = 1e-12


def check_N(N):
    return integer("N", N, lo=1)


class FluxModel:
    """Interface: ``.N`` (number of discs) and ``.log_rate(n)``, log F(n) for
    0 <= n <= N (array-valued, n may be real). Subclasses implement ``_log_rate``."""

    N: int

    def log_rate(self, n):
        """log F(n) for discs n on the emitting side; -inf at n = 0."""
        n = array("n", n, lo=0.0, ndim_max=8)
        if np.any(n > self.N):
            raise ValueError(f"n must lie in [0, N={self.N}], got max {n.max()!r}")
        out = np.full(n.shape, -np.inf)
        pos = n > 0
        out[pos] = self._log_rate(n[pos])
        if np.any(np.isnan(out)):
            raise FloatingPointError(f"{type(self).__name__}.log_rate produced NaN")
        return out

    def log_rates(self):
        """(log_down, log_up) over n = 0..N: log F(n) and log F(N - n)."""
        check_memory(8.0 * 4 * (self.N + 1), "N (the rates over n = 0..N)")
        n = np.arange(self.N + 1, dtype=float)
        ld = self.log_rate(n)
        return ld, ld[::-1].copy()

    def _log_rate(self, n):  # pragma: no cover - interface
        raise NotImplementedError


@dataclass(frozen=True)
class SimplifiedFlux(FluxModel):
    """Constant-temperature flux in reduced units (time in 1/F0):
    ``F(n) = N^2 g(n/N)``, ``g(x) = x^2 exp(-mu x^2)`` (paper eqs. const, dte)."""

    N: int
    mu: float

    def __post_init__(self):
        object.__setattr__(self, "N", check_N(self.N))
        object.__setattr__(self, "mu", real("mu", self.mu, lo=0.0))

    def _log_rate(self, n):
        x = n / self.N
        return 2.0 * np.log(n) - self.mu * x * x


@dataclass(frozen=True)
class TabulatedFlux(FluxModel):
    """Flux from measured or computed data: pairs (n_i, F_i) with F_i > 0, interpolated
    monotonically (PCHIP) in log F against log n; F(0) = 0.

    Below the smallest tabulated n the flux is continued as ``F ~ n^2``, the dilute limit
    of every column theory (a hot, dilute column emits ``S g Nbar_side / sqrt(2 pi T)``
    with ``T ~ Nbar_side^-2``); the continuum functions need F down to n -> 0. The data
    must reach n = N (the chain needs every rate); it is never extrapolated above."""

    N: int
    n: np.ndarray
    F: np.ndarray
    _interp: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "N", check_N(self.N))
        n = array("n", self.n, lo=0.0, lo_open=True, ndim_max=1)
        F = array("F", self.F, lo=0.0, lo_open=True, ndim_max=1)
        if n.shape != F.shape or n.ndim != 1 or n.size < 2:
            raise ValueError("n and F must be 1-D arrays of the same length >= 2")
        order = np.argsort(n)
        n, F = n[order], F[order]
        if np.any(np.diff(n) <= 0):
            raise ValueError("n must hold distinct values")
        if n[-1] < self.N * (1 - _DATA_EDGE):
            raise ValueError(f"n must reach N = {self.N} (the chain needs F(n) up to n = N), got max {n[-1]!r}")
        object.__setattr__(self, "n", n)
        object.__setattr__(self, "F", F)
        object.__setattr__(self, "_interp", PchipInterpolator(np.log(n), np.log(F), extrapolate=False))

    def _log_rate(self, n):
        lo, hi = self.n[0], self.n[-1]
        if np.any(n > hi * (1 + _DATA_EDGE)):
            raise ValueError(f"n must be <= {hi}, the largest tabulated n")
        ln = np.log(np.clip(n, lo, hi))
        out = self._interp(ln)
        below = n < lo
        out[below] += 2.0 * (np.log(n[below]) - ln[below])
        return out
