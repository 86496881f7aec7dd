"""Gillespie simulation of the hopping chain on K compartments.

The state is the composition (N_0, ..., N_{K-1}), sum N; one disc crosses slit s from
compartment a to its neighbour b at the rate F_s(N_a) of the slit's flux model (or
F_s(N_a, N_b) for a model with ``log_rate_pair``): the chain whose exact law is
``reduced.compartments.law`` (product form) or ``lattice`` (the generator), and whose
mean-field flow is ``meanfield``. For K = 2 in a row it is the two-compartment chain of
``reduced.chain.gillespie`` with n_left = N_0, and a fresh run gives that module's
trajectories exactly (same seed, same numbers: the kernel takes the same step on the
same tables).

Method (:data:`METHODS`)
------------------------
``"ssa"``: the exact direct method, one uniform per event (``_kernels.ssa``): the
uniform picks a compartment by its total out-rate (K weights) and then one of its slits;
a jump changes two occupations, so only the two compartments' rates (and, for
receiver-dependent fluxes, those of the compartments emitting into them) are looked up
again in the rate tables. The tables hold every rate the chain can meet, built once in
log space: log F_s(n), n = 0..N, per distinct model, or, for receiver-dependent models,
log F_s(n_from, n_to) on the (N + 1)^2 pairs (refused, with the memory it would take,
when that does not fit). Time runs in units of 1/R_max, R_max a power of two at least
the largest channel rate, as in ``reduced.chain.gillespie``.

Continuation and schedules
--------------------------
A run ends in a :class:`ChainState` (``ChainResult.final``): the compositions, the replica
streams, the jump each replica had drawn and not made, the time. ``simulate(...,
start=state)`` continues from it, with the same flux models or others: a schedule of
piecewise constant flux models (a slow ramp of the slit height) is a sequence of calls
(:func:`ramp`). With the same ``Compartments`` object the drawn jump is made, so a run
split in two is the one long run, number for number; with other models it is dropped
and drawn again from the switch time, which is exact (the holding time is memoryless).
A continued run samples at t_start + dt_sample, t_start + 2 dt_sample, ..., so the
samples of consecutive calls join without repeating one.

Long runs, as ``reduced.chain.gillespie``: chunks of ~2**24 events return to Python (Ctrl-C,
``progress=``); ``record="histogram"`` keeps, per replica, the histogram of the cluster
max_k N_k and its block sums (``reduced.core.recording``; the Summary's "eps" there is the
cluster fraction max_k N_k / N) instead of every composition; memory and work are
checked before anything is allocated.

``"tau-leap"``: Poisson tau-leaping for large N (``_kernels.tau_leap``): a leap of
length tau draws a Poisson number of jumps for every channel. The leap rule is
``reduced.chain.gillespie.leap_lengths``' applied per compartment at the current state (the
expected change and standard deviation of every N_k at most max(tau_error N_k / 2, 1),
after Cao, Gillespie and Petzold, J. Chem. Phys. 124, 044109 (2006)), and tau at most
tau_error / lambda, lambda = max_k sum over the channels touching k of |dF/dn| (a
Gershgorin bound on the drift's Jacobian: a leap shorter than the fastest local
relaxation, so the scheme is a stable Euler-like step; the relative bias of the
stationary variance is about tau_error / 2). Leaps end on the sampling times. Where a
leap would hold fewer than 10 events the kernel takes exact SSA steps. A compartment
left below 0 by a leap is clipped by undoing jumps out of it (sum N is kept; such leaps
count in ``ChainResult.clipped``). A split tau-leap run is the long run too.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from reduced.chain import _gillespie as _chain, replicas
from reduced.chain._gillespie import HOLD_MAX
from reduced.core import _recording, recording
from reduced.core.seeding import SeedInfo, replica_states
from reduced.core.validation import check_memory, choice, instance, integer_array, real

from . import _gillespie as _kernels
from .geometry import Compartments

__all__ = ["ChainState", "ChainResult", "ChainRun", "Ramp", "simulate", "ramp", "default_start", "METHODS"]

_LN2 = math.log(2.0)
ON_GRID = 1e-12  # t_end / dt_sample may miss an integer by this much (relative) and still count
SAMPLE_BYTES = 8  # per count kept


def default_start(compartments):
    """The default composition: N // K discs in each compartment, one more in each of the
    first N % K (the uniform state, as near as counts allow)."""
    comp = instance("compartments", compartments, Compartments)
    q, rem = divmod(comp.N, comp.K)
    c = np.full(comp.K, q, dtype=np.int64)
    c[:rem] += 1
    return c


def _padded(lists, pad):
    """Lists of indices as a 2D array of one width, short rows filled with ``pad``."""
    out = np.full((len(lists), max(1, max(len(x) for x in lists))), pad, np.int64)
    for i, x in enumerate(lists):
        out[i, :len(x)] = x
    return out


class Tables:
    """The rate tables of one ``Compartments`` for the kernels (log space -> scaled)."""

    def __init__(self, comp, general=False):
        self.comp = comp
        K, N, slits = comp.K, comp.N, comp.slits
        self.two = K == 2 and not comp.ring and not comp.pair and not general
        n_ch = 2 * comp.n_slits
        # channel 2 s: a -> b through slit s, 2 s + 1: b -> a; then one padding channel out
        # of a padding compartment K that stays empty (rate 0), so that every index list
        # of the kernel has a fixed width
        self.src = np.full(n_ch + 1, K, np.int64)
        self.dst = np.full(n_ch + 1, K, np.int64)
        self.src[0:n_ch:2], self.dst[0:n_ch:2] = slits[:, 0], slits[:, 1]
        self.src[1:n_ch:2], self.dst[1:n_ch:2] = slits[:, 1], slits[:, 0]
        # by compartment, for the SSA: compartment a's j-th out-channel leads to nbr[a, j]
        # (padding: the empty compartment K, rate 0); a jump changes the rates out of the
        # two compartments it joins and, for receiver-dependent fluxes, out of the
        # compartments emitting into them (near)
        outs = [[c for c in range(n_ch) if self.src[c] == a] for a in range(K + 1)]
        self.nbr = _padded([[int(self.dst[c]) for c in o] for o in outs], K)
        emitters = [[a] + ([int(self.src[c]) for c in range(n_ch) if self.dst[c] == a] if comp.pair else [])
                    for a in range(K + 1)]
        self.near = _padded(emitters, K)
        self.deg = np.array([len(o) for o in outs], np.int64)
        if self.two:
            from reduced.chain.gillespie import chain_tables  # the two-compartment chain's own tables
            ct = chain_tables(comp.flux[0])
            self.scale_exp = ct.scale_exp
            self.p_up, self.hold = ct.p_up, ct.hold
            with np.errstate(divide="ignore"):
                self.inv_up = 1.0 / ct.p_up
                self.inv_dn = 1.0 / (1.0 - ct.p_up)
            self.max_rate = 2.0
            self.bundle = _chain.Tables(self.p_up, self.inv_up, self.inv_dn, self.hold)
            return
        models, row = [], np.zeros(n_ch + 1, np.int64)
        for c in range(n_ch):
            m = comp.flux[c // 2]
            ids = [i for i, mm in enumerate(models) if mm is m]
            if not ids:
                models.append(m)
                ids = [len(models) - 1]
            row[c] = ids[0]
        self.row = row
        if comp.pair:
            check_memory(3 * 8.0 * len(models) * (N + 1.0) ** 2,
                         f"the receiver-dependent rate tables ({len(models)} model(s) on (N + 1)^2 = "
                         f"{(N + 1.0) ** 2:.3g} pairs, N = {N})", "use fewer discs or an emitter-only flux model")
            nf, nt = np.meshgrid(np.arange(N + 1.0), np.arange(N + 1.0), indexing="ij")
            s_of = [next(c // 2 for c in range(n_ch) if row[c] == i) for i in range(len(models))]
            logs = np.stack([comp.log_rate_pairs(s, nf, nt).ravel() for s in s_of])
            logs[:, : N + 1] = -np.inf  # n_from = 0: nothing to emit
            self.m_from, self.m_to = N + 1, 1
        else:
            s_of = [next(c // 2 for c in range(n_ch) if row[c] == i) for i in range(len(models))]
            logs = np.stack([comp.log_rates(s) for s in s_of])
            logs[:, 0] = -np.inf
            self.m_from, self.m_to = 1, 0
        if np.any(np.isnan(logs)) or np.any(logs == np.inf):
            raise ValueError("the flux models' log rates must be finite or -inf")
        top = float(np.max(logs))
        if not math.isfinite(top):
            raise ValueError("the flux models give no positive rate (every state would be absorbing)")
        self.scale_exp = int(math.ceil(top / _LN2))
        with np.errstate(under="ignore"):
            # and a last row of zeros: the rates of the padding channels
            self.tab = np.vstack([np.exp(logs - self.scale_exp * _LN2), np.zeros((1, logs.shape[1]))])
        self.rowk = _padded([[int(row[c]) for c in o] for o in outs], len(models))
        # one emitter-only model: every channel out of a holds F(N_a) (at most two: row, ring)
        self.one = len(models) == 1 and not comp.pair and self.nbr.shape[1] <= 2
        self.max_rate = float(n_ch)
        self.bundle = _kernels.Rates(self.tab, self.row, self.src, self.dst, self.rowk, self.nbr, self.near, self.deg,
                                     self.one, self.m_from, self.m_to)

    @property
    def time_scale(self):
        return math.ldexp(1.0, self.scale_exp)

    def scratch(self, n):
        """The SSA's ``Scratch`` for n replicas or lanes (its kernels allocate nothing)."""
        K1, D = self.nbr.shape
        return _kernels.Scratch(np.zeros((n, K1)), np.zeros((n, K1, D)))


