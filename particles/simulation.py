"""The public event-driven simulation of the vibrated two-compartment disc gas.

Geometry (x horizontal, z up, the floor at z = 0):

* ``mode="two-compartment"``: the left compartment is -W < x < 0, the right one
  0 < x < W, elastic side walls at x = -W and x = W, open top. The dividing wall at
  x = 0 has zero thickness. Its slit is defined through the region barred to disc
  CENTRES: the rectangles |x| < r below z = h - S/2 and above z = h + S/2. A centre
  reaching x = +-r with |z - h| >= S/2 bounces (vx -> -vx); inside the channel
  |x| < r the lines z = h -+ S/2 are the slit edges (vz -> -vz). Hence a disc changes
  side (its centre crosses x = 0) exactly when |z - h| < S/2, and the effective opening
  of the effusion formula ``F = S_eff n(h) sqrt(T / 2 pi)`` is ``S_eff = system.S``
  exactly. As a solid this is a zero-thickness wall ending at z = h - S/2 - r and
  resuming at z = h + S/2 + r (gap S + 2r), whose ends keep disc centres out of the
  whole strip |x| < r rather than out of a half-disc around the end point: square
  instead of rounded ends, which keeps every wall event linear or parabolic in time.
  Discs interact with each other across the divider as the geometry allows (e.g. a
  disc in the slit and one just beside the wall end).
* ``mode="column"``: one column 0 < x < W, no divider (the paper's profile case).

The floor is a sawtooth (v_z' = 2 v_b - v_z at z = r for the centre) or, with
``static_floor=True``, an elastic static floor (v_z' = -v_z). See docs/physics.md,
'The disc simulation'.

``eps = n_left / N - 1/2`` (so the abstract's (Nbar_side - Nbar)/Nbar is 2 eps).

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
"""

import math
import time

import numpy as np
import pandas as pd

from reduced.system import System
from reduced.validation import check_work, flag, instance, integer, nonnegative, positive

from . import _checkpoint, _engine
from . import _layout as L
from ._checkpoint import CheckpointError
from ._settings import (MODES, generator, parameters_of, path_arg, settings,
                        settings_of_file, window_of)
from ._state import allocate

_EPS_BUFFER = 1 << 12  # eps samples the kernel records before it returns to be drained
_CHUNK_EVENTS = 1 << 20  # events per kernel call: Ctrl-C is seen between calls
_NO_TARGET = np.iinfo(np.int64).max


