"""Forward flux sampling of the cluster's hop across K compartments.

In a row the cluster, once formed in an end compartment, lives there for a time that
grows exponentially with N before it moves, by way of the inner compartments, to the
other end. That time is far beyond direct simulation for the N of interest; forward
flux sampling (``reduced.rare.splitting_mfpt``) estimates it with an error bar.
This module gives it the dynamics: :class:`CompartmentDynamics`, an adapter to the
duck-typed contract of ``reduced.rare.Dynamics``, running the exact SSA of the
chain on the compositions (``reduced.compartments._gillespie``).

Order parameter: the centre of mass of the occupations, scaled to [-1/2, 1/2],

    eps = sum_k k N_k / (N (K - 1)) - 1/2,

-1/2 with every disc in compartment 0 and +1/2 with every disc in compartment K - 1,
on a grid of spacing 1/(N (K - 1)); a jump moves it by one grid step, so the chain
crosses every interface (no skipping).

Estimator, and why the default start is (N, 0, ..., 0)
------------------------------------------------------
The composition is not a function of eps, but with the start S = (N, 0, ..., 0) the
state A = {eps <= -1/2} is S alone: every failed excursion returns to S, the cycles
(basin run + excursion) are renewals, and the estimator's cycle formula
T = (t_1 + E[d]) / P (``reduced.rare.splitting``, ``markov_in_order = True``) is
exact. It also counts the time trials spend in the middle-cluster states on the way
(stage durations D_i), which matters: in a row the hop must pass through a cluster in
an inner compartment, and the product-form law gives every placement of the cluster
the same weight, so that state is as probable as the start and long-lived (K = 3,
N = 20, mu = 9: the exact MFPT is 2.77e7 from S and 2.09e7 from (0, 20, 0)).

Any other start leaves A several compositions, and the instance sets
``markov_in_order = False``: the estimator then takes the flux through its first
interface from long basin trajectories (the standard FFS rate, T = tau / P). There the
time in the middle cluster enters tau only through the rare basin excursions that reach
it, so with too few basin cycles to see them (a few thousand, as usual) the estimate is
biased low: at K = 3, N = 20, mu = 9 it gave 2.05e7 +- 1.6e6 against the exact 2.77e7
(-4.5 SE); at N = 14, 1.02e6 +- 9.5e4 against 1.60e6 (-6.2 SE), where the renewal
estimator from S gives 1.44e6 +- 1.8e5 (-0.9 SE; tested). Use the default start. The
MFPT from S differs from the one from the cluster's most probable composition
(:func:`cluster_start`) by a relaxation time within the basin (K = 3, N = 20, mu = 9:
by 20 in 2.77e7).
"""

import math

import numpy as np

from reduced.core._rng import seed_states
from reduced.core.validation import check_memory, instance, integer, integer_array
from reduced.rare.dynamics import N_LANES, PARALLEL_WORK, Trials, batch, ends

from . import _gillespie as _kernels
from .geometry import Compartments
from .gillespie import Tables

__all__ = ["CompartmentDynamics", "order", "cluster_start"]


def order(states, K=None, N=None):
    """The order parameter eps = sum_k k N_k / (N (K - 1)) - 1/2 of compositions.

    Parameters
    ----------
    states : array_like of int, shape (..., K)
        Compositions: K >= 2 counts >= 0 each, at least one disc in all.
    K : int, optional
        The number of compartments, which the last axis must match (default: its length).
    N : int, optional
        The discs, which every composition must hold (default: each its own sum).

    Returns
    -------
    float or ndarray, shape (...)
        In [-1/2, 1/2].
    """
    s = integer_array("states", states, lo=0)
    if s.ndim < 1 or s.shape[-1] < 2:
        raise ValueError(f"states must be compositions of K >= 2 counts (shape (..., K)), got shape {s.shape}")
    if K is not None and integer("K", K, lo=2) != s.shape[-1]:
        raise ValueError(f"K must be None or {s.shape[-1]}, the counts along the states' last axis, got {K!r}")
    K, total = s.shape[-1], s.sum(axis=-1)
    if N is None:
        if np.any(total == 0):
            raise ValueError("states must hold at least one disc each (eps of an empty box is undefined)")
        N = total
    elif np.any(total != integer("N", N, lo=1)):
        raise ValueError(f"states must be compositions of N = {N} discs, got sums {np.unique(total)[:3].tolist()}")
    return (s @ np.arange(K)) / (N * (K - 1.0)) - 0.5


