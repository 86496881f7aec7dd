"""Long runs of the chain, Langevin and splitting kernels: chunk boundaries are invisible,
Ctrl-C interrupts within seconds, record="histogram" gives the statistics of the full
samples of the same streams in bounded memory, and the runs start at the wall when the
stable state is the wall."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time
import tracemalloc

import numpy as np
import pytest

from reduced import rare
from reduced.chain import gillespie, langevin, replicas
from reduced.core import recording
from reduced.core.estimators import batch_means
from reduced.theory.models import SimplifiedFlux

ROOT = Path(__file__).resolve().parents[2]


def _runs():
    m = SimplifiedFlux(30, 5.0)  # switches every ~30 time units
    return (gillespie.simulate(m, 300.0, 0.5, n_replicas=3, rng=7, progress=False),
            gillespie.simulate(SimplifiedFlux(20000, 6.0), 2.0, 0.25, n_replicas=2, rng=8, method="tau-leap",
                               progress=False),
            langevin.simulate(m, 60.0, 0.01, 0.5, method="em", n_replicas=3, rng=9, progress=False),
            langevin.simulate(m, 60.0, 0.01, 0.5, method="weak2", n_replicas=3, rng=9, progress=False,
                              record=recording.Histogram(n_blocks=4, bins=16)))


def test_chunk_boundaries_change_no_number(monkeypatch):
    """Every kernel cut into chunks of a few events (down from 2**24) gives the numbers
    of the uncut run: the carried state is the whole state."""
    ref = _runs()
    monkeypatch.setattr(replicas, "CHUNK", 1)
    monkeypatch.setattr(replicas, "MIN_CHUNK", 7)  # odd: boundaries fall anywhere
    cut = _runs()
    for i, (a, b) in enumerate(zip(ref, cut)):
        if a.eps is not None:
            assert np.array_equal(a.eps, b.eps)
        else:
            assert np.array_equal(a.summary.counts, b.summary.counts)
            assert np.array_equal(a.summary.block_sum_sq, b.summary.block_sum_sq)
        assert all(np.array_equal(x, y) for x, y in zip(a.switching.t, b.switching.t))
        if i != 1:  # N = 2e4 does not switch; the others do, so the comparison has teeth
            assert sum(len(x) for x in a.switching.t) > 3
    assert np.array_equal(ref[0].events, cut[0].events) and np.array_equal(ref[1].leaps, cut[1].leaps)
    assert np.array_equal(ref[2].reflections, cut[2].reflections)


_SCRIPT = """
import sys
import numpy as np
from reduced import gillespie, langevin, rare
from reduced.theory.models import SimplifiedFlux
m = SimplifiedFlux(200, 6.0)
kind = sys.argv[1]
if kind == "ssa":
    gillespie.simulate(m, 1.0, 0.5, rng=0, progress=False)
    print("ready", flush=True)
    gillespie.simulate(m, 3e9, 1e6, rng=1, progress=False)  # ~2e12 events: hours
elif kind == "em":
    langevin.simulate(m, 0.01, 1e-4, 0.01, rng=0, progress=False)
    print("ready", flush=True)
    langevin.simulate(m, 1e7, 1e-4, 10.0, rng=1, progress=False)  # 1e11 steps
else:  # one splitting trial that cannot end soon: well to well at N = 200, mu = 6 (T ~ 1e20)
    dyn = rare.ChainDynamics(m)
    st = dyn.streams(np.random.SeedSequence(1))
    print("ready", flush=True)
    dyn.run_until(dyn.initial(-0.4, 1), -1.0, 0.4, st)