@dataclass(frozen=True)
class ChainState:
    """Where a run ended, to continue it (``simulate(..., start=state)``).

    Attributes
    ----------
    counts : ndarray of int, shape (n_replicas, K)
        The compositions at time ``t``.
    t : float
        The time the run ended (its last sampling time), in the flux models' unit.
    compartments : Compartments
        The chain it ran.
    seed : SeedInfo
        Where the replica streams came from.
    method : str
    streams, carry : ndarray
        The generator states and the kernels' carried state (private).
    scale_exp, t0, k0, dt_sample :
        The kernel's clock (private): samples were at ``(t0 + (k0 + k) dt_s) / 2**scale_exp``.
    """

    counts: np.ndarray
    t: float
    compartments: Compartments
    seed: SeedInfo
    method: str
    streams: np.ndarray
    carry: np.ndarray
    scale_exp: int
    t0: float
    k0: int
    dt_sample: float

    @property
    def n_replicas(self):
        return self.counts.shape[0]


@dataclass(frozen=True, kw_only=True)
class ChainResult(replicas.RunResult):
    """What :func:`simulate` returns: a ``reduced.chain.replicas.RunResult`` (method,
    seed, times, summary, sampling; here the summary
    is the histogram of max_k N_k, one bin per count, edges in the cluster fraction
    max_k N_k / N, with its block sums) and

    Attributes
    ----------
    counts : ndarray of int, shape (n_replicas, n_samples, K), or None
        The compositions at the sampling times (None with ``record="histogram"``).
    K, N : int
    ring : bool
    events : ndarray, shape (n_replicas,)
        Jumps made in this call.
    leaps, clipped : ndarray, shape (n_replicas,)
        Tau-leaps and clipped leaps (zeros for SSA).
    final : ChainState
        Where the run ended, to continue it.
    """

    counts: object
    K: int
    N: int
    ring: bool
    events: np.ndarray
    leaps: np.ndarray
    clipped: np.ndarray
    final: ChainState

    @property
    def cluster(self):
        """max_k N_k / N at the sampling times, shape (n_replicas, n_samples) (None
        without samples)."""
        return None if self.counts is None else self.counts.max(axis=2) / self.N


