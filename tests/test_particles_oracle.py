"""Next-event prediction of the engine against the brute-force O(N^2) oracle."""

import numpy as np
import pytest

from particles import Simulation
from reduced import System

from .naive_events import next_event

SKIP = (-1, 7)  # stale predictions and cell crossings are bookkeeping, not physics


@pytest.mark.parametrize("mode,seed,n_events", [("two-compartment", 1, 1500),
                                                ("two-compartment", 2, 1500),
                                                ("column", 3, 500)])
def test_next_event_matches_oracle(mode, seed, n_events):
    system = System(r=0.01, e=0.9, v_b=0.1, W=0.12, S=0.03)
    h = 0.06
    sim = Simulation(system, 14, h, mode=mode, rng=seed, T0=0.02, tc=0.0, v_elastic=0.0,
                     sample_dt=0.0)
    sim.step(2000)  # leave the lattice, populate the slit channel
    kinds = set()
    for _ in range(n_events):
        snap = sim.snapshot()
        dt, kind, who = next_event(snap, system.r, system.g, h, system.S, system.W,
                                   mode == "two-compartment")
        t0 = sim.t
        while True:
            k, i, j = sim.step(1)
            if k not in SKIP:
                break
        assert k == kind
        assert {i, j} - {-1} == who
        assert sim.t - t0 == pytest.approx(dt, rel=1e-8, abs=1e-13)
        kinds.add(k)
    assert 0 in kinds and 1 in kinds and 2 in kinds  # pairs, floor, walls were exercised
    if mode == "two-compartment":  # divider, slit edges, crossings, channel exits too
        assert {3, 4, 5, 6} <= kinds
