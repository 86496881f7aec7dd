"""Checkpoints of a :class:`particles.Simulation`: writing, reading and refusing.

A checkpoint is an ``.npz`` archive holding a format tag (``format``: name and version),
the run's settings (``meta``, JSON), the recorded eps series (``eps``) and every array of
the engine's :class:`particles._state.State` under its own name. It is written to a
temporary file and renamed, so a reader never sees half a file.

Reading trusts nothing: numba kernels do not check bounds, so a file whose arrays were cut,
edited or corrupted could read out of bounds, run silently wrong or crash the process.
:func:`read` refuses, with :class:`CheckpointError` and a message saying what is wrong,

* anything that is not a sanddemon checkpoint (random bytes, text, an empty or truncated
  file, a foreign ``.npz`` or ``.npy``);
* settings that do not pass the constructor's own validation, or that imply other
  parameter arrays than the ones stored;
* an array of the wrong dtype or shape (against N and the grid of the settings), with
  NaN or infinite entries where none can be, or out of its range;
* a state that breaks the invariants the engine keeps: discs inside the box and outside
  the divider, no two overlapping (a k-d tree, O(N log N)), side / channel / cell flags
  and the cell lists agreeing with the positions, the event queue and its tournament tree
  consistent, n_left equal to the discs on the left and inside the window.

Files of format version 1 (written before the tag existed, with the engine's old array
names) are converted on reading and then checked the same way; their horizontal-impulse
ledger (new in version 2) starts at zero.
"""

import json
import os

import numpy as np

from reduced.validation import memory_limit

from . import _layout as L
from ._state import FIELDS, FLOAT_FIELDS, State, shapes, tree_width

FORMAT = "sanddemon.particles.Simulation"
VERSION = 2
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
    """Write ``state`` (a State), ``meta`` (JSON-able settings) and ``eps`` ((2, n)
    array) to ``path`` atomically."""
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
    """(meta, State, eps) from ``path``.

    ``validate_meta(meta)`` returns the settings cleaned by the constructor's rules (or
    raises ValueError); ``expected_parameters(meta)`` the (prm, iprm, slits) arrays they
    imply. Raises :class:`CheckpointError` for anything else than a valid checkpoint;
    a missing or unreadable path raises the usual OSError."""
    where = os.fspath(path)
    tag, meta, arrays, eps = _read_raw(where)
    version = tag["version"]
    if version == 1:
        full = [0, meta["N"]] if meta.get("mode") == "two-compartment" else [meta["N"]] * 2
        meta = dict(meta, window=full)
    try:
        clean = validate_meta(meta)
    except (ValueError, TypeError, KeyError) as err:
        raise CheckpointError(f"{where}: invalid sanddemon checkpoint: its settings are "
                              f"invalid: {err}") from None
    if version == 1:
        try:
            arrays = _from_v1(arrays, clean)
        except (ValueError, IndexError):
            raise _bad(where, "its version-1 parameter arrays have unexpected shapes") from None
    prm, iprm, slits = expected_parameters(clean)
    _check_arrays(where, clean, arrays, eps, prm, iprm, slits)
    state = State(**{k: arrays[k] for k in FIELDS})
    _check_state(where, clean, state)
    return clean, state, eps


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
                if version != VERSION:
                    raise CheckpointError(f"{where}: sanddemon checkpoint of format version "
                                          f"{version!r}; this version reads 1 and {VERSION}")
                names = set(FIELDS)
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
    if out["ist"].shape == (L.N_IST,):  # version 1 kept the last call's buffer fill
        out["ist"] = out["ist"].copy()
        out["ist"][L.EPS_FILL] = 0
    cross = out.pop("cross_out")
    out["crossed"] = cross[None] if two else np.zeros((0,) + cross.shape, cross.dtype)
    out["reflected"] = np.zeros_like(out["crossed"])
    return out


def _bad(where, what):
    return CheckpointError(f"{where}: invalid sanddemon checkpoint: {what}")


