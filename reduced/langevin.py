"""The Langevin (diffusion) approximation of the hopping model, integrated for many
replicas.

The Ito SDE of ``shared/NOTES.md`` (Kramers-Moyal; paper eqs. dte and xi):

    d eps = [F(N_r) - F(N_l)] / N dt + sqrt(F(N_l) + F(N_r)) / N dW,
    N_l = N (1/2 + eps),  N_r = N (1/2 - eps),

with F from the same flux model as the chain (for ``SimplifiedFlux`` this is
``N [g(1/2-eps) - g(1/2+eps)] dt + sqrt(g(1/2-eps) + g(1/2+eps)) dW``). The noise is
multiplicative and Ito. eps is reflected at +-1/2.

Drift a and noise b are tabulated once on a uniform grid of ``n_grid`` intervals over
[-1/2, 1/2] from ``model.log_rate`` and read by linear interpolation: the error is at
most h^2/8 max|a''| (h = 1/n_grid): relative to max|a|, 3e-8 for mu = 6 at the default
n_grid = 2**14 (:meth:`SDETable.interpolation_error` measures it; tested). Any drift and
noise can be tabulated with :meth:`SDETable.from_functions` (tests use OU and geometric
Brownian motion, for which linear interpolation is exact).

Methods
-------
"em"
    Euler-Maruyama: weak order 1 (bias of the stationary variance ~ lambda dt / 2).
"weak2"
    Platen's explicit weak order 2.0 scheme (Kloeden & Platen eq. 15.1.1) with
    three-point increments. Chosen because it needs no derivatives of a and b (which
    are tabulated), its increments cost one uniform instead of a normal, and its
    variance bias is O(dt^2), so a given accuracy is reached with far larger steps;
    with injected Gaussian increments it is also strongly of order 1 for scalar noise
    (it contains the Milstein term), which lets tests compare it pathwise.
"sdeint-euler", "sdeint-sri2"
    ``sdeint.itoEuler`` / ``sdeint.itoSRI2`` on a and b evaluated directly from the
    model (no table): the slow reference path. sdeint does not reflect; paths that
    leave [-1/2, 1/2] raise.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from . import _langevin
from ._seeding import replica_states
from .validation import positive
from .switching import (SwitchingEvents, _check_eps_in, _switch_capacity, hysteresis_threshold,
                        stable_asymmetry)

METHODS = ("em", "weak2", "sdeint-euler", "sdeint-sri2")


def _drift_noise(model, eps):
    """a(eps), b(eps) directly from the model's log rates (NOTES.md)."""
    N = model.N
    eps = np.clip(np.asarray(eps, dtype=float), -0.5, 0.5)
    Fl = np.exp(model.log_rate(N * (0.5 + eps)))
    Fr = np.exp(model.log_rate(N * (0.5 - eps)))
    return (Fr - Fl) / N, np.sqrt(Fl + Fr) / N


