"""Checkpoints: a loaded state continues exactly, and every file that is not a valid
checkpoint is refused with CheckpointError (a ValueError) saying what is wrong, before
any kernel touches it. Each damaged file is made from a valid one by one edit."""

import json
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from particles import CheckpointError, Simulation
from reduced import System

SYSTEM = System(r=0.01, e=0.9, v_b=0.149, W=0.4, S=0.04)
DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    sim = Simulation(SYSTEM, 60, 0.12, rng=3, sample_dt=0.2)
    sim.run(t=3.0, progress=False)
    path = tmp_path_factory.mktemp("ck") / "ok.npz"
    sim.save(path)
    return sim, path


def _arrays(path):
    with np.load(path) as f:
        return {k: f[k].copy() for k in f.files}


def _write(tmp_path, arrays, name="bad.npz"):
    p = tmp_path / name
    np.savez(p, **arrays)
    return p


def test_format_tag_and_exact_resume(saved, tmp_path):
    sim, path = saved
    a = _arrays(path)
    assert json.loads(str(a["format"])) == {"format": "sanddemon.particles.Simulation",
                                             "version": 4}
    b = Simulation.load(path)
    twin = sim.copy(history=True)
    twin.run(t=2.0, progress=False)
    b.run(t=2.0, progress=False)
    pd.testing.assert_frame_equal(twin.snapshot(), b.snapshot(), check_exact=True)
    pd.testing.assert_frame_equal(twin.eps, b.eps, check_exact=True)
    assert twin.counts == b.counts and b.window == (0, 60)


@pytest.mark.parametrize("content", [b"", b"hello, world\n", bytes(range(256)) * 8,
                                     b"PK\x03\x04" + b"\x00" * 40])
def test_garbage_is_not_a_checkpoint(tmp_path, content):
    p = tmp_path / "junk.npz"
    p.write_bytes(content)
    with pytest.raises(CheckpointError, match="not a sanddemon checkpoint"):
        Simulation.load(p)


