"""Checkpoints of a :class:`particles.Simulation`: writing, reading and refusing.

A checkpoint is an ``.npz`` archive holding a format tag (``format``: name and version),
the run's settings (``meta``, JSON), the recorded samples (``eps``: time and the
occupation of every compartment) and every array of the engine's
:class:`particles._state.State` under its own name. It is written to a temporary file
and renamed, so a reader never sees half a file.

Reading trusts nothing: numba kernels do not check bounds, so a file whose arrays were cut,
edited or corrupted could read out of bounds, run silently wrong or crash the process.
:func:`read` refuses, with :class:`CheckpointError` and a message saying what is wrong,

* anything that is not a sanddemon checkpoint (random bytes, text, an empty or truncated
  file, a foreign ``.npz`` or ``.npy``);
* settings that do not pass the constructor's own validation, or that imply other
  parameter arrays than the ones stored;
* an array of the wrong dtype or shape (against N and the grid of the settings), with
  NaN or infinite entries where none can be, or out of its range;
* a state that breaks the invariants the engine keeps: discs inside the box, inside
  their own compartment and outside the dividers unless in a slit channel that bounds
  it, no two overlapping (a k-d tree, O(N log N); periodic in a ring), side / channel /
  cell flags and the cell lists agreeing with the positions, the event queue and its
  tournament tree consistent, the occupations equal to the discs in each compartment
  and n_left inside the window.

Older files are converted on reading and then checked the same way: format version 1
(written before the tag existed, with the engine's old array names; its
horizontal-impulse ledger starts at zero), version 2 (two compartments or the column,
before K compartments: one n_left instead of the occupations, crossings of the right
side indexed by n_left) and version 3 (the index fields, ``_state.INDEX_FIELDS``, in
int64 rather than int32).
"""

import json
import os

import numpy as np

from reduced.core.system import System
from reduced.core.validation import memory_limit

from . import _layout as L
from ._state import FIELDS, INDEX_FIELDS, dividers_of, dtype_of, shapes, state_type, tree_width

FORMAT = "sanddemon.particles.Simulation"
VERSION = 4
_V2_FIELDS = frozenset(("x", "z", "vx", "vz", "t_disc", "t_collided", "version", "side",
                        "in_slit", "cell", "cell_next", "cell_prev", "cell_head",
                        "event_time", "event_kind", "event_arg", "partner_version",
                        "next_time", "next_kind", "next_arg", "tree", "prm", "iprm", "slits",
                        "clock", "ist", "counts", "prof", "occ_time", "crossed", "reflected"))
_MAX_META_BYTES = 1 << 20  # the settings are a few hundred bytes of JSON
_HEADER_BYTES = 4096  # allowance for an .npy header above the data it describes
_OVERLAP_TOL = 1e-6  # relative to r: round-off contacts of a valid run are ~1e-12 r

_V1_NAMES = {"tl": "t_disc", "lastc": "t_collided", "cnt": "version", "chan": "in_slit",
             "head": "cell_head", "nxt": "cell_next", "prv": "cell_prev",
             "et": "next_time", "ek": "next_kind", "ej": "next_arg", "ec": "partner_version",
             "pt": "event_time", "pk": "event_kind", "pj": "event_arg"}
_V1_ARRAYS = frozenset(("x", "z", "vx", "vz", "side", "cell", "tree", "prm", "iprm", "clock",
                        "ist", "counts", "prof", "occ_time", "cross_out")) | set(_V1_NAMES)


class CheckpointError(ValueError):
    """A file that is not a sanddemon disc checkpoint, or one that is damaged or
    inconsistent; the message says which and what is wrong."""


