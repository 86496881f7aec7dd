"""The Langevin (diffusion) approximation of the hopping model, integrated for many
replicas.

The Ito SDE of docs/physics.md, 'The Langevin equation' (Kramers-Moyal; paper eqs.
dte and xi):

    d eps = [F(n_right) - F(n_left)] / N dt + sqrt(F(n_left) + F(n_right)) / N dW,
    n_left = N (1/2 + eps),  n_right = N (1/2 - eps),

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

:data:`METHODS` maps each name to its implementation.

Long runs
---------
em and weak2 run in chunks of at most ~2**24 steps over all replicas and return to
Python in between, so Ctrl-C interrupts within about a second and ``progress=True``
shows a bar (after a second); chunks do not change the numbers. ``record="histogram"``
keeps a summary of bounded size instead of every sample (``reduced.core.recording``). The
memory and the number of steps a call implies are checked before anything is
allocated.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from reduced.chain.exact.asymptotics import stable_asymmetry
from reduced.core import recording
from reduced.core.seeding import replica_states
from reduced.core.switching import switching_entries
from reduced.core.validation import array, check_work, choice, flux_model, integer, positive

from . import _langevin, replicas

N_GRID = 2**14  # default intervals of the drift/noise table (interpolation error 3e-8 at mu = 6)
GRID_BYTES = 96  # per grid point: a, b, the packed table and temporaries
SDEINT_COST = 1e4  # an sdeint step (Python) costs about this many numba steps
ON_GRID = 1e-9  # dt_sample / dt may miss an integer by this much (relative)


def _drift_noise(model, eps):
    """a(eps), b(eps) directly from the model's log rates (docs/physics.md, 'The
    Langevin equation')."""
    N = model.N
    eps = np.clip(np.asarray(eps, dtype=float), -0.5, 0.5)
    Fl = np.exp(model.log_rate(N * (0.5 + eps)))
    Fr = np.exp(model.log_rate(N * (0.5 - eps)))
    return (Fr - Fl) / N, np.sqrt(Fl + Fr) / N


def _n_grid(n_grid):
    n_grid = integer("n_grid", n_grid, lo=2)
    replicas.check_memory_bytes(GRID_BYTES * (n_grid + 1.0), f"n_grid = {n_grid}")
    return n_grid


