"""Gillespie simulation of the two-compartment hopping model.

The state is n_left (``n`` in the formulas of the chain) in {0..N}; the left side emits
one disc at rate F(n) (n -> n-1) and the right side at rate F(N-n) (n -> n+1), with F
from any flux model (docs/physics.md, 'The chain'). ``eps = n/N - 1/2``.

Rates and underflow
-------------------
The model gives log F. The kernels use, per state, tables built ONCE in log space:
the total rate R(n) = F(n) + F(N-n) (by logaddexp), the up-probability
F(N-n)/R(n) and the holding time 1/R(n). Time is measured in units of 1/R_max, with
R_max rounded up to a power of two so that converting back is exact; every scaled rate
is then <= 1 and the mean holding time 1/R(n) = exp(log R_max - log R(n)) is computed
from logs, so a rate that underflows in double precision does NOT make its state
absorbing: it makes the state long-lived, as it should. Holding times beyond 1e300
(in units of 1/R_max) are clamped there; such a state is never left within any
representable t_end. A direction whose conditional probability is below 2^-53 is not
resolved (it happens less than once per 10^16 events). A state with R(n) = 0 exactly
(log F = -inf on both sides) would be truly absorbing; the model must not produce one
and ``simulate`` raises if it does.

Methods (:data:`METHODS`)
-------------------------
``"ssa"``: the exact direct method (one uniform per event, reused for the holding
time). ``"tau-leap"``: Poisson tau-leaping for large N with the error parameter
``tau_error`` (see :func:`leap_lengths`); exact SSA steps are taken in states where a
leap would hold fewer than 10 events.

Long runs
---------
The kernels run in chunks of at most ~2**24 events over all replicas (0.1-0.5 s) and
return to Python in between, so Ctrl-C interrupts a run within about a second and
``progress=True`` shows a bar (after a second; short runs show none). Chunks do not
change the numbers. ``record="histogram"`` keeps a summary of bounded size instead of
every sample (``reduced.core.recording``). The memory and the number of events a call
implies are checked before anything is allocated (``reduced.core.validation``).
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from reduced.chain.exact.asymptotics import stable_asymmetry
from reduced.core import recording
from reduced.core.seeding import replica_states
from reduced.core.switching import threshold_counts
from reduced.core.system import eps_of_count, nearest_count
from reduced.core.validation import check_work, choice, flux_model, instance, integer_array, real

from . import _gillespie, replicas

_LN2 = math.log(2.0)
EXACT_BELOW = 10.0  # tau-leaping takes single SSA steps where a leap holds fewer events
TABLE_BYTES = 160  # per state: the model's log rates, the tables and their temporaries
ON_GRID = 1e-12  # t_end / dt_sample may miss an integer by this much (relative) and still count


@dataclass(frozen=True)
class ChainTables:
    """Per-state tables of the chain in scaled time (units of 1/R_max, R_max = 2**scale_exp)."""

    N: int
    scale_exp: int
    a_dn: np.ndarray  # F(n) / R_max
    a_up: np.ndarray  # F(N-n) / R_max
    p_up: np.ndarray  # F(N-n) / R(n)
    hold: np.ndarray  # R_max / R(n), clamped to 1e300

    @property
    def time_scale(self):
        """R_max: a time t corresponds to t * R_max kernel units."""
        return math.ldexp(1.0, self.scale_exp)


def chain_tables(model):
    """Build the per-state rate tables from ``model.log_rates()`` (in log space)."""
    N = flux_model("model", model)
    ld, lu = (np.asarray(x, dtype=float) for x in model.log_rates())
    if ld.shape != (N + 1,) or lu.shape != (N + 1,):
        raise ValueError(f"model.log_rates() must return two arrays of shape (N+1,) = ({N + 1},), "
                         f"got {ld.shape} and {lu.shape}")
    if np.any(np.isnan(ld)) or np.any(np.isnan(lu)) or np.any(ld == np.inf) or np.any(lu == np.inf):
        raise ValueError("model.log_rates() must be finite or -inf")
    lR = np.logaddexp(ld, lu)
    if np.any(lR == -np.inf):
        bad = np.nonzero(lR == -np.inf)[0][:3]
        raise ValueError(f"model has states with zero total rate (absorbing), n = {bad}")
    e = int(math.ceil(lR.max() / _LN2))
    ls = e * _LN2
    with np.errstate(under="ignore", over="ignore"):
        hold = np.minimum(np.exp(ls - lR), _gillespie.HOLD_MAX)
        tabs = ChainTables(N, e, np.exp(ld - ls), np.exp(lu - ls), np.exp(lu - lR), hold)
    return tabs


def leap_lengths(tabs, tau_error):
    """Leap length per state (scaled time) for tau-leaping, and the flag of states
    simulated exactly.

    Cao, Gillespie & Petzold (J. Chem. Phys. 124, 044109, 2006) bound the expected
    change and the standard deviation of every reactant population x in a leap by
    max(tau_error x / g, 1), g = 2 here since F(n) grows like n^2 at small n; applied
    to x = n and x = N - n. Near a stable state of a large system this still allows
    leaps longer than the relaxation time (the propensities hardly change in relative
    terms while their difference, the drift, does), which would be unstable; so the
    leap is also bounded by tau_error / lambda(n), lambda = |d(a_up - a_dn)/dn| the
    local relaxation rate. With that bound the scheme is a stable Euler-like step:
    the relative bias of the within-well variance is about tau_error / 2 (tested).
    """
    instance("tabs", tabs, ChainTables)
    tau_error = _tau_error(tau_error)
    a_dn, a_up, N = tabs.a_dn, tabs.a_up, tabs.N
    n = np.arange(N + 1, dtype=float)
    drift = a_up - a_dn
    sig2 = a_up + a_dn
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.full(N + 1, np.inf)
        for x in (n, N - n):
            lim = np.maximum(tau_error * x / 2.0, 1.0)
            tau = np.minimum(tau, lim / np.abs(drift))
            tau = np.minimum(tau, lim * lim / sig2)
        lam = np.abs(np.gradient(drift))
        tau = np.minimum(tau, tau_error / lam)
    exact = ~(tau * sig2 >= EXACT_BELOW)
    tau = np.where(exact, 0.0, tau)
    return tau, exact


def _tau_error(tau_error):
    return real("tau_error", tau_error, lo=0.0, hi=0.2, lo_open=True)


class SSA:
    """The exact direct method (``_gillespie.ssa``)."""

    def __init__(self, tabs, tau_error):
        self.tabs = tabs
        with np.errstate(divide="ignore"):
            self.inv_up = 1.0 / tabs.p_up
            self.inv_dn = 1.0 / (1.0 - tabs.p_up)
        self.bundle = _gillespie.Tables(tabs.p_up, self.inv_up, self.inv_dn, tabs.hold)

    def rate(self):
        """Kernel iterations per unit of scaled time, per state."""
        return self.tabs.a_dn + self.tabs.a_up

    def __call__(self, carry, state, clock, rec, sw):
        return _gillespie.ssa(carry, state, self.bundle, clock, rec, sw)


class TauLeap:
    """Poisson tau-leaping with the leap lengths of :func:`leap_lengths`
    (``_gillespie.tau_leap``)."""

    def __init__(self, tabs, tau_error):
        self.tabs = tabs
        self.tau, self.exact = leap_lengths(tabs, tau_error)
        self.bundle = _gillespie.LeapTables(tabs.a_dn, tabs.a_up, self.tau, self.exact, tabs.p_up, tabs.hold,
                                            tabs.N)

    def rate(self):
        """Kernel iterations per unit of scaled time, per state: events where steps are
        exact, leaps elsewhere."""
        with np.errstate(divide="ignore"):
            return np.where(self.exact, self.tabs.a_dn + self.tabs.a_up, 1.0 / np.where(self.exact, 1.0, self.tau))

    def __call__(self, carry, state, clock, rec, sw):
        return _gillespie.tau_leap(carry, state, self.bundle, clock, rec, sw)


METHODS = {"ssa": SSA, "tau-leap": TauLeap}


@dataclass(frozen=True, kw_only=True)
class ChainResult(replicas.RunResult):
    """What :func:`simulate` returns: a ``reduced.chain.replicas.RunResult`` (method,
    seed, times, summary, sampling) with

    Attributes
    ----------
    eps : ndarray, shape (n_replicas, n_samples), or None
        eps = n/N - 1/2 at the sampling times (None with ``record="histogram"``).
    N : int
    events : ndarray, shape (n_replicas,)
        Jumps simulated per replica (for tau-leaping: the sum of the Poisson increments).
    leaps : ndarray, shape (n_replicas,)
        Tau-leaps per replica (zeros for SSA).
    clipped : ndarray
        Leaps whose increment was clipped to [0, N] (tau-leaping only).
    switching : SwitchingEvents or None
        Entries into the states, recorded at every event (exact times for SSA); None
        when no threshold was given and the model has no asymmetric state.
    """

    eps: object
    N: int
    events: np.ndarray
    leaps: np.ndarray
    clipped: np.ndarray
    switching: object

    @property
    def n(self):
        """n_left = N (eps + 1/2) at the sampling times, as integers (None without samples);
        rounding inverts ``system.eps_of_count`` exactly."""
        return None if self.eps is None else np.rint((self.eps + 0.5) * self.N).astype(np.int64)


def _start_counts(n0, model, N, n_replicas):
    """n_left per replica: ``n0`` (one integer or one per replica, in [0, N]) or, by
    default, the count nearest the upper stable state eps* (N // 2 if there is none)."""
    if n0 is None:
        e = stable_asymmetry(model)
        return np.full(n_replicas, N // 2 if e is None else nearest_count(N, e), dtype=np.int64)
    a = integer_array("n0", n0, lo=0, hi=N)
    if a.ndim > 1 or (a.ndim == 1 and a.size != n_replicas):
        raise ValueError(f"n0 must be one integer or one per replica (n_replicas = {n_replicas}), "
                         f"got shape {a.shape}")
    return np.broadcast_to(a, (n_replicas,)).copy()


def _expected_events(model, kernel, n0, t_end_s):
    """Kernel iterations per replica, about: t_end times the larger of the start states'
    rate and the stationary mean rate (from ``exact.log_stationary_distribution``; the
    largest rate where that cannot be computed)."""
    from .exact import log_stationary_distribution

    rate = kernel.rate()
    try:
        with np.errstate(under="ignore"):
            # not ``@``: a BLAS call leaves OpenBLAS threads spinning, which slows the
            # kernel that follows (measured: tau-leaping at N = 1e5 took twice the CPU time)
            mean = float(np.sum(np.exp(log_stationary_distribution(model)) * rate))
    except (ValueError, FloatingPointError):
        mean = float(rate.max())
    return t_end_s * max(mean, float(rate[n0].max()))


def simulate(model, t_end, dt_sample, *, n_replicas=1, n0=None, rng=None, method="ssa",
             eps_in="auto", tau_error=0.03, max_switches=None, record="samples", progress=True):
    """Simulate independent replicas of the hopping model.

    Parameters
    ----------
    model : flux model
        Anything with ``.N`` and ``.log_rates()`` (``reduced.theory.models``).
    t_end : float
        Duration, > 0, in the model's time unit (1/F0 for ``SimplifiedFlux``).
    dt_sample : float
        Sampling interval, in (0, t_end]; samples at 0, dt_sample, ... <= t_end.
    n_replicas : int, optional
        Number of independent replicas (>= 1), run in parallel over the cores.
    n0 : int or array_like of int, optional
        Initial n_left, one for all or one per replica, in [0, N]; default: the count
        nearest the stable state eps* (the upper one; N if it is the wall), else N // 2.
    rng : None, int, numpy.random.SeedSequence or numpy.random.Generator
        Source of the replica streams, one child SeedSequence per replica (see
        ``ChainResult.seed``). Results for a given int seed are identical whatever the
        number of threads.
    method : {"ssa", "tau-leap"}
        Exact SSA, or tau-leaping with error parameter ``tau_error`` (for N >~ 1e4);
        the keys of :data:`METHODS`.
    eps_in : "auto", float or None
        Hysteresis threshold for the switching events, in (0, 1/2); "auto" uses
        ``switching.hysteresis_threshold(model)``; None records none.
    tau_error : float
        Tau-leaping error parameter in (0, 0.2]: bounds the relative change of the
        populations and the fraction of a relaxation time per leap
        (:func:`leap_lengths`); the within-well variance is biased by about
        +tau_error/2 relative.
    max_switches : int, optional
        Switching entries stored per replica (default: 100000, fewer for many replicas
        so that the buffers stay below 2**22 entries in all); later ones are counted
        only (``SwitchingEvents.complete`` is then False).
    record : "samples", "histogram" or recording.Histogram
        Keep every sample (``eps``), or a summary of bounded size (``summary``: a
        histogram of n_left and block sums for ``reduced.core.estimators.batch_means``).
    progress : bool
        Show a tqdm progress bar on runs longer than a second.

    Returns
    -------
    ChainResult
    """
    N = flux_model("model", model)
    method = choice("method", method, tuple(METHODS))
    t_end, dt_sample = replicas.run_length(t_end, dt_sample)
    n_replicas = replicas.replicas(n_replicas)
    tau_error = _tau_error(tau_error)
    eps_in = replicas.threshold(eps_in, model)
    cap = replicas.switch_capacity(max_switches, n_replicas, eps_in)
    hist = recording.spec(record)
    progress = replicas.progress_flag(progress)
    # before rounding: t_end / dt_sample may exceed every integer type (or be inf)
    check_work(n_replicas * t_end / dt_sample, f"t_end / dt_sample = {t_end / dt_sample:.3g} samples with "
               f"n_replicas = {n_replicas}", "use a longer dt_sample")
    n_samples = math.floor(t_end / dt_sample * (1 + ON_GRID)) + 1
    plan = replicas.Plan(n_replicas, n_samples, cap, hist, N + 1, 16, TABLE_BYTES * (N + 1.0), f"model.N = {N}")
    n0 = _start_counts(n0, model, N, n_replicas)
    tabs = chain_tables(model)
    scale = tabs.time_scale
    t_end_s, dt_s = t_end * scale, dt_sample * scale
    if not (math.isfinite(t_end_s) and t_end_s < _gillespie.HOLD_MAX):
        raise ValueError(f"t_end * R_max = {t_end_s:g} exceeds the double range; shorten t_end")
    kernel = METHODS[method](tabs, tau_error)
    per_replica = _expected_events(model, kernel, n0, t_end_s) + n_samples + replicas.REPLICA_WORK
    check_work(n_replicas * per_replica, f"t_end = {t_end:g} at dt_sample = {dt_sample:g} with n_replicas = "
               f"{n_replicas}", "shorten t_end or use fewer replicas")

    state, seed = replica_states(rng, n_replicas)
    n_lo, n_hi = (-1, N + 1) if eps_in is None else threshold_counts(N, eps_in)
    carry = _gillespie.new_carry(n0, n_lo, n_hi)
    rec = plan.recording(np.int64, int(n0[0]), 0.5 * N)  # sums about the first start; |n - N/2| for |eps|
    sw = plan.switching(n_lo, n_hi)
    clock = _gillespie.run_clock(dt_s, n_samples, replicas.chunk(n_replicas))
    c0, w0 = time.process_time(), time.perf_counter()
    replicas.run_chunks(lambda: kernel(carry, state, clock, rec, sw),
                         lambda: float(carry["k"].sum() * dt_sample), n_replicas * n_samples * dt_sample,
                         progress, "t")
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return _result(method, N, seed, carry, rec, hist, sw, eps_in, scale, dt_sample, n_samples, cpu, wall)


def _result(method, N, seed, carry, rec, hist, sw, eps_in, scale, dt_sample, n_samples, cpu, wall):
    """The ChainResult of a finished run: samples as eps or the summary, counters, entries."""
    summary = None
    if hist is not None:
        # half way between the counts (not counts, so not through eps_of_count)
        edges = (np.arange(N + 2) - 0.5) / N - 0.5
        summary = recording.summary_from_kernel(rec.hist, rec.mom, rec.bounds, edges=edges, scale=N, shift=rec.shift,
                                                mid=rec.mid,
                                                dt_sample=dt_sample, n_samples=n_samples,
                                                discard=hist.discard, outside=False)
    return ChainResult(
        t=None if hist is not None else np.arange(n_samples) * dt_sample,
        eps=None if hist is not None else eps_of_count(rec.out, N),
        N=N,
        method=method,
        seed=seed,
        events=carry["events"].copy(),
        leaps=carry["leaps"].copy(),
        clipped=carry["clipped"].copy(),
        cpu_time=cpu,
        wall_time=wall,
        switching=replicas.switching_events(eps_in, sw.t, sw.w, carry["switches"], float((n_samples - 1) * dt_sample),
                                             scale),
        summary=summary,
        dt_sample=dt_sample,
        n_samples=n_samples,
    )
