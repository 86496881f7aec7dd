"""The splitting estimator: forward flux sampling of the mean first-passage time between
the two asymmetric states, far beyond direct simulation (docs/physics.md, 'Forward flux
sampling').

Above the pitchfork the demon switches between eps ~ -eps* and +eps* (paper, Fig. 4)
at a rate that falls like exp(-N dS): for the simplified model at mu = 6, N = 200 the
mean first-passage time is ~1e20 time units. This module estimates
it, with an honest standard error, for any dynamics that can be advanced until its
order parameter eps leaves an interval, copied, and read as eps.

Method: forward flux sampling (FFS; Allen, Warren & ten Wolde, PRL 94, 018104 (2005))
-----------------------------------------------------------------------------------------
Chosen over adaptive multilevel splitting because (i) the order parameter of the chain,
n_left, is discrete, and AMS's killing of the lowest-level trajectories is then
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

Dynamics
--------
``splitting.ChainDynamics`` (the exact SSA of the birth-death chain, ``reduced.chain.gillespie``
tables), ``splitting.LangevinDynamics`` (the Ito SDE, Euler-Maruyama or weak order 2 with
reflection at +-1/2, ``reduced.chain.langevin.SDETable``) and, for the disc simulation, the
adapter next to ``particles.Simulation`` (perturbed copies of the deterministic
event-driven state). Any object with the methods of ``splitting.Dynamics`` works; it
need not subclass it.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from reduced.chain.exact.asymptotics import stable_asymmetry
from reduced.core.seeding import replica_states
from reduced.core.switching import FirstPassage
from reduced.core.system import eps_of_count, nearest_count
from reduced.core.validation import array, check_memory, check_work, flag, integer, probability, real

from . import budget as _budget
from .dynamics import STATE_BYTES, as_dynamics, option, run

BASIN_PATHS = 10  # long basin trajectories per replica for dynamics with memory
LAMBDA0_FRACTION = 0.05  # continuous eps: lambda_0 = A + this fraction of (B - A)
MIN_STEP = 1e-3  # continuous eps: interfaces at least this fraction of (B - A) apart
ON_B = 1e-12  # an interface this close to B is B
LOG_MAX = 709.0  # exp() overflows double precision above ~709.78
LOG_NO_SHIFT = 700.0  # ln T beyond which the O(t_1) shift is below T's rounding
REPLICA_OVERHEAD = 2e5  # a replica's Python and seeding cost (~2 ms), in events' worth


@dataclass(frozen=True, kw_only=True)
class SplittingResult(FirstPassage):
    """A forward-flux-sampling estimate of the mean first-passage time A -> B
    (``method = "splitting"``; ``count`` is the number of replicas).

    Attributes
    ----------
    mfpt, stderr : float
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
    n_trials, n_pilot : int
        Trials per interface per replica, pilot trials.
    trajectories : int
        Trial trajectories run, pilot included.
    replica_log_mfpt : ndarray
        Each replica's own estimate ln(num_r / P_r) (-inf never; +inf if P_r = 0).
    dynamics : str
    count, work, cpu_time, wall_time, seed
        As in :class:`~reduced.core.switching.FirstPassage`, the pilot included; of
        ``root = seed.replica(0)``, child 0 drove the pilot and child r + 1 replica r,
        each split into trial streams and a resampler.
    """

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
    n_trials: int
    n_pilot: int
    trajectories: int
    replica_log_mfpt: np.ndarray
    dynamics: str
    method: str = "splitting"

    @property
    def rel_stderr(self):
        """Relative standard error of the MFPT (and of the rate)."""
        return self.log_stderr


def _default_states(dyn):
    """(-eps*, +eps*): the stable asymmetric states of the dynamics' flux model; for a
    count (resolution 1/N) the symmetric pair of grid points n_A = N - n_B, n_B nearest
    to eps*."""
    model = option(dyn, "model")
    if model is None:
        raise ValueError("eps_start and eps_target are needed for dynamics without a flux model")
    e = stable_asymmetry(model)
    if e is None:
        raise ValueError("the model has no asymmetric states (monostable, e.g. mu <= 4): "
                         "give eps_start and eps_target")
    resolution = option(dyn, "resolution")
    if resolution > 0:
        N = round(1.0 / resolution)
        nB = nearest_count(N, e)
        return eps_of_count(N - nB, N), eps_of_count(nB, N)
    return -e, e


def _streams(dyn, seq):
    """Trial streams and the generator that resamples entrance states, from one sequence."""
    lane_seq, gen_seq = seq.spawn(2)
    return dyn.streams(lane_seq), np.random.default_rng(gen_seq)


def endpoints(dynamics, eps_start, eps_target):
    """(dynamics, A, B): a plain flux model becomes ChainDynamics; missing states default
    to the stable states; -1/2 <= A < B <= 1/2 is checked."""
    dyn = as_dynamics(dynamics)
    if eps_start is None or eps_target is None:
        a, b = _default_states(dyn)
        eps_start = a if eps_start is None else eps_start
        eps_target = b if eps_target is None else eps_target
    A = real("eps_start", eps_start, lo=-0.5, hi=0.5)
    B = real("eps_target", eps_target, lo=-0.5, hi=0.5)
    if not A < B:
        raise ValueError(f"eps_start, eps_target must satisfy -1/2 <= eps_start < eps_target <= 1/2, "
                         f"got {eps_start!r}, {eps_target!r}")
    return dyn, A, B


def root_sequence(rng):
    """The SeedSequence all streams come from, and its SeedInfo."""
    _, info = replica_states(rng, 1)
    return info.replica(0), info


def _pilot(dyn, A, B, lam0, p_target, n_pilot, seq, max_interfaces):
    """Interfaces by the quantile rule of the module docstring; returns (interfaces,
    estimated p_i, work, runs): the interfaces lambda_0 < ... < lambda_M = B and the
    fraction of pilot trials that reached each next one."""
    st, gen = _streams(dyn, seq)
    tr = run(dyn, dyn.initial(A, n_pilot), -math.inf, lam0, st, "pilot basin runs")
    work, runs = tr.work, n_pilot
    _check_pilot_work(work, n_pilot)
    pool = tr.states
    lams = [lam0]
    p_est = []
    resolution = option(dyn, "resolution")
    step = resolution if resolution > 0 else MIN_STEP * (B - A)
    k = max(1, int(math.ceil(p_target * n_pilot)))
    while lams[-1] < B:
        starts = dyn.take(pool, gen.integers(len(pool), size=n_pilot))
        tr = run(dyn, starts, A, B, st, "pilot trials")
        work, runs = work + tr.work, runs + n_pilot
        _check_pilot_work(work, n_pilot)
        q = np.sort(tr.max_order)[::-1][k - 1]  # reached by a fraction >= p_target
        lam = option(dyn, "snap_up")(max(q, lams[-1] + step))
        if lam >= B - ON_B or len(lams) >= max_interfaces - 1:
            lams.append(B)
            p_est.append(max(np.mean(tr.max_order >= B), 1.0 / n_pilot))
            break
        tr = run(dyn, dyn.take(pool, gen.integers(len(pool), size=n_pilot)), A, lam, st, "pilot trials")
        work, runs = work + tr.work, runs + n_pilot
        _check_pilot_work(work, n_pilot)
        ok = np.flatnonzero(tr.code == 1)
        if ok.size == 0:
            raise ValueError(f"n_pilot, p_target: none of the {n_pilot} pilot trials reached eps = {lam:.6g} "
                             f"from {lams[-1]:.6g} (placed where a fraction p_target = {p_target:g} of the "
                             "previous ones went); raise n_pilot or p_target")
        pool = dyn.take(tr.states, ok)
        lams.append(lam)
        p_est.append(ok.size / n_pilot)
    return np.array(lams), np.array(p_est), work, runs


def _replica(dyn, A, lams, n_trials, seq):
    """One FFS estimate: (t_1, t_1', log p_i (M,), D_i (M,), successes (M,), work, runs),
    with t_1' the basin time from where failed excursions re-entered A."""
    st, gen = _streams(dyn, seq)
    M = lams.size - 1
    tr = run(dyn, dyn.initial(A, n_trials), -math.inf, lams[0], st, "basin runs")
    t1 = float(tr.elapsed.mean())
    work, runs = tr.work, n_trials
    pool = tr.states
    tau = None
    if not option(dyn, "markov_in_order") and M > 0:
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
                tr = run(dyn, cur, -math.inf, lams[0], st, "basin trajectory")
                total += float(tr.elapsed[0])
                work, runs = work + tr.work, runs + 1
                pool += dyn.take(tr.states, [0])
                tr = run(dyn, tr.states, A, lams[-1], st, "basin trajectory")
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
        tr = run(dyn, starts, A, lams[i + 1], st, f"stage {i}")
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
        tr = run(dyn, dyn.take(returns, gen.integers(len(returns), size=n_trials)), -math.inf, lams[0], st,
                 "basin runs from the returns")
        t1_ret = float(tr.elapsed.mean())
        work, runs = work + tr.work, runs + n_trials
    return t1, t1_ret, logp, D, succ, work, runs


def _replica_terms(t1_ret, logp, D):
    """(num_r, ln P_r): num = t_1 + sum_i prod_{j<i} p_j D_i, t_1 from the return states
    (no stages when lambda_0 is B: T = t_1)."""
    reach = np.concatenate([[0.0], np.cumsum(logp)])[: logp.size]  # ln P(reach lambda_i)
    w = np.where(np.isfinite(reach), np.exp(reach), 0.0)
    return t1_ret + float(np.sum(w * D)), float(np.sum(logp))


def _pooled(num, logP, shift=0.0, error=True):
    """ln T, T = mean(num) / mean(P) + shift, and the jackknife standard error of ln T
    (inf without ``error``: it costs O(R) per call, so the replica loop asks for it only
    when it needs it). ``shift`` = t_1(start) - t_1(returns), the first cycle's different
    basin time (O(t_1), negligible unless T is small; its own noise is ignored)."""
    num = np.asarray(num, dtype=float)
    logP = np.asarray(logP, dtype=float)
    R = num.size
    if not np.any(np.isfinite(logP)):
        return math.inf, math.inf  # no replica reached B: no estimate, no error bar
    L = logP[np.isfinite(logP)].max()
    P = np.exp(logP - L)  # scaled, so tiny P do not underflow
    def log_T(lm, lp):
        lr = lm - lp - L
        if shift == 0.0 or lr > LOG_NO_SHIFT:
            return lr
        return math.log(math.exp(lr) + shift)

    lnT = log_T(math.log(num.mean()), math.log(P.mean()))
    if R < 2 or not error:
        return lnT, math.inf
    sn, sp = num.sum(), P.sum()
    if np.any(sp - P <= 0.0):
        return lnT, math.inf  # one replica carries all the weight: no error estimate
    loo = np.array([log_T(math.log((sn - a) / (R - 1)), math.log((sp - b) / (R - 1)))
                    for a, b in zip(num, P)])  # leave one out
    rel = np.exp(loo - lnT)  # T_(-r) / T
    return lnT, float(math.sqrt((R - 1) / R * np.sum((rel - rel.mean()) ** 2)))


def _fixed_interfaces(interfaces, A, B):
    lams = array("interfaces", interfaces).ravel().copy()
    if lams.size == 0 or lams[-1] < B - ON_B:
        lams = np.append(lams, B)
    if not (lams[0] > A and np.all(np.diff(lams) > 0) and abs(lams[-1] - B) < ON_B):
        raise ValueError("interfaces must increase strictly from above eps_start up to eps_target")
    lams[-1] = B
    return lams


def _interfaces(dyn, A, B, interfaces, lambda0, p_target, n_pilot, seq, max_interfaces):
    """(interfaces, pilot's p_i or None, work, runs): the fixed ``interfaces``, or the
    pilot's placement from ``lambda0`` (default one grid step or LAMBDA0_FRACTION of the
    way from A)."""
    if interfaces is not None:
        return _fixed_interfaces(interfaces, A, B), None, 0, 0
    if lambda0 is None:
        resolution = option(dyn, "resolution")
        lam0 = option(dyn, "snap_up")(A + (resolution if resolution > 0 else LAMBDA0_FRACTION * (B - A)))
    else:
        lam0 = real("lambda0", lambda0)
    if not A < lam0 < B:
        raise ValueError(f"lambda0 must lie in (eps_start, eps_target) = ({A}, {B}), got {lam0!r}")
    return _pilot(dyn, A, B, lam0, p_target, n_pilot, seq, max_interfaces)


def _check_replica_work(bud, per_replica, trajectories, log_var):
    per_replica = per_replica + REPLICA_OVERHEAD
    R = bud.expected_replicas(log_var, per_replica, trajectories)
    check_work(R * per_replica, f"n_trials = {bud.n_trials} per interface with n_replicas = {bud.n_replicas} "
               f"(about {R:.3g} expected from the budgets)",
               "give a budget (cpu_budget, max_trajectories), fewer replicas or a looser rel_error")


def _check_pilot_work(work, n_pilot):
    """The pilot's cost is known only as it runs: refuse once it exceeds the work limit."""
    check_work(work, f"the pilot of n_pilot = {n_pilot} trials per interface", "lower n_pilot or move the states")


class _Pool:
    """The replicas' terms as they come, and the pooled estimate so far."""

    def __init__(self):
        self.nums, self.logPs, self.succ, self.t1s, self.first = [], [], [], [], []
        self.lnT, self.se = math.nan, math.inf

    def add(self, t1, t1r, logp, D, s, error):
        num, lP = _replica_terms(t1r, logp, D)
        self.nums.append(num)
        self.logPs.append(lP)
        self.succ.append(s)
        self.t1s.append(t1)
        self.first.append(t1 - t1r)
        self.update(error)

    def update(self, error=True):
        self.lnT, self.se = _pooled(self.nums, self.logPs, np.mean(self.first), error)


def _run_replicas(dyn, A, lams, bud, root, c0, work, runs, progress):
    """Replicas until the budget says stop; returns (pool, work, runs)."""
    pool = _Pool()
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=None if bud.n_replicas >= _budget.UNBOUNDED_REPLICAS else bud.n_replicas,
                   desc="splitting", unit="replica")
    try:
        while not bud.exhausted(len(pool.nums), time.process_time() - c0, runs, pool.se):
            t1, t1r, logp, D, s, w, n = _replica(dyn, A, lams, bud.n_trials, root.spawn(1)[0])
            if not pool.nums:  # the first replica's work is the estimate now (fixed interfaces: the only one)
                _check_replica_work(bud, w, n, np.sum((1.0 - s / bud.n_trials) / np.maximum(s, 1)))
            pool.add(t1, t1r, logp, D, s, error=bud.rel_error is not None or bar is not None)
            work, runs = work + w, runs + n
            if bar is not None:
                bar.update(1)
                bar.set_postfix(log10_T=f"{pool.lnT / math.log(10):.3f}", rel_err=f"{pool.se:.3g}")
    finally:
        if bar is not None:
            bar.close()
    pool.update()
    return pool, work, runs