@dataclass(frozen=True)
class SDETable:
    """Drift and noise tabulated on eps_i = -1/2 + i / n_grid, i = 0..n_grid.

    Attributes
    ----------
    a, b : ndarray
        Drift and noise amplitude at the grid points.
    source : object
        The flux model (or a description) they came from.
    """

    a: np.ndarray
    b: np.ndarray
    source: object = None

    @classmethod
    def from_model(cls, model, n_grid=2**14):
        """Tabulate the Ito SDE of the flux ``model``."""
        e = cls._grid(n_grid)
        a, b = _drift_noise(model, e)
        return cls(a, b, model)

    @classmethod
    def from_functions(cls, drift, noise, n_grid=2**14, source="functions"):
        """Tabulate arbitrary vectorised ``drift(eps)`` and ``noise(eps)`` on [-1/2, 1/2]."""
        e = cls._grid(n_grid)
        a = np.broadcast_to(np.asarray(drift(e), dtype=float), e.shape).copy()
        b = np.broadcast_to(np.asarray(noise(e), dtype=float), e.shape).copy()
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))) or np.any(b < 0):
            raise ValueError("drift and noise must be finite on [-1/2, 1/2], noise >= 0")
        return cls(a, b, source)

    @staticmethod
    def _grid(n_grid):
        if isinstance(n_grid, bool) or int(n_grid) != n_grid or n_grid < 2:
            raise ValueError(f"n_grid must be an integer >= 2, got {n_grid!r}")
        return np.linspace(-0.5, 0.5, int(n_grid) + 1)

    @property
    def n_grid(self):
        return self.a.size - 1

    def packed(self):
        """(n_grid+1, 4) array (a_i, a_{i+1}-a_i, b_i, b_{i+1}-b_i) for the kernels."""
        t = np.zeros((self.a.size, 4))
        t[:, 0], t[:, 2] = self.a, self.b
        t[:-1, 1], t[:-1, 3] = np.diff(self.a), np.diff(self.b)
        return t

    def __call__(self, eps):
        """Interpolated (a, b) at eps (what the kernels use)."""
        e = np.clip(np.asarray(eps, dtype=float), -0.5, 0.5)
        g = np.linspace(-0.5, 0.5, self.a.size)
        return np.interp(e, g, self.a), np.interp(e, g, self.b)

    def interpolation_error(self, n_test=10_001):
        """Max relative error of the interpolated a and b against the model at
        midpoints-and-more (needs a flux model as source): (err_a, err_b), relative to
        max|a| and max|b|."""
        e = np.linspace(-0.5, 0.5, n_test) + 0.37 / self.n_grid
        e = e[np.abs(e) < 0.5]
        a0, b0 = _drift_noise(self.source, e)
        a1, b1 = self(e)
        return np.abs(a1 - a0).max() / np.abs(a0).max(), np.abs(b1 - b0).max() / np.abs(b0).max()


@dataclass(frozen=True)
class PathResult:
    """Result of :func:`simulate`.

    Attributes
    ----------
    t : ndarray, shape (n_samples,)
    eps : ndarray, shape (n_replicas, n_samples)
    method : str
    dt : float
        Time step.
    seed : SeedInfo or None
        Where the replicas' streams came from (None when em/weak2 ran on injected
        ``dW`` and used no random numbers).
    steps : int
        Steps per replica; path-steps = steps * n_replicas.
    reflections : ndarray, shape (n_replicas,)
        Steps that left [-1/2, 1/2] and were reflected.
    cpu_time, wall_time : float
        Process CPU time (all threads) and wall time of the integration, seconds.
    switching : SwitchingEvents or None
        Entries into the states, checked at every step.
    """

    t: np.ndarray
    eps: np.ndarray
    method: str
    dt: float
    seed: object
    steps: int
    reflections: np.ndarray
    cpu_time: float
    wall_time: float
    switching: object


