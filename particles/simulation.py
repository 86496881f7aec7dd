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
``static_floor=True``, an elastic static floor (v_z' = -v_z).

``eps = N_l / N - 1/2`` (so the abstract's (Nbar_side - Nbar)/Nbar is 2 eps).
"""

import json
import math
import time

import numpy as np
import pandas as pd

from reduced import System

from . import _engine
from . import _layout as L
from ._state import ARRAY_NAMES, allocate

MODES = ("two-compartment", "column")
_EPS_BUFFER = 1 << 16
_CHUNK_EVENTS = 1 << 20


def _real(name, v, lo, strict):
    try:
        x = float(v)
    except (TypeError, ValueError):
        x = math.nan
    if not (math.isfinite(x) and (x > lo if strict else x >= lo)):
        raise ValueError(f"{name} must be a finite number {'>' if strict else '>='} {lo}, "
                         f"got {v!r}")
    return x


def _positive(name, v):
    return _real(name, v, 0.0, True)


def _nonnegative(name, v):
    return _real(name, v, 0.0, False)


def _count(name, v, lo=1):
    ok = isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))
    if not ok and isinstance(v, (float, np.floating)) and math.isfinite(v) and v == int(v):
        ok = True
    if not ok or v < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    return int(v)


def _generator(rng):
    """A numpy Generator and a JSON-able record of how it was seeded."""
    if isinstance(rng, np.random.Generator):
        return rng, {"generator_state": rng.bit_generator.state}
    ss = rng if isinstance(rng, np.random.SeedSequence) else np.random.SeedSequence(rng)
    return np.random.default_rng(ss), {"entropy": ss.entropy,
                                        "spawn_key": list(ss.spawn_key)}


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
    v_elastic : float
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
        Height of the cell grid; its top row is open upwards. Default
        ``max(2 h + S, 8 T_est / g)``, with ``T_est`` the constant-temperature estimate
        ``system.T_inf(Nbar_column)`` (capped at ``100 v_b^2``) if e < 1, else ``T0``.
    cell_size : float, optional
        Smallest cell side, >= 2r. Larger cells mean fewer cell-crossing events but
        more pair predictions per event. Default: 1.4 times the mean spacing at the
        floor of the constant-temperature profile, ``1.4 sqrt(T_est / (g Nbar_column))``,
        but at least 2r (about 0.1 in the paper's geometry).
    check : {0, 1, 2}
        Test mode: after every event verify exactly the involved discs (1) or all discs
        (2) against all others and the walls; see :attr:`violations`.
    """

    def __init__(self, system, N, h, *, mode="two-compartment", rng=None, tc=1e-5,
                 v_elastic=None, n_left=None, T0=None, static_floor=False, sample_dt=0.1,
                 profile_dz=None, profile_height=None, grid_height=None, cell_size=None,
                 check=0):
        if not isinstance(system, System):
            raise ValueError(f"system must be a reduced.System, got {type(system).__name__}")
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        N = _count("N", N)
        h = _nonnegative("h", h)
        r, W, S = system.r, system.W, system.S
        two = mode == "two-compartment"
        if W < 8.0 * r:
            raise ValueError(f"system.W must be >= 8 r = {8 * r}, got {W}")
        if two and not h > S / 2 + r:
            raise ValueError(f"h must be > S/2 + r = {S / 2 + r} (slit above the floor), "
                             f"got {h}")
        tc = _nonnegative("tc", tc)
        v_elastic = 1e-4 * system.v_b if v_elastic is None else _nonnegative("v_elastic",
                                                                               v_elastic)
        if n_left is None:
            n_left = N - N // 2 if two else N
        n_left = _count("n_left", n_left, lo=0)
        if n_left > N or (not two and n_left != N):
            raise ValueError(f"n_left must lie in [0, N] (and be N in column mode), "
                             f"got {n_left}")
        T0 = system.v_b ** 2 if T0 is None else _positive("T0", T0)
        sample_dt = _nonnegative("sample_dt", sample_dt)
        # a rough temperature scale for the default grid (results do not depend on it)
        nbar_col = N / W / (2.0 if two else 1.0)
        T_est = (min(system.T_inf(nbar_col), 100.0 * system.v_b ** 2) if system.e < 1.0
                 else T0)
        grid_height = (max(2.0 * h + S, 8.0 * T_est / system.g) if grid_height is None
                       else _positive("grid_height", grid_height))
        profile_dz = r if profile_dz is None else _positive("profile_dz", profile_dz)
        profile_height = grid_height if profile_height is None else _positive(
            "profile_height", profile_height)
        if cell_size is None:
            cell_size = max(2.0 * r, 1.4 * math.sqrt(T_est / (system.g * nbar_col)))
        cell_size = _positive("cell_size", cell_size)
        if cell_size < 2.0 * r:
            raise ValueError(f"cell_size must be >= 2 r = {2 * r}, got {cell_size}")
        check = _count("check", check, lo=0)
        if check > 2:
            raise ValueError(f"check must be 0, 1 or 2, got {check}")

        gen, seed = _generator(rng)
        x0, lx = (-W, 2.0 * W) if two else (0.0, W)
        nx = max(1, int(lx / cell_size))
        nz = max(2, int(grid_height / cell_size))
        grid = (x0, nx, lx / nx, nz, grid_height / nz)
        prm = np.zeros(L.N_PRM)
        prm[[L.R, L.E, L.G, L.VB, L.H, L.HALF_S, L.TC, L.VEL]] = (
            r, system.e, system.g, system.v_b, h, S / 2, tc, v_elastic)
        prm[L.XLO], prm[L.XHI] = x0 + r, x0 + lx - r
        prm[L.X0], prm[L.CW], prm[L.CH] = x0, grid[2], grid[4]
        prm[L.DZP], prm[L.DTS] = profile_dz, sample_dt
        iprm = np.zeros(L.N_IPRM, np.int64)
        iprm[[L.NX, L.NZ, L.MODE, L.STATIC, L.CHECK, L.NPROF]] = (
            nx, nz, L.MODE_TWO if two else L.MODE_COLUMN, int(bool(static_floor)), check,
            max(1, int(round(profile_height / profile_dz))))

        self.system, self.N, self.h, self.mode = system, N, h, mode
        self._meta = dict(system=system.params(), N=N, h=h, mode=mode, tc=tc,
                          v_elastic=v_elastic, T0=T0, n_left=n_left,
                          static_floor=bool(static_floor), sample_dt=sample_dt,
                          profile_dz=profile_dz, profile_height=profile_height,
                          grid_height=grid_height, cell_size=cell_size, check=check,
                          seed=seed)
        self._a = allocate(N, n_left, prm, iprm, grid, gen, T0)
        self._eps_chunks = []
        self._predict_all()
        self._a["clock"][L.E_AVG0] = self.energy()

    # ----------------------------------------------------------------- engine
    def _predict_all(self):
        a = self._a
        _engine.predict_all(a["clock"][L.T], a["x"], a["z"], a["vx"], a["vz"], a["tl"],
                            a["cnt"], a["side"], a["chan"], a["cell"], a["head"], a["nxt"],
                            a["prm"], a["iprm"], a["et"], a["ek"], a["ej"], a["ec"],
                            a["pt"], a["pk"], a["pj"], a["tree"])

    def _kernel(self, t_end, pair_target, max_events, n_bounds=None):
        a = self._a
        eps_t = np.empty(_EPS_BUFFER)
        eps_n = np.empty(_EPS_BUFFER, np.int64)
        a["ist"][L.EPS_FILL] = 0
        status = _engine.run(
            a["x"], a["z"], a["vx"], a["vz"], a["tl"], a["lastc"], a["cnt"], a["side"],
            a["chan"], a["cell"], a["head"], a["nxt"], a["prv"], a["et"], a["ek"], a["ej"],
            a["ec"], a["pt"], a["pk"], a["pj"], a["tree"], a["prm"], a["iprm"], a["clock"],
            a["ist"], a["counts"],
            eps_t, eps_n, a["prof"], a["occ_time"], a["cross_out"], float(t_end),
            int(pair_target), int(max_events), *(n_bounds or (-1, self.N + 1)))
        f = a["ist"][L.EPS_FILL]
        if f:
            self._eps_chunks.append(np.stack([eps_t[:f], eps_n[:f].astype(float)]))
        return status

    def _events_done(self):
        return int(self._a["counts"][:L.C_TC].sum())  # all kinds, stale included

    def step(self, events=1):
        """Process ``events`` events exactly (including stale and cell events); returns
        the kind of the last one (see ``particles._layout``), for tests and debugging."""
        target = self._events_done() + _count("events", events)
        while self._events_done() < target:  # the kernel pauses when its eps buffer fills
            self._kernel(np.inf, np.iinfo(np.int64).max, target - self._events_done())
        ist = self._a["ist"]
        return int(ist[L.LAST_KIND]), int(ist[L.LAST_I]), int(ist[L.LAST_J])

    def run(self, t=None, collisions=None, *, until=None, n_left_range=None, progress=True,
            checkpoint=None, checkpoint_every=600.0):
        """Advance the simulation.

        Parameters
        ----------
        t : float, optional
            Simulated time to run for (> 0).
        collisions : int, optional
            Number of further pair collisions to run for (>= 1). With both, the run
            stops at whichever comes first; at least one is required.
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
            Save a checkpoint there every ``checkpoint_every`` seconds of wall time and
            at the end, so that an interrupted long run resumes from :meth:`load`.
        """
        if until is not None:
            if t is not None:
                raise ValueError("give t or until, not both")
            until = _nonnegative("until", until)
            if until <= self.t:
                return self
            t = until - self.t
        if t is None and collisions is None:
            raise ValueError("give t (simulated time) or collisions (pair collisions)")
        t_end = np.inf if t is None else (until if until is not None
                                          else self.t + _positive("t", t))
        target = (np.iinfo(np.int64).max if collisions is None
                  else self.counts["pair"] + _count("collisions", collisions))
        checkpoint_every = _positive("checkpoint_every", checkpoint_every)
        bounds = None
        if n_left_range is not None:
            if self.mode != "two-compartment":
                raise ValueError("n_left_range needs mode='two-compartment'")
            lo, hi = n_left_range
            lo = _count("n_left_range[0]", lo, lo=-1)
            hi = _count("n_left_range[1]", hi, lo=0)
            if not lo < hi <= self.N + 1:
                raise ValueError(f"n_left_range must satisfy -1 <= lo < hi <= N + 1 = "
                                 f"{self.N + 1}, got ({lo}, {hi})")
            if not lo < self.n_left < hi:
                return self
            bounds = (lo, hi)
        bar = None
        if progress:
            from tqdm.auto import tqdm
            bar = (tqdm(total=float(t), unit="t") if t is not None
                   else tqdm(total=int(collisions), unit="coll"))
        t_start, c_start = self.t, self.counts["pair"]
        last_save = time.monotonic()
        try:
            while True:
                status = self._kernel(t_end, target, _CHUNK_EVENTS, bounds)
                if bar is not None:
                    bar.n = (self.t - t_start if t is not None
                             else self.counts["pair"] - c_start)
                    bar.refresh()
                if checkpoint is not None and time.monotonic() - last_save > checkpoint_every:
                    self.save(checkpoint)
                    last_save = time.monotonic()
                if status in (0, 1, 4):
                    break
        finally:
            if bar is not None:
                bar.close()
        if checkpoint is not None:
            self.save(checkpoint)
        return self

    # ------------------------------------------------------------ observables
    @property
    def t(self):
        """Current simulated time."""
        return float(self._a["clock"][L.T])

    @property
    def counts(self):
        """Events by type (dict), including stale predictions and the collapse guards
        (``tc_elastic``, ``cutoff_elastic``: collisions made elastic by each)."""
        return {k: int(v) for k, v in zip(L.COUNT_NAMES, self._a["counts"])}

    @property
    def n_left(self):
        return int(self._a["ist"][L.N_LEFT])

    @property
    def violations(self):
        """Invariant violations found in check mode (overlap beyond 1e-9 r, a centre in a
        wall, a side/channel/cell flag inconsistent with the position)."""
        return int(self._a["ist"][L.VIOLATIONS])

    @property
    def max_overlap(self):
        """Largest disc-disc overlap seen in check mode (absolute length)."""
        return float(self._a["clock"][L.MAX_OVERLAP])

    @property
    def max_slit_offset(self):
        """Largest |z - h| of a centre at a crossing of x = 0 (must be < S/2)."""
        return float(self._a["clock"][L.MAX_SLIT_Z])

    @property
    def eps(self):
        """DataFrame of t, N_left and eps = N_left / N - 1/2 at the sampling times."""
        if self._eps_chunks:
            d = np.concatenate(self._eps_chunks, axis=1)
        else:
            d = np.empty((2, 0))
        return pd.DataFrame({"t": d[0], "N_left": d[1].astype(np.int64),
                             "eps": d[1] / self.N - 0.5})

    @property
    def info(self):
        """Parameters of the run (system, N, h, mode, tc, v_elastic, seed, ...) and the
        number of collisions each collapse guard made elastic."""
        d = dict(self._meta)
        c = self.counts
        d.update(t=self.t, tc_elastic=c["tc_elastic"], cutoff_elastic=c["cutoff_elastic"],
                 pair_collisions=c["pair"])
        return d

    def snapshot(self):
        """Positions and velocities of all discs at the current time (DataFrame x, z,
        vx, vz, side, chan)."""
        a = self._a
        dt = self.t - a["tl"]
        g = self.system.g
        return pd.DataFrame({"x": a["x"] + a["vx"] * dt,
                             "z": a["z"] + (a["vz"] - 0.5 * g * dt) * dt,
                             "vx": a["vx"].copy(), "vz": a["vz"] - g * dt,
                             "side": a["side"].copy(), "chan": a["chan"].copy()})

    def energy(self):
        """Kinetic plus potential energy now (m = 1)."""
        s = self.snapshot()
        return float(0.5 * (s.vx ** 2 + s.vz ** 2).sum() + self.system.g * s.z.sum())

    def copy(self, *, history=False):
        """An independent copy of the simulation (state, event queue, averages), without
        the recorded eps series unless ``history``: a copy continues exactly as the
        original would (the dynamics is deterministic given the state)."""
        import copy as _copy
        chunks = self._eps_chunks
        if not history:
            self._eps_chunks = []
        try:
            return _copy.deepcopy(self)
        finally:
            self._eps_chunks = chunks

    def perturb_velocities(self, rng, relative):
        """Kick every velocity by independent Gaussians of ``relative`` times the rms
        speed, then rescale all by one factor so that the kinetic energy is unchanged;
        positions, sides and the total energy stay exact. Used to branch trajectories
        of this deterministic dynamics (rare-event sampling)."""
        relative = _nonnegative("relative", relative)
        if relative == 0.0:
            return
        a = self._a
        t, g = self.t, self.system.g
        dt = t - a["tl"]  # bring every disc to the current time first
        a["x"] += a["vx"] * dt
        a["z"] += (a["vz"] - 0.5 * g * dt) * dt
        a["vz"] -= g * dt
        a["tl"][:] = t
        ke = float(np.sum(a["vx"] ** 2 + a["vz"] ** 2))
        scale = relative * math.sqrt(ke / self.N)
        a["vx"] += scale * rng.standard_normal(self.N)
        a["vz"] += scale * rng.standard_normal(self.N)
        f = math.sqrt(ke / float(np.sum(a["vx"] ** 2 + a["vz"] ** 2)))
        a["vx"] *= f
        a["vz"] *= f
        self._predict_all()

    def reset_averages(self):
        """Start the time averages (profiles, crossings, occupation times, ledger) afresh
        from now, e.g. after a warm-up."""
        a = self._a
        a["prof"][:] = 0.0
        a["ist"][L.PROF_SAMPLES] = 0
        a["occ_time"][:] = 0.0
        a["cross_out"][:] = 0
        a["clock"][[L.FLOOR_IMPULSE, L.FLOOR_ENERGY, L.COLL_LOSS, L.EDGE_IMPULSE]] = 0.0
        a["clock"][L.T_AVG0] = self.t
        a["clock"][L.T_OCC] = self.t
        a["clock"][L.E_AVG0] = self.energy()

    @property
    def ledger(self):
        """Energy and momentum ledger since the last :meth:`reset_averages` (or the
        start): floor energy input, collisional loss, energy change (which must equal
        input minus loss), floor impulse and its rate against N m g, and the vertical
        impulse taken by the slit edges (floor + edges balance the weight exactly:
        their impulse minus N m g t is the change of total vertical momentum)."""
        c = self._a["clock"]
        span = self.t - c[L.T_AVG0]
        return {"time": span, "floor_energy_in": float(c[L.FLOOR_ENERGY]),
                "collisional_loss": float(c[L.COLL_LOSS]),
                "energy_change": self.energy() - float(c[L.E_AVG0]),
                "floor_impulse": float(c[L.FLOOR_IMPULSE]),
                "floor_impulse_rate": float(c[L.FLOOR_IMPULSE]) / span if span > 0 else np.nan,
                "edge_impulse": float(c[L.EDGE_IMPULSE]),
                "N_m_g": self.N * self.system.g}

    def profiles(self):
        """Time-averaged profiles per side since the last reset: DataFrame side, z (bin
        centre), n (discs per unit area: its integral over z is <N_side> / W), T
        ((<vx^2> + <vz^2>) / 2 in the bin), Tx, Tz, samples (disc-snapshots in the bin)."""
        a = self._a
        ns = int(a["ist"][L.PROF_SAMPLES])
        dz = a["prm"][L.DZP]
        nb = a["prof"].shape[1]
        z = (np.arange(nb) + 0.5) * dz
        names = ("column",) if self.mode == "column" else ("left", "right")
        rows = []
        for s, name in enumerate(names):
            cnt, sx, sz = a["prof"][s].T
            with np.errstate(invalid="ignore", divide="ignore"):
                tx, tz = sx / cnt, sz / cnt
            rows.append(pd.DataFrame({
                "side": name, "z": z,
                "n": cnt / (max(ns, 1) * self.system.W * dz),
                "T": 0.5 * (tx + tz), "Tx": tx, "Tz": tz, "samples": cnt}))
        return pd.concat(rows, ignore_index=True)

    def crossings(self):
        """Measured slit flux F(N_side) since the last reset.

        Each crossing of x = 0 is booked to the emitting side and that side's occupation
        N_side just before it; F = crossings / (time spent at that occupation). Rows for
        side "left", "right" and "both" (the two pooled at equal N_side: both sides emit
        at every instant, so its times add up to twice the elapsed time). ``F_err`` is the
        Poisson error sqrt(crossings) / time: it treats crossings as independent (quick
        back-and-forth recrossings make the true error somewhat larger).
        """
        a = self._a
        N = self.N
        n = np.arange(N + 1)
        occ = a["occ_time"]
        out = a["cross_out"]
        left = pd.DataFrame({"side": "left", "N_side": n, "crossings": out[0], "time": occ})
        right = pd.DataFrame({"side": "right", "N_side": N - n, "crossings": out[1],
                              "time": occ})
        right = right.iloc[::-1].reset_index(drop=True)
        both = pd.DataFrame({"side": "both", "N_side": n,
                             "crossings": left.crossings.values + right.crossings.values,
                             "time": left.time.values + right.time.values})
        df = pd.concat([left, right, both], ignore_index=True)
        df = df[df.time > 0].reset_index(drop=True)
        df["Nbar_side"] = df.N_side / self.system.W
        df["F"] = df.crossings / df.time
        df["F_err"] = np.sqrt(df.crossings) / df.time
        return df[["side", "N_side", "Nbar_side", "crossings", "time", "F", "F_err"]]

    # ------------------------------------------------------------ checkpoints
    def save(self, path):
        """Write the complete state (event queue included) to ``path`` (.npz); a
        :meth:`load`-ed copy continues exactly as this one would."""
        eps = (np.concatenate(self._eps_chunks, axis=1) if self._eps_chunks
               else np.empty((2, 0)))
        tmp = str(path) + ".tmp.npz"
        np.savez_compressed(tmp, meta=np.array(json.dumps(self._meta)), eps=eps,
                            **{k: self._a[k] for k in ARRAY_NAMES})
        import os
        os.replace(tmp, path)

    @classmethod
    def load(cls, path):
        """Restore a simulation written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as f:
            meta = json.loads(str(f["meta"]))
            arrays = {k: f[k].copy() for k in ARRAY_NAMES}
            eps = f["eps"].copy()
        self = cls.__new__(cls)
        self.system = System(**meta["system"])
        self.N, self.h, self.mode = meta["N"], meta["h"], meta["mode"]
        self._meta = meta
        m = int(arrays["iprm"][L.M])
        if arrays["et"].shape[0] < m:  # written before et was padded to the tree's width
            arrays["et"] = np.concatenate([arrays["et"], np.full(m - self.N, np.inf)])
            _engine.tree_build(arrays["tree"], arrays["et"])
        self._a = arrays
        self._eps_chunks = [eps] if eps.shape[1] else []
        return self

    def memory_bytes(self):
        """Bytes held by the engine's arrays."""
        return int(sum(v.nbytes for v in self._a.values()))


__all__ = ["Simulation", "MODES"]
