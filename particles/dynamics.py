"""The event-driven disc simulation (:class:`particles.Simulation`) as a dynamics for
forward flux sampling (``reduced.rare.splitting_mfpt``, ``direct_mfpt``).

States are ``Simulation`` objects; the order parameter is eps = N_l / N - 1/2
(``Simulation.n_left``) for two compartments, or any function of the occupations
(``order_parameter``, e.g. the cluster fraction ``max_k N_k / N`` of K compartments). A
trial runs until the slit crossing that takes it across an interface or back into A
(``Simulation.run(n_left_range=...)`` or ``run(stop_when=...)`` stops on that event), so
the state stored at an interface is the state right at its crossing. ``check_dt`` only sets how long each
chunk of a trial may run, i.e. how often the running maximum of eps is looked at, and
how often the source of start states in A is looked at (``initial``).

Branching a deterministic dynamics
----------------------------------
Between collisions the discs fly on parabolas and the sawtooth floor gives every disc
the same deterministic kick, so the simulation is deterministic given its state: two
copies of one state stay identical forever, and FFS trials started from the same stored
state would all share one fate. Every trial therefore starts from a *perturbed* copy:
the discs are moved to the current time, their velocities get independent Gaussian
kicks of relative size ``perturbation`` (default 1e-9 of the rms speed) and are
rescaled by one common factor so that the kinetic energy is unchanged (positions,
sides and total energy are exact; momentum changes by ~1e-9 of its scale), and the
event queue is rebuilt. Hard-disc dynamics is strongly chaotic: at N = 40, W = 0.2,
h = 1.16 a difference at rounding level (1e-16) grows to 1e-10 in 0.5 time units and to
O(1) in 2, and a 1e-9 kick is O(1) after ~1 time unit (measured; re-predicting the
queue without a kick reproduces the trajectory to rounding), so siblings decorrelate
within a few slit crossings, while the physics (energy, momentum, collision rules) is
changed by less than the rounding of a few collisions. What the splitting averages over is then the
diversity of the stored entrance states (different histories), as FFS needs; sibling
trials that are still correlated when they hit the next interface make each stage's
binomial error too small, but the replicas are independent, so the jackknife error
over replicas stays honest.

Memory: the disc state is not its n_left (a dense column relaxes slowly; here a state
deep in A takes ~60 time units to leave it, against ~3 after a quick dip), so successive
cycles are correlated and the flux through lambda_0 is measured on long basin
trajectories (``markov_in_order = False``; see ``reduced.rare``). With that, FFS at
N = 40, W = 0.2, h = 1.16 gave 4150 +- 860 against 3580 +- 390 and 4420 +- 540 from
direct first passages of the same engine; an earlier variant that took the entrance
states after one burn-in cycle came out 1.5-3 times high. On a short monostable
passage the two agree as well (tests).

Contract
--------
The splitting estimator duck-types its dynamics (any object with ``run_until``), so
this adapter does not derive from ``reduced.rare.Dynamics``; it gives ``resolution``,
``markov_in_order``, ``snap_up``, ``initial``, ``order``, ``take``, ``streams``,
``run_until`` (returning ``reduced.rare.Trials``, the named tuple ``(states, elapsed,
code, max_order, work)`` of every dynamics, here with pair collisions as the work). It uses
the simulation's public interface (``copy``, ``perturb_velocities``, ``run``,
``n_left``, ``n_k``, ``K``, ``t``, ``counts``, ``window``) and, to refuse a ``check_dt`` that implies
absurd work, its estimate of events per unit time.
"""

import math

import numpy as np

from reduced.core.system import count_at_least, count_at_most, eps_of_count
from reduced.core.validation import check_work, instance, nonnegative, positive
from reduced.rare.dynamics import Trials

from .simulation import Simulation