ChainRun = ChainResult  # its former name


def _start_counts(comp, n0, n_replicas):
    if n0 is None:
        return np.broadcast_to(default_start(comp), (n_replicas, comp.K)).copy()
    a = integer_array("n0", n0, lo=0, hi=comp.N)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != comp.K or a.shape[0] not in (1, n_replicas):
        raise ValueError(f"n0 must be one composition ({comp.K} counts) or one per replica (shape "
                         f"({n_replicas}, {comp.K})), got shape {np.shape(n0)}")
    sums = a.sum(axis=1)
    if np.any(sums != comp.N):
        raise ValueError(f"n0 must sum to N = {comp.N} (each composition), got sums {sorted(set(sums.tolist()))}")
    return np.broadcast_to(a, (n_replicas, comp.K)).astype(np.int64)


class SSA:
    """The exact direct method (``_kernels.ssa``; ``_kernels.ssa_two`` for K = 2 in a row)."""

    general = False  # K = 2 in a row runs on the two-compartment chain's tables

    def __init__(self, tabs, tau_error):
        self.tabs = tabs
        # the budget checks' span: at most K D channels of rate <= 1 (the chain: R <= 1)
        self.rate_bound = 1 if tabs.two else (tabs.nbr.shape[0] - 1) * tabs.nbr.shape[1]
        self.scratch = None

    def __call__(self, carry, counts, state, clock, rec):
        tb = self.tabs
        if tb.two:
            return _kernels.ssa_two(carry, counts, state, tb.bundle, clock, rec)
        if self.scratch is None:
            self.scratch = tb.scratch(counts.shape[0])
        return _kernels.ssa(carry, counts, state, tb.bundle, clock, rec, self.scratch)