def _check_arrays(where, meta, a, eps, prm, iprm, slits):
    """dtype, shape, finiteness and ranges of every array; the fixed parameters as the
    settings imply them."""
    N = meta["N"]
    cells = int(iprm[L.NX] * iprm[L.NZ])
    want = shapes(N, tree_width(N), cells, int(iprm[L.NPROF]), slits.shape[0])
    for k in FIELDS:
        v = a[k]
        dtype = np.float64 if k in FLOAT_FIELDS else np.int64
        if v.dtype != dtype:
            raise _bad(where, f"{k} has dtype {v.dtype}, expected {np.dtype(dtype)}")
        if v.shape != want[k]:
            raise _bad(where, f"{k} has shape {v.shape}, expected {want[k]} for N = {N} and "
                              f"the grid of its settings")
    for k, ref in (("prm", prm), ("iprm", iprm), ("slits", slits)):
        if not np.array_equal(a[k], ref):
            raise _bad(where, f"{k} does not match the settings in meta (N, h, system, grid, "
                              f"window, ...)")
    for k in ("x", "z", "vx", "vz", "t_disc", "clock", "prof", "occ_time"):
        if not np.all(np.isfinite(a[k])):
            raise _bad(where, f"{k} holds NaN or infinite values")
    t = a["clock"][L.T]
    if not t >= 0.0 or not np.all(a["t_disc"] <= t):
        raise _bad(where, "disc clocks t_disc lie after the simulation time")
    if np.any(np.isnan(a["t_collided"])) or np.any(a["t_collided"] > t):
        raise _bad(where, "t_collided holds NaN or times after the simulation time")
    for k, lo, hi in (("version", 0, None), ("side", 0, 1), ("in_slit", 0, 1),
                      ("cell", 0, cells - 1), ("cell_next", -1, N - 1),
                      ("cell_prev", -1, N - 1), ("cell_head", -1, N - 1),
                      ("event_kind", L.EV_PAIR, L.EV_EXIT), ("next_kind", 0, L.EV_CELL),
                      ("partner_version", 0, None), ("tree", 0, tree_width(N) - 1),
                      ("counts", 0, None), ("crossed", 0, None), ("reflected", 0, None)):
        v = a[k]
        if v.size and (v.min() < lo or (hi is not None and v.max() > hi)):
            raise _bad(where, f"{k} holds values outside [{lo}, {hi if hi is not None else 'inf'}]")
    if np.any(a["prof"] < 0) or np.any(a["occ_time"] < 0):
        raise _bad(where, "negative profile sums or occupation times")
    ist = a["ist"]
    if ist[L.EPS_FILL] != 0 or min(ist[L.SAMPLE_K], ist[L.PROF_SAMPLES], ist[L.VIOLATIONS]) < 0:
        raise _bad(where, "ist holds invalid counters")
    if not (-1 <= ist[L.LAST_J] < N and -1 <= ist[L.LAST_KIND] <= L.EV_CELL and 0 <= ist[L.LAST_I] < N):
        raise _bad(where, "ist holds an invalid last event")
    if eps.dtype != np.float64 or eps.ndim != 2 or eps.shape[0] != 2:
        raise _bad(where, f"eps has dtype {eps.dtype} and shape {eps.shape}, expected float64 (2, n)")
    if not np.all(np.isfinite(eps)) or np.any(np.diff(eps[0]) <= 0) or np.any(eps[0] > t):
        raise _bad(where, "eps holds non-finite or unordered sample times")
    if np.any((eps[1] < 0) | (eps[1] > N) | (eps[1] != np.round(eps[1]))):
        raise _bad(where, "eps holds n_left values that are not counts in [0, N]")


def _check_state(where, meta, s):
    """The invariants of a running engine (see the module docstring)."""
    N = meta["N"]
    prm, iprm = s.prm, s.iprm
    r, g, t = prm[L.R], prm[L.G], s.clock[L.T]
    two = iprm[L.MODE] == L.MODE_TWO
    tol = _OVERLAP_TOL * r
    dt = t - s.t_disc
    x = s.x + s.vx * dt
    z = s.z + (s.vz - 0.5 * g * dt) * dt
    if np.any(z < r - tol) or np.any(x < prm[L.XLO] - tol) or np.any(x > prm[L.XHI] + tol):
        raise _bad(where, "a disc centre lies outside the box")
    n_left = int(np.sum(s.side == 0)) if two else N
    if s.ist[L.N_LEFT] != n_left:
        raise _bad(where, f"n_left = {s.ist[L.N_LEFT]} but {n_left} discs are on the left")
    if not iprm[L.WIN_LO] <= n_left <= iprm[L.WIN_HI]:
        raise _bad(where, f"n_left = {n_left} lies outside the window")
    if two:
        h, half = s.slits[0]
        right = s.side == 1
        if np.any(right & (x < -tol)) or np.any(~right & (x > tol)):
            raise _bad(where, "a side flag disagrees with its disc's position")
        chan = s.in_slit == 1
        if np.any(chan & ((np.abs(x) > r + tol) | (np.abs(z - h) > half + tol))):
            raise _bad(where, "a disc flagged inside the slit channel lies outside it")
        if np.any(~chan & (np.abs(x) < r - tol)):
            raise _bad(where, "a disc centre lies inside the divider")
    elif np.any(s.side != 0) or np.any(s.in_slit != 0):
        raise _bad(where, "side or channel flags set in column mode")
    nx, nz = iprm[L.NX], iprm[L.NZ]
    ix, iz = s.cell % nx, s.cell // nx
    x0 = prm[L.X0] + ix * prm[L.CW]
    off = ((x < x0 - tol) | (x > x0 + prm[L.CW] + tol) | (z < iz * prm[L.CH] - tol)
           | ((iz < nz - 1) & (z > (iz + 1) * prm[L.CH] + tol)))
    if np.any(off):
        raise _bad(where, f"disc {int(np.argmax(off))} is not in the cell it is listed in")
    _check_cells(where, s, N)
    if N > 1:
        from scipy.spatial import cKDTree
        pairs = cKDTree(np.column_stack([x, z])).query_pairs(2.0 * r - tol, output_type="ndarray")
        if len(pairs):
            i, j = pairs[0]
            d = float(np.hypot(x[i] - x[j], z[i] - z[j]))
            raise _bad(where, f"discs {i} and {j} overlap (distance {d:.6g} < 2r = {2 * r:g})")
    _check_queue(where, s, N, t)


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
