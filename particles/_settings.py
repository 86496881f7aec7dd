"""The settings of a :class:`particles.Simulation`: every argument validated (with
``reduced.core.validation``) and every default resolved, before anything is allocated.

The resolved settings are a JSON-able dict (``Simulation.info``, the checkpoint's
``meta``); :func:`parameters_of` turns them into the engine's fixed arrays, and
:func:`settings_of_file` re-validates those of a checkpoint by the same rules. The
defaults of the cell grid only set how the engine books its neighbours (the top row is
open upwards; results do not depend on the grid), so they follow a rough temperature
scale of the gas, not the slit alone: a slit far above the gas does not make the grid
grow. Settings whose arrays would exceed ``reduced.core.validation.check_memory`` are refused
with the parameters named.
"""

import math
import os

import numpy as np

from reduced.core.system import System
from reduced.core.validation import (
    array,
    check_memory,
    check_work,
    choice,
    flag,
    instance,
    integer,
    integer_array,
    nonnegative,
    positive,
)

from ._state import INDEX_MAX, bytes_needed, grid_cells, pair_bytes, parameters

MODES = ("two-compartment", "compartments", "column")
_TV_ELASTIC = 1e-4  # default v_elastic in units of v_b
_T_CAP = 100.0  # cap of the grid's temperature scale, in units of v_b^2
_GRID_GAS = 8.0  # default grid height in gas heights T_est / g
_GRID_SLIT = 32.0  # ... raised to cover the slit (2h + S) up to this many gas heights
_GRID_SLIT_ROWS = 64  # ... or this many rows of cells, whichever is more
_CELL_SPACING = 1.4  # default cell side in mean floor spacings
PAIR_TABLES_AUTO = 1 << 26  # bytes up to which K >= 3 keeps the pair-resolved tables by default


def generator(rng):
    """A numpy Generator and a JSON-able record of how it was seeded."""
    if isinstance(rng, np.random.Generator):
        return rng, {"generator_state": rng.bit_generator.state}
    if isinstance(rng, np.random.SeedSequence):
        ss = rng
    elif rng is None:
        ss = np.random.SeedSequence()
    else:
        ss = np.random.SeedSequence(integer("rng", rng, lo=0))
    return np.random.default_rng(ss), {"entropy": ss.entropy, "spawn_key": list(ss.spawn_key)}


def path_arg(name, value, write=False):
    """A file path: a non-empty str or os.PathLike without NUL; to write, its folder
    must exist."""
    if not isinstance(value, (str, os.PathLike)):
        raise ValueError(f"{name} must be a str or os.PathLike, got {value!r}")
    p = os.fspath(value)
    if not isinstance(p, str) or not p or "\0" in p:
        raise ValueError(f"{name} must be a non-empty file name, got {value!r}")
    if write and (os.path.isdir(p) or not os.path.isdir(os.path.dirname(p) or ".")):
        raise ValueError(f"{name} must name a file in an existing folder, got {value!r}")
    return p


def window_of(value, N, n_left, two):
    """The window (lo, hi) of n_left as a pair of ints; None is the full range."""
    if value is None:
        return [0, N]
    if not two:
        raise ValueError("window needs mode='two-compartment' (a window holds n_left, the "
                         "one count that is the state of two compartments)")
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ValueError(f"window must be a pair (lo, hi) of counts, got {value!r}")
    lo = integer("window[0]", value[0], lo=0, hi=N)
    hi = integer("window[1]", value[1], lo=0, hi=N)
    if not lo <= n_left <= hi:
        raise ValueError(f"window must satisfy 0 <= lo <= n_left = {n_left} <= hi <= N = {N}, "
                         f"got ({lo}, {hi})")
    return [lo, hi]


