"""The dynamics that forward flux sampling runs, and the contract any other must meet.

:class:`Dynamics` states the contract (as ``scipy.integrate.OdeSolver`` does for its
solvers). Nothing has to subclass it: :func:`splitting_mfpt` and :func:`direct_mfpt`
use any object with the required methods (duck typing), and read the optional
attributes with the defaults given there, so an adapter that lives outside this package
(the disc simulation's, in ``particles``) needs to import nothing from it. Two adapters
live here: :class:`ChainDynamics` (the exact SSA of the birth-death chain) and
:class:`LangevinDynamics` (the Ito SDE, Euler-Maruyama or weak order 2, reflected at
+-1/2).
"""

import math
from typing import NamedTuple

import numpy as np

from reduced.chain import _gillespie, _langevin
from reduced.chain.langevin import N_GRID, SDETable, check_step
from reduced.core._rng import seed_states
from reduced.core.system import count_at_least, count_at_most, eps_of_count, nearest_count
from reduced.core.validation import check_memory, choice, flux_model, integer, positive

from . import _trials as _kernels

N_LANES = 64  # random streams per batch; fixed, so results do not depend on threads
PARALLEL_WORK = 200_000  # expected events/steps in a batch above which lanes go parallel
CHUNK = 2**24  # events or steps per kernel call over all lanes: 0.1-0.5 s on one core
STATE_BYTES = 64  # per trial: start and end state, duration, code, maximum, work
LOG_WORK_CAP = 700.0  # ln of expected work is capped here: far beyond any work limit, below exp overflow