@dataclass(frozen=True)
class SDETable:
    """Drift and noise tabulated on eps_i = -1/2 + i / n_grid, i = 0..n_grid.

    Attributes
    ----------
    a, b : ndarray, shape (n_grid + 1,)
        Drift and noise amplitude at the grid points (finite; b >= 0).
    source : object
        The flux model (or a description) they came from.
    """

    a: np.ndarray
    b: np.ndarray
    source: object = None

    def __post_init__(self):
        src = self.source
        if not (src is None or isinstance(src, str) or callable(getattr(src, "log_rate", None))):
            raise ValueError(f"source must be None, a description (str) or a flux model, got {self.source!r:.60}")
        a = array("a", self.a, ndim=1, min_size=3)
        b = array("b", self.b, ndim=1, lo=0.0, shape=a.shape)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    @classmethod
    def from_model(cls, model, n_grid=N_GRID):
        """Tabulate the Ito SDE of the flux ``model`` on ``n_grid`` intervals (>= 2)."""
        flux_model("model", model)
        e = cls._grid(n_grid)
        a, b = _drift_noise(model, e)
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise ValueError("model: its drift or noise is not finite on [-1/2, 1/2]")
        return cls(a, b, model)

    @classmethod
    def from_functions(cls, drift, noise, n_grid=N_GRID, source="functions"):
        """Tabulate arbitrary vectorised ``drift(eps)`` and ``noise(eps)`` on [-1/2, 1/2]."""
        for name, f in (("drift", drift), ("noise", noise)):
            if not callable(f):
                raise ValueError(f"{name} must be a callable of eps (vectorised), got {f!r}")
        e = cls._grid(n_grid)
        a = cls._values("drift", drift, e)
        b = cls._values("noise", noise, e)
        if np.any(b < 0):
            raise ValueError("noise must be >= 0 on [-1/2, 1/2]")
        return cls(a, b, source)

    @staticmethod
    def _values(name, f, e):
        try:
            v = np.broadcast_to(np.asarray(f(e), dtype=float), e.shape).copy()
        except (TypeError, ValueError) as err:
            raise ValueError(f"{name}(eps) must return numbers broadcastable to eps: {err}") from None
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{name} must be finite on [-1/2, 1/2]")
        return v

    @staticmethod
    def _grid(n_grid):
        return np.linspace(-0.5, 0.5, _n_grid(n_grid) + 1)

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
        """Interpolated (a, b) at eps (what the kernels use); eps is clipped to [-1/2, 1/2]."""
        e = np.clip(array("eps", eps), -0.5, 0.5)
        g = np.linspace(-0.5, 0.5, self.a.size)
        return np.interp(e, g, self.a), np.interp(e, g, self.b)

    def interpolation_error(self, n_test=10_001):
        """Max relative error of the interpolated a and b against the model at
        ``n_test`` points off the grid (needs a flux model as source): (err_a, err_b),
        relative to max|a| and max|b|."""
        n_test = integer("n_test", n_test, lo=3)
        replicas.check_memory_bytes(64.0 * n_test, f"n_test = {n_test}")
        if not (callable(getattr(self.source, "log_rate", None)) and hasattr(self.source, "N")):
            raise ValueError("interpolation_error needs a table made from a flux model (source)")
        e = np.linspace(-0.5, 0.5, n_test) + 0.37 / self.n_grid  # off the grid points, where the error is
        e = e[np.abs(e) < 0.5]
        a0, b0 = _drift_noise(self.source, e)
        a1, b1 = self(e)
        scale_a, scale_b = np.abs(a0).max(), np.abs(b0).max()
        return (np.abs(a1 - a0).max() / (scale_a if scale_a > 0 else 1.0),
                np.abs(b1 - b0).max() / (scale_b if scale_b > 0 else 1.0))


@dataclass(frozen=True, kw_only=True)
class LangevinResult(replicas.RunResult):
    """What :func:`simulate` returns: a ``reduced.chain.replicas.RunResult`` (method,
    seed, times, summary, sampling) with

    Attributes
    ----------
    dt : float
        Time step.
    steps : int
        Steps per replica; path-steps = steps * n_replicas.
    eps : ndarray, shape (n_replicas, n_samples), or None
        eps at the sampling times (None with ``record="histogram"``).
    reflections : ndarray, shape (n_replicas,)
        Steps that left [-1/2, 1/2] and were reflected.
    switching : SwitchingEvents or None
        Entries into the states, checked at every step (sdeint: at every sample).
    """

    dt: float
    steps: int
    eps: object
    reflections: np.ndarray
    switching: object


PathResult = LangevinResult  # its former name


@dataclass
class _Run:
    """Everything a method needs, prepared and checked by :func:`simulate`."""

    table: SDETable
    flux: object
    x0: np.ndarray
    dt: float
    n_steps: int
    stride: int
    n_samples: int
    dW: object
    eps_in: object
    seed: object
    plan: object
    hist: object
    progress: bool
    dt_sample: float

    @property
    def t_last(self):
        """Time of the last sample."""
        return (self.n_samples - 1) * self.dt_sample


