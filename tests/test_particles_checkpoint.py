"""Checkpoints: a loaded state continues exactly, and every file that is not a valid
checkpoint is refused with CheckpointError (a ValueError) saying what is wrong, before
any kernel touches it. Each damaged file is made from a valid one by one edit."""

import json
import zipfile

import numpy as np
import pandas as pd
import pytest

from particles import CheckpointError, Simulation
from reduced import System

SYSTEM = System(r=0.01, e=0.9, v_b=0.149, W=0.4, S=0.04)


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
                                             "version": 2}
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
        (_edit(a, meta=_meta(a, N=10)), "n_left must be an integer in \\[0, 10\\]"),
        (_edit(a, meta=_meta(a, N=10, n_left=5, window=[0, 10])), "x has shape \\(60,\\), expected \\(10,\\)"),
        (_edit(a, meta=_meta(a, h=0.5)), "prm|slits|settings"),
        (_edit(a, meta=_meta(a, mode="three")), "mode"),
        (_edit(a, meta=_meta(a, extra=1)), "keys"),
        (_edit(a, x=x_nan), "x holds NaN"),
        (_edit(a, x=x_out), "outside the box"),
        (_edit(a, side=side), "n_left|side"),
        (_edit(a, tree=tree), "tree"),
        (_edit(a, cell_next=nxt), "cell lists"),
        (_edit(a, event_arg=partner, event_kind=kind), "partner|event"),
        (_edit(a, vx=a["vx"].astype(np.float32)), "dtype"),
        (_edit(a, format=np.array('{"format": "sanddemon.particles.Simulation", "version": 7}')),
         "version 7"),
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


def test_version_1_files_load_and_continue_exactly(saved, tmp_path):
    """The layout written before the format tag (old array names, H and S/2 inside prm,
    no window) is converted on reading: the run continues bit for bit."""
    sim, path = saved
    a = _arrays(path)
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


def test_save_is_atomic_and_keeps_no_temporary(saved, tmp_path):
    sim, _ = saved
    p = tmp_path / "run.ckpt"  # any name: the scene runner uses .ckpt
    sim.save(p)
    sim.save(p)
    assert [q.name for q in tmp_path.iterdir()] == ["run.ckpt"]
    assert zipfile.is_zipfile(p)
    assert Simulation.load(p).t == sim.t
