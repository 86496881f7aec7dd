"""Windowed runs: crossings that would take n_left out of [lo, hi] are reflected at the
slit. Checked against the free run (a window the free run never touches changes nothing,
bit for bit; rates agree where both have data), against the conservation laws the
reflection must keep (energy exactly, momentum through the booked impulses) and against
the bookkeeping (attempts = crossings + reflections, n_left inside the window)."""

import numpy as np
import pandas as pd
import pytest

from particles import Simulation
from reduced import System

SYSTEM = System(r=0.01, e=0.9, v_b=0.149, W=0.2, S=0.1)
N, H = 40, 0.3
T0 = SYSTEM.T_inf(N / SYSTEM.W / 2)


def _sim(seed, **kw):
    return Simulation(SYSTEM, N, H, rng=seed, sample_dt=0.0, T0=T0, **kw)


def test_a_window_never_reached_changes_nothing():
    free = _sim(11)
    free.run(t=30.0, progress=False)
    c = free.crossings()
    n_seen = c[(c.side == "both") & (c.time > 0)].N_side
    lo, hi = int(n_seen.min()), int(n_seen.max())  # every n_left the free run visited
    assert hi - lo >= 4
    for window in ((0, N), (lo, hi)):
        w = _sim(11, window=window)
        w.run(t=30.0, progress=False)
        assert w.reflections == 0 and w.window == window
        pd.testing.assert_frame_equal(w.snapshot(), free.snapshot(), check_exact=True)
        assert w.counts == free.counts
    tight = _sim(11, window=(lo + 1, hi - 1))
    tight.run(t=30.0, progress=False)
    assert tight.reflections > 0  # the same start, held: now the window acts


def test_reflections_keep_energy_momentum_and_the_books():
    w = _sim(5, n_left=20, window=(19, 21), check=1)
    w.run(t=5.0, progress=False)
    w.reset_averages()
    s0, r0 = w.snapshot(), w.reflections
    w.run(collisions=60_000, progress=False)
    led = w.ledger
    assert w.violations == 0  # side and channel flags stay consistent after reflections
    # energy: reflections change no speed, so input - loss is still the whole change
    assert led["energy_change"] == pytest.approx(
        led["floor_energy_in"] - led["collisional_loss"], abs=1e-9 * led["floor_energy_in"])
    s1 = w.snapshot()
    # momentum: pairs conserve it; the walls, divider faces and reflections took the rest
    assert led["slit_impulse_x"] != 0.0
    assert s1.vx.sum() - s0.vx.sum() == pytest.approx(
        led["wall_impulse_x"] + led["slit_impulse_x"], abs=1e-9 * np.abs(s1.vx).sum())
    assert s1.vz.sum() - s0.vz.sum() == pytest.approx(
        led["floor_impulse"] + led["edge_impulse"] - N * SYSTEM.g * led["time"],
        abs=1e-9 * led["floor_impulse"])
    c = w.crossings()
    assert (c.attempts == c.crossings + c.reflections).all()
    both = c[c.side == "both"]
    assert set(both.N_side) <= {19, 20, 21}  # occupation never left the window
    assert both.time.sum() == pytest.approx(2 * led["time"], rel=1e-12)
    left, right = c[c.side == "left"], c[c.side == "right"]
    # only a crossing out of the window is reflected: left emitters at n_left = lo,
    # right emitters at n_left = hi (N_side = N - hi)
    assert set(left[left.reflections > 0].N_side) == {19}
    assert set(right[right.reflections > 0].N_side) == {N - 21}
    assert left[left.N_side == 19].crossings.sum() == 0
    assert c[c.side == "both"].reflections.sum() == w.reflections - r0 > 100
    assert w.counts["slit_crossing"] > 0


def test_windowed_rates_agree_with_the_free_run():
    """Emission rates F_l(n_left), F_r(n_left) of one windowed run (window 19..23 around
    the symmetric state, which the free run visits most) against one free run, at the
    three inner occupations of the window, within 3.5 combined Poisson standard errors
    (sqrt(attempts) / time). At N = 40 the z-scores of eight seeds had unit spread at
    these occupations; the edges are compared loosely (4.5 SE): there the windowed gas
    spends long stretches that the free run only visits in passing, which moves the
    left rate at the upper edge by about 1.5 SE in this run length."""
    free = _sim(11)
    free.run(t=20.0, progress=False)
    free.reset_averages()
    free.run(t=1500.0, progress=False)
    w = _sim(12, n_left=21, window=(19, 23))
    w.run(t=20.0, progress=False)
    w.reset_averages()
    w.run(t=600.0, progress=False)
    assert w.reflections > 0
    f, g = free.crossings(), w.crossings()
    for side in ("left", "right"):
        a = f[f.side == side].set_index("N_side")
        b = g[g.side == side].set_index("N_side")
        for n_left in range(19, 24):
            n_side = n_left if side == "left" else N - n_left
            assert b.attempts[n_side] > 150 and a.attempts[n_side] > 150
            z = (b.F[n_side] - a.F[n_side]) / np.hypot(b.F_err[n_side], a.F_err[n_side])
            assert abs(z) < (3.5 if 19 < n_left < 23 else 4.5), (side, n_left, z)


def test_window_is_validated_settable_and_checkpointed(tmp_path):
    with pytest.raises(ValueError, match="window"):
        _sim(1, n_left=20, window=(21, 25))
    with pytest.raises(ValueError, match="window"):
        _sim(1, window=(-1, 50))
    with pytest.raises(ValueError, match="window"):
        Simulation(SYSTEM, 10, H, mode="column", window=(0, 10))
    sim = _sim(2)
    sim.run(t=2.0, progress=False)
    n = sim.n_left
    sim.window = (n - 1, n + 1)
    assert sim.window == (n - 1, n + 1) and sim.info["window"] == [n - 1, n + 1]
    path = tmp_path / "w.npz"
    sim.save(path)
    back = Simulation.load(path)
    assert back.window == sim.window
    sim.run(t=5.0, progress=False)
    back.run(t=5.0, progress=False)
    assert back.reflections == sim.reflections > 0
    pd.testing.assert_frame_equal(back.snapshot(), sim.snapshot(), check_exact=True)
    with pytest.raises(ValueError, match="window"):
        sim.window = (sim.n_left + 1, sim.n_left + 2)


@pytest.mark.parametrize("seed", [1, 2])
def test_a_lone_disc_held_on_its_side_heats_at_the_floors_power(seed):
    """Why no held window measures F(n_side = 1): a lone disc has nothing to collide
    with, so its |vx| never changes (elastic walls, reflections at the slit, a floor that
    only acts on vz) and the floor feeds it the exact power v_b g m (its mean force is the
    weight, moving up at v_b): its energy grows without bound and its rate of reaching
    the slit falls as the hold lasts, so a held run has no stationary F(1) to measure."""
    s = System(W=0.4)
    sim = Simulation(s, 20, 0.9, rng=seed, window=(19, 19), n_left=19)

    def lone():
        sn = sim.snapshot()
        j = int(np.flatnonzero(sn.x.values > 0)[0])
        vx, vz, z = sn.vx.values[j], sn.vz.values[j], sn.z.values[j]
        return abs(vx), 0.5 * (vx * vx + vz * vz) + s.g * z

    vx0, e0 = lone()
    sim.run(t=1500.0, progress=False)
    vx1, e1 = lone()
    assert sim.n_left == 19 and vx1 == vx0
    # one bounce's gain 2 v_b |vz| over 1500 units of ~0.15: a few % of phase noise
    assert (e1 - e0) / 1500.0 == pytest.approx(s.v_b * s.g, rel=0.05)
