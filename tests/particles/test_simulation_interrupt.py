"""Ctrl-C stops a long run: the kernel returns to Python every 2^20 events, so SIGINT
becomes a KeyboardInterrupt within a fraction of a second also at N = 10^4, and a run
with a checkpoint path leaves a valid checkpoint of the state it stopped in.

The bound asserted on the delay (5 s) only guards against a run that ignores the
signal; the measured delay is printed (about 0.2 s on a quiet machine at N = 10^4)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from particles import Simulation

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = """
import sys, time
sys.path.insert(0, {root!r})
from particles import Simulation
from reduced import System
N, ckpt = int(sys.argv[1]), (sys.argv[2] if len(sys.argv) > 2 else None)
s = System(W=N / 225.0)
sim = Simulation(s, N, 0.9, rng=1, T0=s.T_inf(N / s.W / 2), sample_dt=0.1)
sim.run(collisions=2000, progress=False)
print("running", flush=True)
try:
    sim.run(t=1e5, progress=False, checkpoint=ckpt, checkpoint_every=1e9)
except KeyboardInterrupt:
    print("interrupted", repr(sim.t), flush=True)
    raise
"""


def _interrupt(tmp_path, *args):
    script = tmp_path / "long_run.py"
    script.write_text(SCRIPT.format(root=str(ROOT)))
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, str(script), *map(str, args)], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stdout.readline().strip() == "running"
        time.sleep(1.0)  # well inside the long run
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        line = proc.stdout.readline()  # printed by the handler of KeyboardInterrupt
        delay = time.monotonic() - t0
        out, err = proc.communicate(timeout=60)
        out = line + out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    print(f"N = {args[0]}: KeyboardInterrupt {delay:.2f} s after SIGINT")
    assert proc.returncode != 0 and "KeyboardInterrupt" in err, err[-2000:]
    assert delay < 5.0
    return out


@pytest.mark.parametrize("N", [360, 10_000])
def test_sigint_stops_a_long_run(tmp_path, N):
    out = _interrupt(tmp_path, N)
    assert out.splitlines()[-1].startswith("interrupted")


def test_sigint_leaves_a_valid_checkpoint(tmp_path):
    ckpt = tmp_path / "run.npz"
    out = _interrupt(tmp_path, 360, ckpt)
    t_stopped = float(out.splitlines()[-1].split()[1])
    sim = Simulation.load(ckpt)  # validated on load
    assert sim.t == t_stopped > 0.0
    assert len(sim.eps) > 0 and sim.eps.t.iloc[-1] <= sim.t
    sim.run(t=1.0, progress=False)
    assert [p.name for p in tmp_path.iterdir() if "tmp" in p.name] == []
