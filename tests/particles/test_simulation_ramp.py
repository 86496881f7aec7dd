"""Moving the slits between runs (``Simulation.set_h``, for a hysteresis ramp of h), the
stop on an order parameter of the occupations (``run(stop_when=...)``) and the forward
flux sampling adapter with that hook for K compartments."""

import numpy as np
import pandas as pd
import pytest

from particles import ParticleDynamics, Simulation
from reduced import System

SYSTEM = System(r=0.01, e=0.9, v_b=0.149, W=0.2, S=0.1)
T0 = SYSTEM.T_inf(60 / 0.2 / 3)


def _sim(seed=1, h=(0.3, 0.3), sample_dt=0.1, **kw):
    return Simulation(SYSTEM, 60, list(h), K=3, rng=seed, sample_dt=sample_dt, T0=T0, **kw)


def test_setting_the_same_heights_changes_nothing():
    a = _sim()
    a.run(t=3.0, progress=False)
    b = a.copy(history=True)
    assert b.set_h(0.3) == 0.0 and b.set_h([0.3, 0.3]) == 0.0
    for s in (a, b):
        s.run(t=3.0, progress=False)
    pd.testing.assert_frame_equal(a.snapshot(), b.snapshot(), check_exact=True)
    pd.testing.assert_frame_equal(a.occupations, b.occupations, check_exact=True)


def test_set_h_moves_the_slits_and_keeps_the_state_valid(tmp_path):
    """After the change every disc in a channel lies inside its new slit (check mode
    finds no violation in the run that follows); a slit raised far above the gas
    (the probability of a disc at z = 5 is ~exp(-5 g / T) = 0) passes no disc, while
    the other one goes on; the new heights are part of the checkpoint."""
    sim = _sim(check=1)
    sim.run(t=3.0, progress=False)
    waited = sim.set_h([0.25, 5.0])
    assert waited >= 0.0 and sim.heights == (0.25, 5.0) and sim.h == (0.25, 5.0)
    assert sim.info["h"] == [0.25, 5.0]
    chan = sim._s.in_slit > 0
    d = sim._s.in_slit[chan] - 1
    z = sim.snapshot().z.to_numpy()[chan]
    assert np.all(np.abs(z - np.array(sim.heights)[d]) < SYSTEM.S / 2)
    sim.reset_averages()
    sim.run(t=20.0, progress=False)
    out = sim._s.crossed.sum(axis=(1, 2))
    assert out[0] > 50 and out[1] == 0
    assert sim.violations == 0
    path = tmp_path / "ramp.npz"
    sim.save(path)
    back = Simulation.load(path)
    assert back.heights == (0.25, 5.0)
    for s in (sim, back):
        s.set_h(0.3)
        s.run(t=5.0, progress=False)
    pd.testing.assert_frame_equal(back.snapshot(), sim.snapshot(), check_exact=True)
    assert back.info["h"] == 0.3


def test_set_h_waits_for_the_channel_discs():
    """A disc inside a channel that the new opening would not contain delays the change
    to the first event boundary at which it fits (here: the oracle is the set of
    channel discs and their heights after the change)."""
    sim = Simulation(SYSTEM, 40, 0.3, rng=3, sample_dt=0.0, T0=SYSTEM.T_inf(100))
    sim.run(t=2.0, progress=False)
    while not np.any(sim._s.in_slit > 0):  # wait for a disc in the channel
        sim.step(1)
    z = sim.snapshot().z.to_numpy()[sim._s.in_slit > 0]
    new = float(z.max() + 0.75 * SYSTEM.S)  # its disc is below the new slit
    t0 = sim.t
    waited = sim.set_h(new)
    assert waited > 0.0 and sim.t == t0 + waited
    chan = sim._s.in_slit > 0
    assert np.all(np.abs(sim.snapshot().z.to_numpy()[chan] - new) < SYSTEM.S / 2)
    with pytest.raises(ValueError, match="h"):
        sim.set_h(0.01)
    with pytest.raises(ValueError, match="h"):
        sim.set_h([0.3, 0.4])
    with pytest.raises(ValueError, match="h"):
        Simulation(SYSTEM, 10, 0.3, mode="column").set_h(0.4)


def test_stop_when_ends_on_the_crossing():
    """Oracle: single events until the condition holds; the run with the hook must end
    on that same event, at the same time and state."""
    sim = _sim(seed=4)
    sim.run(t=3.0, progress=False)
    target = int(sim.n_k.max()) + 2

    def cond(n):
        return n.max() >= target
    ref = sim.copy()
    while not cond(ref.n_k):
        ref.step(1)
    sim.run(t=1e6, stop_when=cond, progress=False)
    assert sim.t == ref.t and cond(sim.n_k)
    pd.testing.assert_frame_equal(sim.snapshot(), ref.snapshot(), check_exact=True)
    t = sim.t
    sim.run(t=1.0, stop_when=cond, progress=False)  # true already: no-op
    assert sim.t == t
    with pytest.raises(ValueError, match="stop_when"):
        sim.run(t=1.0, stop_when=3, progress=False)
    with pytest.raises(ValueError, match="stop_when|n_left_range"):
        sim.run(t=1.0, stop_when=cond, n_left_range=(0, 60), progress=False)


def test_particle_dynamics_with_an_order_parameter_of_the_counts():
    """The splitting contract with the hook (K = 3, order parameter the cluster fraction
    max_k N_k / N on the grid 1/N): each trial ends on the crossing that decides its
    code, and the recorded maximum is the largest value seen."""
    sim = _sim(seed=5, sample_dt=0.0)
    sim.run(t=5.0, progress=False)
    with pytest.raises(ValueError, match="order_parameter"):
        ParticleDynamics(sim, 0.5)
    frac = lambda n: n.max() / n.sum()  # noqa: E731
    dyn = ParticleDynamics(sim, 0.5, order_parameter=frac, resolution=1 / 60)
    q0 = dyn.order([sim])[0]
    assert q0 == sim.n_k.max() / 60
    assert dyn.snap_up(q0 + 0.001) == pytest.approx(q0 + 1 / 60)
    lo, hi = q0 - 2 / 60, q0 + 2 / 60
    states, elapsed, code, top, work = dyn.run_until(dyn.take([sim], [0, 0, 0]), lo, hi,
                                                     np.random.default_rng(2))
    assert len(states) == 3 and work > 0 and np.all(elapsed > 0)
    for s, c, m in zip(states, code, top):
        q = frac(s.n_k)
        assert c in (0, 1) and (q >= hi - 1e-12 if c == 1 else q <= lo + 1e-12)
        assert m >= q - 1e-12 and m <= hi + 1e-12
    start = dyn.initial(q0, 2)
    assert all(frac(s.n_k) <= q0 for s in start)