def geometry_of(mode, K, ring):
    """(mode, K, ring) resolved: the column has K = 1, a row of two is 'two-compartment'."""
    if mode is not None:
        mode = choice("mode", mode, MODES)
    ring = flag("ring", ring)
    if K is not None:
        K = integer("K", K, lo=1 if mode == "column" else 2)
        check_memory(64.0 * K, f"K = {K} compartments")
    if mode == "column":
        if K not in (None, 1):
            raise ValueError(f"K must be left out in mode='column' (one compartment), got {K}")
        if ring:
            raise ValueError("ring needs K >= 3 compartments, not mode='column'")
        return "column", 1, False
    if K is None:
        K = 2
    if ring and K < 3:
        raise ValueError(f"ring needs K >= 3 (two compartments in a ring would share two "
                         f"walls), got K = {K}")
    if mode == "two-compartment" and (K != 2 or ring):
        raise ValueError(f"K must be 2 in mode='two-compartment' (mode='compartments' for "
                         f"K = {K}{' in a ring' if ring else ''})")
    return ("two-compartment" if K == 2 else "compartments"), K, ring


def heights_of(h, K, ring, system):
    """The slit heights: (the setting, one float or a list of one per divider; the tuple
    of one per divider). Every slit above the floor, h > S/2 + r (the box is open
    upwards: any finite height above is allowed)."""
    D = K if ring else K - 1
    if K == 1 or np.ndim(h) == 0 or isinstance(h, (str, bytes)):
        h = nonnegative("h", h)
        hs = (h,) * D
    else:
        try:
            arr = array("h", h, lo=0.0, ndim=1, shape=(D,))
        except ValueError as err:
            raise ValueError(f"{err} (h is one height or one per divider: {D} for K = {K}"
                             f"{' in a ring' if ring else ''})") from None
        hs = tuple(float(v) for v in arr)
        h = hs[0] if len(set(hs)) == 1 else list(hs)
    floor = system.S / 2 + system.r
    low = [v for v in hs if not v > floor]
    if low:
        raise ValueError(f"h must be > S/2 + r = {floor} (slit above the floor), got {low[0]}")
    return h, hs


