"""The stage graph: a scene computes exactly what its outputs need, and caches it."""

import dataclasses
import hashlib
import os
import pickle
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

from analysis import run as run_mod
from analysis.stages import plan
from reduced.core import cache as disk_cache
import reduced.theory.profile
from tests.hostile import Planted

SIMPLIFIED = """
name = "t-simplified"
outputs = ["bifurcation_simplified"]
[system]
e = 0.9
[bifurcation]
N = 200
n_h = 8
"""

THEORY = """
name = "t-theory"
outputs = ["profiles", "bifurcation"]
[system]
e = 0.9
[profile]
N = 100
[bifurcation]
N = 200
n_h = 6
n_grid = 64
"""


def _write(tmp_path, text, name="scene.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_simplified_scene_never_solves_a_profile(tmp_path, monkeypatch):
    def forbidden(*a, **k):
        raise AssertionError("a profile was solved")

    monkeypatch.setattr(reduced.theory.profile, "solve_profile", forbidden)  # where every theory's profile is solved
    rec = run_mod.run_scene(_write(tmp_path, SIMPLIFIED), tmp_path / "out", cache=tmp_path / "c", max_workers=1)
    assert rec.ran == ["bifurcation_simplified"] and rec.cached == []
    assert plan(["bifurcation_simplified"]) == ["bifurcation_simplified"]


def test_rerun_hits_the_cache_and_a_change_recomputes_only_its_dependents(tmp_path):
    scene = _write(tmp_path, THEORY)
    kw = dict(cache=tmp_path / "c", max_workers=1)
    first = run_mod.run_scene(scene, tmp_path / "o1", **kw)
    assert sorted(first.ran) == ["bifurcation_full", "bifurcation_simplified", "profile_const", "profile_full"]
    second = run_mod.run_scene(scene, tmp_path / "o2", **kw)
    assert second.ran == [] and sorted(second.cached) == sorted(first.ran)
    assert (tmp_path / "o2" / "profiles.csv").read_text() == (tmp_path / "o1" / "profiles.csv").read_text()
    changed = _write(tmp_path, THEORY.replace("N = 100", "N = 120"), "changed.toml")
    third = run_mod.run_scene(changed, tmp_path / "o3", **kw)
    assert sorted(third.ran) == ["profile_const", "profile_full"]
    assert sorted(third.cached) == ["bifurcation_full", "bifurcation_simplified"]


def test_a_corrupt_cache_entry_is_recomputed(tmp_path):
    scene = _write(tmp_path, SIMPLIFIED)
    kw = dict(cache=tmp_path / "c", max_workers=1)
    run_mod.run_scene(scene, tmp_path / "o1", **kw)
    (entry,) = (tmp_path / "c" / "stages").glob("bifurcation_simplified-*.npz")
    entry.write_bytes(entry.read_bytes()[:20])  # as if killed mid-write by another tool
    rec = run_mod.run_scene(scene, tmp_path / "o2", **kw)
    assert rec.ran == ["bifurcation_simplified"]
    assert (tmp_path / "o2" / "bifurcation_simplified.csv").read_text() == \
        (tmp_path / "o1" / "bifurcation_simplified.csv").read_text()


@pytest.mark.parametrize("edit,match", [
    (("n_h = 8", "n_hh = 8"), "bifurcation.n_hh"),
    (("n_h = 8", "n_h = 1"), "bifurcation.n_h"),
    (("e = 0.9", "e = 1.5"), "system.e"),
    (("e = 0.9", "e = 'x'"), "system.e"),
    (("[bifurcation]", "[bifurcations]"), "bifurcations"),
    (('"bifurcation_simplified"', '"nonsense"'), "nonsense"),
])
def test_bad_scenes_fail_before_any_work_naming_the_key(tmp_path, edit, match, monkeypatch):
    monkeypatch.setattr("analysis.run.run_stages", lambda *a, **k: pytest.fail("work started"))
    with pytest.raises(ValueError, match=match):
        run_mod.run_scene(_write(tmp_path, SIMPLIFIED.replace(*edit)), tmp_path / "o", cache=tmp_path / "c")


def test_every_builtin_scene_is_valid():
    from analysis.scene import builtin_names
    for name in builtin_names():
        run_mod.load_scene(name)


HYDRO_HOPPING = """
name = "t-hydro-hopping"
outputs = ["hopping"]
[system]
W = 0.2
[hopping]
model = "hydro"
N = 24
h = 0.9
t_end = 200.0
dt_sample = 1.0
n_replicas = 1
seed = 1
"""


def test_hydrodynamic_rates_are_solved_once_and_reused(tmp_path, monkeypatch):
    kw = dict(cache=tmp_path / "c", max_workers=1)
    monkeypatch.setenv("SANDDEMON_CACHE", str(tmp_path / "c"))
    run_mod.run_scene(_write(tmp_path, HYDRO_HOPPING), tmp_path / "o1", **kw)

    def forbidden(*a, **k):
        raise AssertionError("a profile was solved again")

    monkeypatch.setattr("reduced.theory.profile.solve_profile", forbidden)  # where every theory's profile is solved
    # another seed: the hopping stage runs again, its flux table comes from the cache
    rec = run_mod.run_scene(_write(tmp_path, HYDRO_HOPPING.replace("seed = 1", "seed = 2"), "s2.toml"),
                            tmp_path / "o2", **kw)
    assert rec.ran == ["hopping"]


# -- the cache contract: keys cover defaults and code; entries are checksummed -------------

from dataclasses import replace  # noqa: E402

from analysis import (
    scene as scene_mod,  # noqa: E402
    stages,  # noqa: E402
)

TWO = """
name = "t-two"
outputs = ["bifurcation_simplified", "hopping"]
[bifurcation]
N = 200
n_h = 6
[hopping]
N = 20
t_end = 50.0
n_replicas = 1
"""


def test_changing_a_default_recomputes_the_stages_that_read_it(tmp_path, monkeypatch):
    scene = _write(tmp_path, TWO)
    kw = dict(cache=tmp_path / "c", max_workers=1, progress=False)
    run_mod.run_scene(scene, tmp_path / "o1", **kw)
    sec = scene_mod.SCHEMA["hopping"]
    fields = dict(sec.fields, dt_sample=replace(sec.fields["dt_sample"], default=0.5))
    monkeypatch.setitem(scene_mod.SCHEMA, "hopping", replace(sec, fields=fields))
    rec = run_mod.run_scene(scene, tmp_path / "o2", **kw)
    assert rec.ran == ["hopping"] and rec.cached == ["bifurcation_simplified"]
    assert len((tmp_path / "o2" / "hopping_eps.csv").read_text()) > len((tmp_path / "o1" / "hopping_eps.csv").read_text())


def test_changing_one_line_of_a_kernel_recomputes_the_stages_that_import_it(tmp_path, monkeypatch):
    scene = _write(tmp_path, TWO)
    kw = dict(cache=tmp_path / "c", max_workers=1, progress=False)
    run_mod.run_scene(scene, tmp_path / "o1", **kw)
    assert "reduced.chain._gillespie" in stages.code_modules("analysis.studies.hopping")
    assert "reduced.chain._gillespie" not in stages.code_modules("analysis.studies.theory")
    original = stages._source

    def edited(module):
        src = original(module)
        return src.replace(b"HOLD_MAX = 1e300", b"HOLD_MAX = 1e300  # one line changed") if module == "reduced.chain._gillespie" else src

    monkeypatch.setattr(stages, "_source", edited)
    rec = run_mod.run_scene(scene, tmp_path / "o2", **kw)
    assert rec.ran == ["hopping"] and rec.cached == ["bifurcation_simplified"]


def test_source_changed_during_a_run_does_not_break_it(tmp_path, monkeypatch):
    """The keys are computed before the first stage runs: a module deleted or edited
    while the scene runs (a checkout switching branches) changes nothing in this run."""
    scene = _write(tmp_path, TWO)
    original, started = stages._source, []

    def vanishing(module):
        if started:
            raise FileNotFoundError(module)
        return original(module)

    def marking(func):
        def run(*args):
            started.append(func)
            return func(*args)
        return run

    for name, st in list(stages.STAGES.items()):
        monkeypatch.setitem(stages.STAGES, name, dataclasses.replace(st, func=marking(st.func)))
    monkeypatch.setattr(stages, "_source", vanishing)
    rec = run_mod.run_scene(scene, tmp_path / "o", cache=tmp_path / "c", max_workers=1, progress=False)
    assert started and len(rec.ran) >= 2


def test_a_flipped_byte_in_a_stage_entry_is_caught_and_recomputed(tmp_path):
    scene = _write(tmp_path, TWO)
    kw = dict(cache=tmp_path / "c", max_workers=1, progress=False)
    first = run_mod.run_scene(scene, tmp_path / "o1", **kw)
    (entry,) = (tmp_path / "c" / "stages").glob("hopping-*.npz")
    blob = bytearray(entry.read_bytes())
    eps = first.values["hopping"]["eps"].tobytes()
    k = blob.index(eps) + len(eps) // 2  # inside the stored eps (the archive is not compressed)
    blob[k] ^= 0x01
    entry.write_bytes(bytes(blob))
    rec = run_mod.run_scene(scene, tmp_path / "o2", **kw)
    assert rec.ran == ["hopping"]
    assert (tmp_path / "o2" / "hopping_eps.csv").read_text() == (tmp_path / "o1" / "hopping_eps.csv").read_text()


def _old_entry(payload):
    """An entry of the old format: a header holding the SHA-256 of the pickle, then the
    pickle (analysis.stages before entries were data)."""
    return b"sanddemon-pickle-v1\n" + hashlib.sha256(payload).digest() + payload


@pytest.mark.parametrize("form", ["pickle under the new name", "pickled member"])
def test_a_planted_pickle_anywhere_in_the_cache_is_never_run(tmp_path, form):
    scene = _write(tmp_path, TWO)
    kw = dict(cache=tmp_path / "c", max_workers=1, progress=False)
    first = run_mod.run_scene(scene, tmp_path / "o1", **kw)
    marker = tmp_path / "ran"
    payload = pickle.dumps(Planted(marker))
    entries = sorted((tmp_path / "c" / "stages").glob("*.npz"))
    assert [p.name.split("-")[0] for p in entries] == sorted(first.ran)
    for entry in entries:
        entry.with_suffix(".pkl").write_bytes(_old_entry(payload))  # the old name, a valid old header
        if form == "pickle under the new name":
            entry.write_bytes(_old_entry(payload))
        else:  # a well-formed archive whose array is a pickled object
            with open(entry, "wb") as fh:
                np.savez(fh, allow_pickle=True, manifest=np.frombuffer(b"{}", np.uint8),
                         digest=np.zeros(32, np.uint8), a0=np.array([Planted(marker)], dtype=object))
    task, _ = stages.task_cache(str(tmp_path / "c"), "disc-run", {"N": 24}, "analysis.tasks")
    task.write_bytes(_old_entry(payload))
    task.with_suffix(".pkl").write_bytes(_old_entry(payload))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert stages.load_result(task) is None
        rec = run_mod.run_scene(scene, tmp_path / "o2", **kw)
    assert not marker.exists()
    assert sorted(rec.ran) == sorted(first.ran) and rec.cached == []
    for name in ("hopping_eps.csv", "bifurcation_simplified.csv"):
        assert (tmp_path / "o2" / name).read_bytes() == (tmp_path / "o1" / name).read_bytes()
    messages = [str(w.message) for w in caught]
    assert len([m for m in messages if "old pickle format" in m]) == 1, messages
    assert "3 entries of the old pickle format" in " ".join(messages)  # two stages and the task
    for name in first.ran:
        assert any(m.startswith(f"stage {name}: the cache entry") for m in messages), (name, messages)
    again = run_mod.run_scene(scene, tmp_path / "o3", **kw)  # the rebuilt entries serve
    assert again.ran == [] and not marker.exists()


def test_a_tampered_flux_table_is_rebuilt_and_the_scene_is_unchanged(tmp_path, monkeypatch):
    """Every flux table of a scene reversed in place (a valid archive, its old checksum
    kept), the stages dropped so that they read the tables again: the tables are
    rebuilt, with a warning each, and the scene writes the same files."""
    scene = _write(tmp_path, THEORY)
    kw = dict(cache=tmp_path / "c", max_workers=1, progress=False)
    monkeypatch.setenv("SANDDEMON_CACHE", str(tmp_path / "c"))  # where the flux tables go
    run_mod.run_scene(scene, tmp_path / "o1", **kw)
    tables = sorted((tmp_path / "c" / "flux").glob("*.npz"))
    assert tables
    for f in tables:
        with np.load(f, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        arrays["log_flux"] = arrays["log_flux"][::-1].copy()
        with open(f, "wb") as fh:
            np.savez(fh, **arrays)
    for f in (tmp_path / "c" / "stages").glob("*.npz"):
        f.unlink()
    with pytest.warns(disk_cache.CacheWarning, match="does not match its checksum") as caught:
        rec = run_mod.run_scene(scene, tmp_path / "o2", **kw)
    assert len([w for w in caught if "checksum" in str(w.message)]) == len(tables)
    assert "bifurcation_full" in rec.ran
    for f in sorted((tmp_path / "o1").glob("*.csv")):
        assert (tmp_path / "o2" / f.name).read_bytes() == f.read_bytes(), f.name


def test_an_unwritable_cache_runs_uncached_with_one_warning(tmp_path):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("x")
    with pytest.warns(RuntimeWarning, match="cannot be written") as caught:
        rec = run_mod.run_scene(_write(tmp_path, TWO), tmp_path / "o", cache=blocker, max_workers=1, progress=False)
    assert len([w for w in caught if "cannot be written" in str(w.message)]) == 1
    assert sorted(rec.ran) == ["bifurcation_simplified", "hopping"] and rec.cache is None
    assert (tmp_path / "o" / "hopping_eps.csv").exists() and "Caching was off" in (tmp_path / "o" / "report.md").read_text()


def test_every_setting_a_stage_reads_is_declared_with_a_default():
    resolved = scene_mod.resolve({})
    for st in stages.STAGES.values():
        for path in st.reads:
            section, _, key = path.partition(".")
            assert section in resolved, (st.name, path)
            assert not key or key in resolved[section], (st.name, path)


# -- code edited while a process runs ------------------------------------------------------

def test_the_start_is_the_first_import_of_the_project_not_the_fork_of_the_process():
    """The reference time is when the process began to run the project's code. A
    process that the shell execs after a second's work (as ``bash -c 'pip install . &&
    sanddemon run'`` does) has its /proc start a second earlier: files written in that
    second must not count as edited."""
    code = ("import time; t0 = time.time(); import reduced; t1 = time.time(); import analysis.stages as s; "
            "print(t0, t1, s._STARTED)")
    before = time.time()
    out = subprocess.run(["bash", "-c", f"sleep 1; exec {sys.executable} -c '{code}'"], capture_output=True,
                         text=True, check=True).stdout.split()
    t0, t1, started = map(float, out)
    assert before + 1.0 < t0 and t0 - 0.025 <= started <= t1 - 0.015


def test_a_module_modified_after_the_process_started_is_found(tmp_path, monkeypatch):
    """A real file: a first-party package imported, then rewritten on disk."""
    pkg = tmp_path / "sdedited"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from . import kernel\n")
    (pkg / "kernel.py").write_text("RATE = 1.0\n")
    past = stages._STARTED - 60.0
    for f in pkg.iterdir():
        os.utime(f, (past, past))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(stages, "FIRST_PARTY", stages.FIRST_PARTY + ("sdedited",))
    import sdedited  # noqa: F401

    assert stages.edited_since_start("sdedited") == []
    (pkg / "kernel.py").write_text("RATE = 2.0\n")
    assert stages.edited_since_start("sdedited") == ["sdedited.kernel"]
    os.utime(pkg / "kernel.py", (past, past))
    assert stages.edited_since_start("sdedited") == []
    (pkg / "kernel.py").unlink()  # a module gone counts as edited
    assert stages.edited_since_start("sdedited") == ["sdedited.kernel"]


def _edited(monkeypatch, module):
    original = stages._modified
    monkeypatch.setattr(stages, "_WARNED", set())
    monkeypatch.setattr(stages, "_modified", lambda m: time.time() if m == module else original(m))


def test_a_stage_whose_code_changed_after_the_process_started_is_computed_but_not_stored(tmp_path, monkeypatch):
    scene = _write(tmp_path, TWO)
    kw = dict(cache=tmp_path / "c", max_workers=1, progress=False)
    _edited(monkeypatch, "reduced.chain._gillespie")  # the hopping stage's kernel, not the bifurcation's
    with pytest.warns(RuntimeWarning, match="reduced.chain._gillespie changed after this process started") as caught:
        rec = run_mod.run_scene(scene, tmp_path / "o1", **kw)
    assert sorted(rec.ran) == ["bifurcation_simplified", "hopping"]
    assert len([w for w in caught if "changed after" in str(w.message)]) == 1
    assert (tmp_path / "o1" / "hopping_eps.csv").exists()
    assert [p.name.split("-")[0] for p in (tmp_path / "c" / "stages").glob("*.npz")] == ["bifurcation_simplified"]
    monkeypatch.undo()
    again = run_mod.run_scene(scene, tmp_path / "o2", **kw)
    assert again.ran == ["hopping"] and again.cached == ["bifurcation_simplified"]


def test_a_task_whose_code_changed_after_the_process_started_runs_uncached(tmp_path, monkeypatch):
    desc = {"N": 24, "h": 0.6}
    _edited(monkeypatch, "particles.simulation")
    with pytest.warns(RuntimeWarning, match="particles.simulation changed"):
        assert stages.task_cache(str(tmp_path), "disc-run", desc, "analysis.tasks") == (None, None)
    assert not (tmp_path / "tasks").exists()
    monkeypatch.undo()
    done, ckpt = stages.task_cache(str(tmp_path), "disc-run", desc, "analysis.tasks")
    assert done.parent == tmp_path / "tasks" and ckpt.suffix == ".ckpt"
