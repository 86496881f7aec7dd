"""The Langevin (diffusion) approximation of the hopping chain on K compartments.

The chain moves one disc at a time through slit s (from compartment a to b) at rate
F_s(N_a), and back at F_s(N_b). Its Kramers-Moyal expansion to second order is the Ito
SDE with one independent Wiener process W_s per slit,

    dN_b = [F_s(N_a) - F_s(N_b)] dt + sqrt(F_s(N_a) + F_s(N_b)) dW_s,   dN_a = -(the same),

summed over the slits of each compartment: a diffusion in the K - 1 dimensions of the
simplex sum_k N_k = N, the K-compartment form of docs/physics.md, 'The Langevin
equation'. For K = 2 in a row it is ``reduced.chain.langevin``'s SDE in n_left = N_0 =
N (1/2 + eps), with that module's dW equal to -dW_0 here (its eps grows when a disc
enters compartment 0; slit 0's dW_0 carries discs from 0 to 1). Its mean-field limit is
``reduced.compartments.meanfield.flow``; its stationary law approaches the chain's exact
law (``reduced.compartments.law``) as N grows, with differences of relative order 1/N
in the moments (the diffusion approximation drops the third and higher jump moments).

Integration (``_langevin.em``): Euler-Maruyama (weak order 1) on a table of each slit's
F at n_i = i N / M, i = 0..M (M = ``n_grid``, default 2**14 as ``reduced.chain.langevin``),
read by linear interpolation. Every slit's transfer is subtracted from one compartment
and added to the other, so sum N stays N up to rounding. A compartment pushed below 0
is reflected (N_k -> -N_k, the 2 |N_k| discs this adds taken from its neighbours in
proportion to their occupations, or from every compartment if the neighbours hold
too few; for K = 2 the mirror at eps = +-1/2 of
``reduced.chain.langevin``). Reflection acts within O(sqrt(dt)) of a face of the simplex; its
details change the law only there, at the order of the step's bias. The step is
refused where it would be unstable: ``dt * G > 1``, G = max_k sum over the slits of k
of 2 max_n |F_s'(n)| (a Gershgorin bound on the drift's Jacobian over the whole simplex,
so a step is below every relaxation time the flow has).

Receiver-dependent fluxes (``log_rate_pair``) are not integrated here (their F is a
function of two counts): use the SSA (``reduced.compartments.gillespie``).

Long runs as ``reduced.chain.langevin``: chunks of ~2**24 steps over all replicas return to
Python (Ctrl-C, ``progress=``); replicas get SeedSequence streams (``rng=``, recorded in
``seed``); ``dW=`` injects the increments (tests compare paths); ``record="histogram"``
keeps, per replica, the histogram of the cluster fraction max_k N_k / N and its block
sums (``reduced.core.recording``; the Summary's "eps" there is the cluster fraction) instead
of every composition, so memory does not grow with t_end.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from reduced.chain import replicas
from reduced.chain._langevin import Steps
from reduced.chain.langevin import N_GRID, step_grid
from reduced.core import _recording, recording
from reduced.core.seeding import replica_states
from reduced.core.validation import array, check_memory, instance, integer

from . import _langevin
from .geometry import Compartments
from .gillespie import default_start

__all__ = ["LangevinResult", "LangevinRun", "simulate", "step_limit"]

SUM_TOL = 1e-9  # n0 must sum to N to this relative precision


@dataclass(frozen=True, kw_only=True)
class LangevinResult(replicas.RunResult):
    """What :func:`simulate` returns: a ``reduced.chain.replicas.RunResult`` (method,
    seed, times, summary, sampling; here the summary
    is the histogram of the cluster fraction max_k N_k / N with its block sums, and the
    seed None with injected ``dW``) and

    Attributes
    ----------
    counts : ndarray of float, shape (n_replicas, n_samples, K), or None
        The compositions (real; each sums to N up to rounding); None with
        ``record="histogram"``.
    K, N : int
    ring : bool
    dt : float
        Time step.
    steps : int
        Steps per replica.
    reflections : ndarray, shape (n_replicas,)
        Reflections at N_k = 0 made.
    last : ndarray, shape (n_replicas, K)
        The compositions at the last sample.
    """

    counts: np.ndarray
    K: int
    N: int
    ring: bool
    dt: float
    steps: int
    reflections: np.ndarray
    last: np.ndarray = None

    @property
    def cluster(self):
        """max_k N_k / N at the sampling times, shape (n_replicas, n_samples) (None
        without samples)."""
        return None if self.counts is None else self.counts.max(axis=2) / self.N

    @property
    def final(self):
        """The compositions at the last sample, shape (n_replicas, K) (a start ``n0``
        for a next call)."""
        return self.last.copy()


LangevinRun = LangevinResult  # its former name


def _tables(comp, n_grid):
    """(tab (n_models, M + 1, 2), row per slit, max |F_s'| per slit)."""
    if comp.pair:
        raise ValueError("compartments: a receiver-dependent flux (log_rate_pair) has no one-count F to "
                         "tabulate for the Langevin equation; use reduced.compartments.gillespie (the SSA)")
    M, N = n_grid, comp.N
    check_memory(8.0 * 4 * comp.n_slits * (M + 1.0), f"the flux tables (n_grid = {M}, {comp.n_slits} slits)")
    n = np.linspace(0.0, N, M + 1)
    models, row = [], np.zeros(comp.n_slits, np.int64)
    for s, m in enumerate(comp.flux):
        ids = [i for i, mm in enumerate(models) if mm is m]
        if not ids:
            models.append(m)
            ids = [len(models) - 1]
        row[s] = ids[0]
    tab = np.zeros((len(models), M + 1, 2))
    for i, m in enumerate(models):
        s = int(np.nonzero(row == i)[0][0])
        with np.errstate(under="ignore"):
            F = np.exp(comp.log_rate_pairs(s, n, n))
        F[0] = 0.0  # an empty compartment emits nothing
        if not np.all(np.isfinite(F)):
            raise ValueError(f"compartments: flux[{s}] is not finite on [0, N]")
        tab[i, :, 0] = F
        tab[i, :-1, 1] = np.diff(F)
    slope = np.abs(tab[:, :-1, 1]).max(axis=1) * M / N
    return tab, row, slope[row]


def step_limit(compartments, n_grid=N_GRID):
    """The longest step :func:`simulate` accepts: 1 / G, G = max_k sum over the slits of
    k of 2 max_n |F_s'(n)| (F' from the table on ``n_grid`` intervals)."""
    comp = instance("compartments", compartments, Compartments)
    _, _, slope = _tables(comp, integer("n_grid", n_grid, lo=2))
    G = np.zeros(comp.K)
    for s, (a, b) in enumerate(comp.slits):
        G[a] += 2.0 * slope[s]
        G[b] += 2.0 * slope[s]
    g = float(G.max())
    return math.inf if g == 0 else 1.0 / g


def _start(comp, n0, n_replicas):
    if n0 is None:
        return np.broadcast_to(default_start(comp).astype(float), (n_replicas, comp.K)).copy()
    a = array("n0", n0, lo=0.0, hi=float(comp.N))
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != comp.K or a.shape[0] not in (1, n_replicas):
        raise ValueError(f"n0 must be one composition ({comp.K} counts) or one per replica (shape "
                         f"({n_replicas}, {comp.K})), got shape {np.shape(n0)}")
    dev = np.abs(a.sum(axis=1) - comp.N)
    if np.any(dev > SUM_TOL * comp.N):
        raise ValueError(f"n0 must sum to N = {comp.N} (each composition), got sums "
                         f"{sorted(set(np.round(a.sum(axis=1), 9).tolist()))[:4]}")
    return np.broadcast_to(a, (n_replicas, comp.K)).copy()


def simulate(compartments, t_end, dt, dt_sample, *, n_replicas=1, n0=None, rng=None, dW=None, n_grid=N_GRID,
             method="em", record="samples", progress=True):
    """Integrate independent replicas of the Langevin equation on K compartments.

    Parameters
    ----------
    compartments : Compartments
        Geometry (row or ring) and the flux model of each slit (emitter-only models).
    t_end : float
        Duration, > 0, in the flux models' time unit.
    dt : float
        Time step in (0, dt_sample], at most :func:`step_limit`; the run has round(t_end
        / dt) steps, cut down to whole sampling intervals.
    dt_sample : float
        Sampling interval in (0, t_end], an integer multiple of dt (to 1e-9 relative).
        Samples at 0, dt_sample, ...
    n_replicas : int
        Independent replicas (>= 1), in parallel over the cores.
    n0 : array_like, shape (K,) or (n_replicas, K), optional
        Initial compositions, real, >= 0, each summing to N (to 1e-9 relative); default
        the uniform state of ``simulate.default_start``.
    rng : None, int, SeedSequence or Generator
        Source of the replica streams (one child SeedSequence per replica).
    dW : array_like, shape (n_replicas, n_steps, n_slits), optional
        Injected Wiener increments (variance dt each), slit s of ``compartments.slits``
        carrying discs from slits[s, 0] to slits[s, 1]; ``rng`` is then not used.
    n_grid : int
        Intervals of the flux tables over [0, N], >= 2.
    method : {"em"}
        Euler-Maruyama.
    record : "samples", "histogram" or recording.Histogram
        Keep every composition (``counts``), or per replica the histogram of the cluster
        fraction max_k N_k / N and its block sums (``summary``), whose size does not grow
        with t_end. The histogram's ``bins``: a number of equal bins on [1/K, 1] (the
        range of the cluster fraction), or increasing edges (samples outside them are
        counted in ``Summary.below`` and ``above``).
    progress : bool
        A tqdm bar on runs longer than a second.

    Returns
    -------
    LangevinResult
    """
    comp = instance("compartments", compartments, Compartments)
    if method != "em":
        raise ValueError(f"method must be 'em', got {method!r}")
    t_end, dt_sample = replicas.run_length(t_end, dt_sample)
    n_replicas = replicas.replicas(n_replicas)
    dt, stride, n_steps = step_grid(t_end, dt, dt_sample, n_replicas)
    n_grid = integer("n_grid", n_grid, lo=2)
    progress = replicas.progress_flag(progress)
    K, n_sl = comp.K, comp.n_slits
    replicas.check_run_work(n_replicas * n_steps * n_sl, f"t_end / dt = {n_steps:.3g} steps of {n_sl} slits with "
                             f"n_replicas = {n_replicas}")
    n_samples = n_steps // stride + 1
    hist = recording.spec(record)
    edges = np.zeros(2) if hist is None else _cluster_edges(hist, K)
    plan = replicas.Plan(n_replicas, n_samples, 1, hist, edges.size + 1, 8.0 * K,
                          0.0 if dW is None else 8.0 * n_replicas * n_steps * n_sl,
                          "" if dW is None else f"dW of {n_steps} steps")
    tab, row, _ = _tables(comp, n_grid)
    limit = step_limit(comp, n_grid)
    if dt > limit:
        raise ValueError(f"dt = {dt:g} exceeds the step limit {limit:.3g} (1 / G, G = max_k sum of 2 max|F'| over "
                         "the slits of k): Euler-Maruyama would be unstable; use a smaller dt")
    x = _start(comp, n0, n_replicas)
    if dW is not None:
        dW = array("dW", dW, shape=(n_replicas, n_steps, n_sl))
    state, seed = replica_states(rng, n_replicas)
    carry = np.zeros(n_replicas, dtype=_langevin.CARRY)
    carry["countdown"] = stride
    shift = float(x[0].max() / comp.N)  # the first sample's cluster fraction: block sums near 0
    if hist is None:
        rec = _recording.Recording(_recording.SAMPLES, np.empty((n_replicas, n_samples, K)), np.zeros((1, 1), np.int64),
                                   np.zeros((1, 1, 4)), np.zeros(2, np.int64), shift, 0.0, edges)
    else:
        mode, _, h, mom, bounds = plan.arrays(float)
        rec = _recording.Recording(mode, np.empty((1, 1, 1)), h, mom, bounds, shift, 0.0, edges)
    src = np.ascontiguousarray(comp.slits[:, 0], dtype=np.int64)
    dst = np.ascontiguousarray(comp.slits[:, 1], dtype=np.int64)
    slits = _langevin.Slits(tab, row, src, dst, float(comp.N), dt)
    steps = Steps(n_steps, stride, max(replicas.chunk(n_replicas) // n_sl, 1), dW is not None,
                  np.zeros((1, 1, 1)) if dW is None else dW)
    c0, w0 = time.process_time(), time.perf_counter()
    replicas.run_chunks(lambda: _langevin.em(carry, x, state, slits, steps, rec),
                        lambda: float(carry["j"].sum() * dt), n_replicas * n_steps * dt, progress, "t")
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    if carry["escaped"].sum():
        raise FloatingPointError(f"a path left the simplex N_k >= 0 (dt = {dt:g}, step limit {limit:.3g}); the "
                                 "step is too long there, use a smaller dt")
    summary = None
    if hist is not None:
        summary = recording.summary_from_kernel(rec.hist, rec.mom, rec.bounds, edges=edges, scale=1.0, shift=shift,
                                                mid=0.0, dt_sample=dt_sample, n_samples=n_samples,
                                                discard=hist.discard, outside=True)
    samples = hist is None
    return LangevinResult(t=np.arange(n_samples) * dt_sample if samples else None, counts=rec.out if samples else None,
                          K=K, N=comp.N, ring=comp.ring, method="em", dt=dt, seed=None if dW is not None else seed,
                          steps=n_steps, reflections=carry["reflections"].copy(), cpu_time=cpu, wall_time=wall,
                          dt_sample=dt_sample, n_samples=n_samples, summary=summary, last=x.copy())


def _cluster_edges(hist, K):
    """Bin edges of the cluster fraction: ``hist.bins`` equal bins on [1/K, 1], or the
    edges given."""
    if isinstance(hist.bins, np.ndarray):
        return np.asarray(hist.bins, dtype=float)
    return np.linspace(1.0 / K, 1.0, int(hist.bins) + 1)
