"""Next-event prediction of the engine against the brute-force O(N^2) oracle, for two
compartments, the column, three compartments in a row and in a ring."""

import pytest

from particles import Simulation
from reduced import System

from ..naive_events import next_event

SKIP = (-1, 7)  # stale predictions and cell crossings are bookkeeping, not physics


@pytest.mark.parametrize("K,ring,heights,seed,n_events", [
    (2, False, (0.06,), 1, 1500), (2, False, (0.06,), 2, 1500), (1, False, (), 3, 500),
    (3, False, (0.06, 0.05), 4, 1500), (3, True, (0.06, 0.05, 0.045), 5, 1500)])
def test_next_event_matches_oracle(K, ring, heights, seed, n_events):
    system = System(r=0.01, e=0.9, v_b=0.1, W=0.12, S=0.03)
    h = list(heights) if K > 2 else (heights[0] if heights else 0.06)
    mode = "column" if K == 1 else None
    sim = Simulation(system, 14 if K < 3 else 7 * K, h, K=None if K == 1 else K, ring=ring, mode=mode,
                     rng=seed, T0=0.02, tc=0.0, v_elastic=0.0, sample_dt=0.0)
    sim.step(2000)  # leave the lattice, populate the slit channels
    kinds = set()
    seam = 0  # pair collisions through a ring's seam
    for _ in range(n_events):
        snap = sim.snapshot()
        dt, kind, who = next_event(snap, system.r, system.g, sim.heights, system.S,
                                   system.W, K, ring)
        t0 = sim.t
        while True:
            k, i, j = sim.step(1)
            if k not in SKIP:
                break
        assert k == kind
        assert {i, j} - {-1} == who
        assert sim.t - t0 == pytest.approx(dt, rel=1e-8, abs=1e-13)
        kinds.add(k)
        if k == 0 and abs(snap.x[i] - snap.x[j]) > K * system.W / 2:
            seam += 1
    assert 0 in kinds and 1 in kinds  # pairs and the floor were exercised
    if not ring:
        assert 2 in kinds  # side walls (a ring has none)
    else:  # discs crossed the seam's slit and collided through it
        assert sim.max_slit_offsets[K - 1] > 0 and seam > 0
    if K > 1:  # divider faces, slit edges, crossings, channel exits too
        assert {3, 4, 5, 6} <= kinds