class Numba:
    """em and weak2: the chunked numba kernel ``_langevin.integrate``."""

    cost = 1.0  # work units per step
    summarizes = True

    def __init__(self, scheme):
        self.scheme = scheme

    def __call__(self, run, state):
        R = run.x0.shape[0]
        e_in = math.inf if run.eps_in is None else run.eps_in
        carry = _langevin.new_carry(run.x0, e_in, run.stride)
        rec = run.plan.recording(float, float(run.x0[0]), 0.0, None if run.hist is None else run.hist.edges())
        sw = run.plan.switching(-e_in, e_in)
        dW = np.zeros((1, 1)) if run.dW is None else run.dW
        sde = _langevin.sde(run.table.packed(), run.dt, self.scheme)
        steps = _langevin.Steps(run.n_steps, run.stride, replicas.chunk(R), run.dW is not None, dW)
        replicas.run_chunks(lambda: _langevin.integrate(carry, state, sde, steps, rec, sw),
                            lambda: float(carry["j"].sum() * run.dt), R * run.n_steps * run.dt, run.progress, "t")
        summary = None
        if run.hist is not None:
            summary = recording.summary_from_kernel(rec.hist, rec.mom, rec.bounds, edges=rec.edges, scale=1.0,
                                                    shift=rec.shift, mid=0.0, dt_sample=run.dt_sample,
                                                    n_samples=run.n_samples, discard=run.hist.discard, outside=True)
        switching = replicas.switching_events(run.eps_in, sw.t, sw.w, carry["switches"], run.t_last)
        return (rec.out if run.hist is None else None), summary, switching, carry["reflections"].copy(), \
            int(carry["escaped"].sum())


class Sdeint:
    """sdeint's ``itoEuler`` / ``itoSRI2`` on a and b evaluated from the model (no
    table), one replica at a time: the slow reference, which keeps its samples."""

    cost = SDEINT_COST
    summarizes = False

    def __init__(self, name):
        self.name = name

    def __call__(self, run, state):
        import sdeint

        ab = run.table if run.flux is None else (lambda y: _drift_noise(run.flux, y))

        def f(y, t):
            y = np.asarray(y, dtype=float)
            if np.any(np.abs(y) > 0.5):
                raise FloatingPointError("sdeint path left [-1/2, 1/2] (sdeint does not reflect)")
            return ab(y)[0]

        def G(y, t):
            return ab(np.asarray(y, dtype=float))[1].reshape(1, 1)

        integrate = getattr(sdeint, self.name)
        R = run.x0.size
        tspan = np.linspace(0.0, run.n_steps * run.dt, run.n_steps + 1)
        out = np.empty((R, run.n_samples))
        bar = replicas.bar(run.progress, R, "replica")
        try:
            for r in range(R):
                gen = np.random.default_rng(run.seed.replica(r))
                dw = (gen.normal(0.0, math.sqrt(run.dt), (run.n_steps, 1)) if run.dW is None
                      else run.dW[r].reshape(-1, 1))
                kw = {"generator": gen} if self.name == "itoSRI2" else {}
                out[r] = integrate(f, G, np.array([run.x0[r]]), tspan, dW=dw, **kw)[:: run.stride, 0]
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
        t = np.arange(run.n_samples) * run.dt_sample
        switching = None if run.eps_in is None else switching_entries(out, t, run.eps_in)
        return out, None, switching, np.zeros(R, dtype=np.int64), int(np.sum(np.abs(out) > 0.5))


METHODS = {"em": Numba(_langevin.EM), "weak2": Numba(_langevin.WEAK2),
           "sdeint-euler": Sdeint("itoEuler"), "sdeint-sri2": Sdeint("itoSRI2")}