def _result(pool, dyn, A, B, lams, bud, n_pilot, work, runs, cpu, wall, info):
    R = len(pool.nums)
    lnT, se = pool.lnT, pool.se
    logPs = np.array(pool.logPs)
    T = math.exp(lnT) if lnT < LOG_MAX else math.inf
    p_cond = np.sum(pool.succ, axis=0) / (R * bud.n_trials)
    finite_P = logPs[np.isfinite(logPs)]
    L = finite_P.max() if finite_P.size else -math.inf
    log_p = (L + math.log(np.mean(np.exp(logPs - L)))) if finite_P.size else -math.inf
    with np.errstate(divide="ignore"):
        rep = np.log(np.array(pool.nums)) - logPs
    rate = math.exp(-lnT) if lnT > -LOG_MAX else math.inf  # 0 when no replica reached B (T = inf)
    return SplittingResult(
        mfpt=T, stderr=T * se if se > 0 else 0.0, count=R, work=int(work), cpu_time=cpu, wall_time=wall, seed=info,
        log_mfpt=lnT, log_stderr=se, rate=rate, rate_stderr=rate * se if rate > 0 and se > 0 else 0.0,
        eps_start=A, eps_target=B, interfaces=lams, p_cond=p_cond, log_p=float(log_p),
        t_basin=float(np.mean(pool.t1s)), n_trials=bud.n_trials, n_pilot=n_pilot, trajectories=int(runs),
        replica_log_mfpt=rep, dynamics=type(dyn).__name__)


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
        adapter, or any object with the methods of :class:`Dynamics` (no subclass needed).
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
        Pilot trials per interface for the placement (>= 10; default ``n_trials``, at
        least 200; 1000 with ``n_trials="auto"``).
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
        Source of all streams (``reduced.core.seeding``); a fixed int gives a fixed result.
    progress : bool
        Show a tqdm progress bar over the replicas.

    Returns
    -------
    SplittingResult
        ``stderr`` and ``log_stderr`` are inf when no error bar can be given (no replica
        reached B, or one carries all the weight).
    """
    dyn, A, B = endpoints(dynamics, eps_start, eps_target)
    bud = _budget.parse(n_trials, n_pilot, n_replicas, cpu_budget, max_trajectories, rel_error,
                        interfaces is not None)
    p_target = probability("p_target", p_target)
    max_interfaces = integer("max_interfaces", max_interfaces, lo=2)
    progress = flag("progress", progress)
    check_memory(STATE_BYTES * float(max(bud.n_trials, bud.n_pilot)), f"n_trials = {bud.n_trials}, "
                 f"n_pilot = {bud.n_pilot} trials per batch")
    root, info = root_sequence(rng)
    pilot_seq = root.spawn(1)[0]  # spawned even with fixed interfaces: replica seeds stay put
    c0, w0 = time.process_time(), time.perf_counter()
    lams, p_est, work, runs = _interfaces(dyn, A, B, interfaces, lambda0, p_target, bud.n_pilot, pilot_seq,
                                          max_interfaces)
    if p_est is not None:
        if bud.auto:
            bud = bud.with_trials(_budget.auto_trials(p_est))
        # the pilot's trials per interface stand for a replica's, for the work check
        _check_replica_work(bud, work * bud.n_trials / bud.n_pilot, runs * bud.n_trials / bud.n_pilot,
                            np.sum((1.0 - p_est) / p_est) / bud.n_trials)
    pool, work, runs = _run_replicas(dyn, A, lams, bud, root, c0, work, runs, progress)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return _result(pool, dyn, A, B, lams, bud, 0 if interfaces is not None else bud.n_pilot, work, runs, cpu,
                   wall, info)