print("finished", flush=True)
"""


@pytest.mark.parametrize("kind", ["ssa", "em", "ffs"])
def test_ctrl_c_interrupts_a_long_run(kind, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-c", _SCRIPT, kind], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(1.5)  # well inside the kernel
        assert p.poll() is None
        t0 = time.monotonic()
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=20)
        waited = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert p.returncode != 0 and "KeyboardInterrupt" in err, err[-2000:]
    assert waited < 5.0, waited


def test_histogram_record_gives_the_samples_statistics_of_the_same_streams():
    """The summary of a run equals the full samples of the same seed: the histogram
    exactly, the batch-means estimates and errors to rounding."""
    m = SimplifiedFlux(40, 5.0)
    hist = recording.Histogram(n_blocks=10, discard=7)
    for run in (lambda rec: gillespie.simulate(m, 400.0, 0.1, n_replicas=3, rng=21, record=rec, progress=False),
                lambda rec: gillespie.simulate(m, 400.0, 0.1, n_replicas=3, rng=21, record=rec, method="tau-leap",
                                               progress=False),
                lambda rec: langevin.simulate(m, 200.0, 2e-3, 0.1, n_replicas=3, rng=21, record=rec, progress=False,
                                              method="weak2")):
        full, red = run("samples"), run(hist)
        assert red.eps is None and red.t is None and red.n_samples == full.eps.shape[1]
        s = red.summary
        x = full.eps[:, hist.discard:]
        if s.edges.size == m.N + 2:  # the chain: one bin per count
            counts = np.array([np.bincount(row, minlength=m.N + 1) for row in full.n[:, hist.discard:]])
        else:
            counts = np.array([np.histogram(row, s.edges)[0] for row in x])
            assert np.all(s.below == 0) and np.all(s.above == 0)
        assert np.array_equal(s.counts, counts)
        for name in ("well_std", "second_moment", "mean_abs"):
            a = batch_means(full.eps, name, n_batches=10, discard=7)
            b = batch_means(s, name)
            np.testing.assert_allclose(b, a, rtol=1e-10)
        assert all(np.array_equal(p, q) for p, q in zip(full.switching.t, red.switching.t))
        with pytest.raises(ValueError, match="n_batches"):
            batch_means(s, "mean_abs", n_batches=20)


def test_histogram_record_memory_does_not_grow_with_the_run():
    m = SimplifiedFlux(30, 5.0)
    shapes, peaks = [], []
    for t_end in (1e3, 1e5):  # 1e4 and 1e6 samples
        tracemalloc.start()
        r = gillespie.simulate(m, t_end, 0.1, n_replicas=2, rng=1, record="histogram", eps_in=None, progress=False)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        shapes.append((r.summary.counts.shape, r.summary.block_count.shape))
        assert r.summary.block_count.sum() == 2 * r.n_samples
    assert shapes[0] == shapes[1]
    # the samples of the long run alone would be 2 x 1e6 x 16 B = 32 MB
    assert peaks[1] < 2 * 2**20 and peaks[1] < 2 * peaks[0] + 2**18, peaks


def test_the_memory_a_call_implies_is_refused_before_allocation():
    m = SimplifiedFlux(30, 5.0)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="dt_sample") as err:
        gillespie.simulate(m, 72.8, 1e-13, progress=False)  # 7e14 samples
    assert "TiB" in str(err.value) or "PiB" in str(err.value)
    with pytest.raises(ValueError, match="n_replicas"):
        gillespie.simulate(m, 1.0, 0.5, n_replicas=10**9, progress=False)
    with pytest.raises(ValueError, match="t_end"):
        langevin.simulate(m, 1e13, 1e-3, 1e9, progress=False)  # 1e16 steps
    assert time.perf_counter() - t0 < 5.0  # refused, not attempted (SeedSequence.spawn of 1e9 takes minutes)


def test_a_stable_state_at_the_wall_is_the_default_start():
    """At mu = 200 the stable state is the wall n_left = N (its exit rate F(N) = N^2 e^-200
    is zero for any run); the default starts are N and eps = 1/2, and the runs stay."""
    m = SimplifiedFlux(30, 200.0)
    r = gillespie.simulate(m, 100.0, 1.0, n_replicas=2, rng=1, progress=False)
    assert np.all(r.n == 30) and np.all(r.events == 0) and r.switching.eps_in == 0.25
    lv = langevin.simulate(m, 1.0, 1e-3, 0.1, n_replicas=2, rng=1, progress=False)
    assert np.all(lv.eps[:, 0] == 0.5) and np.all(np.abs(lv.eps - 0.5) < 1e-6)


def test_methods_registries_select_the_implementation():
    assert set(gillespie.METHODS) == {"ssa", "tau-leap"}
    assert set(langevin.METHODS) == {"em", "weak2", "sdeint-euler", "sdeint-sri2"}
    m = SimplifiedFlux(20, 5.0)
    a = gillespie.simulate(m, 20.0, 0.5, rng=3, method="ssa", progress=False)
    b = gillespie.simulate(m, 20.0, 0.5, rng=3, method="tau-leap", progress=False)
    assert a.method == "ssa" and b.method == "tau-leap" and np.all(a.leaps == 0)
    # N = 20: every state holds fewer than 10 events per leap, so tau-leaping is exact
    # SSA steps with two uniforms per event: a different stream use, so a different path
    assert np.all(b.leaps == 0) and not np.array_equal(a.eps, b.eps)


def test_argument_errors_name_the_argument():
    m = SimplifiedFlux(20, 5.0)
    with pytest.raises(ValueError, match="model"):
        gillespie.simulate("notamodel", 1.0, 0.1)
    with pytest.raises(ValueError, match="n0"):
        gillespie.simulate(m, 1.0, 0.1, n_replicas=2, n0=[1, 2, 3])
    with pytest.raises(ValueError, match="eps0"):
        langevin.simulate(m, 1.0, 0.01, 0.1, n_replicas=2, eps0=[0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="record"):
        gillespie.simulate(m, 1.0, 0.1, record="everything")
    with pytest.raises(ValueError, match="record"):
        langevin.simulate(m, 1.0, 0.01, 0.1, method="sdeint-euler", record="histogram")
    with pytest.raises(ValueError, match="progress"):
        gillespie.simulate(m, 1.0, 0.1, progress="yes")
    with pytest.raises(ValueError, match="dynamics"):
        rare.splitting_mfpt("notamodel", -0.3, 0.3)
    with pytest.raises(ValueError, match="max_events"):
        rare.ChainDynamics(m, max_events=0)