def write(path, meta, state, eps):
    """Write ``state`` (a State or RingState), ``meta`` (JSON-able settings) and the
    samples ``eps`` ((1 + K, n) array) to ``path`` atomically."""
    tmp = f"{os.fspath(path)}.{os.getpid()}.tmp.npz"
    tag = json.dumps({"format": FORMAT, "version": VERSION})
    try:
        np.savez_compressed(tmp, format=np.array(tag), meta=np.array(json.dumps(meta)),
                            eps=eps, **state._asdict())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def read(path, validate_meta, expected_parameters):
    """(meta, state, samples) from ``path``.

    ``validate_meta(meta)`` returns the settings cleaned by the constructor's rules (or
    raises ValueError); ``expected_parameters(meta)`` the (prm, iprm, slits, bounds,
    links) arrays they imply. Raises :class:`CheckpointError` for anything else than a
    valid checkpoint; a missing or unreadable path raises the usual OSError."""
    where = os.fspath(path)
    tag, meta, arrays, eps = _read_raw(where)
    version = tag["version"]
    try:
        if version < 3:
            meta = _meta_from_v2(meta, version)
        clean = validate_meta(meta)
    except (ValueError, TypeError, KeyError) as err:
        raise CheckpointError(f"{where}: invalid sanddemon checkpoint: its settings are "
                              f"invalid: {err}") from None
    fixed = expected_parameters(clean)
    if version < 3:
        try:
            if version == 1:
                arrays = _from_v1(arrays, clean)
            arrays, eps = _from_v2(arrays, eps, clean, fixed)
        except (ValueError, IndexError, TypeError):
            raise _bad(where, f"its version-{version} arrays have unexpected shapes") from None
    if version < 4:
        arrays = _from_v3(where, arrays)
    _check_arrays(where, clean, arrays, eps, fixed)
    state = state_type(clean["ring"])(**{k: arrays[k] for k in FIELDS})
    _check_state(where, clean, state)
    return clean, state, eps


def _meta_from_v2(meta, version):
    """The settings of a version-1 or -2 file (two compartments or the column) in the
    current form: K, ring, the initial counts, no pair tables; version 1 had no window."""
    m = dict(meta)
    N = m.get("N")
    two = m.get("mode") == "two-compartment"
    if version == 1:
        m["window"] = [0, N] if two else [N, N]
    n_left = m.pop("n_left", None)
    if not isinstance(n_left, int) or isinstance(n_left, bool):
        raise ValueError(f"meta.n_left must be an integer, got {n_left!r}")
    m.update(K=2 if two else 1, ring=False, pair_rates=False,
             n_initial=[n_left, N - n_left] if two else [n_left])
    return m


def _from_v2(a, eps, meta, fixed):
    """Arrays of format version 2 (one divider at most) re-laid out as version 3."""
    _, _, _, bounds, links = fixed
    K, N = meta["K"], meta["N"]
    two = K == 2
    out = dict(a)
    prm, iprm, clock, ist = (np.asarray(out[k]) for k in ("prm", "iprm", "clock", "ist"))
    if prm.shape != (13,) or iprm.shape != (9,) or clock.shape != (12,) or ist.shape != (8,):
        raise ValueError("parameter arrays")
    out["prm"] = np.concatenate([prm, [K * System(**meta["system"]).W]])
    mode = {1: 2, 0: 1}.get(int(iprm[2]), -1)  # version 2's MODE_TWO, MODE_COLUMN
    out["iprm"] = np.array([iprm[0], iprm[1], mode, 0, *iprm[3:9], 0], dtype=iprm.dtype)
    out["clock"] = clock[[0, 2, 3, 4, 5, 7, 8, 9, 10, 11]]
    out["ist"] = ist[1:]
    D = dividers_of(K, False)
    out["t_changed"] = np.full(K, clock[1])
    out["max_offset"] = np.full(D, clock[6])
    n_left = ist[0]
    out["occupation"] = np.array([n_left, N - n_left] if two else [n_left], dtype=ist.dtype)
    out["bounds"], out["links"] = bounds.copy(), links.copy()
    out["prof"] = out["prof"][:K]
    occ = out["occ_time"]
    out["occ_time"] = np.stack([occ, occ[::-1]]) if two else occ[None]
    for k in ("crossed", "reflected"):  # version 2 indexed both sides by n_left
        v = out[k]
        out[k] = np.stack([v[:, 0], v[:, 1, ::-1]], axis=1) if v.ndim == 3 else v
    for kind, arg in (("event_kind", "event_arg"), ("next_kind", "next_arg")):
        # version 2 did not say which face a divider event was for: the side it moves to
        hit = out[kind] == L.EV_DIVIDER
        out[arg] = np.where(hit, (np.asarray(out["vx"]) > 0).astype(np.int64), out[arg])
    out["pair_time"] = np.zeros((0, 0, 0))
    out["pair_crossed"] = np.zeros((0, 2, 0, 0), np.int64)
    out["t_pair"] = np.zeros(0)
    if eps.ndim == 2 and eps.shape[0] == 2:
        eps = np.vstack([eps, N - eps[1:2]]) if two else eps
    return out, eps