class Simulation:
    """Event-driven hard-disc simulation of Eggers' granular Maxwell's demon.

    Parameters
    ----------
    system : reduced.System
        Disc radius ``r``, restitution ``e``, floor speed ``v_b``, gravity ``g``,
        compartment width ``W`` and the slit's effective opening ``S`` (exact, see the
        module docstring).
    N : int
        Number of discs (>= 1).
    h : float
        Height of the slit's centre, ``S/2 + r < h`` in two-compartment mode (ignored
        geometrically in column mode, but kept for the record).
    mode : {"two-compartment", "column"}
        Two compartments of width W with the slit, or one column of width W.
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
        Discs initially in the left compartment (default ``N - N // 2``).
    T0 : float, optional
        Initial granular temperature of the Gaussian velocities (default ``v_b**2``).
    static_floor : bool
        Elastic static floor instead of the sawtooth (equilibrium tests).
    sample_dt : float
        Interval at which eps is recorded and the profiles are sampled (default 0.1;
        0 switches sampling off).
    profile_dz, profile_height : float, optional
        Bin width (default ``r``) and extent (default ``grid_height``) of the profiles.
    grid_height : float, optional
        Height of the cell grid (>= 4 r); its top row is open upwards, so the grid is
        bookkeeping only. Default ``max(8 T_est / g, min(2 h + S, max(32 T_est / g,
        64 cell_size)), 4 r)``: eight heights of the gas, and the slit while it is within
        16 of them or 64 rows of cells; ``T_est`` is the constant-temperature estimate
        ``system.T_inf(Nbar_column)`` (capped at ``100 v_b^2``) if e < 1, else ``T0``.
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

    Raises
    ------
    ValueError
        For any invalid argument (the message names it), and for settings whose arrays
        would exceed the memory limit of ``reduced.validation.check_memory``.
    """

    def __init__(self, system, N, h, *, mode="two-compartment", rng=None, tc=1e-5,
                 v_elastic=None, n_left=None, T0=None, static_floor=False, sample_dt=0.1,
                 profile_dz=None, profile_height=None, grid_height=None, cell_size=None,
                 check=0, window=None):
        meta = settings(system, N, h, mode=mode, tc=tc, v_elastic=v_elastic, n_left=n_left,
                         T0=T0, static_floor=static_floor, sample_dt=sample_dt,
                         profile_dz=profile_dz, profile_height=profile_height,
                         grid_height=grid_height, cell_size=cell_size, check=check,
                         window=window)
        gen, meta["seed"] = generator(rng)
        prm, iprm, slits = parameters_of(meta)
        self._setup(system, meta, allocate(meta["N"], meta["n_left"], prm, iprm, slits, gen,
                                           meta["T0"]), np.empty((2, 0)))
        self._predict_all()
        self._s.clock[L.E_AVG0] = self.energy()

    def _setup(self, system, meta, state, eps):
        self.system, self.N, self.h, self.mode = system, meta["N"], meta["h"], meta["mode"]
        self._meta = meta
        self._s = state
        self._eps_chunks = [eps] if eps.shape[1] else []
        n = _EPS_BUFFER if meta["mode"] == "two-compartment" and meta["sample_dt"] > 0 else 1
        self._eps_t, self._eps_n = np.empty(n), np.empty(n, np.int64)

    # ----------------------------------------------------------------- engine
    def _predict_all(self):
        _engine.predict_all(self._s, self._s.clock[L.T])

    def _drain(self):
        """Move the kernel's eps buffer to the recorded series (a Ctrl-C between the
        two statements leaves a duplicate that :attr:`eps` drops)."""
        f = int(self._s.ist[L.EPS_FILL])
        if f:
            self._eps_chunks.append(np.stack([self._eps_t[:f].copy(),
                                              self._eps_n[:f].astype(float)]))
            self._s.ist[L.EPS_FILL] = 0

    def _kernel(self, t_end, pair_target, max_events, n_bounds=None):
        if self._s.ist[L.EPS_FILL] >= self._eps_t.shape[0]:
            self._drain()
        lo, hi = n_bounds or (-1, self.N + 1)
        return _engine.run(self._s, self._eps_t, self._eps_n, float(t_end), int(pair_target),
                           int(max_events), lo, hi)

    def _events_done(self):
        c = self._s.counts  # all kinds, stale and reflections included
        return int(c[:L.C_TC].sum() + c[L.C_REFLECT])

    def _check_cost(self, events, what):
        """Refuse work beyond ``reduced.validation.check_work``; test modes cost O(N)
        (check=1) or O(N^2) (check=2) per event."""
        per = {0: 1.0, 1: float(self.N), 2: float(self.N) ** 2}[self._meta["check"]]
        check_work(events * per, what)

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
        target = self._events_done() + events
        while self._events_done() < target:  # the kernel pauses when its eps buffer fills
            self._kernel(np.inf, _NO_TARGET, target - self._events_done())
        ist = self._s.ist
        return int(ist[L.LAST_KIND]), int(ist[L.LAST_I]), int(ist[L.LAST_J])

    def _events_per_time(self):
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

    def run(self, t=None, collisions=None, *, until=None, n_left_range=None, progress=True,
            checkpoint=None, checkpoint_every=600.0):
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
            :attr:`n_left` to ``<= lo`` or ``>= hi`` (two-compartment mode), so a first
            passage ends on its event, not at the next look; returns at once if n_left
            is already outside ``(lo, hi)``.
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
            For invalid arguments, a run that cannot end (collisions with one disc) or
            one beyond ``reduced.validation.check_work``.
        RuntimeError
            If simulated time stops advancing (an inelastic collapse: with a static
            floor and e < 1 the gas can freeze into infinitely many collisions).
        """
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
        progress = flag("progress", progress)
        checkpoint_every = positive("checkpoint_every", checkpoint_every)
        if checkpoint is not None:
            path_arg("checkpoint", checkpoint, write=True)
        bounds = self._bounds(n_left_range)
        if until is not None:
            if until <= self.t:
                return self
            t = until - self.t
        t_end = np.inf if t is None else (until if until is not None else self.t + t)
        if not math.isfinite(t_end):
            if t is not None:
                raise ValueError(f"t = {t} takes the simulated time beyond the float range")
        elif collisions is None:
            self._check_cost(t * self._events_per_time(), "t (or until)")
        if bounds is False:
            return self
        target = _NO_TARGET if collisions is None else self.counts["pair"] + collisions
        bar = None
        if progress:
            from tqdm.auto import tqdm
            bar = (tqdm(total=float(t), unit="t") if t is not None
                   else tqdm(total=int(collisions), unit="coll"))
        t_start, c_start = self.t, self.counts["pair"]
        last_save = time.monotonic()
        try:
            while True:
                t_before = self.t
                status = self._kernel(t_end, target, _CHUNK_EVENTS, bounds)
                if status == 2 and self.t == t_before:
                    raise RuntimeError(f"simulated time stopped advancing at t = {self.t}: "
                                       f"{_CHUNK_EVENTS} events without progress (an "
                                       f"inelastic collapse)")
                if bar is not None:
                    bar.n = (self.t - t_start if t is not None
                             else self.counts["pair"] - c_start)
                    bar.refresh()
                if checkpoint is not None and time.monotonic() - last_save > checkpoint_every:
                    self.save(checkpoint)
                    last_save = time.monotonic()
                if status in (0, 1, 4):
                    break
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

    def _bounds(self, n_left_range):
        """Engine bounds of ``n_left_range``: None (none), False (already outside)."""
        if n_left_range is None:
            return None
        if self.mode != "two-compartment":
            raise ValueError("n_left_range needs mode='two-compartment'")
        if isinstance(n_left_range, (str, bytes)) or not hasattr(n_left_range, "__len__") \
                or len(n_left_range) != 2:
            raise ValueError(f"n_left_range must be a pair (lo, hi), got {n_left_range!r}")
        lo = integer("n_left_range[0]", n_left_range[0], lo=-1)
        hi = integer("n_left_range[1]", n_left_range[1], lo=0)
        if not lo < hi <= self.N + 1:
            raise ValueError(f"n_left_range must satisfy -1 <= lo < hi <= N + 1 = "
                             f"{self.N + 1}, got ({lo}, {hi})")
        return (lo, hi) if lo < self.n_left < hi else False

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
        """Crossings of x = 0 that the window reflected (all of the run)."""
        return int(self._s.counts[L.C_REFLECT])

    @property
    def n_left(self):
        """Discs in the left compartment now."""
        return int(self._s.ist[L.N_LEFT])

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
        """Largest |z - h| of a centre at a crossing of x = 0 (must be < S/2)."""
        return float(self._s.clock[L.MAX_SLIT_Z])

    def _eps_array(self):
        f = int(self._s.ist[L.EPS_FILL])
        parts = self._eps_chunks + [np.stack([self._eps_t[:f], self._eps_n[:f].astype(float)])]
        d = np.concatenate(parts, axis=1) if parts else np.empty((2, 0))
        if d.shape[1] > 1:  # samples are strictly increasing in time: drop a duplicate
            keep = np.concatenate([[True], d[0, 1:] > np.maximum.accumulate(d[0])[:-1]])
            d = d[:, keep]
        return d

    @property
    def eps(self):
        """DataFrame of t, N_left and eps = N_left / N - 1/2 at the sampling times."""
        d = self._eps_array()
        return pd.DataFrame({"t": d[0], "N_left": d[1].astype(np.int64),
                             "eps": d[1] / self.N - 0.5})

    @property
    def info(self):
        """Parameters of the run (system, N, h, mode, tc, v_elastic, window, seed, ...),
        the number of collisions each collapse guard made elastic and of reflections."""
        d = dict(self._meta)
        c = self.counts
        d.update(t=self.t, tc_elastic=c["tc_elastic"], cutoff_elastic=c["cutoff_elastic"],
                 pair_collisions=c["pair"], reflections=self.reflections)
        return d

    def snapshot(self):
        """Positions and velocities of all discs at the current time (DataFrame x, z,
        vx, vz, side, chan)."""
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

    def copy(self, *, history=False):
        """An independent copy of the simulation (state, event queue, averages), without
        the recorded eps series unless ``history``: a copy continues exactly as the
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
            twin._s.ist[L.EPS_FILL] = 0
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
        s.clock[[L.FLOOR_IMPULSE, L.FLOOR_ENERGY, L.COLL_LOSS, L.EDGE_IMPULSE,
                 L.WALL_IMPULSE_X, L.SLIT_IMPULSE_X]] = 0.0
        s.clock[L.T_AVG0] = self.t
        s.clock[L.T_OCC] = self.t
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
        reflections at x = 0 (``slit_impulse_x``): their sum is the change of total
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
        """Time-averaged profiles per side since the last reset: DataFrame side, z (bin
        centre), n (discs per unit area: its integral over z is <N_side> / W), T
        ((<vx^2> + <vz^2>) / 2 in the bin), Tx, Tz, samples (disc-snapshots in the bin).
        T, Tx and Tz are NaN in bins without samples (no disc, no temperature)."""
        s = self._s
        ns = int(s.ist[L.PROF_SAMPLES])
        dz = s.prm[L.DZP]
        nb = s.prof.shape[1]
        z = (np.arange(nb) + 0.5) * dz
        names = ("column",) if self.mode == "column" else ("left", "right")
        rows = []
        for k, name in enumerate(names):
            cnt, sx, sz = s.prof[k].T
            with np.errstate(invalid="ignore", divide="ignore"):
                tx, tz = sx / cnt, sz / cnt
            rows.append(pd.DataFrame({
                "side": name, "z": z,
                "n": cnt / (max(ns, 1) * self.system.W * dz),
                "T": 0.5 * (tx + tz), "Tx": tx, "Tz": tz, "samples": cnt}))
        return pd.concat(rows, ignore_index=True)

    def crossings(self):
        """Measured slit flux F(N_side) since the last reset.

        Every arrival of a centre at x = 0 inside the slit is an attempt, booked to the
        emitting side and that side's occupation N_side just before it: a crossing, or
        in a windowed run a reflection. ``F = attempts / (time spent at that
        occupation)`` is the emission rate (in a free run attempts = crossings). Rows
        for side "left", "right" and "both" (the two pooled at equal N_side: both sides
        emit at every instant, so its times add up to twice the elapsed time).
        ``F_err`` is the Poisson error sqrt(attempts) / time: it treats attempts as
        independent (quick back-and-forth recrossings make the true error somewhat
        larger). Empty in column mode.

        Returns
        -------
        pandas.DataFrame
            Columns side, N_side, Nbar_side (N_side / W), crossings, reflections,
            attempts, time, F, F_err; rows with time > 0 only.
        """
        s = self._s
        N = self.N
        n = np.arange(N + 1)
        occ = s.occ_time
        if s.crossed.shape[0] == 0:
            out = ref = np.zeros((2, N + 1), np.int64)
            occ = np.zeros(N + 1)
        else:
            out, ref = s.crossed[0], s.reflected[0]
        left = pd.DataFrame({"side": "left", "N_side": n, "crossings": out[0],
                             "reflections": ref[0], "time": occ})
        right = pd.DataFrame({"side": "right", "N_side": N - n, "crossings": out[1],
                              "reflections": ref[1], "time": occ})
        right = right.iloc[::-1].reset_index(drop=True)
        both = pd.DataFrame({"side": "both", "N_side": n,
                             "crossings": left.crossings.values + right.crossings.values,
                             "reflections": left.reflections.values + right.reflections.values,
                             "time": left.time.values + right.time.values})
        df = pd.concat([left, right, both], ignore_index=True)
        df = df[df.time > 0].reset_index(drop=True)
        df["attempts"] = df.crossings + df.reflections
        df["Nbar_side"] = df.N_side / self.system.W
        df["F"] = df.attempts / df.time
        df["F_err"] = np.sqrt(df.attempts) / df.time
        return df[["side", "N_side", "Nbar_side", "crossings", "reflections", "attempts",
                   "time", "F", "F_err"]]

    # ------------------------------------------------------------ checkpoints
    def save(self, path):
        """Write the complete state (event queue, window and recorded eps series
        included) to ``path`` (.npz, written to a temporary file and renamed); a
        :meth:`load`-ed copy continues exactly as this one would."""
        path_arg("path", path, write=True)
        state = self._s._replace(ist=self._s.ist.copy())
        state.ist[L.EPS_FILL] = 0  # the buffer's samples go into eps
        _checkpoint.write(path, self._meta, state, self._eps_array())

    @classmethod
    def load(cls, path):
        """Restore a simulation written by :meth:`save`, after checking everything in it.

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
        meta, state, eps = _checkpoint.read(path, settings_of_file, parameters_of)
        self = cls.__new__(cls)
        self._setup(System(**meta["system"]), meta, state, eps)
        return self

    def memory_bytes(self):
        """Bytes held by the engine's state (per-disc arrays, cells, queue, histograms;
        not the recorded eps series)."""
        return int(sum(v.nbytes for v in self._s))


__all__ = ["Simulation", "MODES", "CheckpointError"]
