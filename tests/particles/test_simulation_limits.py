"""Runs that cannot end and allocations sized from user input are refused up front with
a ValueError naming the parameters; a run whose time stops advancing raises instead of
hanging; the default cell grid does not grow with a slit far above the gas."""

import numpy as np
import pytest

from particles import Simulation
from reduced import System
from tests.hostile import small_limits

SYSTEM = System(r=0.01, e=0.9, v_b=0.149, W=0.2, S=0.1)


def test_collisions_with_a_single_disc_are_refused():
    with pytest.raises(ValueError, match="collisions"):  # hung for ever before
        Simulation(System(), 1, 0.9).run(collisions=1)
    for mode in ("two-compartment", "column"):
        sim = Simulation(SYSTEM, 1, 0.3, mode=mode, n_left=1, rng=1)
        with pytest.raises(ValueError, match="collisions needs N >= 2"):
            sim.run(collisions=1, progress=False)
        sim.run(t=1.0, progress=False)  # time alone still ends
        assert sim.t == 1.0 and sim.counts["pair"] == 0


def test_time_that_stops_advancing_raises():
    """A disc at rest on a static floor has its next floor event now, forever (the end
    state of an inelastic collapse): the run raises instead of spinning."""
    sim = Simulation(System(r=0.01, e=0.5, W=0.2), 1, 0.3, mode="column", rng=1,
                     static_floor=True, sample_dt=0.0)
    s = sim._s
    s.z[0], s.vx[0], s.vz[0] = SYSTEM.r, 0.0, 0.0
    sim._predict_all()
    with pytest.raises(RuntimeError, match="stopped advancing"):
        sim.run(t=1.0, progress=False)


def test_absurd_work_is_refused(monkeypatch):
    small_limits(monkeypatch)
    sim = Simulation(SYSTEM, 40, 0.3, rng=1)
    for kwargs, name in ((dict(t=1e300), "t"), (dict(until=1e12), "until"),
                         (dict(collisions=10**9), "collisions")):
        with pytest.raises(ValueError, match=name):
            sim.run(progress=False, **kwargs)
    with pytest.raises(ValueError, match="events"):
        sim.step(10**9)
    checked = Simulation(SYSTEM, 400, 0.3, rng=1, check=2)  # O(N^2) per event
    with pytest.raises(ValueError, match="collisions"):
        checked.run(collisions=1000, progress=False)
    assert sim.t == 0.0


def test_default_grid_does_not_follow_a_high_slit():
    low = Simulation(System(), 360, 0.9, rng=1)
    high = Simulation(System(), 360, 1e6, rng=1)  # 14.8 GB of cells before
    assert Simulation(System(), 360, 1e8, rng=1).memory_bytes() == high.memory_bytes()
    assert high.memory_bytes() < 2 * low.memory_bytes() < 10**6
    assert high.info["grid_height"] == pytest.approx(32 * 0.5583642692872156, rel=1e-9)
    high.run(collisions=2000, progress=False)  # the open top row covers the rest
    assert high.counts["slit_crossing"] == 0 and high.counts["pair"] == 2000


@pytest.mark.parametrize("kwargs,names", [
    (dict(grid_height=1e9), ("grid_height", "cell_size")),
    (dict(cell_size=0.021, grid_height=1e7), ("grid_height", "cell_size")),
    (dict(profile_dz=1e-12), ("profile_height", "profile_dz")),
    (dict(profile_height=1e12), ("profile_height", "profile_dz")),
])
def test_absurd_memory_is_refused_naming_the_parameters(monkeypatch, kwargs, names):
    small_limits(monkeypatch)
    with pytest.raises(ValueError, match="memory") as err:
        Simulation(SYSTEM, 40, 0.3, rng=1, **kwargs)
    for name in names:
        assert name in str(err.value)


def test_absurd_N_is_refused(monkeypatch):
    small_limits(monkeypatch)
    with pytest.raises(ValueError, match="N = 1000000000 discs"):
        Simulation(System(W=1e7), 10**9, 0.9, rng=1)
    with pytest.raises(ValueError, match="T0"):
        Simulation(SYSTEM, 40, 0.3, T0=1e307)
    assert np.isfinite(Simulation(SYSTEM, 40, 0.3, T0=1e200).energy())


def test_samples_beyond_memory_are_refused_before_the_run(monkeypatch):
    """Issue 24: sample_dt = 1e-9 over a long run, or a run of 1e12 samples, ran until the
    memory was gone. The samples a run implies (8 (1 + K) bytes each, kept and copied
    when read) are checked against the memory limit before the first event; nothing runs."""
    monkeypatch.setenv("SANDDEMON_MAX_MEMORY", str(2**30))
    monkeypatch.setenv("SANDDEMON_MAX_WORK", "1e30")  # the memory alone refuses
    fine = Simulation(SYSTEM, 40, 0.3, rng=1, sample_dt=1e-9)
    for kwargs, name in ((dict(t=10.0), "t (or until)"), (dict(until=10.0), "t (or until)"),
                         (dict(collisions=10**4), "collisions"), (dict(t=10.0, collisions=10**4), "t and collisions")):
        with pytest.raises(ValueError, match="memory") as err:
            fine.run(progress=False, **kwargs)
        assert name in str(err.value) and "sample_dt = 1e-09" in str(err.value)
    with pytest.raises(ValueError, match="step"):
        fine.step(10**4)
    coarse = Simulation(SYSTEM, 40, 0.3, rng=1, sample_dt=0.1)
    with pytest.raises(ValueError, match="sample_dt = 0.1"):
        coarse.run(t=1e11, progress=False)  # 1e12 samples
    assert fine.t == coarse.t == 0.0 and fine.counts["pair"] == 0
    # the samples kept so far count: a run that fits alone is refused after them
    few = Simulation(SYSTEM, 40, 0.3, rng=1, sample_dt=1e-5)
    few.run(t=0.5, progress=False)
    kept = len(few.eps)
    monkeypatch.setenv("SANDDEMON_MAX_MEMORY", str(16 * 3 * (kept + 0.4 / 1e-5)))
    with pytest.raises(ValueError, match="memory"):
        few.run(t=0.5, progress=False)
    few.run(t=0.3, progress=False)
    assert abs(len(few.eps) - (kept + 30000)) <= 1


def test_counts_beyond_the_int32_indices_are_refused():
    """Disc and cell indices are int32: N or a cell count beyond 2**31 - 2 is refused
    by name (memory refuses long before on most machines, but not on every one)."""
    with pytest.raises(ValueError, match=r"N must be an integer in \[1, 2147483646\]"):
        Simulation(SYSTEM, 2 ** 31, 0.3, rng=1)


@pytest.mark.parametrize("N,W", [(360, 1.6), (10_000, 10_000 / 225)])
def test_memory_per_disc_is_at_most_300_bytes(N, W):
    """The benchmark's two boxes (the paper's, and Nbar = 225 at N = 1e4) hold at most
    300 bytes per disc, and the memory check before allocation counts exactly the
    arrays allocated."""
    from particles._state import bytes_needed

    system = System(r=0.01, e=0.95, v_b=0.149, W=W, S=0.1)
    sim = Simulation(system, N, 0.9, rng=1, T0=system.T_inf(N / W / 2), sample_dt=0.1)
    assert sim.memory_bytes() <= 300 * N
    s = sim._s
    assert bytes_needed(N, s.cell_head.size, s.prof.shape[1], 2) == sim.memory_bytes()