def _not_ours(where, why):
    return CheckpointError(f"{where}: not a sanddemon checkpoint ({why})")


def _read_raw(where):
    """The tag, the settings and the arrays, or CheckpointError for a foreign file."""
    try:
        f = np.load(where, allow_pickle=False)
    except (FileNotFoundError, IsADirectoryError, PermissionError):
        raise
    except Exception as err:  # anything a foreign or damaged file makes numpy raise
        raise _not_ours(where, f"{type(err).__name__}: {err}") from None
    if not isinstance(f, np.lib.npyio.NpzFile):
        raise _not_ours(where, "a single numpy array, not an archive")
    try:
        with f:
            files = set(f.files)
            if "format" in files:
                tag = _json(where, f, "format")
                if not (isinstance(tag, dict) and tag.get("format") == FORMAT):
                    raise _not_ours(where, f"format tag {str(tag)[:80]!r}")
                version = tag.get("version")
                if version not in (2, 3, VERSION) or isinstance(version, bool):
                    raise CheckpointError(f"{where}: sanddemon checkpoint of format version "
                                          f"{version!r}; this version reads 1 to {VERSION}")
                names = set(FIELDS) if version >= 3 else set(_V2_FIELDS)
            elif files >= _V1_ARRAYS | {"meta", "eps"}:
                tag, names = {"format": FORMAT, "version": 1}, _V1_ARRAYS
            else:
                raise _not_ours(where, f"an archive of {sorted(files)[:8]}")
            missing = (names | {"meta", "eps"}) - files
            if missing:
                raise CheckpointError(f"{where}: invalid sanddemon checkpoint: missing "
                                      f"arrays {sorted(missing)}")
            meta = _json(where, f, "meta")
            if not isinstance(meta, dict) or not isinstance(meta.get("N"), int):
                raise CheckpointError(f"{where}: invalid sanddemon checkpoint: meta is not "
                                      f"a dict with an integer N")
            limit = memory_limit()
            for k in names | {"eps"}:
                size = f.zip.getinfo(k + ".npy").file_size
                if size > limit:  # refuse before numpy allocates what a header claims
                    raise CheckpointError(f"{where}: invalid sanddemon checkpoint: array {k} "
                                          f"holds {size} bytes, more than N = {meta['N']} "
                                          f"allows")
            arrays = {k: f[k] for k in names}
            eps = f["eps"]
    except CheckpointError:
        raise
    except Exception as err:  # a truncated or corrupt member
        raise _not_ours(where, f"unreadable archive: {type(err).__name__}: {err}") from None
    return tag, meta, arrays, eps


def _json(where, f, key):
    if f.zip.getinfo(key + ".npy").file_size > _MAX_META_BYTES:
        raise _not_ours(where, f"{key} is too large")
    raw = f[key]
    if raw.dtype.kind != "U" or raw.ndim != 0:
        raise _not_ours(where, f"{key} is not a text entry")
    try:
        return json.loads(str(raw))
    except ValueError as err:
        raise _not_ours(where, f"{key} is not JSON: {err}") from None