def _sdeint_paths(table_or_model, method, x0, dt, n_steps, stride, dW, seed):
    import sdeint

    if isinstance(table_or_model, SDETable):
        ab = table_or_model
    else:
        ab = lambda y: _drift_noise(table_or_model, y)

    def f(y, t):
        y = np.asarray(y, dtype=float)
        if np.any(np.abs(y) > 0.5):
            raise FloatingPointError("sdeint path left [-1/2, 1/2] (sdeint does not reflect)")
        return ab(y)[0]

    def G(y, t):
        return ab(np.asarray(y, dtype=float))[1].reshape(1, 1)

    tspan = np.linspace(0.0, n_steps * dt, n_steps + 1)
    out = np.empty((x0.size, n_steps // stride + 1))
    for r in range(x0.size):
        gen = np.random.default_rng(seed.replica(r))
        dw = (gen.normal(0.0, math.sqrt(dt), (n_steps, 1)) if dW is None else dW[r].reshape(-1, 1))
        if method == "sdeint-euler":
            y = sdeint.itoEuler(f, G, np.array([x0[r]]), tspan, dW=dw)
        else:
            y = sdeint.itoSRI2(f, G, np.array([x0[r]]), tspan, dW=dw, generator=gen)
        out[r] = y[::stride, 0]
    return out


def _check_step(model, dt, n_grid):
    """Refuse what would be a silent wrong answer at a stable state eps*:

    - a step longer than the linear relaxation time 1/|a'(eps*)|: beyond it the schemes
      do not approximate the SDE (Euler-Maruyama is unstable for |a'| dt > 2 and its
      stationary variance is off by 1/(1 - |a'| dt / 2) below);
    - a drift table coarser than the well: an interval 1/n_grid wider than the
      linear-noise std 1/sqrt(N s) (at large mu and N the well is a few 1e-6 wide).

    |a'(eps*)| = F(N_l*) s / N with s the fixed point's stiffness
    (``reduced.exact.FixedPoint``)."""
    from .exact import fixed_points
    N = model.N
    for p in fixed_points(model):
        if p.stable:
            rate = float(np.exp(model.log_rate(np.array([N * (0.5 + p.eps)]))[0])) * p.stiffness / N
            if rate * dt > 1.0:
                raise ValueError(f"dt = {dt:g} exceeds the relaxation time 1/|a'| = {1.0 / rate:.3g} of the "
                                 f"stable state eps = {p.eps:.4g}: the integrators need dt * |a'| <= 1 "
                                 "(use dt well below it; the bias grows like |a'| dt)")
            sd = 1.0 / math.sqrt(N * p.stiffness)
            if 1.0 / n_grid > sd:
                raise ValueError(f"n_grid = {n_grid} is too coarse for the stable state eps = {p.eps:.6g}: its "
                                 f"width (std {sd:.3g}) is below the table interval {1.0 / n_grid:.3g}; "
                                 f"use n_grid >= {2 ** math.ceil(math.log2(2.0 / sd))}")


def simulate(model, t_end, dt, dt_sample, *, method="em", n_replicas=1, eps0=None, rng=None,
             dW=None, eps_in="auto", n_grid=2**14, max_switches=None):
    """Integrate independent replicas of the Langevin equation.

    Parameters
    ----------
    model : flux model or SDETable
        A flux model (``.N``, ``.log_rate``), tabulated here, or a ready
        :class:`SDETable` (any drift and noise).
    t_end : float
        Duration, > 0.
    dt : float
        Time step, in (0, dt_sample]; the number of steps is round(t_end / dt), cut
        down to whole sampling intervals.
    dt_sample : float
        Sampling interval, an integer multiple of dt (to 1e-9 relative).
    method : {"em", "weak2", "sdeint-euler", "sdeint-sri2"}
    n_replicas : int
        Number of independent replicas, >= 1 (parallel over cores for em/weak2).
    eps0 : float or array_like, optional
        Initial eps per replica in [-1/2, 1/2]; default the upper stable state eps*
        (0 if the symmetric state is stable).
    rng : None, int, SeedSequence or Generator
        Source of the replica streams (one child SeedSequence per replica).
    dW : array_like, shape (n_replicas, n_steps), optional
        Injected Wiener increments (variance dt each); then ``rng`` is not used by
        em/weak2 (weak2 uses them in place of its three-point increments).
    eps_in : "auto", float or None
        Hysteresis threshold for the switching events (see ``reduced.switching``).
    n_grid : int
        Intervals of the drift/noise table (ignored when ``model`` is an SDETable).
    max_switches : int, optional
        Switching entries stored per replica (default: 100000, fewer for many replicas
        so that the buffers stay below 2**22 entries in all).

    Returns
    -------
    PathResult
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    t_end = positive("t_end", t_end)
    dt = positive("dt", dt)
    dt_sample = positive("dt_sample", dt_sample)
    if dt > dt_sample:
        raise ValueError(f"dt must lie in (0, dt_sample={dt_sample}], got {dt!r}")
    stride = int(round(dt_sample / dt))
    if abs(stride * dt - dt_sample) > 1e-9 * dt_sample:
        raise ValueError(f"dt_sample must be an integer multiple of dt, got {dt_sample!r} / {dt!r}")
    if dt_sample > t_end:
        raise ValueError(f"dt_sample must lie in (0, t_end={t_end}], got {dt_sample!r}")
    if isinstance(n_replicas, bool) or int(n_replicas) != n_replicas or n_replicas < 1:
        raise ValueError(f"n_replicas must be an integer >= 1, got {n_replicas!r}")
    n_replicas = int(n_replicas)
    n_steps = int(round(t_end / dt))
    n_steps -= n_steps % stride  # whole sampling intervals

    table = model if isinstance(model, SDETable) else SDETable.from_model(model, n_grid)
    flux = None if isinstance(model, SDETable) else model
    if flux is not None:
        _check_step(flux, dt, table.n_grid)
    if isinstance(eps_in, str):
        if eps_in != "auto":
            raise ValueError(f"eps_in must be 'auto', None or a float in (0, 1/2), got {eps_in!r}")
        eps_in = None if flux is None else hysteresis_threshold(flux)
    elif eps_in is not None:
        eps_in = _check_eps_in(eps_in)
    if eps0 is None:
        e = None if flux is None else stable_asymmetry(flux)
        x0 = np.full(n_replicas, 0.0 if e is None else e)
    else:
        x0 = np.broadcast_to(np.asarray(eps0, dtype=float), (n_replicas,)).copy()
        if not np.all(np.isfinite(x0)) or np.any(np.abs(x0) > 0.5):
            raise ValueError("eps0 must lie in [-1/2, 1/2]")
    if dW is not None:
        dW = np.asarray(dW, dtype=float)
        if dW.shape != (n_replicas, n_steps):
            raise ValueError(f"dW must have shape (n_replicas, n_steps) = {(n_replicas, n_steps)}, got {dW.shape}")
        if not np.all(np.isfinite(dW)):
            raise ValueError("dW must be finite")
    max_switches = _switch_capacity(max_switches, n_replicas)
    state, seed = replica_states(rng, n_replicas)

    n_samples = n_steps // stride + 1
    cap = int(max_switches) if eps_in is not None else 1
    sw_t = np.empty((n_replicas, cap))
    sw_w = np.empty((n_replicas, cap), dtype=np.int8)
    sw_count = np.zeros(n_replicas, dtype=np.int64)
    refl = np.zeros(n_replicas, dtype=np.int64)
    c0, w0 = time.process_time(), time.perf_counter()
    if method in ("em", "weak2"):
        out = np.empty((n_replicas, n_samples))
        scheme = _langevin.EM if method == "em" else _langevin.WEAK2
        _langevin.integrate(x0, state, table.packed(), dt, n_steps, stride, scheme,
                            dW is not None, np.zeros((1, 1)) if dW is None else dW,
                            np.inf if eps_in is None else eps_in,
                            out, sw_t, sw_w, sw_count, refl)
    else:
        out = _sdeint_paths(flux if flux is not None else table, method, x0, dt, n_steps,
                            stride, dW, seed)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    if not np.all(np.abs(out) <= 0.5):  # a step overshot past the far wall: unstable dt
        slope = float(np.abs(np.gradient(table.a, 1.0 / table.n_grid)).max())
        raise FloatingPointError(f"a path left [-1/2, 1/2] (dt = {dt:g} against the drift's steepest "
                                 f"slope max|a'| = {slope:.3g}: dt * max|a'| = {dt * slope:.3g}); the scheme "
                                 "is unstable there, use dt well below 1/max|a'|")
    t = np.arange(n_samples) * dt_sample

    switching = None
    if eps_in is not None:
        if method.startswith("sdeint"):
            from .switching import switching_times
            switching = switching_times(out, t, eps_in)
        else:
            m = np.minimum(sw_count, cap)
            switching = SwitchingEvents(
                eps_in,
                tuple(sw_t[r, : m[r]].copy() for r in range(n_replicas)),
                tuple(sw_w[r, : m[r]].copy() for r in range(n_replicas)),
                float(t[-1]),
                bool(np.all(sw_count <= cap)),
            )
    used_seed = None if (dW is not None and method in ("em", "weak2")) else seed
    return PathResult(t, out, method, dt, used_seed, n_steps, refl, cpu, wall, switching)
