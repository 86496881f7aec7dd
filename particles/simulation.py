"""The public event-driven simulation of the vibrated disc gas in K compartments.

Geometry (x horizontal, z up, the floor at z = 0):

* ``mode="two-compartment"`` (K = 2, the paper's box): the left compartment is
  -W < x < 0, the right one 0 < x < W, elastic side walls at x = -W and x = W, open top.
  The dividing wall at x = 0 has zero thickness. Its slit is defined through the region
  barred to disc CENTRES: the rectangles |x| < r below z = h - S/2 and above
  z = h + S/2. A centre reaching x = +-r with |z - h| >= S/2 bounces (vx -> -vx); inside
  the channel |x| < r the lines z = h -+ S/2 are the slit edges (vz -> -vz). Hence a
  disc changes side (its centre crosses x = 0) exactly when |z - h| < S/2, and the
  effective opening of the effusion formula ``F = S_eff n(h) sqrt(T / 2 pi)`` is
  ``S_eff = system.S`` exactly. As a solid this is a zero-thickness wall ending at
  z = h - S/2 - r and resuming at z = h + S/2 + r (gap S + 2r), whose ends keep disc
  centres out of the whole strip |x| < r rather than out of a half-disc around the end
  point: square instead of rounded ends, which keeps every wall event linear or
  parabolic in time. Discs interact with each other across the divider as the geometry
  allows (e.g. a disc in the slit and one just beside the wall end).
* ``mode="compartments"`` (K >= 3): K compartments of width W side by side,
  compartment k spanning (k - K/2) W < x < (k + 1 - K/2) W, elastic side walls at the
  two outer ends; divider d (d = 0 .. K - 2) at x_d = (d + 1 - K/2) W joins compartments
  d and d + 1 through its own slit at height h_d, each built as the divider above (a
  centre crosses x_d exactly when |z - h_d| < S/2). With ``ring=True`` the box is
  periodic in x with period K W and a K-th divider, at the period's ends
  x = -+K W / 2, joins compartment K - 1 to compartment 0: every compartment has two
  slits. K = 2 in a row is exactly the two-compartment box (same trajectories).
* ``mode="column"``: one column 0 < x < W, no divider (the paper's profile case).

The floor is a sawtooth (v_z' = 2 v_b - v_z at z = r for the centre) or, with
``static_floor=True``, an elastic static floor (v_z' = -v_z). See docs/physics.md,
'The disc simulation'.

``eps = n_left / N - 1/2`` (so the abstract's (Nbar_side - Nbar)/Nbar is 2 eps) for two
compartments; for K compartments the state is the occupation N_k of every compartment
(:attr:`Simulation.n_k` now, :attr:`Simulation.occupations` at the sampling times).
``n_left`` is the occupation of compartment 0 (the leftmost) for any K.

Changing the slits between runs
-------------------------------
:meth:`Simulation.set_h` moves the slits (one height, or one per divider), e.g. to ramp
h slowly up and down for a hysteresis loop. A disc inside a slit channel must fit the
new opening, so the change takes effect at the first event boundary at which every disc
in a channel of a moved slit lies within it (typically after a few events; the run goes
on with the old slits until then). Setting the same heights changes nothing.

Windowed runs
-------------
With ``window=(lo, hi)`` the run is held in lo <= n_left <= hi: a disc whose crossing
of x = 0 would take n_left outside is reflected at x = 0 inside the slit channel (its
vx reversed; speed, energy and vertical motion unchanged) and stays on its side, as if
a mirror closed the slit for that one passage. Every arrival at x = 0 is an *attempt*
booked to the emitting side and the current n_left, crossed or reflected, so
:meth:`Simulation.crossings` gives the emission rates F_l(n_left), F_r(n_left) also at
the window's edges, where a free run rarely is.

What the reflection does to the dynamics: a reflected disc keeps its energy on its
side, where in the free run it would have carried it across, and the other side does
not receive it. At an edge of the window one direction of the exchange of cold discs of
the dense side for hot discs of the dilute side is blocked, so the dilute side near the
slit stays hotter and thinner. Measured at N = 180, W = 0.8, h = 0.9 at n_left = 142..144
against a free run at the same occupation: held in the window [142, 144] (every state
an edge) the dilute side at |z - h| < 0.3 was 12-17 % thinner and 23-27 % hotter
(10-14 SE), the dense side 1-7 % thinner and 3-4 % cooler; held in [136, 150] the same
occupations agreed with the free run within 2 SE (<= 3 %). The perturbation stays at
the edges: use windows a few states wider than the occupations whose rates are wanted
(overlapping windows), and read the edge rates as the attempt rates of that slightly
modified gas.
For K >= 3 compartments (and the ring) no window is offered: a window holds one count,
n_left, which is the whole state only for two compartments.
"""

import math
import time

import numpy as np
import pandas as pd

from reduced.core.system import System
from reduced.core.validation import check_memory, check_work, flag, instance, integer, nonnegative, positive

from . import _checkpoint, _engine, _layout as L, _tables, profiling
from ._checkpoint import CheckpointError
from ._settings import MODES, generator, heights_of, parameters_of, path_arg, settings, settings_of_file, window_of
from ._state import allocate, stop_conditions

_EPS_BUFFER = 1 << 12  # samples the kernel records before it returns to be drained
_CHUNK_EVENTS = 1 << 20  # events per kernel call: Ctrl-C is seen between calls
_NO_TARGET = np.iinfo(np.int64).max
_SET_H_EVENTS = 10 ** 7  # events set_h waits at most for the slit channels to fit



