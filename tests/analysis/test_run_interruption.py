"""Scenes killed or interrupted mid-stage and mid-write: no orphan worker, no partial file
under a final name, and a rerun that finishes with the same tables as an uninterrupted
run (finished tasks come from the cache)."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time
import uuid

import pytest

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")

SWEEP = """
name = "t-kill"
outputs = ["crosscheck"]
[system]
W = 0.2
[discs]
N = 40
hs = [1.1, 1.2, 1.3, 1.4]
t_warmup = 20.0
t_run = 6000.0
n_replicas = 1
sample_dt = 0.5
# the windowed rates of the crosscheck kept small: the test is about the disc tasks
[windowed]
attempts = 50
t_warmup = 20.0
chunk = 100.0
t_max = 300.0
"""

THEORY = """
name = "t-write"
outputs = ["bifurcation_simplified"]
[bifurcation]
N = 200
n_h = 8
"""

# a driver whose third atomic write stops after writing its temporary file, as if the
# process were killed in the middle of writing the folder
SLOW_WRITER = """
import os, pathlib, sys, time
import analysis.report as report
original, calls = report.atomic_write, [0]
def atomic_write(path, write):
    calls[0] += 1
    if calls[0] == 3:
        def stuck(tmp):
            write(tmp)
            pathlib.Path(os.environ["SANDDEMON_TEST_READY"]).write_text("writing")
            time.sleep(120)
        return original(path, stuck)
    return original(path, write)
report.atomic_write = atomic_write
from analysis.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _tagged(tag):
    """pids of live processes whose environment carries ``tag``."""
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if f"SANDDEMON_TEST_TAG={tag}".encode() in (d / "environ").read_bytes():
                    stat = (d / "stat").read_text()
                    if stat.rsplit(")", 1)[1].split()[0] != "Z":  # zombies have exited
                        pids.append(int(d.name))
            except OSError:
                pass
    return pids


def _wait_gone(tag, seconds=10.0):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if not _tagged(tag):
            return True
        time.sleep(0.1)
    return False


def _start(tmp_path, scene, out, cache, *, driver=None, ready=None):
    tag = uuid.uuid4().hex
    env = dict(os.environ, SANDDEMON_CACHE=str(cache), SANDDEMON_TEST_TAG=tag, PYTHONPATH=str(REPO),
               SANDDEMON_TEST_READY=str(ready or tmp_path / "ready"))
    head = [sys.executable, "-c", driver] if driver else [sys.executable, "-m", "analysis.cli"]
    proc = subprocess.Popen(head + ["run", str(scene), "--out", str(out), "--workers", "2"], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    return proc, tag


def _wait_for(predicate, proc, seconds=120.0):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if predicate():
            return
        if proc.poll() is not None:
            raise AssertionError(f"the run ended early: {proc.communicate()[1].decode()[-2000:]}")
        time.sleep(0.05)
    raise AssertionError("timed out waiting for the run")


def _finish(scene, out, cache, tmp_path):
    proc, tag = _start(tmp_path, scene, out, cache)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err.decode()[-2000:]
    assert _wait_gone(tag)
    return out


def _finished_runs(cache):
    """The disc runs whose results are in the task cache (not the temporary files of
    their checkpoints, ``disc-run-<key>.ckpt.<pid>.tmp.npz``)."""
    return [p for p in (cache / "tasks").glob("disc-run-*.npz") if p.name.count(".") == 1] \
        if (cache / "tasks").exists() else []


def _tables(folder):
    return {p.name: p.read_bytes() for p in sorted(Path(folder).glob("*.csv"))}


@pytest.fixture(scope="module")
def sweep_reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("reference")
    scene = tmp / "sweep.toml"
    scene.write_text(SWEEP)
    return _tables(_finish(scene, tmp / "out", tmp / "cache", tmp))


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_a_scene_killed_mid_stage_leaves_no_worker_and_resumes(tmp_path, sweep_reference, sig):
    scene = tmp_path / "sweep.toml"
    scene.write_text(SWEEP)
    cache = tmp_path / "cache"
    proc, tag = _start(tmp_path, scene, tmp_path / "out", cache)
    # wait until the first disc run has finished (its result is in the task cache)
    _wait_for(lambda: bool(_finished_runs(cache)), proc)
    assert len(_tagged(tag)) >= 2  # the scene and its workers are running
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    if sig == signal.SIGINT:
        assert proc.returncode == 130, err.decode()
        assert err.decode().strip().splitlines()[-1].startswith("sanddemon run: interrupted")
    assert _wait_gone(tag), f"workers outlived the scene: {_tagged(tag)}"
    assert not (tmp_path / "out" / "crosscheck.csv").exists()
    done = len(_finished_runs(cache))
    assert done >= 1
    _finish(scene, tmp_path / "out", cache, tmp_path)
    assert _tables(tmp_path / "out") == sweep_reference


def test_a_scene_killed_mid_write_leaves_no_partial_file_and_is_marked(tmp_path):
    scene = tmp_path / "theory.toml"
    scene.write_text(THEORY)
    reference = _tables(_finish(scene, tmp_path / "ref", tmp_path / "ref-cache", tmp_path))
    out, ready = tmp_path / "out", tmp_path / "ready"
    proc, tag = _start(tmp_path, scene, out, tmp_path / "cache", driver=SLOW_WRITER, ready=ready)
    _wait_for(ready.exists, proc)
    proc.kill()
    proc.communicate(timeout=30)
    assert _wait_gone(tag)
    assert (out / "INCOMPLETE").exists()  # the folder says it is unfinished
    finished = {p.name for p in out.iterdir() if not p.name.startswith(".")}
    assert "report.md" not in finished
    for name, data in _tables(out).items():  # whatever stands under a final name is whole
        assert data == reference[name], name
    _finish(scene, out, tmp_path / "cache", tmp_path)
    assert not (out / "INCOMPLETE").exists() and not list(out.glob(".*.tmp*"))
    assert _tables(out) == reference