def _from_v1(a, meta):
    """Arrays of format version 1 renamed and re-laid out as version 2."""
    two = meta["mode"] == "two-compartment"
    out = {_V1_NAMES.get(k, k): v for k, v in a.items()}
    old = np.asarray(out["prm"], float)
    if old.shape != (15,):
        raise ValueError("prm")
    out["prm"] = old[[0, 1, 2, 3, 6, 7, 8, 9, 10, 11, 12, 13, 14]]
    out["slits"] = old[None, 4:6].copy() if two else np.zeros((0, 2))
    iprm = np.asarray(out["iprm"])
    out["iprm"] = (np.concatenate([iprm, np.array(meta["window"], iprm.dtype)]) if iprm.ndim == 1
                   else iprm)
    for k, extra in (("clock", 2), ("counts", 1)):
        v = out[k]
        out[k] = np.concatenate([v, np.zeros(extra, v.dtype)]) if v.ndim == 1 else v
    if out["ist"].shape == (8,):  # version 1 kept the last call's buffer fill (ist[1])
        out["ist"] = out["ist"].copy()
        out["ist"][1] = 0
    cross = out.pop("cross_out")
    out["crossed"] = cross[None] if two else np.zeros((0,) + cross.shape, cross.dtype)
    out["reflected"] = np.zeros_like(out["crossed"])
    return out


def _from_v3(where, arrays):
    """Arrays of format versions 1 to 3 (every index field int64) with the index fields
    as int32; values an int32 cannot hold are refused, not wrapped."""
    out = dict(arrays)
    lo, hi = np.iinfo(np.int32).min, np.iinfo(np.int32).max
    for k in INDEX_FIELDS:
        v = out.get(k)
        if v is None or v.dtype != np.int64:
            continue  # missing or of a wrong dtype: _check_arrays names it
        if v.size and (v.min() < lo or v.max() > hi):
            raise _bad(where, f"{k} holds values outside the int32 range of an index")
        out[k] = v.astype(np.int32)
    return out


def _bad(where, what):
    return CheckpointError(f"{where}: invalid sanddemon checkpoint: {what}")


def _check_arrays(where, meta, a, eps, fixed):
    """dtype, shape, finiteness and ranges of every array; the fixed parameters as the
    settings imply them."""
    prm, iprm, slits, bounds, links = fixed
    N, K, ring = meta["N"], meta["K"], meta["ring"]
    D = dividers_of(K, ring)
    cells = int(iprm[L.NX] * iprm[L.NZ])
    want = shapes(N, tree_width(N), cells, int(iprm[L.NPROF]), K, ring, meta["pair_rates"])
    for k in FIELDS:
        v = a[k]
        dtype = dtype_of(k)
        if v.dtype != dtype:
            raise _bad(where, f"{k} has dtype {v.dtype}, expected {np.dtype(dtype)}")
        if v.shape != want[k]:
            raise _bad(where, f"{k} has shape {v.shape}, expected {want[k]} for N = {N}, "
                              f"K = {K} and the grid of its settings")
    for k, ref in (("prm", prm), ("iprm", iprm), ("slits", slits), ("bounds", bounds),
                   ("links", links)):
        if not np.array_equal(a[k], ref):
            raise _bad(where, f"{k} does not match the settings in meta (N, K, h, system, "
                              f"grid, window, ...)")
    for k in ("x", "z", "vx", "vz", "t_disc", "clock", "t_changed", "max_offset", "prof",
              "occ_time", "pair_time", "t_pair"):
        if not np.all(np.isfinite(a[k])):
            raise _bad(where, f"{k} holds NaN or infinite values")
    t = a["clock"][L.T]
    if not t >= 0.0 or not np.all(a["t_disc"] <= t):
        raise _bad(where, "disc clocks t_disc lie after the simulation time")
    if np.any(a["t_changed"] > t) or np.any(a["t_pair"] > t):
        raise _bad(where, "occupation clocks t_changed or t_pair lie after the simulation time")
    if np.any(np.isnan(a["t_collided"])) or np.any(a["t_collided"] > t):
        raise _bad(where, "t_collided holds NaN or times after the simulation time")
    for k, lo, hi in (("version", 0, None), ("side", 0, K - 1), ("in_slit", 0, D),
                      ("cell", 0, cells - 1), ("cell_next", -1, N - 1),
                      ("cell_prev", -1, N - 1), ("cell_head", -1, N - 1),
                      ("event_kind", L.EV_PAIR, L.EV_EXIT), ("next_kind", 0, L.EV_CELL),
                      ("partner_version", 0, None), ("tree", 0, tree_width(N) - 1),
                      ("counts", 0, None), ("occupation", 0, N), ("crossed", 0, None),
                      ("reflected", 0, None), ("pair_crossed", 0, None)):
        v = a[k]
        if v.size and (v.min() < lo or (hi is not None and v.max() > hi)):
            raise _bad(where, f"{k} holds values outside [{lo}, {hi if hi is not None else 'inf'}]")
    if (np.any(a["prof"] < 0) or np.any(a["occ_time"] < 0) or np.any(a["pair_time"] < 0)
            or np.any(a["max_offset"] < 0)):
        raise _bad(where, "negative profile sums, occupation times or slit offsets")
    ist = a["ist"]
    if ist[L.FILL] != 0 or min(ist[L.SAMPLE_K], ist[L.PROF_SAMPLES], ist[L.VIOLATIONS]) < 0:
        raise _bad(where, "ist holds invalid counters")
    if not (-1 <= ist[L.LAST_J] < N and -1 <= ist[L.LAST_KIND] <= L.EV_CELL and 0 <= ist[L.LAST_I] < N):
        raise _bad(where, "ist holds an invalid last event")
    if eps.dtype != np.float64 or eps.ndim != 2 or eps.shape[0] != 1 + K:
        raise _bad(where, f"eps has dtype {eps.dtype} and shape {eps.shape}, expected float64 "
                          f"({1 + K}, n)")
    if not np.all(np.isfinite(eps)) or np.any(np.diff(eps[0]) <= 0) or np.any(eps[0] > t):
        raise _bad(where, "eps holds non-finite or unordered sample times")
    n = eps[1:]
    if np.any((n < 0) | (n > N) | (n != np.round(n))) or np.any(n.sum(axis=0) != N):
        raise _bad(where, "eps holds occupations that are not counts in [0, N] summing to N")