def _progress_bar(t, collisions):
    """A tqdm bar over the run's simulated time ``t`` or, without one, its pair
    collisions."""
    from tqdm.auto import tqdm
    return (tqdm(total=float(t), unit="t") if t is not None
            else tqdm(total=int(collisions), unit="coll"))


class Simulation:
    """Event-driven hard-disc simulation of Eggers' granular Maxwell's demon, in two or
    K compartments (or one column).

    Parameters
    ----------
    system : reduced.System
        Disc radius ``r``, restitution ``e``, floor speed ``v_b``, gravity ``g``,
        compartment width ``W`` and the slits' effective opening ``S`` (exact, see the
        module docstring).
    N : int
        Number of discs (>= 1).
    h : float or sequence of float
        Height of the slit centres: one for every divider, or one per divider (K - 1 in
        a row, K in a ring); each finite with ``S/2 + r < h`` (ignored geometrically in
        column mode, but kept for the record). Changed between runs by :meth:`set_h`.
    K : int, optional
        Number of compartments (>= 2; default 2, 1 in column mode).
    ring : bool
        K >= 3 compartments in a ring (periodic in x, K dividers) instead of a row.
    mode : {"two-compartment", "compartments", "column"}, optional
        Two compartments of width W with the slit, K compartments, or one column of width
        W. Default: from K (a row of two is always "two-compartment").
    rng : None, int, numpy.random.SeedSequence or numpy.random.Generator
        Seed of the initial state; recorded in :attr:`info`.
    tc : float
        TC model: a collision is elastic if either partner collided less than ``tc``
        ago (>= 0; 0 switches it off). Default 1e-5 (about 1e-3 of the time a disc at
        the paper's bottom temperature needs to cross its own radius).
    v_elastic : float, optional
        Collisions with normal relative speed below ``v_elastic`` are elastic (>= 0).
        Default ``1e-4 * v_b``.
    n_left : int, optional
        Two compartments: discs initially in the left one (default ``N - N // 2``).
    n_initial : sequence of int, optional
        Discs initially in each compartment (K counts summing to N). Default as even as
        possible, the first ``N mod K`` compartments holding one more.
    T0 : float, optional
        Initial granular temperature of the Gaussian velocities (default ``v_b**2``).
    static_floor : bool
        Elastic static floor instead of the sawtooth (equilibrium tests).
    sample_dt : float
        Interval at which the occupations are recorded and the profiles are sampled
        (>= 0; default 0.1; 0 switches sampling off). Each sample keeps 8 (1 + K) bytes:
        a run whose samples would exceed the memory limit is refused before it starts.
    profile_dz, profile_height : float, optional
        Bin width (default ``r``) and extent (default ``grid_height``) of the profiles.
    grid_height : float, optional
        Height of the cell grid (>= 4 r); its top row is open upwards, so the grid is
        bookkeeping only. Default ``max(8 T_est / g, min(2 h + S, max(32 T_est / g,
        64 cell_size)), 4 r)`` (h the highest slit): eight heights of the gas, and the
        slits while they are within 16 of them or 64 rows of cells; ``T_est`` is the
        constant-temperature estimate ``system.T_inf(Nbar_column)`` (capped at
        ``100 v_b^2``; ``Nbar_column = N / (K W)``) if e < 1, else ``T0``.
    cell_size : float, optional
        Smallest cell side, >= 2r. Larger cells mean fewer cell-crossing events but
        more pair predictions per event. Default: 1.4 times the mean spacing at the
        floor of the constant-temperature profile, ``1.4 sqrt(T_est / (g Nbar_column))``,
        but at least 2r (about 0.1 in the paper's geometry).
    check : {0, 1, 2}
        Test mode: after every event verify exactly the involved discs (1) or all discs
        (2) against all others and the walls; see :attr:`violations`.
    window : (int, int), optional
        Hold the run in ``lo <= n_left <= hi`` by reflecting the crossings that would
        leave it (two-compartment mode; see the module docstring). Default: no window,
        ``(0, N)``. Can be changed between runs through :attr:`window`.
    pair_rates : bool, optional
        K >= 3: also keep the crossings and times per slit resolved by the occupations
        of both compartments of the slit (``crossings(pair=True)``; 3 (N + 1)^2 numbers
        per slit). Default: kept if they take at most 64 MiB (N <= 1181 for K = 3).

    Raises
    ------
    ValueError
        For any invalid argument (the message names it), and for settings whose arrays
        would exceed the memory limit of ``reduced.core.validation.check_memory``.
    """

    def __init__(self, system, N, h, *, K=None, ring=False, mode=None, rng=None, tc=1e-5,
                 v_elastic=None, n_left=None, n_initial=None, T0=None, static_floor=False,
                 sample_dt=0.1, profile_dz=None, profile_height=None, grid_height=None,
                 cell_size=None, check=0, window=None, pair_rates=None):
        meta = settings(system, N, h, K=K, ring=ring, mode=mode, tc=tc, v_elastic=v_elastic,
                         n_left=n_left, n_initial=n_initial, T0=T0, static_floor=static_floor,
                         sample_dt=sample_dt, profile_dz=profile_dz,
                         profile_height=profile_height, grid_height=grid_height,
                         cell_size=cell_size, check=check, window=window,
                         pair_rates=pair_rates)
        gen, meta["seed"] = generator(rng)
        state = allocate(meta["N"], meta["n_initial"], parameters_of(meta), gen, meta["T0"])
        self._setup(system, meta, state, np.empty((1 + meta["K"], 0)))
        self._predict_all()
        self._s.clock[L.E_AVG0] = self.energy()

    def _setup(self, system, meta, state, samples):
        self.system, self.N, self.mode = system, meta["N"], meta["mode"]
        self.K, self.ring = meta["K"], meta["ring"]
        self._meta = meta
        self._s = state
        self._eps_chunks = [samples] if samples.shape[1] else []
        n = _EPS_BUFFER if meta["K"] > 1 and meta["sample_dt"] > 0 else 1
        self._eps_t, self._eps_n = np.empty(n), np.empty((n, meta["K"]), np.int64)

    # ----------------------------------------------------------------- engine
    def _predict_all(self):
        _engine.predict_all(self._s, self._s.clock[L.T])

    def _drain(self):
        """Move the kernel's sample buffer to the recorded series (a Ctrl-C between the
        two statements leaves a duplicate that :meth:`_samples` drops)."""
        f = int(self._s.ist[L.FILL])
        if f:
            self._eps_chunks.append(np.vstack([self._eps_t[None, :f].copy(),
                                               self._eps_n[:f].T.astype(float)]))
            self._s.ist[L.FILL] = 0

    def _kernel(self, t_end, pair_target, max_events, n_bounds=None, timing=None):
        """One kernel call; ``n_bounds`` = (k, lo, hi): stop after the crossing that
        leaves compartment k with <= lo or >= hi discs; ``timing``: the cycle counters
        of the profiled loop (``_layout.N_TIMING`` int64 slots) or None."""
        if self._s.ist[L.FILL] >= self._eps_t.shape[0]:
            self._drain()
        k, lo, hi = n_bounds or (0, -1, self.N + 1)
        until = stop_conditions(t_end, pair_target, max_events, k, lo, hi)
        return _engine.run(self._s, self._eps_t, self._eps_n, until, timing)

    def _events_done(self):
        c = self._s.counts  # all kinds, stale and reflections included
        return int(c[:L.C_TC].sum() + c[L.C_REFLECT])

    def _check_cost(self, events, what):
        """Refuse work beyond ``reduced.core.validation.check_work``; test modes cost O(N)
        (check=1) or O(N^2) (check=2) per event."""
        per = {0: 1.0, 1: float(self.N), 2: float(self.N) ** 2}[self._meta["check"]]
        check_work(events * per, what)

    def _check_samples(self, span, what):
        """Refuse a stretch of ``span`` simulated time whose samples (every ``sample_dt``)
        would take more than ``reduced.core.validation.check_work`` (each visits every
        disc) or, kept with those recorded so far, more than ``check_memory``."""
        dts = self._meta["sample_dt"]
        if not (dts > 0.0 and span > 0.0):
            return
        n = span / dts
        check_work(n * self.N, f"{what} at sample_dt = {dts:g}: {n:.3g} samples, each visiting the N = {self.N} "
                   "discs", "build the Simulation with a larger sample_dt (0 records none)")
        if self.K > 1:  # the time and K occupations of every sample, kept and copied when read
            kept = sum(c.shape[1] for c in self._eps_chunks) + int(self._s.ist[L.FILL]) + n
            check_memory(16.0 * (1 + self.K) * kept, f"{what} at sample_dt = {dts:g}: {kept:.3g} samples of the "
                         f"time and the K = {self.K} occupations", "build the Simulation with a larger sample_dt "
                         "(0 records none), or drop the recorded samples between runs (copy(history=False))")

    def step(self, events=1):
        """Process exactly ``events`` events (stale predictions and cell crossings
        included), for tests and debugging.

        Returns
        -------
        (kind, i, j) : tuple of int
            The last event's kind (``particles._layout.EV_*``; -1 for a stale prediction,
            a reflection at a window's edge is ``EV_CROSS``), its disc and its partner
            (-1 unless a pair collided).
        """
        events = integer("events", events, lo=1)
        self._check_cost(events, "step(events)")
        self._check_samples(events / self.events_per_time(), "step(events)")
        target = self._events_done() + events
        while self._events_done() < target:  # the kernel pauses when its eps buffer fills
            self._kernel(np.inf, _NO_TARGET, target - self._events_done())
        ist = self._s.ist
        return int(ist[L.LAST_KIND]), int(ist[L.LAST_I]), int(ist[L.LAST_J])

    def events_per_time(self):
        """An estimate of events per unit time, to refuse absurd runs before they start:
        the rate measured so far, or, before any, the cell crossings, floor and wall
        hits of discs at the rms speed of the mean energy per disc (cell crossings
        dominate: about four per pair collision)."""
        if self.t > 0.0 and self._events_done() > 0:
            return self._events_done() / self.t
        g, r = self.system.g, self.system.r
        # no slower than a bounce of its own radius: a gas at rest is left to the stall
        # check of run (its events all come at one instant)
        v = max(math.sqrt(2.0 * max(self.energy() / self.N - g * r, 0.0)), math.sqrt(g * r))
        prm = self._s.prm
        cell = min(prm[L.CW], prm[L.CH])
        return self.N * (v / cell + g / (2.0 * v) + v / (prm[L.XHI] - prm[L.XLO]))

    def _events_per_pair(self):
        """Events per pair collision: measured (after 100), or 8 (cell crossings, stale predictions,
        floor and wall hits) before there is a measurement."""
        pairs = int(self._s.counts[L.EV_PAIR])
        return self._events_done() / pairs if pairs >= 100 else 8.0

    def run(self, t=None, collisions=None, *, until=None, n_left_range=None, stop_when=None,
            progress=True, checkpoint=None, checkpoint_every=600.0):
        """Advance the simulation.

        Parameters
        ----------
        t : float, optional
            Simulated time to run for (> 0).
        collisions : int, optional
            Number of further pair collisions to run for (>= 1; needs N >= 2). With
            both, the run stops at whichever comes first; at least one is required.
        until : float, optional
            Absolute simulated time to run to, instead of ``t``: a run resumed from a
            checkpoint with the same ``until`` ends where the uninterrupted one would.
        n_left_range : (int, int), optional
            ``(lo, hi)``: also stop right after the slit crossing that brings
            :attr:`n_left` (compartment 0) to ``<= lo`` or ``>= hi``, so a first passage
            ends on its event, not at the next look; returns at once if n_left is
            already outside ``(lo, hi)``.
        stop_when : callable, optional
            ``stop_when(n_k) -> bool`` of the occupations (an int array of K counts),
            asked after every slit crossing: the run also stops right after the first
            crossing at which it is true (and returns at once if it is true now). An
            order-parameter hook for K compartments (e.g. ``lambda n: n.max() >= 400``);
            each crossing then returns to Python, which costs some speed. Not together
            with ``n_left_range``.
        progress : bool
            Show a tqdm progress bar.
        checkpoint : str or path, optional
            Save a checkpoint there every ``checkpoint_every`` seconds of wall time, at
            the end and on KeyboardInterrupt (the state between two kernel calls is
            always complete), so that an interrupted long run resumes from :meth:`load`.
        checkpoint_every : float
            Wall-clock seconds between checkpoints (> 0).

        Returns
        -------
        Simulation
            ``self``.

        Raises
        ------
        ValueError
            For invalid arguments, a run that cannot end (collisions with one disc), one
            beyond ``reduced.core.validation.check_work``, or one whose samples (every
            ``sample_dt``, kept with those recorded so far) would exceed
            ``reduced.core.validation.check_memory``.
        RuntimeError
            If simulated time stops advancing (an inelastic collapse: with a static
            floor and e < 1 the gas can freeze into infinitely many collisions).
        """
        t, collisions, until = self._run_amounts(t, collisions, until)
        progress = flag("progress", progress)
        checkpoint_every = positive("checkpoint_every", checkpoint_every)
        if checkpoint is not None:
            path_arg("checkpoint", checkpoint, write=True)
        bounds = self._stop_bounds(n_left_range, stop_when)
        if until is not None:
            if until <= self.t:
                return self
            t = until - self.t
        t_end = self._t_end(t, until, collisions)
        if bounds is False:
            return self
        target = _NO_TARGET if collisions is None else self.counts["pair"] + collisions
        bar = _progress_bar(t, collisions) if progress else None
        try:
            self._run_chunks(t_end, target, bounds, stop_when, bar=bar, by_time=t is not None,
                             checkpoint=checkpoint, every=checkpoint_every)
        except KeyboardInterrupt:
            if checkpoint is not None:
                self.save(checkpoint)
            raise
        finally:
            if bar is not None:
                bar.close()
        if checkpoint is not None:
            self.save(checkpoint)
        return self

    def _run_amounts(self, t, collisions, until):
        """:meth:`run`'s ``t``, ``collisions`` and ``until``, checked (collisions also
        against the work limit)."""
        if until is not None:
            if t is not None:
                raise ValueError("give t or until, not both")
            until = nonnegative("until", until)
        elif t is not None:
            t = positive("t", t)
        if t is None and until is None and collisions is None:
            raise ValueError("give t (simulated time) or collisions (pair collisions)")
        if collisions is not None:
            collisions = integer("collisions", collisions, lo=1)
            if self.N < 2:
                raise ValueError("collisions needs N >= 2: a single disc never collides")
            self._check_cost(collisions * self._events_per_pair(), "collisions")
        return t, collisions, until

    def _stop_bounds(self, n_left_range, stop_when):
        """Engine bounds of :meth:`run`'s ``n_left_range`` or ``stop_when``: None (none),
        False (stop now), else (k, lo, hi); with ``stop_when`` every crossing stops the
        kernel, which then asks it."""
        bounds = self._bounds(n_left_range)
        if stop_when is not None:
            if not callable(stop_when):
                raise ValueError(f"stop_when must be a callable of the occupations, got "
                                 f"{stop_when!r}")
            if n_left_range is not None:
                raise ValueError("give n_left_range or stop_when, not both")
            if self.K < 2:
                raise ValueError("stop_when needs compartments (the column has no slit)")
            bounds = False if stop_when(self.n_k) else (0, self.N, self.N + 1)
        return bounds

    def _t_end(self, t, until, collisions):
        """The absolute end time of a run for ``t`` more (inf: none); refuses a t beyond
        the float range and, without a collision count, a t beyond the work limit, and a
        run whose samples would exceed the work or memory limit."""
        t_end = np.inf if t is None else (until if until is not None else self.t + t)
        if not math.isfinite(t_end):
            if t is not None:
                raise ValueError(f"t = {t} takes the simulated time beyond the float range")
        elif collisions is None:
            self._check_cost(t * self.events_per_time(), "t (or until)")
        span = t_end - self.t
        if collisions is not None:  # the time they take, at the events per collision and per time so far
            span = min(span, collisions * self._events_per_pair() / self.events_per_time())
        self._check_samples(span, "t (or until)" if collisions is None else "collisions" if t is None
                            else "t and collisions")
        return t_end

    def _run_chunks(self, t_end, target, bounds, stop_when, *, bar, by_time, checkpoint,
                    every):
        """:meth:`run`'s kernel calls, until a stop it was asked for: the progress ``bar``
        (or None) follows simulated time if ``by_time``, else pair collisions; a
        ``checkpoint`` (or None) is saved every ``every`` wall-clock seconds."""
        t_start, c_start = self.t, self.counts["pair"]
        last_save = time.monotonic()
        while True:
            t_before = self.t
            status = self._kernel(t_end, target, _CHUNK_EVENTS, bounds)
            if status == 2 and self.t == t_before:
                raise RuntimeError(f"simulated time stopped advancing at t = {self.t}: "
                                   f"{_CHUNK_EVENTS} events without progress (an "
                                   f"inelastic collapse)")
            if bar is not None:
                bar.n = (self.t - t_start if by_time else self.counts["pair"] - c_start)
                bar.refresh()
            if checkpoint is not None and time.monotonic() - last_save > every:
                self.save(checkpoint)
                last_save = time.monotonic()
            if status == 4 and stop_when is not None and not stop_when(self.n_k):
                continue
            if status in (0, 1, 4):
                break

    def _bounds(self, n_left_range):
        """Engine bounds of ``n_left_range``: None (none), False (already outside)."""
        if n_left_range is None:
            return None
        if self.K < 2:
            raise ValueError("n_left_range needs compartments, not mode='column'")
        if isinstance(n_left_range, (str, bytes)) or not hasattr(n_left_range, "__len__") \
                or len(n_left_range) != 2:
            raise ValueError(f"n_left_range must be a pair (lo, hi), got {n_left_range!r}")
        lo = integer("n_left_range[0]", n_left_range[0], lo=-1)
        hi = integer("n_left_range[1]", n_left_range[1], lo=0)
        if not lo < hi <= self.N + 1:
            raise ValueError(f"n_left_range must satisfy -1 <= lo < hi <= N + 1 = "
                             f"{self.N + 1}, got ({lo}, {hi})")
        return (0, lo, hi) if lo < self.n_left < hi else False

    # ------------------------------------------------------------ the slits
    @property
    def h(self):
        """The slit height (a float if every slit has it, else a tuple, one per
        divider); changed by :meth:`set_h`."""
        h = self._meta["h"]
        return tuple(h) if isinstance(h, list) else h

    @property
    def heights(self):
        """The height of every divider's slit (tuple, one per divider; empty in column
        mode)."""
        return tuple(float(v) for v in self._s.slits[:, L.SLIT_H])

    @property
    def dividers(self):
        """The x of every divider's line (array, one per divider; in a ring the last one
        is the seam at x = +-K W / 2)."""
        s = self._s
        return np.array([s.bounds[k, L.LINE_HI] for k in range(self.K)
                         if s.links[k, L.LINK_HI] >= 0])

    def set_h(self, h):
        """Move the slits to the heights ``h`` between runs (one for every divider, or
        one per divider; each > S/2 + r), e.g. for a slow ramp of h.

        A disc inside a slit channel must fit the new opening: the change takes effect
        at the first event boundary at which every disc in a channel of a moved slit
        has ``|z - h_new| < S/2``; until then the run goes on with the old slits (a few
        events, typically). The event queue is then predicted afresh. Heights equal to
        the current ones change nothing. Part of the checkpoint from then on.

        Returns
        -------
        float
            The simulated time the change waited for.

        Raises
        ------
        ValueError
            For invalid heights, or in column mode.
        RuntimeError
            If the channels do not clear within 10^7 events.
        """
        if self.K < 2:
            raise ValueError("h: the column has no slit to move")
        setting, hs = heights_of(h, self.K, self.ring, self.system)
        s = self._s
        new = np.array(hs)
        if np.array_equal(new, s.slits[:, L.SLIT_H]):
            self._meta["h"] = setting
            return 0.0
        half = self.system.S / 2
        moved = new != s.slits[:, L.SLIT_H]
        t0, done, chunk = self.t, 0, 1
        while True:
            chan = s.in_slit > 0
            d = s.in_slit[chan] - 1
            dt = self.t - s.t_disc[chan]
            z = s.z[chan] + (s.vz[chan] - 0.5 * self.system.g * dt) * dt
            if np.all(~moved[d] | (np.abs(z - new[d]) < half)):
                break
            if done >= _SET_H_EVENTS:
                raise RuntimeError(f"set_h: the slit channels did not clear for the new "
                                   f"heights within {_SET_H_EVENTS} events")
            self._kernel(np.inf, _NO_TARGET, chunk)  # a few events at a time
            done += chunk
            chunk = min(2 * chunk, 1 << 12)
        s.slits[:, L.SLIT_H] = new
        self._meta["h"] = setting
        self._predict_all()
        return self.t - t0

    # ------------------------------------------------------------ observables
    @property
    def t(self):
        """Current simulated time."""
        return float(self._s.clock[L.T])

    @property
    def counts(self):
        """Events by type (dict), including stale predictions and the collapse guards
        (``tc_elastic``, ``cutoff_elastic``: collisions made elastic by each). Crossings
        a window reflected are in :attr:`reflections`."""
        return {k: int(v) for k, v in zip(L.COUNT_NAMES, self._s.counts)}

    @property
    def reflections(self):
        """Crossings of a slit that the window reflected (all of the run)."""
        return int(self._s.counts[L.C_REFLECT])

    @property
    def n_left(self):
        """Discs in the left compartment (compartment 0) now."""
        return int(self._s.occupation[0])

    @property
    def n_k(self):
        """Discs in each compartment now (int array of K; the column: [N])."""
        return self._s.occupation.copy()

    @property
    def window(self):
        """``(lo, hi)``: the run is held in lo <= n_left <= hi (``(0, N)``: free). Set it
        between runs (two-compartment mode; n_left must lie inside); part of the
        checkpoint."""
        return tuple(int(v) for v in self._s.iprm[[L.WIN_LO, L.WIN_HI]])

    @window.setter
    def window(self, value):
        lo, hi = window_of(value, self.N, self.n_left, self.mode == "two-compartment")
        self._s.iprm[L.WIN_LO], self._s.iprm[L.WIN_HI] = lo, hi
        self._meta["window"] = [lo, hi]

    @property
    def violations(self):
        """Invariant violations found in check mode (overlap beyond 1e-9 r, a centre in a
        wall, a side/channel/cell flag inconsistent with the position)."""
        return int(self._s.ist[L.VIOLATIONS])

    @property
    def max_overlap(self):
        """Largest disc-disc overlap seen in check mode (absolute length)."""
        return float(self._s.clock[L.MAX_OVERLAP])

    @property
    def max_slit_offset(self):
        """Largest |z - h_d| of a centre at a crossing of any divider (must be < S/2)."""
        return float(self._s.max_offset.max(initial=0.0))

    @property
    def max_slit_offsets(self):
        """Largest |z - h_d| of a centre at a crossing, per divider (array)."""
        return self._s.max_offset.copy()

    def _samples(self):
        """The recorded samples, (1 + K, n): time, then the occupations."""
        f = int(self._s.ist[L.FILL])
        parts = self._eps_chunks + [np.vstack([self._eps_t[None, :f],
                                               self._eps_n[:f].T.astype(float)])]
        d = np.concatenate(parts, axis=1)
        if d.shape[1] > 1:  # samples are strictly increasing in time: drop a duplicate
            keep = np.concatenate([[True], d[0, 1:] > np.maximum.accumulate(d[0])[:-1]])
            d = d[:, keep]
        return d

    @property
    def occupations(self):
        """DataFrame t, N_0, ..., N_{K-1}: the occupation of every compartment at the
        sampling times (every ``sample_dt``; empty in column mode)."""
        return _tables.occupations(self._samples(), self.K)

    @property
    def eps(self):
        """DataFrame of t, n_left and eps = n_left / N - 1/2 at the sampling times (two
        compartments; empty in column mode). K >= 3: see :attr:`occupations`."""
        if self.K > 2:
            raise ValueError(f"eps is the asymmetry of two compartments; with K = {self.K} "
                             f"see Simulation.occupations")
        return _tables.eps(self._samples(), self.N)

    def occupation_time(self):
        """Time each compartment spent holding each number of discs since the last
        reset (exact, booked at every crossing): DataFrame compartment, N_k, time; rows
        with time > 0. Normalised per compartment, the time-averaged law of N_k."""
        return _tables.occupation_time(self._s)

    def slit_books(self):
        """The raw books of slit 0 since the last reset: (time the first compartment held
        each number of discs, shape (N + 1,); the crossings through slit 0 by direction
        and by the first compartment's occupation at the crossing, shape (2, N + 1)),
        copies (the arrays behind :meth:`occupation_time` and :meth:`crossings`)."""
        return self._s.occ_time[0].copy(), self._s.crossed[0].copy()

    @property
    def info(self):
        """Parameters of the run (system, N, K, ring, h, mode, tc, v_elastic, window,
        n_initial, seed, ...), the number of collisions each collapse guard made elastic
        and of reflections."""
        d = dict(self._meta)
        c = self.counts
        d.update(t=self.t, tc_elastic=c["tc_elastic"], cutoff_elastic=c["cutoff_elastic"],
                 pair_collisions=c["pair"], reflections=self.reflections)
        return d

    def snapshot(self):
        """Positions and velocities of all discs at the current time (DataFrame x, z,
        vx, vz, side: the compartment, chan: d + 1 inside divider d's slit channel,
        else 0)."""
        s = self._s
        dt = self.t - s.t_disc
        g = self.system.g
        return pd.DataFrame({"x": s.x + s.vx * dt,
                             "z": s.z + (s.vz - 0.5 * g * dt) * dt,
                             "vx": s.vx.copy(), "vz": s.vz - g * dt,
                             "side": s.side.copy(), "chan": s.in_slit.copy()})

    def energy(self):
        """Kinetic plus potential energy now (m = 1)."""
        s = self.snapshot()
        return float(0.5 * (s.vx ** 2 + s.vz ** 2).sum() + self.system.g * s.z.sum())

    def compartment_energies(self):
        """Discs, kinetic and potential energy and temperature of each compartment now.

        Computed from :meth:`snapshot` (m = 1): a disc belongs to the compartment in
        ``side``, also while it is inside a slit channel (it changes side when its centre
        crosses the divider). With d = 2 the granular temperature ``T = <v^2> / 2`` is
        the kinetic energy per disc (docs/physics.md, 'Conventions'); it is the
        instantaneous value, which trades with the potential energy as the discs fly
        (the sum relaxes more slowly: docs/physics.md, 'The memory of slit passages').

        Returns
        -------
        pandas.DataFrame
            One row per compartment (index 0 .. K - 1; the column: one row), columns
            ``n`` (discs, equal to :attr:`n_k`), ``kinetic`` (sum of v^2 / 2),
            ``potential`` (sum of g z) and ``T`` (``kinetic / n``; NaN for an empty
            compartment, which has no temperature).
        """
        s = self.snapshot()
        side = s.side.to_numpy()
        n = np.bincount(side, minlength=self.K)
        kinetic = np.bincount(side, weights=0.5 * (s.vx ** 2 + s.vz ** 2), minlength=self.K)
        potential = np.bincount(side, weights=self.system.g * s.z, minlength=self.K)
        T = np.where(n > 0, kinetic / np.maximum(n, 1), np.nan)
        return pd.DataFrame({"n": n, "kinetic": kinetic, "potential": potential, "T": T},
                            index=pd.RangeIndex(self.K, name="compartment"))

    def copy(self, *, history=False):
        """An independent copy of the simulation (state, event queue, averages), without
        the recorded occupations (eps) unless ``history``: a copy continues exactly as the
        original would (the dynamics is deterministic given the state)."""
        import copy as _copy
        history = flag("history", history)
        chunks = self._eps_chunks
        if not history:
            self._eps_chunks = []
        try:
            twin = _copy.deepcopy(self)
        finally:
            self._eps_chunks = chunks
        if not history:
            twin._s.ist[L.FILL] = 0
        return twin

    def perturb_velocities(self, rng, relative):
        """Kick every velocity by independent Gaussians of ``relative`` times the rms
        speed, then rescale all by one factor so that the kinetic energy is unchanged;
        positions, sides and the total energy stay exact. Used to branch trajectories
        of this deterministic dynamics (rare-event sampling).

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of the kicks.
        relative : float
            Size of the kicks relative to the rms speed (>= 0; 0 leaves the state alone).
        """
        instance("rng", rng, np.random.Generator, "a numpy.random.Generator")
        relative = nonnegative("relative", relative)
        if relative == 0.0:
            return
        s = self._s
        t, g = self.t, self.system.g
        dt = t - s.t_disc  # bring every disc to the current time first
        s.x[:] += s.vx * dt
        s.z[:] += (s.vz - 0.5 * g * dt) * dt
        s.vz[:] -= g * dt
        s.t_disc[:] = t
        ke = float(np.sum(s.vx ** 2 + s.vz ** 2))
        scale = relative * math.sqrt(ke / self.N)
        s.vx[:] += scale * rng.standard_normal(self.N)
        s.vz[:] += scale * rng.standard_normal(self.N)
        k1 = float(np.sum(s.vx ** 2 + s.vz ** 2))
        if not (math.isfinite(k1) and k1 > 0.0):
            raise ValueError(f"relative = {relative} kicks the velocities out of the float range")
        f = math.sqrt(ke / k1)
        s.vx[:] *= f
        s.vz[:] *= f
        self._predict_all()

    def reset_averages(self):
        """Start the time averages (profiles, crossings, occupation times, ledger) afresh
        from now, e.g. after a warm-up."""
        s = self._s
        s.prof[:] = 0.0
        s.ist[L.PROF_SAMPLES] = 0
        s.occ_time[:] = 0.0
        s.crossed[:] = 0
        s.reflected[:] = 0
        s.pair_time[:] = 0.0
        s.pair_crossed[:] = 0
        s.t_changed[:] = self.t
        s.t_pair[:] = self.t
        s.clock[[L.FLOOR_IMPULSE, L.FLOOR_ENERGY, L.COLL_LOSS, L.EDGE_IMPULSE,
                 L.WALL_IMPULSE_X, L.SLIT_IMPULSE_X]] = 0.0
        s.clock[L.T_AVG0] = self.t
        s.clock[L.E_AVG0] = self.energy()

    @property
    def ledger(self):
        """Energy and momentum ledger since the last :meth:`reset_averages` (or the
        start): floor energy input, collisional loss, energy change (which must equal
        input minus loss: walls, slit edges and window reflections conserve kinetic
        energy), floor impulse and its rate against N m g, the vertical impulse taken by
        the slit edges (floor + edges balance the weight exactly: their impulse minus
        N m g t is the change of total vertical momentum), and the horizontal impulse
        taken by the side walls and divider faces (``wall_impulse_x``) and by window
        reflections at a slit (``slit_impulse_x``): their sum is the change of total
        horizontal momentum."""
        c = self._s.clock
        span = self.t - c[L.T_AVG0]
        return {"time": span, "floor_energy_in": float(c[L.FLOOR_ENERGY]),
                "collisional_loss": float(c[L.COLL_LOSS]),
                "energy_change": self.energy() - float(c[L.E_AVG0]),
                "floor_impulse": float(c[L.FLOOR_IMPULSE]),
                "floor_impulse_rate": float(c[L.FLOOR_IMPULSE]) / span if span > 0 else None,
                "edge_impulse": float(c[L.EDGE_IMPULSE]),
                "wall_impulse_x": float(c[L.WALL_IMPULSE_X]),
                "slit_impulse_x": float(c[L.SLIT_IMPULSE_X]),
                "N_m_g": self.N * self.system.g}

    def profiles(self):
        """Time-averaged profiles per compartment since the last reset: DataFrame side
        ("left", "right"; "column") or, for K >= 3, compartment (0 .. K - 1), then z (bin
        centre), n (discs per unit area: its integral over z is <N_k> / W), T
        ((<vx^2> + <vz^2>) / 2 in the bin), Tx, Tz, samples (disc-snapshots in the bin).
        T, Tx and Tz are NaN in bins without samples (no disc, no temperature)."""
        names = {"column": ("column",), "two-compartment": ("left", "right")}.get(self.mode)
        return _tables.profiles(self._s, self.system.W, names)

    def crossings(self, pair=False):
        """Measured slit flux F(N_side) since the last reset.

        Every arrival of a centre at a divider's line x_d inside its slit is an attempt,
        booked to the emitting compartment and its occupation N_side just before it: a
        crossing, or in a windowed run a reflection. ``F = attempts / (time spent at that
        occupation)`` is the emission rate through that slit (in a free run attempts =
        crossings). ``F_err`` is the Poisson error sqrt(attempts) / time: it treats
        attempts as independent (quick back-and-forth recrossings make the true error
        somewhat larger).

        Two compartments: rows for side "left", "right" and "both" (the two pooled at
        equal N_side: both sides emit at every instant, so its times add up to twice the
        elapsed time); empty in column mode. K >= 3: rows per slit d (column ``slit``)
        and side ("left": out of compartment d, "right": out of compartment d + 1 mod K;
        column ``compartment``), and the rows of all slits and sides pooled at equal
        N_side (slit -1, side "both", compartment -1: the flux through one slit; an inner
        compartment of a row emits through two, so its time counts twice).

        Parameters
        ----------
        pair : bool
            K >= 3 with the pair-resolved tables (``pair_rates``): rows per slit, side
            and the occupations of both compartments of the slit, ``N_side`` of the
            emitter and ``N_other`` of the receiver, with the time spent at that pair;
            F(N_side, N_other) is the flux model's ``log_rate_pair`` measured.

        Returns
        -------
        pandas.DataFrame
            Columns [slit, compartment,] side, N_side, [N_other,] Nbar_side
            (N_side / W), crossings, reflections, attempts, time, F, F_err; rows with
            time > 0 only.
        """
        pair = flag("pair", pair)
        if pair:
            if self._s.pair_time.shape[0] == 0:
                raise ValueError("pair=True needs the pair-resolved tables: K >= 3 and "
                                 "Simulation(..., pair_rates=True)")
            return _tables.crossings_pair(self._s, self.system.W)
        if self.K > 2:
            return _tables.crossings_k(self._s, self.system.W)
        return _tables.crossings_two(self._s, self.system.W)

    # ------------------------------------------------------------ checkpoints
    def profile(self, collisions=100_000):
        """Run ``collisions`` more pair collisions in the timed event loop and say where
        the time went: per event kind and phase (see :mod:`particles.profiling`).

        The run is the run :meth:`run` would make (the same events, samples and
        tables); only the timing differs.

        Parameters
        ----------
        collisions : int
            Pair collisions to profile (>= 1; needs N >= 2).

        Returns
        -------
        particles.profiling.EventProfile
        """
        collisions = integer("collisions", collisions, lo=1)
        if self.N < 2:
            raise ValueError("profile needs N >= 2 discs (pair collisions)")
        events = collisions * self._events_per_pair()
        self._check_cost(events, "profile(collisions)")
        self._check_samples(events / self.events_per_time(), "profile(collisions)")
        timing = np.zeros(L.N_TIMING, np.int64)
        target = self.counts["pair"] + collisions
        self.copy()._kernel(np.inf, _NO_TARGET, 1, None, timing.copy())  # compile or load
        wall = 0.0
        while True:
            t0, t_before = time.perf_counter(), self.t
            status = self._kernel(np.inf, target, _CHUNK_EVENTS, None, timing)
            wall += time.perf_counter() - t0
            if status == 2 and self.t == t_before:
                raise RuntimeError(f"simulated time stopped advancing at t = {self.t}")
            if status == 1:
                return profiling.EventProfile.from_counters(timing, wall)

    def save(self, path):
        """Write the complete state (event queue, window, slit heights and recorded
        occupations included) to ``path`` (.npz, written to a temporary file and
        renamed); a :meth:`load`-ed copy continues exactly as this one would."""
        path_arg("path", path, write=True)
        state = self._s._replace(ist=self._s.ist.copy())
        state.ist[L.FILL] = 0  # the buffer's samples go into the recorded series
        _checkpoint.write(path, self._meta, state, self._samples())

    @classmethod
    def load(cls, path):
        """Restore a simulation written by :meth:`save` (also by earlier versions),
        after checking everything in it.

        Raises
        ------
        particles.CheckpointError
            (a ValueError) if ``path`` is not a sanddemon checkpoint (random bytes,
            text, empty, truncated, a foreign archive) or holds an inconsistent state;
            the message says what is wrong.
        OSError
            If the file cannot be opened.
        """
        path_arg("path", path)
        meta, state, samples = _checkpoint.read(path, settings_of_file, parameters_of)
        self = cls.__new__(cls)
        self._setup(System(**meta["system"]), meta, state, samples)
        return self

    def memory_bytes(self):
        """Bytes held by the engine's state (per-disc arrays, cells, queue, histograms;
        not the recorded samples)."""
        return int(sum(v.nbytes for v in self._s))


__all__ = ["Simulation", "MODES", "CheckpointError"]
