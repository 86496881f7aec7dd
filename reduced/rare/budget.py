"""How much forward flux sampling does: trials per interface, pilot trials, and when to
stop starting replicas (a count, a CPU time, a number of trajectories or a target
error), parsed and checked once for :func:`splitting_mfpt`.
"""

from dataclasses import dataclass
import math

import numpy as np

from reduced.core.validation import integer, positive, probability

AUTO_TRIALS = 1000  # n_trials with fixed interfaces, and the pilot's size, under "auto"
AUTO_LOG_VAR = 0.25  # target per-replica variance of ln P for n_trials="auto"
AUTO_RANGE = (100, 10**6)  # n_trials="auto" stays within these
MIN_PILOT = 200  # pilot trials per interface at least, when n_pilot is not given
DEFAULT_REPLICAS = 16  # without a budget
UNBOUNDED_REPLICAS = 10**6  # with a budget: as many as it allows
MIN_REPLICAS = 8  # before a CPU or trajectory budget may stop: the jackknife needs a few
MIN_REPLICAS_REL = 16  # before a stop on the estimated error itself (else it stops on lucky lows)
EVENTS_PER_CPU_SECOND = 1e9  # generous: how much a CPU budget can buy, for the work check


@dataclass(frozen=True)
class Budget:
    """Trials per interface and when the replica loop stops.

    Attributes
    ----------
    n_trials : int
        Trials per interface per replica (the "auto" value is set after the pilot).
    auto : bool
        ``n_trials="auto"`` with interfaces from the pilot.
    n_pilot : int
        Pilot trials per interface.
    n_replicas : int
        Replicas at most.
    min_replicas : int
        Replicas before a budget may stop the loop.
    cpu_budget, max_trajectories, rel_error : float, int, float or None
        The budgets (None: not set).
    """

    n_trials: int
    auto: bool
    n_pilot: int
    n_replicas: int
    min_replicas: int
    cpu_budget: object = None
    max_trajectories: object = None
    rel_error: object = None

    def exhausted(self, done, cpu, trajectories, rel_se):
        """Whether to stop before replica number ``done`` (0-based) starts."""
        if done >= self.n_replicas:
            return True
        if done < self.min_replicas:
            return False
        return ((self.cpu_budget is not None and cpu >= self.cpu_budget)
                or (self.max_trajectories is not None and trajectories >= self.max_trajectories)
                or (self.rel_error is not None and rel_se <= self.rel_error))

    def expected_replicas(self, log_var, work_per_replica, trajectories_per_replica):
        """Replicas the loop is expected to run, for the work check: the count, cut by
        the budgets (a target error needs about ``log_var / rel_error^2`` replicas, with
        ``log_var`` the per-replica variance of ln P)."""
        R = float(self.n_replicas)
        if self.max_trajectories is not None:
            R = min(R, max(self.min_replicas, math.ceil(self.max_trajectories / max(trajectories_per_replica, 1))))
        if self.cpu_budget is not None:
            R = min(R, max(self.min_replicas, self.cpu_budget * EVENTS_PER_CPU_SECOND / max(work_per_replica, 1.0)))
        if self.rel_error is not None and self.rel_error ** 2 > 0.0:  # else no cut (underflow)
            R = min(R, max(self.min_replicas, log_var / self.rel_error ** 2))
        return R

    def with_trials(self, n_trials):
        return Budget(n_trials, False, self.n_pilot, self.n_replicas, self.min_replicas, self.cpu_budget,
                      self.max_trajectories, self.rel_error)


def auto_trials(p_est):
    """n_trials for which the predicted per-replica variance of ln P,
    sum (1 - p_i) / (p_i n_trials), is :data:`AUTO_LOG_VAR`: there the replicas' P are
    nearly Gaussian and the ratio of means and its jackknife error behave (much larger
    and one replica dominates)."""
    p_est = np.asarray(p_est, dtype=float)
    n = math.ceil(np.sum((1.0 - p_est) / p_est) / AUTO_LOG_VAR)
    return int(min(max(n, AUTO_RANGE[0]), AUTO_RANGE[1]))


def parse(n_trials, n_pilot, n_replicas, cpu_budget, max_trajectories, rel_error, fixed_interfaces):
    """The :class:`Budget` of the arguments of :func:`splitting_mfpt` (validated)."""
    auto = isinstance(n_trials, str)
    if auto and n_trials != "auto":
        raise ValueError(f"n_trials must be an integer >= 2 or 'auto', got {n_trials!r}")
    n_trials = AUTO_TRIALS if auto else integer("n_trials", n_trials, lo=2)
    auto = auto and not fixed_interfaces
    if n_pilot is None:
        n_pilot = AUTO_TRIALS if auto else max(n_trials, MIN_PILOT)
    else:
        n_pilot = integer("n_pilot", n_pilot, lo=10)
    if cpu_budget is not None:
        cpu_budget = positive("cpu_budget", cpu_budget)
    if max_trajectories is not None:
        max_trajectories = integer("max_trajectories", max_trajectories, lo=1)
    if rel_error is not None:
        rel_error = probability("rel_error", rel_error)
    budgets = (cpu_budget, max_trajectories, rel_error)
    if n_replicas is None:
        n_replicas = DEFAULT_REPLICAS if all(b is None for b in budgets) else UNBOUNDED_REPLICAS
    n_replicas = integer("n_replicas", n_replicas, lo=2)
    min_replicas = min(MIN_REPLICAS_REL if rel_error is not None else MIN_REPLICAS, n_replicas)
    return Budget(n_trials, auto, n_pilot, n_replicas, min_replicas, cpu_budget, max_trajectories, rel_error)
