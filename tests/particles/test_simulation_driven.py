"""Driven steady state (sawtooth floor, e < 1)."""

import numpy as np

from particles import Simulation
from reduced import System


def test_floor_impulse_balances_weight():
    """Time-averaged floor impulse per unit time = N m g within 3 batch-means standard
    errors, in the column (no slit edges to share the weight)."""
    system = System(r=0.005, e=0.9, v_b=0.149, W=0.5)
    N = 100
    sim = Simulation(system, N, 0.5, mode="column", rng=13, sample_dt=0.0, cell_size=0.05)
    sim.run(t=50.0, progress=False)
    rates = []
    for _ in range(20):
        sim.reset_averages()
        sim.run(t=10.0, progress=False)
        rates.append(sim.ledger["floor_impulse_rate"])
    rates = np.array(rates)
    m, se = rates.mean(), rates.std(ddof=1) / np.sqrt(len(rates))
    assert se < 0.02 * N * system.g  # resolves a 2 % error
    assert abs(m - N * system.g) < 3 * se
    # steady: energy input and loss balance on average over the last batch
    led = sim.ledger
    assert abs(led["floor_energy_in"] - led["collisional_loss"]) < 0.2 * led["floor_energy_in"]