class ParticleDynamics:
    """Disc simulation adapter for ``reduced.rare.splitting_mfpt``.

    Parameters
    ----------
    simulation : particles.Simulation
        A warmed-up template (two or K compartments, no window). Start states are taken
        from a copy of it that runs on (see :meth:`initial`); the template is not changed.
        Best built with ``sample_dt=0`` (no samples or profiles recorded in the trials).
    check_dt : float
        Longest stretch a trial runs between looks at its running maximum of eps, and
        the interval at which the source of start states in A is looked at (> 0).
        Interfaces and the return to A are caught on the crossing event itself.
    decorrelation : float
        Simulated time between successive start states taken from the running
        template (> 0; several relaxation times of eps are safe).
    perturbation : float
        Relative size of the velocity kicks at every branching (>= 0; 0 only for a
        stochastic variant of the engine, else all siblings coincide).
    max_time : float
        Cap on the simulated time of one trial (a capped trial raises).
    order_parameter : callable, optional
        ``order_parameter(n_k) -> float`` of the occupations (an int array of K counts):
        the order parameter of the splitting instead of eps (needed for K >= 3). It is
        evaluated after every slit crossing of a trial (so interfaces are caught on
        their crossing and the running maximum is exact), which costs some speed.
    resolution : float, optional
        With ``order_parameter``: the spacing of its values, which lie on the grid
        ``resolution * k`` (e.g. 1/N for ``max_k N_k / N``); 0 (default) if they do not.
    """

    markov_in_order = False  # the state is not n_left alone

    def __init__(self, simulation, check_dt, *, decorrelation=10.0, perturbation=1e-9, max_time=1e7,
                 order_parameter=None, resolution=None):
        instance("simulation", simulation, Simulation, "a particles.Simulation")
        if simulation.K < 2 or simulation.window != (0, simulation.N):
            raise ValueError("simulation must be a particles.Simulation with compartments "
                             "and without a window")
        if order_parameter is None:
            if simulation.K != 2:
                raise ValueError(f"order_parameter is needed for K = {simulation.K} "
                                 f"compartments (eps is the order of two), e.g. "
                                 f"lambda n: n.max() / n.sum()")
            if resolution is not None:
                raise ValueError("resolution goes with order_parameter (eps has 1/N)")
        elif not callable(order_parameter):
            raise ValueError(f"order_parameter must be a callable of the occupations, got "
                             f"{order_parameter!r}")
        self.order_parameter = order_parameter
        self.template = simulation
        self.N = int(simulation.N)
        self.resolution = (1.0 / self.N if order_parameter is None
                           else 0.0 if resolution is None else nonnegative("resolution", resolution))
        self.check_dt = positive("check_dt", check_dt)
        self.perturbation = nonnegative("perturbation", perturbation)
        self.max_time = positive("max_time", max_time)
        check_work(self.max_time / self.check_dt, "max_time / check_dt (chunks of one trial)")
        check_work(self.check_dt * simulation.events_per_time(), "check_dt (events of one chunk)")
        self.decorrelation = positive("decorrelation", decorrelation)
        self._start = {}

    def snap_up(self, eps):
        """The smallest value of the order parameter's grid that is >= eps."""
        if self.order_parameter is None:
            return eps_of_count(count_at_least(self.N, eps), self.N)
        if self.resolution > 0:
            return self.resolution * math.ceil(eps / self.resolution - 1e-9)
        return eps

    def _order(self, sim):
        if self.order_parameter is None:
            return sim.n_left / self.N - 0.5
        return float(self.order_parameter(sim.n_k))

    def _copy(self, sim):
        return sim.copy()

    def initial(self, eps, size):
        """``size`` distinct start states in A = {eps' <= eps}: a source copy of the
        template runs on, and a state is taken each time it is in A at least
        ``decorrelation`` after the previous one (never reused, so replicas stay
        independent). Copies of one state would not do: the basin runs are too short
        for the perturbations to grow, so all entrance states at lambda_0 would share
        one history. The source's running is preparation, not part of any passage."""
        src = self._start.get(eps)
        if src is None:
            src = self._start[eps] = [self._copy(self.template), -math.inf]
        out = []
        t0 = src[0].t
        while len(out) < size:
            s = src[0]
            if self._in_a(s, eps) and s.t - src[1] >= self.decorrelation:
                out.append(self._copy(s))
                src[1] = s.t
                t0 = s.t
                continue
            if s.t - t0 > self.max_time:
                raise RuntimeError(f"the template did not return to eps <= {eps} within max_time")
            self._advance(s)
        return out

    def _in_a(self, sim, eps):
        if self.order_parameter is None:
            return sim.n_left <= count_at_most(self.N, eps)
        return self._order(sim) <= eps

    def _advance(self, sim, n_left_range=None, stop_when=None):
        """One chunk of at most check_dt; refuses a check_dt that the simulated time can
        no longer resolve (t + check_dt == t would loop forever)."""
        t = sim.t
        if t + self.check_dt == t:
            raise ValueError(f"check_dt = {self.check_dt} is below the resolution of the "
                             f"simulated time t = {t}")
        sim.run(t=self.check_dt, n_left_range=n_left_range, stop_when=stop_when,
                progress=False)

    def order(self, states):
        return np.array([self._order(s) for s in states])

    def take(self, states, idx):
        return [self._copy(states[i]) for i in np.asarray(idx).ravel()]

    def streams(self, seq):
        return np.random.default_rng(seq)

    def perturb(self, sim, rng):
        """Kick the velocities (relative rms ``perturbation``) at constant kinetic energy."""
        sim.perturb_velocities(rng, self.perturbation)

    def run_until(self, states, lo, hi, rng):
        if self.order_parameter is not None:
            return self._run_until_order(states, lo, hi, rng)
        m = len(states)
        elapsed = np.empty(m)
        code = np.empty(m, dtype=np.int8)
        mx = np.empty(m)
        work = 0
        N = self.N
        n_lo, n_hi = count_at_most(N, lo), count_at_least(N, hi)
        for i, s in enumerate(states):
            self.perturb(s, rng)
            t0, c0 = s.t, s.counts["pair"]
            top = s.n_left
            code[i] = -1
            while s.t - t0 <= self.max_time:
                if s.n_left >= n_hi:
                    code[i] = 1
                    break
                if s.n_left <= n_lo:
                    code[i] = 0
                    break
                # the engine stops on the crossing itself; check_dt only bounds how
                # long a chunk runs, so that the running maximum of eps is kept
                self._advance(s, (n_lo, n_hi))
                top = max(top, s.n_left)
            top = top / N - 0.5
            elapsed[i] = s.t - t0
            mx[i] = top
            work += s.counts["pair"] - c0
        return Trials(list(states), elapsed, code, mx, int(work))

    def _run_until_order(self, states, lo, hi, rng):
        """run_until with the order-parameter hook: the run stops on the crossing at
        which the order parameter reaches <= lo or >= hi; its maximum is taken at every
        crossing."""
        m = len(states)
        elapsed, code, mx = np.empty(m), np.empty(m, dtype=np.int8), np.empty(m)
        work = 0
        for i, s in enumerate(states):
            self.perturb(s, rng)
            t0, c0 = s.t, s.counts["pair"]
            top = [self._order(s)]

            def leaves(n):
                q = float(self.order_parameter(n))
                top[0] = max(top[0], q)
                return not lo < q < hi
            code[i] = -1
            while s.t - t0 <= self.max_time:
                q = self._order(s)
                if q >= hi:
                    code[i] = 1
                    break
                if q <= lo:
                    code[i] = 0
                    break
                self._advance(s, stop_when=leaves)
            elapsed[i] = s.t - t0
            mx[i] = top[0]
            work += s.counts["pair"] - c0
        return Trials(list(states), elapsed, code, mx, int(work))


__all__ = ["ParticleDynamics", "Trials"]