def initial_counts(N, K, n_left, n_initial):
    """The initial occupation of every compartment: ``n_initial`` (K counts summing to
    N), or for two compartments ``n_left``; default as even as possible (the first
    N mod K compartments hold one more)."""
    if n_left is not None:
        if K > 2:
            raise ValueError(f"n_left is the initial count of two compartments; give "
                             f"n_initial (K = {K} counts) instead")
        n_left = integer("n_left", n_left, lo=0, hi=N)
        if K == 1 and n_left != N:
            raise ValueError(f"n_left must be N in column mode, got {n_left}")
    if n_initial is None:
        if n_left is not None:
            return [n_left, N - n_left] if K == 2 else [N]
        return [N // K + (1 if k < N % K else 0) for k in range(K)]
    try:
        c = integer_array("n_initial", n_initial, lo=0, shape=(K,))
    except ValueError as err:
        raise ValueError(f"{err} (n_initial holds the K = {K} initial counts)") from None
    if int(c.sum()) != N:
        raise ValueError(f"n_initial must sum to N = {N}, got {c.tolist()} (sum {int(c.sum())})")
    if n_left is not None and int(c[0]) != n_left:
        raise ValueError(f"n_left = {n_left} disagrees with n_initial[0] = {int(c[0])}")
    return [int(v) for v in c]


def pair_tables_of(pair_rates, N, K, ring):
    """Whether the pair-resolved rate tables are kept: by default for K >= 3 when they
    take at most PAIR_TABLES_AUTO bytes."""
    if pair_rates is None:
        return K >= 3 and pair_bytes(N, K, ring) <= PAIR_TABLES_AUTO
    pair_rates = flag("pair_rates", pair_rates)
    if pair_rates and K < 3:
        raise ValueError("pair_rates needs K >= 3 compartments (with two, the receiver "
                         "of a crossing holds N - n_side: crossings() resolves it already)")
    if pair_rates:
        check_memory(pair_bytes(N, K, ring), f"the pair-resolved rate tables of N = {N} and "
                     f"K = {K} (pair_rates)", "pass pair_rates=False")
    return pair_rates


def settings(system, N, h, *, K, ring, mode, tc, v_elastic, n_left, n_initial, T0,
             static_floor, sample_dt, profile_dz, profile_height, grid_height, cell_size,
             check, window, pair_rates):
    """Validated and resolved settings (defaults filled in) as a JSON-able dict; refuses
    settings whose arrays would not fit in memory before anything is allocated."""
    instance("system", system, System, "a reduced.System")
    mode, K, ring = geometry_of(mode, K, ring)
    N = integer("N", N, lo=1, hi=INDEX_MAX)
    check_memory(bytes_needed(N, 0, 0, K, ring), f"N = {N} discs")
    r, W, S = system.r, system.W, system.S
    if W < 8.0 * r:
        raise ValueError(f"system.W must be >= 8 r = {8 * r}, got {W}")
    h, hs = heights_of(h, K, ring, system)
    tc = nonnegative("tc", tc)
    v_elastic = (_TV_ELASTIC * system.v_b if v_elastic is None
                 else nonnegative("v_elastic", v_elastic))
    n_initial = initial_counts(N, K, n_left, n_initial)
    T0 = system.v_b ** 2 if T0 is None else positive("T0", T0)
    if not math.isfinite(8.0 * N * T0):
        raise ValueError(f"T0 = {T0} makes the kinetic energy of N = {N} discs overflow")
    sample_dt = nonnegative("sample_dt", sample_dt)
    if sample_dt > 0.0:  # each sample visits every disc
        check_work(N / sample_dt, f"sample_dt = {sample_dt} with N = {N} (N / sample_dt disc "
                   "samples per unit of simulated time)")
    static_floor = flag("static_floor", static_floor)
    check = integer("check", check, lo=0, hi=2)
    # a rough temperature scale for the default grid (results do not depend on it)
    nbar_col = N / W / (2.0 if K == 2 else float(K))
    T_est = (min(system.T_inf(nbar_col), _T_CAP * system.v_b ** 2) if system.e < 1.0 else T0)
    if cell_size is None:
        cell_size = max(2.0 * r, _CELL_SPACING * math.sqrt(T_est / (system.g * nbar_col)))
    cell_size = positive("cell_size", cell_size)
    if cell_size < 2.0 * r:
        raise ValueError(f"cell_size must be >= 2 r = {2 * r}, got {cell_size}")
    if grid_height is None:
        gas = T_est / system.g
        slit = min(2.0 * max(hs, default=0.0) + S, max(_GRID_SLIT * gas,
                                                       _GRID_SLIT_ROWS * cell_size))
        grid_height = max(_GRID_GAS * gas, slit, 4.0 * r)
    else:
        grid_height = positive("grid_height", grid_height)
    if grid_height < 4.0 * r:  # two rows of cells at least 2r high bound the pair search
        raise ValueError(f"grid_height must be >= 4 r = {4 * r}, got {grid_height}")
    profile_dz = r if profile_dz is None else positive("profile_dz", profile_dz)
    default_height = profile_height is None
    profile_height = (grid_height if default_height
                      else positive("profile_height", profile_height))
    cells = grid_cells(W, K, grid_height, cell_size)
    check_memory(8.0 * cells, f"the cell grid (K system.W / cell_size by grid_height / "
                 f"cell_size = {cells:.3g} cells, K = {K})", "raise cell_size or lower grid_height")
    if cells > INDEX_MAX:
        raise ValueError(f"the cell grid (K system.W / cell_size by grid_height / cell_size "
                         f"= {cells:.3g} cells) must have at most {INDEX_MAX} cells (the "
                         "engine's int32 indices); raise cell_size or lower grid_height")
    bins = profile_height / profile_dz
    check_memory(48.0 * K * bins, f"the profiles (profile_height / profile_dz = {bins:.3g} "
                 f"bins in each of K = {K} compartments" + ("; profile_height defaults to "
                                                            "grid_height)" if default_height else ")"),
                 "raise profile_dz or lower profile_height")
    pairs = pair_tables_of(pair_rates, N, K, ring)
    check_memory(bytes_needed(N, cells, max(1, round(bins)), K, ring, pairs),
                 f"N = {N} discs in K = {K} compartments, the cell grid (grid_height, "
                 "cell_size) and the profiles (profile_height, profile_dz) together"
                 + (" with the pair-resolved rate tables (pair_rates)" if pairs else ""))
    window = window_of(window, N, n_initial[0], mode == "two-compartment")
    if mode == "column":
        window = [N, N]
    return dict(system=system.params(), N=N, K=K, ring=ring, h=h, mode=mode, tc=tc,
                v_elastic=v_elastic, T0=T0, n_initial=n_initial, static_floor=static_floor,
                sample_dt=sample_dt, profile_dz=profile_dz, profile_height=profile_height,
                grid_height=grid_height, cell_size=cell_size, check=check, window=window,
                pair_rates=pairs)


def slit_heights(meta):
    """The tuple of the slit heights of resolved settings, one per divider."""
    K, ring = meta["K"], meta["ring"]
    D = K if ring else K - 1
    h = meta["h"]
    return tuple(float(v) for v in h) if isinstance(h, list) else (float(h),) * D


def parameters_of(meta):
    """(prm, iprm, slits, bounds, links) of resolved settings."""
    s = System(**meta["system"])
    return parameters(r=s.r, e=s.e, g=s.g, v_b=s.v_b, W=s.W, S=s.S, h=list(slit_heights(meta)),
                      K=meta["K"], ring=meta["ring"], tc=meta["tc"],
                      v_elastic=meta["v_elastic"], static_floor=meta["static_floor"],
                      check=meta["check"], sample_dt=meta["sample_dt"],
                      profile_dz=meta["profile_dz"],
                      profile_bins=max(1, int(round(meta["profile_height"] / meta["profile_dz"]))),
                      grid_height=meta["grid_height"], cell_size=meta["cell_size"],
                      N=meta["N"], window=meta["window"], pairs=meta["pair_rates"])


KEYS = ("system", "N", "K", "ring", "h", "mode", "tc", "v_elastic", "T0", "n_initial",
        "static_floor", "sample_dt", "profile_dz", "profile_height", "grid_height",
        "cell_size", "check", "window", "pair_rates", "seed")
"""The keys of the resolved settings (``Simulation.info`` adds run counters)."""


def settings_of_file(meta):
    """The settings of a checkpoint, re-validated by the constructor's rules: the file
    must hold them already resolved, exactly as :func:`settings` returns them."""
    missing = [k for k in KEYS if k not in meta]
    if missing or set(meta) - set(KEYS):
        raise ValueError(f"meta must hold exactly the keys {KEYS}; missing {missing}, "
                         f"unknown {sorted(set(meta) - set(KEYS))}")
    if not isinstance(meta["system"], dict) or not isinstance(meta["seed"], dict):
        raise ValueError("meta.system and meta.seed must be dicts")
    system = System(**meta["system"])
    # the window is checked against the current n_left with the state; here its form
    args = {k: meta[k] for k in KEYS if k not in ("system", "N", "h", "seed", "window")}
    clean = settings(system, meta["N"], meta["h"], window=None, n_left=None, **args)
    win = meta["window"]
    if not isinstance(win, list) or len(win) != 2:
        raise ValueError(f"meta.window must be a pair, got {win!r}")
    clean["window"] = [integer("window[0]", win[0], lo=0, hi=clean["N"]),
                       integer("window[1]", win[1], lo=0, hi=clean["N"])]
    for k in clean:
        if clean[k] != meta[k]:
            raise ValueError(f"meta.{k} = {meta[k]!r} is not a resolved setting "
                             f"(expected {clean[k]!r})")
    clean["seed"] = meta["seed"]
    return clean
