"""Equilibrium (e = 1, static elastic floor): Maxwell-Boltzmann velocities, barometric
density, effusion through the slit.

With total energy E the equilibrium temperature is known in advance: equipartition and
the virial theorem of the floor give <vx^2> = <vz^2> = <g (z - r)> = T, so
T = (E/N - g r) / 2 exactly for an ideal gas. Bounds: 4 batch-means standard errors
plus a stated systematic allowance delta = 2 phi0 + 1/N (phi0 = area fraction at the
floor, the hard-disc virial correction; 1/N the microcanonical finite-N correction).
"""

import numpy as np
import pytest

from particles import Simulation
from reduced import System


def batch_mean(per_snapshot, n_batches=20):
    b = np.asarray(per_snapshot).reshape(n_batches, -1).mean(axis=1)
    return b.mean(), b.std(ddof=1) / np.sqrt(n_batches)


@pytest.mark.parametrize("seed", [21])
def test_maxwell_boltzmann_and_barometric(seed):
    system = System(r=0.001, e=1.0, W=1.0)
    N = 300
    sim = Simulation(system, N, 0.5, mode="column", rng=seed, static_floor=True, T0=0.4,
                     sample_dt=0.0, cell_size=0.1, grid_height=1.0)
    # start far from Maxwell-Boltzmann: every disc at the same speed
    state = sim._s
    phi = np.random.default_rng(seed).uniform(0, 2 * np.pi, N)
    state.vx[:], state.vz[:] = np.sqrt(0.8) * np.cos(phi), np.sqrt(0.8) * np.sin(phi)
    sim._predict_all()
    E = sim.energy()
    T = (E / N - system.g * system.r) / 2
    sim.run(t=200.0, progress=False)
    snaps = []
    for _ in range(400):
        sim.run(t=5.0, progress=False)
        snaps.append(sim.snapshot())
    assert abs(sim.energy() - E) < 1e-9 * E
    vx = np.array([s.vx for s in snaps]) / np.sqrt(T)
    vz = np.array([s.vz for s in snaps]) / np.sqrt(T)
    h = np.array([s.z - system.r for s in snaps]) * system.g / T
    phi0 = system.g * N / (system.W * T) * np.pi * system.r ** 2
    delta = 2 * phi0 + 1 / N
    checks = {
        "<vx^2>/T": ((vx ** 2).mean(axis=1), 1.0),
        "<vz^2>/T": ((vz ** 2).mean(axis=1), 1.0),
        "<|v|^4>/8T^2": (((vx ** 2 + vz ** 2) ** 2).mean(axis=1) / 8, 1.0),
        "P(|v|^2 > 4T)": (((vx ** 2 + vz ** 2) > 4).mean(axis=1), np.exp(-2.0)),
        "<g(z-r)>/T": (h.mean(axis=1), 1.0),
        "P(z-r > T/g)": ((h > 1).mean(axis=1), np.exp(-1.0)),
        "P(z-r > 3T/g)": ((h > 3).mean(axis=1), np.exp(-3.0)),
    }
    for name, (series, expected) in checks.items():
        m, se = batch_mean(series)
        print(f"{name}: {m:.4f} +- {se:.4f} (expected {expected:.4f}, delta {delta:.4f})")
        assert se < 0.02 * expected, name  # resolving power
        assert abs(m - expected) < 4 * se + delta * expected, (name, m, se, expected)


def test_effusion_rate_through_slit():
    """Crossings of x = 0 from each side per unit time against S n(h) sqrt(T / 2 pi),
    with n integrated over the slit from the measured profile; within 5 %."""
    system = System(r=0.001, e=1.0, W=0.5, S=0.05)
    N, h, dz = 400, 0.1, 0.025
    sim = Simulation(system, N, h, rng=9, static_floor=True, T0=0.2, sample_dt=0.05,
                     cell_size=0.05, grid_height=1.0, profile_dz=dz, profile_height=1.0)
    E = sim.energy()
    T = (E / N - system.g * system.r) / 2
    sim.run(t=100.0, progress=False)
    sim.reset_averages()
    sim.run(t=600.0, progress=False)
    p = sim.profiles()
    in_slit = p[(p.z > h - system.S / 2) & (p.z < h + system.S / 2)]
    assert len(in_slit) == 4  # two bins per side exactly tile the slit
    out = sim._s.crossed[0].sum(axis=1)
    span = sim.ledger["time"]
    predicted = []
    for k, side in enumerate(("left", "right")):
        n_slit = in_slit[in_slit.side == side].n.sum() * dz  # = S n(h) to O(S^2)
        predicted.append(n_slit * np.sqrt(T / (2 * np.pi)))
        rate = out[k] / span
        assert out[k] > 4000  # Poisson error < 1.6 %: a 5 % test that can fail
        assert rate == pytest.approx(predicted[k], rel=0.05), side
    assert out.sum() / span == pytest.approx(sum(predicted), rel=0.05)
    # the measured F(N_side) table agrees with the same rate near N/2
    df = sim.crossings()
    both = df[(df.side == "both") & (abs(df.N_side - N / 2) < 15)]
    F = both.crossings.sum() / both.time.sum()
    assert F == pytest.approx(np.mean(predicted), rel=0.05)