def cluster_start(compartments, source=0):
    """The start of a hop: the composition with the largest product-form weight
    ``prod_k w(N_k)`` (``reduced.compartments.law``) among those with M discs in
    ``source`` and the rest spread as evenly as counts allow over the others (remainders
    to the compartments nearest ``source``), over every M. Product case only."""
    from .law import stationary_law

    comp = instance("compartments", compartments, Compartments)
    source = integer("source", source, lo=0, hi=comp.K - 1)
    if comp.case != "product":
        raise ValueError("compartments: cluster_start needs the product-form law (case 'product'); give the "
                         "start composition instead")
    lw = stationary_law(comp).log_weights
    K, N = comp.K, comp.N
    others = sorted((k for k in range(K) if k != source), key=lambda k: abs(k - source))
    best, best_c = -math.inf, None
    for M in range(-(-N // K), N + 1):
        q, rem = divmod(N - M, K - 1)
        c = np.zeros(K, np.int64)
        c[source] = M
        for i, k in enumerate(others):
            c[k] = q + (1 if i < rem else 0)
        if c[source] < c.max():
            continue
        v = float(lw[c].sum())
        if v > best:
            best, best_c = v, c
    return best_c


class CompartmentDynamics:
    """The chain on the compositions for ``reduced.rare.splitting_mfpt`` and
    ``direct_mfpt`` (the contract of ``reduced.rare.Dynamics``; nothing subclassed).

    States are compositions: an int array (m, K), or a list of K-arrays (``take``); eps
    is :func:`order`. Times in the
    flux models' unit.

    Parameters
    ----------
    compartments : Compartments
    start : array_like of int, shape (K,), optional
        The composition trials from A start at (``initial``); default (N, 0, ..., 0),
        for which the estimator is exact (module docstring); any other start sets
        ``markov_in_order = False`` (the basin-trajectory flux, biased low when the
        basin runs miss the middle-cluster state).
    max_events : int
        Cap on the jumps of one trial (>= 1; a capped trial raises in the estimator).

    Attributes
    ----------
    eps_start, eps_target : float
        The start's eps, and its mirror image's (the cluster in compartment K - 1 of a
        row): the default end points of a hop, to pass to ``splitting_mfpt``.
    markov_in_order : bool
        True for the start (N, 0, ..., 0): the returns to A are renewals.
    """

    markov_in_order = False  # the instance's: True for the start (N, 0, ..., 0)
    model = None  # no two-compartment flux model: the end points must be given

    def __init__(self, compartments, start=None, max_events=10**10):
        comp = instance("compartments", compartments, Compartments)
        self.compartments = comp
        self.K, self.N = comp.K, comp.N
        self.resolution = 1.0 / (self.N * (self.K - 1))
        self.max_events = integer("max_events", max_events, lo=1)
        if start is None:
            start = np.zeros(self.K, np.int64)
            start[0] = self.N
        self.start = comp.geometry.counts(start, comp.N, name="start")
        self.eps_start = float(order(self.start))
        self.eps_target = -self.eps_start
        # every disc in compartment 0 is the one composition of its eps: each return to
        # A = {eps <= eps_start} is at the start, the cycles are renewals (see above)
        self.markov_in_order = bool(self.start[0] == self.N)
        self._tabs = Tables(comp, general=True)  # the general kernel's tables, for K = 2 too
        self._w = np.arange(self.K + 1, dtype=np.int64)
        self._w[self.K] = 0
        self._warm()

    def _warm(self):
        """Compile or load both kernels now (an empty batch), so that no timing includes it."""
        e = np.zeros((0, self.K + 1), np.int64)
        b = batch(e, np.empty((0, 4), np.uint64), np.zeros(0, _kernels.TRIAL_CARRY), 0, 1, 1)
        trial = _kernels.Trial(*self._tabs.bundle, self._w, e, *self._tabs.scratch(0))
        _kernels.trials(b, trial, ends(e))
        _kernels.trials_parallel(b, trial, ends(e))
        self.per_trial = 0.0

    # -- the contract ----------------------------------------------------------------
    def expected_work(self, eps_start, eps_target):
        return None  # unknown without solving the lattice

    def _j(self, eps):
        """eps -> the grid index j = sum_k k N_k (real)."""
        return (eps + 0.5) * self.N * (self.K - 1)

    def snap_up(self, eps):
        j = math.ceil(self._j(eps) - 1e-9)
        return j / (self.N * (self.K - 1)) - 0.5

    def initial(self, eps, size):
        if self.eps_start > eps + 1e-12:
            raise ValueError(f"eps_start = {eps!r} lies below the start composition's eps = {self.eps_start:.6g}; "
                             "give CompartmentDynamics a start inside A")
        return np.broadcast_to(self.start, (size, self.K)).copy()

    def order(self, states):
        s = np.asarray(states)
        if s.size == 0:  # an empty pool (a list of no compositions)
            return np.zeros(0)
        return order(s, self.K, self.N)

    def take(self, states, idx):
        """A list of compositions (the estimator extends its pools with ``+=``)."""
        s = np.asarray(states).reshape(-1, self.K)
        return [s[i].copy() for i in np.asarray(idx, dtype=np.int64)]

    def streams(self, seq):
        return seed_states(seq.spawn(N_LANES))

    def run_until(self, states, lo, hi, streams):
        import numba

        s = np.asarray(states, dtype=np.int64).reshape(-1, self.K)
        m = s.shape[0]
        check_memory(8.0 * m * (self.K + 6), f"a batch of {m} trials")
        start = np.zeros((m, self.K + 1), np.int64)
        start[:, : self.K] = s
        scale = self.N * (self.K - 1)
        j_lo = -1 if lo == -math.inf else math.floor(self._j(lo) + 1e-9)
        j_hi = math.ceil(self._j(hi) - 1e-9)
        n_lanes = streams.shape[0]
        carry = np.zeros(n_lanes, _kernels.TRIAL_CARRY)
        carry["i"] = np.arange(n_lanes)
        cur = np.zeros((n_lanes, self.K + 1), np.int64)
        busy = carry["i"] < m
        cur[busy] = start[carry["i"][busy]]
        carry["y"][busy] = cur[busy] @ self._w
        carry["top"] = carry["y"]
        out = ends(np.zeros((m, self.K + 1), np.int64))
        big = numba.get_num_threads() > 1 and m * self.per_trial > PARALLEL_WORK
        kernel = _kernels.trials_parallel if big else _kernels.trials
        b = batch(start, streams, carry, j_lo, j_hi, self.max_events)
        trial = _kernels.Trial(*self._tabs.bundle, self._w, cur, *self._tabs.scratch(n_lanes))
        while kernel(b, trial, out):
            pass  # lanes left: Python gets its turn (Ctrl-C) between chunks
        work = out.work.sum()
        if m:
            self.per_trial = work / m
        return Trials(out.state[:, : self.K], out.t / self._tabs.time_scale, out.code, out.top / scale - 0.5,
                      int(work))