def check_step(model, dt, n_grid):
    """Refuse what would be a silent wrong answer at a stable state eps*:

    - a step longer than the linear relaxation time 1/|a'(eps*)|: beyond it the schemes
      do not approximate the SDE (Euler-Maruyama is unstable for |a'| dt > 2 and its
      stationary variance is off by 1/(1 - |a'| dt / 2) below);
    - a drift table coarser than the well: an interval 1/n_grid wider than the
      linear-noise std 1/sqrt(N s) (at large mu and N the well is a few 1e-6 wide);
      not for a well at the wall (``at_wall``: closer to it than double precision
      resolves), where the reflection holds the path at eps = +-1/2 for any table.

    |a'(eps*)| = F(n_left*) s / N with s the fixed point's stiffness
    (``reduced.chain.exact.FixedPoint``)."""
    from .exact import fixed_points
    N = model.N
    for p in fixed_points(model):
        if p.stable and math.isfinite(p.stiffness) and p.stiffness > 0:
            rate = float(np.exp(model.log_rate(np.array([N * (0.5 + p.eps)]))[0])) * p.stiffness / N
            if rate * dt > 1.0:
                raise ValueError(f"dt = {dt:g} exceeds the relaxation time 1/|a'| = {1.0 / rate:.3g} of the "
                                 f"stable state eps = {p.eps:.4g}: the integrators need dt * |a'| <= 1 "
                                 "(use dt well below it; the bias grows like |a'| dt)")
            sd = 1.0 / math.sqrt(N * p.stiffness)
            if 1.0 / n_grid > sd and not p.at_wall:
                raise ValueError(f"n_grid = {n_grid} is too coarse for the stable state eps = {p.eps:.6g}: its "
                                 f"width (std {sd:.3g}) is below the table interval {1.0 / n_grid:.3g}; "
                                 f"use n_grid >= {2 ** math.ceil(math.log2(2.0 / sd))}")


def step_grid(t_end, dt, dt_sample, n_replicas):
    """(dt, stride, n_steps): dt in (0, dt_sample], dt_sample = stride dt, n_steps =
    round(t_end / dt) cut down to whole sampling intervals."""
    dt = positive("dt", dt)
    if dt > dt_sample:
        raise ValueError(f"dt must lie in (0, dt_sample={dt_sample:g}], got {dt!r}")
    # before rounding: t_end / dt may exceed every integer type (or be inf)
    check_work(n_replicas * t_end / dt, f"t_end / dt = {t_end / dt:.3g} steps with n_replicas = {n_replicas}",
               "shorten t_end, raise dt or use fewer replicas")
    stride = round(dt_sample / dt)
    if abs(stride * dt - dt_sample) > ON_GRID * dt_sample:
        raise ValueError(f"dt_sample must be an integer multiple of dt, got {dt_sample!r} / {dt!r}")
    n_steps = round(t_end / dt)
    return dt, stride, n_steps - n_steps % stride


def _start_eps(eps0, flux, n_replicas):
    """eps per replica: ``eps0`` (one value or one per replica, in [-1/2, 1/2]) or, by
    default, the upper stable state eps* (0 if the symmetric state is stable or there is
    no flux model)."""
    if eps0 is None:
        e = None if flux is None else stable_asymmetry(flux)
        return np.full(n_replicas, 0.0 if e is None else e)
    x0 = array("eps0", eps0, lo=-0.5, hi=0.5, ndim_max=1)
    if x0.ndim == 1 and x0.size != n_replicas:
        raise ValueError(f"eps0 must be one value or one per replica (n_replicas = {n_replicas}), "
                         f"got shape {x0.shape}")
    return np.broadcast_to(x0, (n_replicas,)).copy()