def test_foreign_archives_and_truncation(saved, tmp_path):
    _, path = saved
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, a=np.arange(3), meta=np.array("{}"))
    npy = tmp_path / "one.npy"
    np.save(npy, np.arange(5))
    raw = path.read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(raw[: len(raw) // 2])  # a kill while writing a checkpoint in place
    for p in (foreign, npy, cut):
        with pytest.raises(CheckpointError, match="not a sanddemon checkpoint"):
            Simulation.load(p)
    tagged = tmp_path / "tagged.npz"
    np.savez(tagged, format=np.array('{"format": "something.else", "version": 2}'))
    with pytest.raises(CheckpointError, match="not a sanddemon checkpoint"):
        Simulation.load(tagged)
    assert issubclass(CheckpointError, ValueError)
    with pytest.raises(FileNotFoundError):
        Simulation.load(tmp_path / "missing.npz")


def _edit(a, **changes):
    b = dict(a)
    b.update(changes)
    return b


def _meta(a, **changes):
    m = json.loads(str(a["meta"]))
    m.update(changes)
    return np.array(json.dumps(m))


def test_damaged_checkpoints_say_what_is_wrong(saved, tmp_path):
    _, path = saved
    a = _arrays(path)
    x_nan = a["x"].copy()
    x_nan[5] = np.nan
    x_out = a["x"].copy()
    x_out[5] = 1.0  # beyond the side wall at W - r
    side = a["side"].copy()
    side[np.flatnonzero(side == 0)[0]] = 1
    tree = a["tree"].copy()
    tree[1] = (tree[1] + 1) % 60
    nxt = a["cell_next"].copy()
    nxt[np.flatnonzero(nxt >= 0)[0]] = -1  # a disc dropped from its cell's list
    partner = a["event_arg"].copy()
    kind = a["event_kind"].copy()
    kind[0], partner[0] = 0, 600
    cases = [
        (_edit(a, x=a["x"][:40]), "x has shape"),
        (_edit(a, meta=_meta(a, N=10)), "n_initial must sum to N = 10"),
        (_edit(a, meta=_meta(a, N=10, n_initial=[5, 5], window=[0, 10])),
         "x has shape \\(60,\\), expected \\(10,\\)"),
        (_edit(a, meta=_meta(a, K=3, mode="compartments", h=[0.12, 0.13],
                             n_initial=[20, 20, 20])), "shape"),
        (_edit(a, meta=_meta(a, h=0.5)), "prm|slits|settings"),
        (_edit(a, meta=_meta(a, mode="three")), "mode"),
        (_edit(a, meta=_meta(a, extra=1)), "keys"),
        (_edit(a, x=x_nan), "x holds NaN"),
        (_edit(a, x=x_out), "outside the box"),
        (_edit(a, side=side), "occupations|side"),
        (_edit(a, tree=tree), "tree"),
        (_edit(a, cell_next=nxt), "cell lists"),
        (_edit(a, event_arg=partner, event_kind=kind), "partner|event"),
        (_edit(a, vx=a["vx"].astype(np.float32)), "dtype"),
        (_edit(a, format=np.array('{"format": "sanddemon.particles.Simulation", "version": 7}')),
         "version 7"),
        (_edit(a, in_slit=np.full(60, 2)), "in_slit"),
        (_edit(a, occupation=a["occupation"][::-1].copy() + [1, -1]), "occupations"),
    ]
    for k, (arrays, what) in enumerate(cases):
        p = _write(tmp_path, arrays, f"bad{k}.npz")
        with pytest.raises(CheckpointError, match=what):
            Simulation.load(p)


def test_overlap_is_found(saved, tmp_path):
    """Move one disc onto another at the state's time (its clock t_disc = t)."""
    sim, path = saved
    a = _arrays(path)
    t = a["clock"][0]
    snap = sim.snapshot()
    i, j = 3, 4
    x, z = a["x"].copy(), a["z"].copy()
    tl, vx, vz = a["t_disc"].copy(), a["vx"].copy(), a["vz"].copy()
    x[j], z[j], tl[j] = snap.x[i] + 0.5 * SYSTEM.r, snap.z[i], t
    vx[j], vz[j] = snap.vx[i], snap.vz[i]
    p = _write(tmp_path, _edit(a, x=x, z=z, t_disc=tl, vx=vx, vz=vz))
    with pytest.raises(CheckpointError, match="overlap|cell|side|divider"):
        Simulation.load(p)


def _as_v2(a):
    """The arrays of a two-compartment version-3 checkpoint in the layout of version 2
    (written here from the version-2 slot tables: one n_left in ist, T_OCC and
    MAX_SLIT_Z in the clock, no period, a MODE slot, both sides' crossings indexed by
    n_left, no per-compartment arrays)."""
    v2 = {k: a[k] for k in ("x", "z", "vx", "vz", "t_disc", "t_collided", "version", "side",
                            "in_slit", "cell", "cell_next", "cell_prev", "cell_head",
                            "event_time", "event_kind", "event_arg", "partner_version",
                            "next_time", "next_kind", "next_arg", "tree", "slits", "counts",
                            "prof", "format", "eps")}
    v2["format"] = np.array('{"format": "sanddemon.particles.Simulation", "version": 2}')
    for k in ("event_arg", "next_arg"):  # version 2 gave no face for divider events
        kind = a["event_kind" if k == "event_arg" else "next_kind"]
        v2[k] = np.where(kind == 3, -1, a[k])
    v2["prm"] = a["prm"][:13]
    i = a["iprm"]  # NX, NZ, NCOMP, RING, STATIC, CHECK, NPROF, M, WIN_LO, WIN_HI, PAIRS
    v2["iprm"] = np.array([i[0], i[1], 1, i[4], i[5], i[6], i[7], i[8], i[9]])
    c = a["clock"]
    v2["clock"] = np.array([c[0], a["t_changed"][0], c[1], c[2], c[3], c[4],
                            a["max_offset"][0], c[5], c[6], c[7], c[8], c[9]])
    v2["ist"] = np.concatenate([[a["occupation"][0]], a["ist"]])
    v2["occ_time"] = a["occ_time"][0]
    for k in ("crossed", "reflected"):
        v2[k] = np.stack([a[k][:, 0], a[k][:, 1, ::-1]], axis=1)
    v2["eps"] = a["eps"][:2]
    meta = json.loads(str(a["meta"]))
    meta["n_left"] = meta.pop("n_initial")[0]
    for k in ("K", "ring", "pair_rates"):
        del meta[k]
    v2["meta"] = np.array(json.dumps(meta))
    return v2


def test_version_1_files_load_and_continue_exactly(saved, tmp_path):
    """The layout written before the format tag (old array names, H and S/2 inside prm,
    no window) is converted on reading: the run continues bit for bit."""
    sim, path = saved
    a = _as_v2(_arrays(path))
    old = {"tl": "t_disc", "lastc": "t_collided", "cnt": "version", "chan": "in_slit",
           "head": "cell_head", "nxt": "cell_next", "prv": "cell_prev", "et": "next_time",
           "ek": "next_kind", "ej": "next_arg", "ec": "partner_version", "pt": "event_time",
           "pk": "event_kind", "pj": "event_arg"}
    v1 = {k: a[v] for k, v in old.items()}
    for k in ("x", "z", "vx", "vz", "side", "cell", "tree", "ist", "prof", "occ_time", "eps"):
        v1[k] = a[k]
    v1["ist"][1] = 17  # version 1 stored the fill of the last kernel call's eps buffer
    prm = a["prm"]
    v1["prm"] = np.concatenate([prm[:4], a["slits"][0], prm[4:]])
    v1["iprm"] = a["iprm"][:7]
    v1["clock"] = a["clock"][:10]
    v1["counts"] = a["counts"][:13]
    v1["cross_out"] = a["crossed"][0]
    meta = json.loads(str(a["meta"]))
    del meta["window"]
    v1["meta"] = np.array(json.dumps(meta))
    b = Simulation.load(_write(tmp_path, v1, "v1.npz"))
    twin = sim.copy()
    twin.run(t=1.0, progress=False)
    b.run(t=1.0, progress=False)
    pd.testing.assert_frame_equal(twin.snapshot(), b.snapshot(), check_exact=True)


def test_version_2_layout_converts_exactly(saved, tmp_path):
    """A state in the version-2 layout loads into the same state: every table and the
    continued run agree bit for bit."""
    sim, path = saved
    b = Simulation.load(_write(tmp_path, _as_v2(_arrays(path)), "v2.npz"))
    twin = sim.copy(history=True)
    for s in (twin, b):
        s.run(t=1.5, progress=False)
    pd.testing.assert_frame_equal(twin.snapshot(), b.snapshot(), check_exact=True)
    pd.testing.assert_frame_equal(twin.crossings(), b.crossings(), check_exact=True)
    pd.testing.assert_frame_equal(twin.eps, b.eps, check_exact=True)
    pd.testing.assert_frame_equal(twin.occupations, b.occupations, check_exact=True)
    assert twin.counts == b.counts and twin.ledger == b.ledger


@pytest.mark.parametrize("name", ["two", "column"])
def test_files_written_by_version_2_load_and_continue_exactly(name):
    """Checkpoints written by the version-2 code (tests/data, a windowed two-compartment
    run with reflections and a column): loaded, they are the state the same seeded run
    of this code reaches (K = 2 and the column are unchanged), and both continue alike."""
    path = DATA / f"checkpoint_v2_{name}.npz"
    system = System(r=0.01, e=0.9, v_b=0.149, W=0.2, S=0.1)
    if name == "two":
        fresh = Simulation(system, 30, 0.3, rng=5, sample_dt=0.25, window=(14, 16),
                           profile_dz=0.05, profile_height=1.0, T0=system.T_inf(30 / 0.2 / 2))
        fresh.run(t=10.0, progress=False)
        assert fresh.reflections > 0 and fresh.counts["slit_crossing"] > 0
    else:
        fresh = Simulation(system, 20, 0.3, mode="column", rng=6, sample_dt=0.25,
                           profile_dz=0.05, profile_height=1.0)
        fresh.run(t=3.0, progress=False)
    old = Simulation.load(path)
    for _ in range(2):
        pd.testing.assert_frame_equal(old.snapshot(), fresh.snapshot(), check_exact=True)
        pd.testing.assert_frame_equal(old.crossings(), fresh.crossings(), check_exact=True)
        pd.testing.assert_frame_equal(old.profiles(), fresh.profiles(), check_exact=True)
        pd.testing.assert_frame_equal(old.eps, fresh.eps, check_exact=True)
        assert old.counts == fresh.counts and old.ledger == fresh.ledger
        assert old.info == fresh.info and old.window == fresh.window
        for s in (old, fresh):
            s.run(t=2.0, progress=False)


def _fresh_v3(name):
    """The seeded runs whose states tests/data/checkpoint_v3_<name>.npz hold, written by
    the engine of format version 3 (int64 index fields)."""
    system = System(r=0.01, e=0.9, v_b=0.149, W=0.2, S=0.1)
    if name == "two":
        sim = Simulation(system, 30, 0.3, rng=7, sample_dt=0.25, window=(13, 17),
                         profile_dz=0.05, profile_height=1.0, T0=system.T_inf(30 / 0.2 / 2))
        sim.run(t=10.0, progress=False)
        assert sim.reflections > 0
    else:
        sim = Simulation(system, 45, [0.3, 0.25, 0.35], K=3, ring=True, rng=8,
                         sample_dt=0.25, profile_dz=0.05, profile_height=1.0,
                         T0=system.T_inf(45 / 0.2 / 3))
        sim.run(t=6.0, progress=False)
    return sim


@pytest.mark.parametrize("name", ["two", "ring"])
def test_files_written_by_version_3_load_and_continue_exactly(name):
    """Checkpoints of the engine before its int32 indices (a windowed run with
    reflections; a ring of three with the pair tables) load into the state the same
    seeded run of this engine reaches, bit for bit, and both continue alike: the index
    fields changed dtype, the physics did not."""
    old = Simulation.load(DATA / f"checkpoint_v3_{name}.npz")
    fresh = _fresh_v3(name)
    assert old._s.cell.dtype == np.int32 and old._s.version.dtype == np.int64
    for _ in range(2):
        pd.testing.assert_frame_equal(old.snapshot(), fresh.snapshot(), check_exact=True)
        pd.testing.assert_frame_equal(old.crossings(), fresh.crossings(), check_exact=True)
        pd.testing.assert_frame_equal(old.occupations, fresh.occupations, check_exact=True)
        assert old.counts == fresh.counts and old.ledger == fresh.ledger
        for s in (old, fresh):
            s.run(t=2.0, progress=False)


def test_version_3_index_beyond_int32_is_refused(tmp_path):
    """An int64 index of a version-3 file that an int32 cannot hold is refused, not
    wrapped into some valid-looking cell."""
    a = _arrays(DATA / "checkpoint_v3_two.npz")
    a["cell"][3] = 2 ** 32 + int(a["cell"][3])
    with pytest.raises(CheckpointError, match="cell holds values outside the int32 range"):
        Simulation.load(_write(tmp_path, a, "wide.npz"))


def test_save_is_atomic_and_keeps_no_temporary(saved, tmp_path):
    sim, _ = saved
    p = tmp_path / "run.ckpt"  # any name: the scene runner uses .ckpt
    sim.save(p)
    sim.save(p)
    assert [q.name for q in tmp_path.iterdir()] == ["run.ckpt"]
    assert zipfile.is_zipfile(p)
    assert Simulation.load(p).t == sim.t