class Trials(NamedTuple):
    """What a batch of trials returns (one entry per trial); a plain tuple in this order
    is as good.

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
    """The contract of a dynamics for :func:`splitting_mfpt` and :func:`direct_mfpt`: a
    stochastic process read through its order parameter eps in [-1/2, 1/2].

    Methods
    -------
    initial(eps, size)
        Required. ``size`` start states at eps (at or below it, for a dynamics whose
        states in A = {eps' <= eps} differ).
    order(states)
        Required. eps of each state, as an array.
    take(states, idx)
        Required. The states at the indices ``idx`` (copies where states are mutable).
    streams(seed_sequence)
        Required. Fresh random streams for the batches of one replica, from a
        ``numpy.random.SeedSequence``.
    run_until(states, lo, hi, streams)
        Required. Run each state until eps <= lo or eps >= hi (``lo`` may be -inf);
        returns :class:`Trials` or the plain tuple ``(states, elapsed, code, max_order,
        work)``.
    snap_up(eps)
        Optional (default: identity, for a continuous eps). The smallest value eps can
        take that is >= eps.
    expected_work(eps_start, eps_target)
        Optional (default: None, unknown). Events or steps one direct passage is
        expected to take (``direct_mfpt`` refuses absurd runs up front).

    Attributes
    ----------
    resolution : float
        Optional (default 0, continuous). Spacing of the values eps can take (1/N for a
        count).
    markov_in_order : bool
        Optional (default True). True if the state is its eps (its future depends on
        nothing else); False makes the estimator measure the flux through the first
        interface on long basin trajectories (``splitting.estimator``).
    model : flux model or None
        Optional (default None). Its stable states are the default end points.
    """

    resolution = 0.0
    markov_in_order = True
    model = None

    def snap_up(self, eps):
        return eps

    def expected_work(self, eps_start, eps_target):
        return None

    def initial(self, eps, size):  # pragma: no cover - contract
        raise NotImplementedError

    def order(self, states):  # pragma: no cover - contract
        raise NotImplementedError

    def take(self, states, idx):  # pragma: no cover - contract
        raise NotImplementedError

    def streams(self, seq):  # pragma: no cover - contract
        raise NotImplementedError

    def run_until(self, states, lo, hi, streams):  # pragma: no cover - contract
        raise NotImplementedError


REQUIRED = ("initial", "order", "take", "streams", "run_until")


def as_dynamics(dynamics):
    """A flux model becomes :class:`ChainDynamics`; any other object must have the
    required methods of :class:`Dynamics`."""
    if all(callable(getattr(dynamics, m, None)) for m in REQUIRED):
        return dynamics
    if callable(getattr(dynamics, "log_rates", None)):
        return ChainDynamics(dynamics)
    raise ValueError("dynamics must be a flux model or provide " + ", ".join(f".{m}()" for m in REQUIRED) +
                     f" (splitting.Dynamics), got {dynamics!r:.60}")


def option(dyn, name):
    """An optional attribute of the contract, with the default of :class:`Dynamics`
    (a default method bound to ``dyn``, so that a duck-typed dynamics may omit it)."""
    if hasattr(dyn, name):
        return getattr(dyn, name)
    default = getattr(Dynamics, name)
    return default.__get__(dyn) if callable(default) else default


def run(dyn, states, lo, hi, streams, what):
    """``dyn.run_until`` as :class:`Trials`; a trial stopped by its cap raises (a
    ValueError: the cap, ``max_events``, ``max_steps`` or ``max_time`` of the dynamics, is
    too small for the passage asked for)."""
    tr = Trials(*dyn.run_until(states, lo, hi, streams))
    code = np.asarray(tr.code)
    if np.any(code < 0):
        raise ValueError(f"max_events/max_steps: {int(np.sum(code < 0))} trial(s) of the {what} hit the "
                         "dynamics' cap per trial; raise it or move the states closer")
    return tr


class _Driver:
    """Runs a batch in chunks, each on the serial or the parallel kernel from the
    expected work of the batch (the mean work per trial of the previous batch); both
    give the same numbers."""

    def __init__(self, serial, parallel):
        self.serial, self.parallel = serial, parallel
        self.per_trial = 0.0

    def warm(self, batch, dyn, out):
        """Compile or load both kernels now (an empty batch of the real one's types), so
        that no timing includes it."""
        self.serial(batch, dyn, out)
        self.parallel(batch, dyn, out)

    def __call__(self, batch, dyn, out):
        import numba

        m = batch.start.shape[0]
        big = numba.get_num_threads() > 1 and m * self.per_trial > PARALLEL_WORK
        kernel = self.parallel if big else self.serial
        while kernel(batch, dyn, out):  # lanes left: Python gets its turn (Ctrl-C) between chunks
            pass

    def learn(self, m, work):
        if m:
            self.per_trial = work / m


def _budget():
    return max(CHUNK // N_LANES, 1)


def _check_batch(m):
    check_memory(STATE_BYTES * float(m), f"a batch of {m} trials")


def batch(start, streams, carry, lo, hi, cap):
    """The kernels' ``Batch``, chunked at :data:`CHUNK` work over the lanes."""
    return _kernels.Batch(start, streams, carry, lo, hi, cap, _budget())


def ends(state):
    """The kernels' ``Ends`` for the trials whose end states go to ``state`` (one row per
    trial; the largest order parameter has the state's dtype)."""
    m = state.shape[0]
    return _kernels.Ends(state, np.empty(m), np.empty(m, dtype=np.int8), np.empty(m, dtype=state.dtype),
                         np.empty(m, dtype=np.int64))


class ChainDynamics(Dynamics):
    """The birth-death chain of a flux model, by the exact SSA (``reduced.chain.gillespie``).

    States are counts n_left; eps = n_left/N - 1/2. Times in the model's unit.

    Parameters
    ----------
    model : flux model
        ``.N`` and ``.log_rates()`` (``reduced.theory.models``).
    max_events : int
        Cap on the jumps of one trial (>= 1; a safety net: a capped trial raises).
    """

    def __init__(self, model, max_events=10**10):
        from reduced.chain.gillespie import chain_tables

        self.N = flux_model("model", model)
        self.model = model
        self.resolution = 1.0 / self.N
        self.max_events = integer("max_events", max_events, lo=1)
        tabs = chain_tables(model)
        self._scale = tabs.time_scale
        with np.errstate(divide="ignore"):
            self._tabs = _gillespie.Tables(tabs.p_up, 1.0 / tabs.p_up, 1.0 / (1.0 - tabs.p_up), tabs.hold)
        self._rate = tabs.a_dn + tabs.a_up  # events per unit of kernel time
        self._run = _Driver(_kernels.chain_trials, _kernels.chain_trials_parallel)
        e_i = np.empty(0, np.int64)
        self._run.warm(batch(e_i, np.empty((0, 4), np.uint64), np.zeros(0, _kernels.LANE_INT), 0, 1, 1), self._tabs,
                       ends(e_i))

    def snap_up(self, eps):
        return eps_of_count(count_at_least(self.N, eps), self.N)

    def initial(self, eps, size):
        return np.full(size, nearest_count(self.N, eps), dtype=np.int64)

    def order(self, states):
        return eps_of_count(np.asarray(states), self.N)

    def take(self, states, idx):
        return states[idx]

    def streams(self, seq):
        return seed_states(seq.spawn(N_LANES))

    def expected_work(self, eps_start, eps_target):
        """Jumps of one passage, about: the exact mean first-passage time
        (``exact.log_mfpt``) times the stationary mean jump rate."""
        from reduced.chain.exact import log_mfpt, log_stationary_distribution

        try:
            lt = log_mfpt(self.model, nearest_count(self.N, eps_start), count_at_least(self.N, eps_target))
            rate = float(np.sum(np.exp(log_stationary_distribution(self.model)) * self._rate)) * self._scale
        except (ValueError, FloatingPointError):
            return None
        return math.exp(min(lt + math.log(rate), LOG_WORK_CAP))

    def run_until(self, states, lo, hi, streams):
        N = self.N
        m = len(states)
        _check_batch(m)
        n0 = np.ascontiguousarray(states, dtype=np.int64)
        carry = _kernels.new_carry(_kernels.LANE_INT, n0, streams.shape[0])
        out = ends(np.empty(m, dtype=np.int64))
        self._run(batch(n0, streams, carry, count_at_most(N, lo), count_at_least(N, hi), self.max_events),
                  self._tabs, out)
        self._run.learn(m, out.work.sum())
        return Trials(out.state, out.t / self._scale, out.code, eps_of_count(out.top, N), int(out.work.sum()))


class LangevinDynamics(Dynamics):
    """The Ito Langevin equation of a flux model (or any tabulated SDE), reflected at
    +-1/2 (``reduced.chain.langevin``). States are float eps; a trial ends at the first time
    step past a boundary.

    Parameters
    ----------
    model : flux model or SDETable
    dt : float
        Time step, > 0 (at most the relaxation time of the model's stable states).
    method : {"em", "weak2"}
        Euler-Maruyama or Platen's weak order 2 scheme (``reduced.chain.langevin``).
    n_grid : int
        Intervals of the drift/noise table when ``model`` is a flux model (>= 2).
    max_steps : int
        Cap on the steps of one trial (>= 1; a capped trial raises).
    """

    SCHEMES = {"em": _langevin.EM, "weak2": _langevin.WEAK2}

    def __init__(self, model, dt, method="em", n_grid=N_GRID, max_steps=10**10):
        self.method = choice("method", method, tuple(self.SCHEMES))
        self.dt = positive("dt", dt)
        self._scheme = self.SCHEMES[self.method]
        self.max_steps = integer("max_steps", max_steps, lo=1)
        if isinstance(model, SDETable):
            self.table, self.model = model, None
        else:
            flux_model("model", model)
            self.table = SDETable.from_model(model, n_grid)
            self.model = model
            check_step(model, self.dt, self.table.n_grid)
        self._sde = _langevin.sde(self.table.packed(), self.dt, self._scheme)
        self._run = _Driver(_kernels.sde_trials, _kernels.sde_trials_parallel)
        self._run.warm(batch(np.empty(0), np.empty((0, 4), np.uint64), np.zeros(0, _kernels.LANE_REAL), 0.0, 0.0, 1),
                       self._sde, ends(np.empty(0)))

    def initial(self, eps, size):
        return np.full(size, float(eps))

    def order(self, states):
        return np.asarray(states, dtype=float)

    def take(self, states, idx):
        return states[idx]

    def streams(self, seq):
        return seed_states(seq.spawn(N_LANES))

    def expected_work(self, eps_start, eps_target):
        """Steps of one passage, about: the Fokker-Planck mean first-passage time over dt."""
        if self.model is None:
            return None
        from reduced.chain.exact import log_fp_mfpt

        try:
            lt = log_fp_mfpt(self.model, eps_start, eps_target)
        except (ValueError, FloatingPointError):
            return None
        return math.exp(min(lt - math.log(self.dt), LOG_WORK_CAP))

    def run_until(self, states, lo, hi, streams):
        m = len(states)
        _check_batch(m)
        x0 = np.ascontiguousarray(states, dtype=float)
        carry = _kernels.new_carry(_kernels.LANE_REAL, x0, streams.shape[0])
        out = ends(np.empty(m))
        self._run(batch(x0, streams, carry, float(lo), float(hi), self.max_steps), self._sde, out)
        self._run.learn(m, out.work.sum())
        return Trials(out.state, out.t, out.code, out.top, int(out.work.sum()))


__all__ = ["Dynamics", "ChainDynamics", "LangevinDynamics", "Trials", "N_LANES", "PARALLEL_WORK"]
