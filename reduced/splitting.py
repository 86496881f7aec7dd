"""Splitting (forward flux sampling) estimates of the mean first-passage time between
the two asymmetric states, far beyond direct simulation.

Above the pitchfork the demon switches between eps ~ -eps* and +eps* (paper, Fig. 4)
at a rate that falls like exp(-N dS) (``shared/NOTES.md``): for the simplified model at
mu = 6, N = 200 the mean first-passage time is ~1e20 time units. This module estimates
it, with an honest standard error, for any dynamics that can be advanced until its
order parameter eps leaves an interval, copied, and read as eps.

Method: forward flux sampling (FFS; Allen, Warren & ten Wolde, PRL 94, 018104 (2005))
-----------------------------------------------------------------------------------------
Chosen over adaptive multilevel splitting because (i) the order parameter of the chain,
n = N_l, is discrete, and AMS's killing of the lowest-level trajectories is then
degenerate (ties), while FFS interfaces sit on the grid without trouble; (ii) FFS only
ever runs *forward* trials from stored states, with no need to store or resume whole
paths, which is what the disc simulation can offer (a checkpoint and a continuation);
(iii) the trials of one interface are independent, so they parallelise over cores.

Let A = {eps <= eps_start}, B = {eps >= eps_target} and interfaces
eps_start < lambda_0 < lambda_1 < ... < lambda_M = eps_target. One replica estimate:

1. *basin runs*: ``n_trials`` runs from the start state until eps >= lambda_0; their mean
   duration is t_1 = E[time from A to lambda_0] and their end states sample the
   entrance distribution at lambda_0;
2. *stages* i = 0..M-1: ``n_trials`` trials from end states of the previous stage,
   drawn uniformly with replacement, each run until it reaches lambda_{i+1} (success)
   or falls back into A; p_i = fraction of successes, D_i = mean trial duration.

Every excursion from lambda_0 ends in A or B; after a return to A the process starts
afresh, so the first passage is a geometric number of (basin run + excursion) cycles
and, by Wald's identity,

    T(A -> B) = (t_1' + E[d]) / P + (t_1 - t_1'),
    P = prod_i p_i,   E[d] = sum_i (prod_{j<i} p_j) D_i,

with d the duration of one excursion (the time in the stages it reached), t_1 the basin
time from the start state and t_1' the basin time from where failed excursions
re-entered A (measured from the end states of the failed stage-0 trials). For the
skip-free chain t_1' = t_1, since A is re-entered at n_A exactly, and the formula is
exact (tested to 3 SE over seven decades); a time-stepped diffusion overshoots into A
by O(b sqrt(dt)) and the cycles are then independent only approximately. This is the
MFPT itself, not the usual 1/rate approximation: at small T the excursion time matters.

The numerator and P are both unbiased in FFS (multinomial resampling of the entrance
states), so the estimate pooled over R independent replicas is the ratio of their
means, ``T = mean(num_r) / mean(P_r)``; it is consistent (bias O(1/R)), and its standard
error is the jackknife over replicas, which the tests check for honesty (z-scores over
seeds have unit spread). A replica's P is a product of M binomial fractions, nearly
lognormal with variance ~ sum (1 - p_i) / (p_i m) in its log; when that is much above 1
the mean over replicas rests on a few of them, hence ``n_trials="auto"``.
Products of probabilities are kept in log space (P can be far below 1e-300).
The rate is k = 1/T with the same relative error.

For a state with memory beyond eps (the disc simulation: ``markov_in_order = False``)
successive cycles are not independent. The flux through lambda_0 then comes from the
standard FFS basin simulation: ``BASIN_PATHS`` long trajectories per replica, each run
on from every crossing of lambda_0 back into A and up again, so that T = tau / P with
tau the trajectory time per crossing (failed excursions included; a path that reaches
B starts afresh, an O(P) effect); the crossing states are the entrance states of the
stages. This is the usual FFS rate k = Phi_0 P, up to an O(tau) term in T.

Interface placement (rule)
--------------------------
Fixed once, by a pilot run with its own random streams (so the replicas that give the
estimate are independent of it and of each other): lambda_0 = eps_start plus
one grid step for a discrete order parameter (n_A + 1 for the chain) and
``0.05 (eps_target - eps_start)`` for a continuous one (far enough from A that the
overshoot of a time-stepped path into A, O(b sqrt(dt)), hardly changes the basin time
t_1: with 0.01 instead, the double-well test is 3 % off at dt = 2e-3); then from the
states at lambda_i, ``n_pilot`` trials run until A or B and record the largest eps they
reach; lambda_{i+1} is the ``p_target`` upper
quantile of those maxima (so that p_i ~ p_target), at least one resolution step above
lambda_i, and set to eps_target once it reaches it; the states at lambda_{i+1} come from
a second set of pilot trials stopped there. p_target = 0.2 by default: with M stages of
m trials each, the relative variance of P is about sum (1 - p_i) / (p_i m) and the work
about M m, so at fixed work the variance goes as (1 - p) / (p ln^2 p), smallest near
p = 0.2.

Dynamics interface
------------------
``ChainDynamics`` (the exact SSA of the birth-death chain, ``reduced.gillespie``
tables), ``LangevinDynamics`` (the Ito SDE, Euler-Maruyama or weak order 2 with
reflection at +-1/2, ``reduced.langevin.SDETable``) and, for the disc simulation,
``reduced.splitting_particles.ParticleDynamics`` (perturbed copies of the deterministic
event-driven state; see that module). Any object with the methods of :class:`Dynamics`
works.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from . import _splitting
from ._rng import seed_states
from ._seeding import replica_states
from .validation import positive, real

N_LANES = 64  # random streams per batch; fixed, so results do not depend on threads
AUTO_LOG_VAR = 0.25  # target per-replica variance of ln P for n_trials="auto"
BASIN_PATHS = 10  # long basin trajectories per replica for dynamics with memory
PARALLEL_WORK = 200_000  # expected events/steps in a batch above which lanes go parallel


def count_bounds(N, lo, hi):
    """The counts n_lo, n_hi of discs on the left with n/N - 1/2 <= lo exactly when
    n <= n_lo and >= hi exactly when n >= n_hi (-1 and N + 1 for infinite bounds)."""
    n_lo = -1 if lo == -math.inf else max(-1, math.floor(N * (0.5 + lo) + 1e-9))
    n_hi = N + 1 if hi == math.inf else min(N + 1, math.ceil(N * (0.5 + hi) - 1e-9))
    return n_lo, n_hi


class _Driver:
    """Picks the serial or the parallel kernel from the expected work of a batch (the
    mean work per trial of the previous batch); both give the same numbers."""

    def __init__(self, serial, parallel):
        self.serial, self.parallel = serial, parallel
        self.per_trial = 0.0

    def warm(self, *args):
        """Compile or load both kernels now (empty batch), so that no timing includes it."""
        self.serial(*args)
        self.parallel(*args)

    def __call__(self, m, *args):
        import numba

        big = numba.get_num_threads() > 1 and m * self.per_trial > PARALLEL_WORK
        (self.parallel if big else self.serial)(*args)

    def learn(self, m, work):
        if m:
            self.per_trial = work / m


@dataclass(frozen=True)
class Trials:
    """What a batch of trials returns (one entry per trial).

    Attributes
    ----------
    states : object
        End states (the dynamics' own representation), in trial order.
    elapsed : ndarray
        Durations in the model's time unit.
    code : ndarray of int8
        1 reached ``hi``, 0 fell to ``lo``, -1 stopped by the step cap.
    max_order : ndarray
        Largest eps visited.
    work : int
        Events or time steps simulated.
    """

    states: object
    elapsed: np.ndarray
    code: np.ndarray
    max_order: np.ndarray
    work: int


class Dynamics:
    """Interface for :func:`splitting_mfpt`: a stochastic dynamics read through its
    order parameter eps.

    ``resolution``: spacing of the values eps can take (1/N for the chain; 0 if
    continuous). ``initial(eps, size)``: ``size`` start states at eps. ``order(states)``:
    eps of each state. ``take(states, idx)``: the states at indices ``idx`` (copies where
    states are mutable). ``streams(seed_sequence)``: fresh random streams for the
    batches of one replica. ``run_until(states, lo, hi, streams)``: run each state until
    eps <= lo or eps >= hi; returns :class:`Trials`. ``snap_up(eps)``: the smallest value
    eps can take that is >= eps (identity if continuous).
    """

    resolution = 0.0
    markov_in_order = True  # the state is its eps (else basin times from returns are measured)

    def snap_up(self, eps):
        return eps


class ChainDynamics(Dynamics):
    """The birth-death chain of a flux model, by the exact SSA (``reduced.gillespie``).

    States are integer n = N_l; eps = n/N - 1/2. Times in the model's unit.

    Parameters
    ----------
    model : flux model
        ``.N`` and ``.log_rates()`` (``reduced.models``).
    max_events : int
        Cap on the jumps of one trial (a safety net; a capped trial raises).
    """

    def __init__(self, model, max_events=10**10):
        from .gillespie import chain_tables

        self.model = model
        self.N = int(model.N)
        self.resolution = 1.0 / self.N
        if isinstance(max_events, bool) or int(max_events) != max_events or max_events < 1:
            raise ValueError(f"max_events must be an integer >= 1, got {max_events!r}")
        self.max_events = int(max_events)
        tabs = chain_tables(model)
        self._scale = tabs.time_scale
        self._p_up = tabs.p_up
        with np.errstate(divide="ignore"):
            self._inv_up = 1.0 / tabs.p_up
            self._inv_dn = 1.0 / (1.0 - tabs.p_up)
        self._hold = tabs.hold
        self._run = _Driver(_splitting.chain_trials, _splitting.chain_trials_parallel)
        e_i, e_f = np.empty(0, np.int64), np.empty(0)
        self._run.warm(e_i, np.empty((0, 4), np.uint64), self._p_up, self._inv_up, self._inv_dn,
                       self._hold, 0, 1, 1, e_i, e_f, np.empty(0, np.int8), e_i, e_i)

    def n_of(self, eps):
        """Nearest n to eps."""
        return int(round(self.N * (0.5 + eps)))

    def snap_up(self, eps):
        return math.ceil(self.N * (0.5 + eps) - 1e-9) / self.N - 0.5

    def initial(self, eps, size):
        return np.full(size, self.n_of(eps), dtype=np.int64)

    def order(self, states):
        return np.asarray(states) / self.N - 0.5

    def take(self, states, idx):
        return states[idx]

    def streams(self, seq):
        return seed_states(seq.spawn(N_LANES))

    def run_until(self, states, lo, hi, streams):
        N = self.N
        lo_n, hi_n = count_bounds(N, lo, hi)
        m = len(states)
        n_out = np.empty(m, dtype=np.int64)
        t_out = np.empty(m)
        code = np.empty(m, dtype=np.int8)
        mx = np.empty(m, dtype=np.int64)
        ev = np.empty(m, dtype=np.int64)
        self._run(m, np.ascontiguousarray(states, dtype=np.int64), streams, self._p_up,
                  self._inv_up, self._inv_dn, self._hold, lo_n, hi_n,
                  self.max_events, n_out, t_out, code, mx, ev)
        self._run.learn(m, ev.sum())
        return Trials(n_out, t_out / self._scale, code, mx / N - 0.5, int(ev.sum()))


class LangevinDynamics(Dynamics):
    """The Ito Langevin equation of a flux model (or any tabulated SDE), reflected at
    +-1/2 (``reduced.langevin``). States are float eps; a trial ends at the first time
    step past a boundary.

    Parameters
    ----------
    model : flux model or SDETable
    dt : float
        Time step, > 0.
    method : {"em", "weak2"}
        Euler-Maruyama or Platen's weak order 2 scheme (``reduced.langevin``).
    n_grid : int
        Intervals of the drift/noise table when ``model`` is a flux model.
    max_steps : int
        Cap on the steps of one trial (a capped trial raises).
    """

    def __init__(self, model, dt, method="em", n_grid=2**14, max_steps=10**10):
        from . import _langevin
        from .langevin import SDETable

        if method not in ("em", "weak2"):
            raise ValueError(f"method must be 'em' or 'weak2', got {method!r}")
        self.dt = positive("dt", dt)
        self.method = method
        self._scheme = _langevin.EM if method == "em" else _langevin.WEAK2
        if isinstance(max_steps, bool) or int(max_steps) != max_steps or max_steps < 1:
            raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")
        self.max_steps = int(max_steps)
        self.table = model if isinstance(model, SDETable) else SDETable.from_model(model, n_grid)
        self.model = None if isinstance(model, SDETable) else model
        self._tab = self.table.packed()
        self._run = _Driver(_splitting.sde_trials, _splitting.sde_trials_parallel)
        e_f = np.empty(0)
        self._run.warm(e_f, np.empty((0, 4), np.uint64), self._tab, self.dt, self._scheme, 0.0, 0.0, 1,
                       e_f, e_f, np.empty(0, np.int8), e_f, np.empty(0, np.int64))

    def initial(self, eps, size):
        return np.full(size, float(eps))

    def order(self, states):
        return np.asarray(states, dtype=float)

    def take(self, states, idx):
        return states[idx]

    def streams(self, seq):
        return seed_states(seq.spawn(N_LANES))

    def run_until(self, states, lo, hi, streams):
        m = len(states)
        x = np.empty(m)
        t = np.empty(m)
        code = np.empty(m, dtype=np.int8)
        mx = np.empty(m)
        steps = np.empty(m, dtype=np.int64)
        self._run(m, np.ascontiguousarray(states, dtype=float), streams, self._tab, self.dt,
                  self._scheme, float(lo), float(hi), self.max_steps, x, t, code, mx, steps)
        self._run.learn(m, steps.sum())
        return Trials(x, t, code, mx, int(steps.sum()))


# ----------------------------------------------------------------------------------
# the estimator
# ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class SplittingResult:
    """A forward-flux-sampling estimate of the mean first-passage time A -> B.

    Attributes
    ----------
    mfpt, mfpt_stderr : float
        Mean first-passage time from eps_start to eps_target and its standard error
        (jackknife over replicas). ``inf`` if beyond double precision: see ``log_mfpt``.
    log_mfpt, log_stderr : float
        ln T and its standard error (= the relative error of T).
    rate, rate_stderr : float
        Transition rate k = 1/T and its standard error.
    eps_start, eps_target : float
        The states A = {eps <= eps_start} and B = {eps >= eps_target} (on the grid).
    interfaces : ndarray
        lambda_0 < ... < lambda_M = eps_target.
    p_cond : ndarray, shape (M,)
        Conditional probabilities p_i = P(reach lambda_{i+1} | at lambda_i), pooled over
        replicas.
    log_p : float
        ln P(reach B before A | at lambda_0), from the pooled mean of the replicas' P.
    t_basin : float
        Mean time from A to lambda_0.
    n_replicas, n_trials, n_pilot : int
        Independent replicas, trials per interface per replica, pilot trials.
    trajectories : int
        Trial trajectories run, pilot included.
    work : int
        Events (chain) or time steps (Langevin) simulated, pilot included.
    cpu_time, wall_time : float
        Process CPU time (all threads) and wall time, seconds, pilot included.
    replica_log_mfpt : ndarray
        Each replica's own estimate ln(num_r / P_r) (-inf never; +inf if P_r = 0).
    seed : SeedInfo
        Where the streams came from: of ``root = seed.replica(0)``, child 0 drove the
        pilot and child r + 1 replica r (each split into trial streams and a resampler).
    dynamics : str
    """

    mfpt: float
    mfpt_stderr: float
    log_mfpt: float
    log_stderr: float
    rate: float
    rate_stderr: float
    eps_start: float
    eps_target: float
    interfaces: np.ndarray
    p_cond: np.ndarray
    log_p: float
    t_basin: float
    n_replicas: int
    n_trials: int
    n_pilot: int
    trajectories: int
    work: int
    cpu_time: float
    wall_time: float
    replica_log_mfpt: np.ndarray
    seed: object
    dynamics: str

    @property
    def rel_stderr(self):
        """Relative standard error of the MFPT (and of the rate)."""
        return self.log_stderr


def _count(name, v, lo):
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    return int(v)


def _default_states(dyn):
    model = getattr(dyn, "model", None)
    if model is None:
        raise ValueError("eps_start and eps_target are needed for dynamics without a flux model")
    from .switching import stable_asymmetry

    e = stable_asymmetry(model)
    if e is None:
        raise ValueError("the model has no asymmetric states (monostable, e.g. mu <= 4): "
                         "give eps_start and eps_target")
    if isinstance(dyn, ChainDynamics):
        nB = dyn.n_of(e)
        return (dyn.N - nB) / dyn.N - 0.5, nB / dyn.N - 0.5  # symmetric pair on the grid
    return -e, e


def _check_trials(tr, what):
    if np.any(tr.code < 0):
        raise RuntimeError(f"{what}: {int(np.sum(tr.code < 0))} trial(s) hit the step cap; "
                           "raise max_events/max_steps or move the states closer")


def _streams(dyn, seq):
    """Trial streams and the generator that resamples entrance states, from one sequence."""
    lane_seq, gen_seq = seq.spawn(2)
    return dyn.streams(lane_seq), np.random.default_rng(gen_seq)


def _pilot(dyn, A, B, lam0, p_target, n_pilot, seq, max_interfaces):
    """Interfaces by the quantile rule of the module docstring; returns (array, work, runs)."""
    st, gen = _streams(dyn, seq)
    tr = dyn.run_until(dyn.initial(A, n_pilot), -math.inf, lam0, st)
    _check_trials(tr, "pilot basin runs")
    work, runs = tr.work, n_pilot
    pool = tr.states
    lams = [lam0]
    p_est = []
    step = dyn.resolution if dyn.resolution > 0 else 1e-3 * (B - A)
    k = max(1, int(math.ceil(p_target * n_pilot)))
    while lams[-1] < B:
        starts = dyn.take(pool, gen.integers(len(pool), size=n_pilot))
        tr = dyn.run_until(starts, A, B, st)
        _check_trials(tr, "pilot trials")
        work, runs = work + tr.work, runs + n_pilot
        q = np.sort(tr.max_order)[::-1][k - 1]  # reached by a fraction >= p_target
        lam = dyn.snap_up(max(q, lams[-1] + step))
        if lam >= B - 1e-12 or len(lams) >= max_interfaces - 1:
            lams.append(B)
            p_est.append(max(np.mean(tr.max_order >= B), 1.0 / n_pilot))
            break
        tr = dyn.run_until(dyn.take(pool, gen.integers(len(pool), size=n_pilot)), A, lam, st)
        _check_trials(tr, "pilot trials")
        work, runs = work + tr.work, runs + n_pilot
        ok = np.flatnonzero(tr.code == 1)
        if ok.size == 0:
            raise RuntimeError(f"no pilot trial reached eps = {lam:.6g} from {lams[-1]:.6g}; "
                               "raise n_pilot")
        pool = dyn.take(tr.states, ok)
        lams.append(lam)
        p_est.append(ok.size / n_pilot)
    return np.array(lams), np.array(p_est), work, runs


def _replica(dyn, A, lams, n_trials, seq):
    """One FFS estimate: (t_1, log p_i (M,), D_i (M,), successes (M,), work, runs)."""
    st, gen = _streams(dyn, seq)
    M = lams.size - 1
    tr = dyn.run_until(dyn.initial(A, n_trials), -math.inf, lams[0], st)
    _check_trials(tr, "basin runs")
    t1 = float(tr.elapsed.mean())
    work, runs = tr.work, n_trials
    pool = tr.states
    tau = None
    if not getattr(dyn, "markov_in_order", True) and M > 0:
        # A state with memory beyond eps (the disc simulation): the cycles are not
        # independent, so the flux through lambda_0 comes from long basin trajectories
        # (standard FFS), each run on from every crossing back into A and again to
        # lambda_0; the time per crossing (tau, failed excursions included) replaces
        # t_1' + E[d], and the crossing states, sampled from the cycles as they follow
        # one another, are the entrance states the stages start from.
        n_paths = min(BASIN_PATHS, n_trials)
        per = -(-n_trials // n_paths)
        total, pool = 0.0, []
        for path in dyn.initial(A, n_paths):
            cur = [path]
            for _ in range(per):
                tr = dyn.run_until(cur, -math.inf, lams[0], st)
                _check_trials(tr, "basin trajectory")
                total += float(tr.elapsed[0])
                work, runs = work + tr.work, runs + 1
                pool += dyn.take(tr.states, [0])
                tr = dyn.run_until(tr.states, A, lams[-1], st)
                _check_trials(tr, "basin trajectory")
                total += float(tr.elapsed[0])
                work = work + tr.work
                cur = dyn.initial(A, 1) if tr.code[0] == 1 else tr.states  # B reached: start afresh
        tau = total / len(pool)
    logp = np.full(M, -math.inf)
    D = np.zeros(M)
    succ = np.zeros(M, dtype=np.int64)
    returns = None
    for i in range(M):
        starts = dyn.take(pool, gen.integers(len(pool), size=n_trials))
        tr = dyn.run_until(starts, A, lams[i + 1], st)
        _check_trials(tr, f"stage {i}")
        work, runs = work + tr.work, runs + n_trials
        ok = np.flatnonzero(tr.code == 1)
        if i == 0 and tau is None:
            returns = dyn.take(tr.states, np.flatnonzero(tr.code == 0))
        D[i] = tr.elapsed.mean()
        succ[i] = ok.size
        if ok.size == 0:
            break  # P_r = 0: a legitimate (unbiased) draw; later stages carry no weight
        logp[i] = math.log(ok.size / n_trials)
        pool = dyn.take(tr.states, ok)
    # Later cycles start where a failed excursion re-entered A, not at the start state:
    # for the skip-free chain that is the start state itself; a time-stepped or
    # high-dimensional dynamics overshoots into A, and the basin time from there differs
    # by O(overshoot / (lambda_0 - eps_start)), so it is measured from those states.
    if tau is not None:  # num = tau: the excursions are already in it
        return tau, tau, logp, np.zeros(M), succ, work, runs
    t1_ret = t1
    same = (returns is not None and np.all(dyn.order(returns) == dyn.order(dyn.initial(A, 1))[0]))
    if returns is not None and len(returns) and not same:
        tr = dyn.run_until(dyn.take(returns, gen.integers(len(returns), size=n_trials)), -math.inf, lams[0], st)
        _check_trials(tr, "basin runs from the returns")
        t1_ret = float(tr.elapsed.mean())
        work, runs = work + tr.work, runs + n_trials
    return t1, t1_ret, logp, D, succ, work, runs


def _replica_terms(t1_ret, logp, D):
    """(num_r, ln P_r): num = t_1 + sum_i prod_{j<i} p_j D_i, t_1 from the return states."""
    reach = np.concatenate([[0.0], np.cumsum(logp)[:-1]])  # ln P(reach lambda_i)
    w = np.where(np.isfinite(reach), np.exp(reach), 0.0)
    return t1_ret + float(np.sum(w * D)), float(np.sum(logp))


def _pooled(num, logP, shift=0.0):
    """ln T, T = mean(num) / mean(P) + shift, and the jackknife standard error of ln T.
    ``shift`` = t_1(start) - t_1(returns), the first cycle's different basin time
    (O(t_1), negligible unless T is small; its own noise is ignored)."""
    num = np.asarray(num, dtype=float)
    logP = np.asarray(logP, dtype=float)
    R = num.size
    if not np.any(np.isfinite(logP)):
        return math.inf, math.nan
    L = logP[np.isfinite(logP)].max()
    P = np.exp(logP - L)  # scaled, so tiny P do not underflow
    def log_T(lm, lp):
        lr = lm - lp - L
        if shift == 0.0 or lr > 700.0:
            return lr
        return math.log(math.exp(lr) + shift)

    lnT = log_T(math.log(num.mean()), math.log(P.mean()))
    if R < 2:
        return lnT, math.nan
    sn, sp = num.sum(), P.sum()
    if np.any(sp - P <= 0.0):
        return lnT, math.inf  # one replica carries all the weight: no error estimate
    loo = np.array([log_T(math.log((sn - a) / (R - 1)), math.log((sp - b) / (R - 1)))
                    for a, b in zip(num, P)])  # leave one out
    rel = np.exp(loo - lnT)  # T_(-r) / T
    return lnT, float(math.sqrt((R - 1) / R * np.sum((rel - rel.mean()) ** 2)))


def _root_sequence(rng):
    _, info = replica_states(rng, 1)
    return info.replica(0), info


def _endpoints(dynamics, eps_start, eps_target):
    """(dynamics, A, B): a plain flux model becomes ChainDynamics; missing states default
    to the stable states; -1/2 <= A < B <= 1/2 is checked."""
    dyn = dynamics if hasattr(dynamics, "run_until") else ChainDynamics(dynamics)
    if eps_start is None or eps_target is None:
        a, b = _default_states(dyn)
        eps_start = a if eps_start is None else eps_start
        eps_target = b if eps_target is None else eps_target
    A = real("eps_start", eps_start)
    B = real("eps_target", eps_target)
    if not -0.5 <= A < B <= 0.5:
        raise ValueError(f"eps_start, eps_target must satisfy -1/2 <= eps_start < eps_target <= 1/2, "
                         f"got {eps_start!r}, {eps_target!r}")
    return dyn, A, B


def splitting_mfpt(dynamics, eps_start=None, eps_target=None, *, n_trials="auto", n_replicas=None,
                   p_target=0.2, n_pilot=None, interfaces=None, lambda0=None, cpu_budget=None,
                   max_trajectories=None, rel_error=None, max_interfaces=500, rng=None,
                   progress=True):
    """Mean first-passage time from eps_start to eps_target by forward flux sampling.

    Parameters
    ----------
    dynamics : flux model or Dynamics
        A flux model (``.N``, ``.log_rates``) is simulated exactly as the chain
        (:class:`ChainDynamics`); or :class:`LangevinDynamics`, the disc simulation's
        adapter, or any object with the :class:`Dynamics` methods.
    eps_start, eps_target : float, optional
        The lower state A = {eps <= eps_start} and the upper one B; eps_start <
        eps_target, both in [-1/2, 1/2]. Default: -eps*, +eps* (the stable asymmetric
        states, ``switching.stable_asymmetry``; for the chain the grid points
        n_A = N - n_B, n_B = round(N (1/2 + eps*)), so that ``exact.mfpt(model, n_A, n_B)``
        is the reference).
    n_trials : int or "auto"
        Trials per interface in each replica (>= 2), also the number of basin runs.
        "auto": 1000 with fixed interfaces, else enough that the predicted per-replica variance of
        ln P, sum (1 - p_i) / (p_i n_trials) from the pilot's p_i, is 0.25, within
        [100, 1e6]. Far smaller and the replicas' P become lognormal with a heavy tail,
        so that their mean, and its error bar, rest on a few replicas.
    n_replicas : int, optional
        Independent replicas (>= 2) giving the estimate and its error bar. Default 16
        when no budget is given, else as many as the budget allows.
    p_target : float
        Target conditional probability per interface, in (0, 1) (see the rule above).
    n_pilot : int, optional
        Pilot trials per interface for the placement (default ``n_trials``, at least
        200; 1000 with ``n_trials="auto"``).
    interfaces : array_like, optional
        Fixed interfaces lambda_0 < ... (the last may be eps_target, which is appended
        if missing); then no pilot runs.
    lambda0 : float, optional
        First interface (default: eps_start plus one grid step if eps is discrete, else
        plus 0.05 (eps_target - eps_start)).
    cpu_budget : float, optional
        Stop starting replicas once this much CPU time (s, pilot included) is spent.
    max_trajectories : int, optional
        Stop starting replicas once this many trial trajectories ran.
    rel_error : float, optional
        Stop once the jackknife relative error is below this, in (0, 1), after at
        least 16 replicas (a sequential stop: the error bar is then slightly optimistic).
        The cpu and trajectory budgets stop after at least 8 replicas.
    max_interfaces : int
        Cap on the number of interfaces the pilot places (>= 2).
    rng : None, int, SeedSequence or Generator
        Source of all streams (``reduced._seeding``); a fixed int gives a fixed result.
    progress : bool
        Show a tqdm progress bar over the replicas.

    Returns
    -------
    SplittingResult
    """
    dyn, A, B = _endpoints(dynamics, eps_start, eps_target)
    auto = isinstance(n_trials, str)
    if auto and n_trials != "auto":
        raise ValueError(f"n_trials must be an integer >= 2 or 'auto', got {n_trials!r}")
    n_trials = 1000 if auto else _count("n_trials", n_trials, 2)
    auto = auto and interfaces is None
    p_target = real("p_target", p_target)
    if not 0.0 < p_target < 1.0:
        raise ValueError(f"p_target must lie in (0, 1), got {p_target!r}")
    n_pilot = (1000 if auto else max(n_trials, 200)) if n_pilot is None else _count("n_pilot", n_pilot, 10)
    max_interfaces = _count("max_interfaces", max_interfaces, 2)
    budgets = (cpu_budget, max_trajectories, rel_error)
    if cpu_budget is not None:
        cpu_budget = positive("cpu_budget", cpu_budget)
    if max_trajectories is not None:
        max_trajectories = _count("max_trajectories", max_trajectories, 1)
    if rel_error is not None:
        rel_error = real("rel_error", rel_error)
        if not 0.0 < rel_error < 1.0:
            raise ValueError(f"rel_error must lie in (0, 1), got {rel_error!r}")
    if n_replicas is None:
        n_replicas = 16 if all(b is None for b in budgets) else 10**6
    n_replicas = _count("n_replicas", n_replicas, 2)
    # a budget may stop only after this many replicas: the jackknife needs a few, and a
    # stop on the estimated error itself needs more, or it stops on lucky underestimates
    min_replicas = min(16 if rel_error is not None else 8, n_replicas)

    root, info = _root_sequence(rng)
    pilot_seq = root.spawn(1)[0]  # spawned even with fixed interfaces: replica seeds stay put
    c0, w0 = time.process_time(), time.perf_counter()
    work = runs = 0
    if interfaces is not None:
        lams = np.asarray(interfaces, dtype=float).ravel()
        if lams.size == 0 or lams[-1] < B - 1e-12:
            lams = np.append(lams, B)
        if not (lams[0] > A and np.all(np.diff(lams) > 0) and abs(lams[-1] - B) < 1e-12):
            raise ValueError("interfaces must increase strictly from above eps_start up to eps_target")
        lams[-1] = B
    else:
        lam0 = (dyn.snap_up(A + (dyn.resolution if dyn.resolution > 0 else 0.05 * (B - A)))
                if lambda0 is None else real("lambda0", lambda0))
        if not A < lam0 < B:
            raise ValueError(f"lambda0 must lie in (eps_start, eps_target) = ({A}, {B}), got {lam0!r}")
        lams, p_est, work, runs = _pilot(dyn, A, B, lam0, p_target, n_pilot, pilot_seq, max_interfaces)
        if auto:
            # per-replica variance of ln P is about sum (1 - p_i) / (p_i m): keep it at
            # AUTO_LOG_VAR, where the replicas' P are nearly Gaussian and the ratio of
            # means and its jackknife error behave (much larger and one replica dominates)
            n_trials = int(min(max(math.ceil(np.sum((1.0 - p_est) / p_est) / AUTO_LOG_VAR), 100), 10**6))

    nums, logPs, succ, t1s, first = [], [], [], [], []
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=None if n_replicas >= 10**6 else n_replicas, desc="splitting", unit="replica")
    lnT, se = math.nan, math.inf
    try:
        while len(nums) < n_replicas:
            r = len(nums)
            if r >= min_replicas and (
                    (cpu_budget is not None and time.process_time() - c0 >= cpu_budget)
                    or (max_trajectories is not None and runs >= max_trajectories)
                    or (rel_error is not None and se <= rel_error)):
                break
            t1, t1r, logp, D, s, w, n = _replica(dyn, A, lams, n_trials, root.spawn(1)[0])
            num, lP = _replica_terms(t1r, logp, D)
            nums.append(num)
            logPs.append(lP)
            succ.append(s)
            t1s.append(t1)
            first.append(t1 - t1r)
            work, runs = work + w, runs + n
            lnT, se = _pooled(nums, logPs, np.mean(first))
            if bar is not None:
                bar.update(1)
                bar.set_postfix(log10_T=f"{lnT / math.log(10):.3f}", rel_err=f"{se:.3g}")
    finally:
        if bar is not None:
            bar.close()
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0

    R = len(nums)
    logPs = np.array(logPs)
    T = math.exp(lnT) if lnT < 709.0 else math.inf
    p_cond = np.sum(succ, axis=0) / (R * n_trials)
    finite_P = logPs[np.isfinite(logPs)]
    L = finite_P.max() if finite_P.size else -math.inf
    log_p = (L + math.log(np.mean(np.exp(logPs - L)))) if finite_P.size else -math.inf
    with np.errstate(divide="ignore"):
        rep = np.log(np.array(nums)) - logPs
    return SplittingResult(
        mfpt=T, mfpt_stderr=T * se, log_mfpt=lnT, log_stderr=se,
        rate=math.exp(-lnT) if lnT > -709.0 else math.inf, rate_stderr=math.exp(-lnT) * se if lnT > -709.0 else math.inf,
        eps_start=A, eps_target=B, interfaces=lams, p_cond=p_cond, log_p=float(log_p),
        t_basin=float(np.mean(t1s)), n_replicas=R, n_trials=n_trials,
        n_pilot=0 if interfaces is not None else n_pilot, trajectories=int(runs), work=int(work),
        cpu_time=cpu, wall_time=wall, replica_log_mfpt=rep, seed=info, dynamics=type(dyn).__name__)


# ----------------------------------------------------------------------------------
# the brute-force reference
# ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class DirectResult:
    """Direct first-passage simulation: ``mfpt`` with standard error ``mfpt_stderr``
    from ``count`` independent passages; ``work`` events or steps; CPU/wall time, s."""

    mfpt: float
    mfpt_stderr: float
    count: int
    work: int
    cpu_time: float
    wall_time: float
    times: np.ndarray


def direct_mfpt(dynamics, eps_start=None, eps_target=None, *, n_runs=100, rng=None):
    """Brute force: ``n_runs`` independent runs from eps_start until eps >= eps_target;
    their mean duration and its standard error (sd / sqrt(n)). Feasible only when the
    MFPT is small; the reference :func:`splitting_mfpt` is compared with in the scenes."""
    dyn, A, B = _endpoints(dynamics, eps_start, eps_target)
    n_runs = _count("n_runs", n_runs, 2)
    root, _ = _root_sequence(rng)
    c0, w0 = time.process_time(), time.perf_counter()
    tr = dyn.run_until(dyn.initial(A, n_runs), -math.inf, B, dyn.streams(root))
    _check_trials(tr, "direct runs")
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    t = tr.elapsed
    return DirectResult(float(t.mean()), float(t.std(ddof=1) / math.sqrt(t.size)), int(t.size),
                        int(tr.work), cpu, wall, t)
