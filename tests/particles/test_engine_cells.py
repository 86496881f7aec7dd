"""The cell grid is bookkeeping: runs that differ only in cell size must follow the same
trajectory. Hard discs are chaotic, so round-off (a disc is advanced at each cell
crossing) only stays small for a few collisions per disc; 500 pair collisions of 120
discs keep it near 1e-10 while a single missed or spurious collision would move discs
by about r = 1e-2."""

import numpy as np
import pytest

from particles import Simulation
from reduced import System


def _run(cell_size):
    system = System(r=0.01, e=0.9, v_b=0.149, W=0.4, S=0.1)
    sim = Simulation(system, 120, 0.2, rng=7, cell_size=cell_size, sample_dt=0.0,
                     T0=0.05, grid_height=1.0)
    sim.run(collisions=500, progress=False)
    return sim


def test_trajectory_does_not_depend_on_cell_size():
    finest = _run(0.021)  # just over 2r: the most cell crossings
    ref = finest.snapshot().to_numpy()
    assert finest.counts["cell_crossing"] > 500
    for cs in (0.05, 0.4):  # 0.4: two cells across each compartment
        other = _run(cs)
        assert other.t == pytest.approx(finest.t, rel=1e-9)
        np.testing.assert_allclose(other.snapshot().to_numpy(), ref, rtol=0, atol=1e-8)
        for kind in ("floor", "side_wall", "divider_bounce", "slit_crossing"):
            assert other.counts[kind] == finest.counts[kind], kind