def _check_state(where, meta, s):
    """The invariants of a running engine (see the module docstring)."""
    N, K, ring = meta["N"], meta["K"], meta["ring"]
    prm, iprm = s.prm, s.iprm
    r, g, t = prm[L.R], prm[L.G], s.clock[L.T]
    tol = _OVERLAP_TOL * r
    dt = t - s.t_disc
    x = s.x + s.vx * dt
    z = s.z + (s.vz - 0.5 * g * dt) * dt
    if np.any(z < r - tol) or np.any(x < prm[L.XLO] - tol) or np.any(x > prm[L.XHI] + tol):
        raise _bad(where, "a disc centre lies outside the box")
    held = np.bincount(s.side, minlength=K)
    if not np.array_equal(s.occupation, held):
        raise _bad(where, f"the occupations {s.occupation.tolist()} disagree with the discs "
                          f"in each compartment {held.tolist()}")
    n_left = int(held[0])
    if not iprm[L.WIN_LO] <= n_left <= iprm[L.WIN_HI]:
        raise _bad(where, f"n_left = {n_left} lies outside the window")
    if K > 1:
        b = s.bounds[s.side]
        if np.any((x < b[:, L.LINE_LO] - tol) | (x > b[:, L.LINE_HI] + tol)):
            raise _bad(where, "a side flag disagrees with its disc's position")
        chan = s.in_slit > 0
        d = np.where(chan, s.in_slit - 1, 0)
        ends = s.links[s.side]
        high = chan & (ends[:, L.LINK_HI] == d)
        if np.any(chan & ~high & (ends[:, L.LINK_LO] != d)):
            raise _bad(where, "a disc is flagged in the slit channel of a divider that does "
                              "not bound its compartment")
        off = np.where(high, b[:, L.LINE_HI] - x, x - b[:, L.LINE_LO])
        h, half = s.slits[d, L.SLIT_H], s.slits[d, L.SLIT_HALF]
        if np.any(chan & ((off > r + tol) | (np.abs(z - h) > half + tol))):
            raise _bad(where, "a disc flagged inside the slit channel lies outside it")
        if np.any(~chan & ((x < b[:, L.FACE_LO] - tol) | (x > b[:, L.FACE_HI] + tol))):
            raise _bad(where, "a disc centre lies inside the divider")
    nx, nz = iprm[L.NX], iprm[L.NZ]
    ix, iz = s.cell % nx, s.cell // nx
    x0 = prm[L.X0] + ix * prm[L.CW]
    off = ((x < x0 - tol) | (x > x0 + prm[L.CW] + tol) | (z < iz * prm[L.CH] - tol)
           | ((iz < nz - 1) & (z > (iz + 1) * prm[L.CH] + tol)))
    if np.any(off):
        raise _bad(where, f"disc {int(np.argmax(off))} is not in the cell it is listed in")
    _check_cells(where, s, N)
    if N > 1:
        _check_overlap(where, x, z, r, tol, prm[L.PERIOD] if ring else None, prm[L.X0])
    _check_queue(where, s, N, t)


