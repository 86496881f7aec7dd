"""Invariants of the event engine: no overlaps, sides changed only through the slit,
energy conserved when it must be, energy and momentum ledgers exact when driven."""

import numpy as np
import pytest

from particles import Simulation
from reduced import System


def assert_state_ok(sim, r, h, S):
    """Independent check from a snapshot: all pairs >= 2r apart (up to 1e-9 r), every
    centre inside the box and outside the divider, side flags agree with sign(x)."""
    s = sim.snapshot()
    x, z = s.x.to_numpy(), s.z.to_numpy()
    d2 = (x[:, None] - x[None, :]) ** 2 + (z[:, None] - z[None, :]) ** 2
    np.fill_diagonal(d2, np.inf)
    assert np.sqrt(d2.min()) > 2 * r * (1 - 1e-9)
    assert z.min() > r * (1 - 1e-9)
    W = sim.system.W
    assert np.all(np.abs(x) < W - r * (1 - 1e-9))
    tol = 1e-9 * r
    assert np.all((s.side == 1) == (x > 0) | (np.abs(x) < tol))
    inner = np.abs(x) < r - tol  # only slit-channel discs may be this close to x = 0
    assert np.all(np.abs(z[inner] - h) < S / 2 + tol)


def test_no_overlap_exact_check_every_event():
    """1e6 events of a dense, driven, inelastic gas in a narrow box; after EVERY event
    the engine checks all discs against all others and the walls (check=2)."""
    system = System(r=0.01, e=0.8, v_b=0.2, W=0.15, S=0.03)
    h = 0.05
    sim = Simulation(system, 40, h, rng=11, check=2, tc=1e-6, sample_dt=0.0)
    n_left = [sim.n_left]
    for _ in range(5):
        sim.step(200_000)
        assert_state_ok(sim, system.r, h, system.S)
        n_left.append(sim.n_left)
    c = sim.counts
    assert sum(c[k] for k in c if k not in ("tc_elastic", "cutoff_elastic",
                                             "grazing")) == 1_000_000
    assert sim.violations == 0
    assert sim.max_overlap < 1e-9 * system.r
    assert c["slit_crossing"] > 500  # the slit was really used ...
    assert sim.max_slit_offset < system.S / 2  # ... and only within |z - h| < S/2
    assert len(set(n_left)) > 1
    # crossings are the only way to change side: the books balance
    out = sim._s.crossed[0].sum(axis=1)
    assert sim.n_left == 20 - out[0] + out[1]


def test_dense_bottom_layer_inelastic():
    """A cold, dense, strongly inelastic bed (e = 0.7): the collapse guards keep it
    moving and check=1 finds no overlap in 3e5 events."""
    system = System(r=0.01, e=0.7, v_b=0.05, W=0.5, S=0.03)
    sim = Simulation(system, 400, 0.1, rng=5, check=1, sample_dt=0.0)
    sim.step(300_000)
    assert sim.violations == 0
    assert_state_ok(sim, system.r, 0.1, system.S)
    assert sim.counts["pair"] > 100_000
    assert sim.t > 0.5  # the bed does not stall in a collapse


def test_energy_conserved_elastic_static_floor():
    """e = 1, static elastic floor: kinetic + potential energy is conserved to 1e-9
    relative over 1e5 pair collisions."""
    system = System(r=0.01, e=1.0, W=0.3, S=0.04)
    sim = Simulation(system, 200, 0.1, rng=3, static_floor=True, T0=0.05, sample_dt=0.0)
    e0 = sim.energy()
    sim.run(collisions=100_000, progress=False)
    assert sim.counts["pair"] == 100_000
    assert abs(sim.energy() - e0) < 1e-9 * e0
    assert sim.counts["slit_crossing"] > 0
    led = sim.ledger
    assert led["floor_energy_in"] == 0.0 and led["collisional_loss"] == 0.0


def test_ledger_driven():
    """Sawtooth floor, e = 0.9: energy change = floor input - collisional loss, and
    floor + slit-edge impulse - N g t = change of total vertical momentum (pair
    collisions and vertical walls conserve it), both to 1e-9 relative."""
    system = System(r=0.01, e=0.9, v_b=0.149, W=0.4, S=0.04)
    sim = Simulation(system, 150, 0.12, rng=4, sample_dt=0.0)
    sim.run(collisions=20_000, progress=False)
    sim.reset_averages()
    p0 = sim.snapshot().vz.sum()
    sim.run(collisions=100_000, progress=False)
    led = sim.ledger
    assert led["collisional_loss"] > 0 and led["floor_energy_in"] > 0
    assert led["energy_change"] == pytest.approx(
        led["floor_energy_in"] - led["collisional_loss"], abs=1e-9 * led["floor_energy_in"])
    dp = sim.snapshot().vz.sum() - p0
    assert led["edge_impulse"] != 0.0
    imp = led["floor_impulse"] + led["edge_impulse"]
    assert imp - sim.N * system.g * led["time"] == pytest.approx(
        dp, abs=1e-9 * led["floor_impulse"])