class TauLeap:
    """Poisson tau-leaping (``_kernels.tau_leap``) with the leap rule of
    ``_kernels._leap_length`` and error parameter ``tau_error``."""

    general = True
    rate_bound = 1  # no budget checks in kernel time: the budget counts leaps and steps

    def __init__(self, tabs, tau_error):
        self.tabs = tabs
        self.tau_error = tau_error

    def __call__(self, carry, counts, state, clock, rec):
        return _kernels.tau_leap(carry, counts, state, self.tabs.bundle, self.tau_error, clock, rec)


METHODS = {"ssa": SSA, "tau-leap": TauLeap}


def _resume(start, comp, dt_sample, tabs):
    """(counts, streams, carry, t0, k0, seed) to go on from ``start`` under ``comp``."""
    instance("start", start, ChainState)
    if start.compartments.K != comp.K or start.compartments.N != comp.N:
        raise ValueError(f"start: a state of K = {start.compartments.K}, N = {start.compartments.N} cannot go on "
                         f"with K = {comp.K}, N = {comp.N}")
    carry = start.carry.copy()
    counts = start.counts.copy()
    same = start.compartments is comp
    if same:
        if dt_sample == start.dt_sample:
            t0, k0 = start.t0, start.k0 + int(carry["k"][0])
        else:  # the same clock, a new sampling grid from the last sample on
            t0, k0 = start.t * tabs.time_scale, 1
    else:  # another chain: its own clock; the drawn jump is dropped (memoryless)
        t_s = start.t * tabs.time_scale
        carry["t"] = t_s
        carry["pending"] = False
        t0, k0 = t_s, 1
    carry["k"] = 0
    carry["events"] = 0
    carry["block"] = 0
    return counts, start.streams.copy(), carry, t0, k0, start.seed