def _check_overlap(where, x, z, r, tol, period, x0):
    """No two discs closer than 2r (less a round-off tolerance); through the seam of a
    ring."""
    from scipy.spatial import cKDTree
    if period is None:
        tree = cKDTree(np.column_stack([x, z]))
    else:
        top = float(z.max()) + 8.0 * r  # z is not periodic: a box taller than the gas
        tree = cKDTree(np.column_stack([np.mod(x - x0, period), z]), boxsize=[period, 2 * top])
    pairs = tree.query_pairs(2.0 * r - tol, output_type="ndarray")
    if len(pairs):
        i, j = pairs[0]
        dx = x[i] - x[j]
        if period is not None:
            dx -= period * np.round(dx / period)
        d = float(np.hypot(dx, z[i] - z[j]))
        raise _bad(where, f"discs {i} and {j} overlap (distance {d:.6g} < 2r = {2 * r:g})")


def _check_cells(where, s, N):
    """Every disc in exactly the list of its own cell, the lists doubly linked."""
    nxt, prv, cell, head = s.cell_next, s.cell_prev, s.cell, s.cell_head
    ok = np.ones(N, bool)
    has_next = nxt >= 0
    ok[has_next] &= (prv[nxt[has_next]] == np.flatnonzero(has_next)) & (cell[nxt[has_next]] == cell[has_next])
    first = prv < 0
    ok[first] &= head[cell[first]] == np.flatnonzero(first)
    used = head >= 0
    if not np.all(ok) or not np.all(prv[head[used]] == -1) or not np.all(cell[head[used]] == np.flatnonzero(used)):
        raise _bad(where, "the cell lists are inconsistent")
    seen = 0
    for c in np.flatnonzero(used):  # walk each list: no cycle, every disc reached once
        k = head[c]
        while k >= 0 and seen <= N:
            seen += 1
            k = nxt[k]
    if seen != N:
        raise _bad(where, "the cell lists do not hold every disc exactly once")


def _check_queue(where, s, N, t):
    """Pending events in the future, partners valid, next events agreeing with the
    physical ones, the tournament tree as a fresh build makes it."""
    from ._engine import tree_build
    et, pt = s.next_time, s.event_time
    if np.any(np.isnan(et)) or np.any(et[:N] < t) or np.any(et[N:] != np.inf):
        raise _bad(where, "next_time holds NaN, past times or a wrong padding")
    if np.any(np.isnan(pt)) or np.any(pt < t):
        raise _bad(where, "event_time holds NaN or past times")
    idx = np.arange(N)
    pair = s.event_kind == L.EV_PAIR
    arg = s.event_arg
    if np.any(pair & ((arg < 0) | (arg >= N) | (arg == idx))):
        raise _bad(where, "a pair event names an invalid partner")
    if np.any(~pair & ((arg < -1) | (arg > 1))):
        raise _bad(where, "event_arg holds an invalid wall or edge")
    if np.any(pair & (s.partner_version > s.version[np.where(pair, arg, 0)])):
        raise _bad(where, "a pair event was predicted against a future version of its partner")
    cellev = s.next_kind == L.EV_CELL
    same = ((et[:N] == pt) & (s.next_kind == s.event_kind) & (s.next_arg == arg))
    if np.any(~cellev & ~same) or np.any(cellev & ((s.next_arg < 0) | (s.next_arg > 3) | (et[:N] > pt))):
        raise _bad(where, "the next events disagree with the physical events")
    fresh = np.zeros_like(s.tree)
    tree_build(fresh, et.copy())
    if not np.array_equal(fresh[1:], s.tree[1:]):
        raise _bad(where, "the event tree is inconsistent with next_time")