def simulate(model, t_end, dt, dt_sample, *, method="em", n_replicas=1, eps0=None, rng=None,
             dW=None, eps_in="auto", n_grid=N_GRID, max_switches=None, record="samples", progress=True):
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
        Sampling interval, in (0, t_end], an integer multiple of dt (to 1e-9 relative).
    method : {"em", "weak2", "sdeint-euler", "sdeint-sri2"}
        The keys of :data:`METHODS`.
    n_replicas : int
        Number of independent replicas, >= 1 (parallel over cores for em/weak2).
    eps0 : float or array_like, optional
        Initial eps, one for all or one per replica, in [-1/2, 1/2]; default the upper
        stable state eps* (1/2 if it is the wall; 0 if the symmetric state is stable).
    rng : None, int, SeedSequence or Generator
        Source of the replica streams (one child SeedSequence per replica).
    dW : array_like, shape (n_replicas, n_steps), optional
        Injected Wiener increments (variance dt each); then ``rng`` is not used by
        em/weak2 (weak2 uses them in place of its three-point increments).
    eps_in : "auto", float or None
        Hysteresis threshold for the switching events (see ``reduced.core.switching``).
    n_grid : int
        Intervals of the drift/noise table, >= 2 (ignored when ``model`` is an SDETable).
    max_switches : int, optional
        Switching entries stored per replica (default: 100000, fewer for many replicas
        so that the buffers stay below 2**22 entries in all).
    record : "samples", "histogram" or recording.Histogram
        Keep every sample (``eps``), or (em, weak2) a summary of bounded size
        (``summary``: a histogram of eps and block sums for
        ``reduced.core.estimators.batch_means``).
    progress : bool
        Show a tqdm progress bar on runs longer than a second.

    Returns
    -------
    LangevinResult
    """
    method = choice("method", method, tuple(METHODS))
    impl = METHODS[method]
    t_end, dt_sample = replicas.run_length(t_end, dt_sample)
    n_replicas = replicas.replicas(n_replicas)
    dt, stride, n_steps = step_grid(t_end, dt, dt_sample, n_replicas)
    if isinstance(model, SDETable):
        flux, n_grid = None, model.n_grid
    else:
        flux_model("model", model)
        flux, n_grid = model, _n_grid(n_grid)
    eps_in = replicas.threshold(eps_in, flux)
    cap = replicas.switch_capacity(max_switches, n_replicas, eps_in)
    hist = recording.spec(record)
    if hist is not None and not impl.summarizes:
        raise ValueError(f"record='histogram' is available for em and weak2; method {method!r} is a "
                         "reference that keeps its samples")
    progress = replicas.progress_flag(progress)
    n_samples = n_steps // stride + 1
    n_columns = 0 if hist is None else hist.edges().size + 1
    plan = replicas.Plan(n_replicas, n_samples, cap, hist, n_columns, 8, GRID_BYTES * (n_grid + 1.0),
                          f"n_grid = {n_grid}")
    check_work(n_replicas * (n_steps * impl.cost + replicas.REPLICA_WORK),
               f"t_end / dt = {n_steps:.3g} steps with n_replicas = {n_replicas} and method {method!r}" +
               ("" if impl.cost == 1 else f" (sdeint: ~{SDEINT_COST:g} times a numba step)"),
               "shorten t_end, raise dt or use fewer replicas")
    x0 = _start_eps(eps0, flux, n_replicas)
    if dW is not None:
        dW = array("dW", dW, shape=(n_replicas, n_steps))
    table = model if flux is None else SDETable.from_model(flux, n_grid)
    if flux is not None:
        check_step(flux, dt, table.n_grid)
    state, seed = replica_states(rng, n_replicas)
    run = _Run(table, flux, x0, dt, n_steps, stride, n_samples, dW, eps_in, seed, plan, hist, progress,
               dt_sample)

    c0, w0 = time.process_time(), time.perf_counter()
    out, summary, switching, refl, escaped = impl(run, state)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    if escaped:  # a step overshot past the far wall: unstable dt
        slope = float(np.abs(np.gradient(table.a, 1.0 / table.n_grid)).max())
        raise FloatingPointError(f"a path left [-1/2, 1/2] (dt = {dt:g} against the drift's steepest "
                                 f"slope max|a'| = {slope:.3g}: dt * max|a'| = {dt * slope:.3g}); the scheme "
                                 "is unstable there, use dt well below 1/max|a'|")
    used_seed = None if (dW is not None and isinstance(impl, Numba)) else seed
    return LangevinResult(t=None if out is None else np.arange(n_samples) * dt_sample, eps=out, method=method, dt=dt,
                          seed=used_seed, steps=n_steps, reflections=refl, cpu_time=cpu, wall_time=wall,
                          switching=switching, summary=summary, dt_sample=dt_sample, n_samples=n_samples)