def simulate(compartments, t_end, dt_sample, *, n_replicas=1, n0=None, rng=None, start=None, method="ssa",
             tau_error=0.03, record="samples", progress=True):
    """Simulate independent replicas of the hopping chain on K compartments.

    Parameters
    ----------
    compartments : Compartments
        The geometry (row or ring) and the flux model of each slit
        (``reduced.compartments.compartments(K, flux, ring=...)``).
    t_end : float
        Duration, > 0, in the flux models' time unit.
    dt_sample : float
        Sampling interval in (0, t_end]. A fresh run samples at 0, dt_sample, ... <=
        t_end; a continued one at t_start + dt_sample, ... <= t_start + t_end.
    n_replicas : int
        Independent replicas (>= 1), run in parallel over the cores. With ``start``:
        None or the start's number.
    n0 : array_like of int, shape (K,) or (n_replicas, K), optional
        Initial compositions (non-negative, each summing to N); default
        :func:`default_start` (the uniform state). Not with ``start``.
    rng : None, int, SeedSequence or Generator
        Source of the replica streams, one child SeedSequence per replica (recorded in
        ``seed``). Not with ``start`` (its streams go on).
    start : ChainState, optional
        Continue a run (``ChainResult.final``) of the same K and N, with these flux models
        (see the module docstring).
    method : {"ssa", "tau-leap"}
        The keys of :data:`METHODS`: the exact SSA, or tau-leaping (for N >~ 1e4).
    tau_error : float
        Tau-leaping's error parameter in (0, 0.2] (see the module docstring): the
        relative change of every N_k and the fraction of the fastest local relaxation
        time a leap may take. The stationary variance is biased by about tau_error / 2
        (relative).
    record : "samples", "histogram" or recording.Histogram
        Keep every composition (``counts``), or per replica the histogram of max_k N_k
        and its block sums (``summary``), whose size does not grow with t_end.
    progress : bool
        A tqdm bar on runs longer than a second.

    Returns
    -------
    ChainResult
    """
    comp = instance("compartments", compartments, Compartments)
    method = choice("method", method, tuple(METHODS))
    t_end, dt_sample = replicas.run_length(t_end, dt_sample)
    hist = recording.spec(record)
    progress = replicas.progress_flag(progress)
    if start is not None:
        instance("start", start, ChainState)
        if n0 is not None or rng is not None:
            raise ValueError("n0 and rng must be None with start (the run goes on from its compositions and "
                             "streams)")
        if n_replicas not in (None, 1, start.n_replicas):
            raise ValueError(f"n_replicas must be None or {start.n_replicas} (the start's) with start, "
                             f"got {n_replicas!r}")
        if method != start.method:
            raise ValueError(f"method must be {start.method!r} (the start's), got {method!r}")
        n_replicas = start.n_replicas
    else:
        n_replicas = replicas.replicas(n_replicas)
    K, N = comp.K, comp.N
    replicas.check_run_work(n_replicas * t_end / dt_sample, f"t_end / dt_sample = {t_end / dt_sample:.3g} "
                             f"samples with n_replicas = {n_replicas}")
    n_samples = math.floor(t_end / dt_sample * (1 + ON_GRID)) + (1 if start is None else 0)
    plan = replicas.Plan(n_replicas, n_samples, 1, hist, N + 1, SAMPLE_BYTES * K,
                          8.0 * 3 * (2 * comp.n_slits) * (N + 1), f"N = {N}, K = {K}")
    tau_error = real("tau_error", tau_error, lo=0.0, hi=0.2, lo_open=True)
    tabs = Tables(comp, general=METHODS[method].general)
    scale = tabs.time_scale
    t_end_s, dt_s = t_end * scale, dt_sample * scale
    if not (math.isfinite(t_end_s) and t_end_s < HOLD_MAX):
        raise ValueError(f"t_end * R_max = {t_end_s:g} exceeds the double range; shorten t_end")
    replicas.check_run_work(n_replicas * (t_end_s * tabs.max_rate + n_samples + replicas.REPLICA_WORK),
                             f"t_end = {t_end:g} at dt_sample = {dt_sample:g} with n_replicas = {n_replicas}")
    if start is None:
        counts = _start_counts(comp, n0, n_replicas)
        state, seed = replica_states(rng, n_replicas)
        carry = np.zeros(n_replicas, dtype=_kernels.CARRY)
        t0, k0 = 0.0, 0
    else:
        counts, state, carry, t0, k0, seed = _resume(start, comp, dt_sample, tabs)
    if not tabs.two:  # the kernel's padding compartment, always empty
        counts = np.concatenate([counts, np.zeros((n_replicas, 1), np.int64)], axis=1)
    rec = _recording_of(plan, hist, K, float(counts[0].max()))
    kernel = METHODS[method](tabs, tau_error)
    clock = _chain.run_clock(dt_s, n_samples, replicas.chunk(n_replicas), t0, k0, kernel.rate_bound)
    c0, w0 = time.process_time(), time.perf_counter()
    replicas.run_chunks(lambda: kernel(carry, counts, state, clock, rec),
                         lambda: float(carry["k"].sum() * dt_sample), n_replicas * n_samples * dt_sample,
                         progress, "t")
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    times = (t0 + (k0 + np.arange(n_samples)) * dt_s) / scale
    final = ChainState(counts[:, :K].copy(), float(times[-1]), comp, seed, method, state.copy(), carry.copy(),
                       tabs.scale_exp, t0, k0, dt_sample)
    return _run(comp, method, seed, carry, rec, hist, times, cpu, wall, dt_sample, n_samples, final)


def _recording_of(plan, hist, K, first):
    """The kernels' Recording: every composition, or the histogram of max_k N_k with its
    block sums about the first replica's start (|x - mid| with mid = 0)."""
    if hist is None:
        R, n = plan.n_replicas, plan.n_samples
        return _recording.Recording(_recording.SAMPLES, np.empty((R, n, K), dtype=np.int64), np.zeros((1, 1), np.int64),
                                    np.zeros((1, 1, 4)), np.zeros(2, np.int64), first, 0.0, np.zeros(2))
    mode, _, h, mom, bounds = plan.arrays(np.int64)
    return _recording.Recording(mode, np.empty((1, 1, 1), dtype=np.int64), h, mom, bounds, first, 0.0, np.zeros(2))


def _run(comp, method, seed, carry, rec, hist, times, cpu, wall, dt_sample, n_samples, final):
    """The ChainResult of a finished call."""
    N = comp.N
    summary = None
    if hist is not None:
        edges = (np.arange(N + 2) - 0.5) / N
        summary = recording.summary_from_kernel(rec.hist, rec.mom, rec.bounds, edges=edges, scale=N, shift=rec.shift,
                                                mid=0.0, dt_sample=dt_sample, n_samples=n_samples,
                                                discard=hist.discard, outside=False)
    return ChainResult(t=None if hist is not None else times, counts=None if hist is not None else rec.out, K=comp.K,
                       N=N, ring=comp.ring, method=method, seed=seed, events=carry["events"].copy(),
                       leaps=carry["leaps"].copy(), clipped=carry["clipped"].copy(), cpu_time=cpu, wall_time=wall,
                       summary=summary, dt_sample=dt_sample, n_samples=n_samples, final=final)


@dataclass(frozen=True)
class Ramp:
    """Result of :func:`ramp`: the pieces' runs and their samples joined.

    Attributes
    ----------
    t : ndarray, shape (n_samples,)
    counts : ndarray of int, shape (n_replicas, n_samples, K)
    piece : ndarray of int, shape (n_samples,)
        Which piece of the schedule each sample belongs to (the first sample, at t = 0,
        to piece 0).
    runs : tuple of ChainResult
    final : ChainState
    """

    t: np.ndarray
    counts: np.ndarray
    piece: np.ndarray
    runs: tuple
    final: ChainState


def ramp(schedule, dt_sample, *, n_replicas=1, n0=None, rng=None, start=None, method="ssa", tau_error=0.03,
         progress=True):
    """Run a schedule of piecewise constant chains: each piece ``(compartments,
    duration)`` continues where the previous one ended (:class:`ChainState`), e.g. the
    flux models of slowly rising, then falling slit heights.

    Parameters
    ----------
    schedule : sequence of (Compartments, float)
        The chains, all of the same K and N, and how long each holds (> 0, at least
        ``dt_sample``).
    dt_sample : float
        Sampling interval.
    n_replicas, n0, rng, start, method, tau_error, progress :
        As :func:`simulate` (for the first piece).

    Returns
    -------
    Ramp
    """
    pieces = list(schedule) if isinstance(schedule, (list, tuple)) else None
    if not pieces:
        raise ValueError("schedule must be a non-empty list of (compartments, duration) pairs")
    for i, p in enumerate(pieces):
        if not (isinstance(p, (list, tuple)) and len(p) == 2):
            raise ValueError(f"schedule[{i}] must be a (compartments, duration) pair, got {p!r:.60}")
        instance(f"schedule[{i}][0]", p[0], Compartments)
        if (p[0].K, p[0].N) != (pieces[0][0].K, pieces[0][0].N):
            raise ValueError(f"schedule[{i}]: every piece must have K = {pieces[0][0].K}, N = {pieces[0][0].N}")
    runs = []
    for i, (comp, duration) in enumerate(pieces):
        if runs or start is not None:
            r = simulate(comp, duration, dt_sample, start=runs[-1].final if runs else start, method=method,
                         tau_error=tau_error, n_replicas=None, progress=progress)
        else:
            r = simulate(comp, duration, dt_sample, n_replicas=n_replicas, n0=n0, rng=rng, method=method,
                         tau_error=tau_error, progress=progress)
        runs.append(r)
    piece = np.concatenate([np.full(r.n_samples, i) for i, r in enumerate(runs)])
    return Ramp(np.concatenate([r.t for r in runs]), np.concatenate([r.counts for r in runs], axis=1), piece,
                tuple(runs), runs[-1].final)
