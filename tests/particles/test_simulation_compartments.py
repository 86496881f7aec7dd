"""K compartments (a row and a ring): the invariants of the engine checked from outside
(no overlap, every centre in its own compartment and outside the dividers unless in a
slit, N conserved, the books of the crossings balancing the occupations), the energy and
momentum ledgers exact, and the equilibrium of an elastic gas on a static floor: the
effusion rate through each slit S n_k(h_d) sqrt(T / 2 pi) and equal occupations whatever
the slit heights (the barometric law is the same in every compartment)."""

import numpy as np
import pandas as pd
import pytest

from particles import Simulation
from reduced import System

SYSTEM = System(r=0.01, e=0.8, v_b=0.2, W=0.15, S=0.03)


def assert_state_ok(sim):
    """From a snapshot alone: all pairs >= 2r apart (nearest image in a ring), every
    centre above the floor, inside the compartment its side flag names (from the
    geometry: compartment k spans (k - K/2) W < x < (k + 1 - K/2) W) and at least r from
    its boundaries, except a disc in a slit channel, which lies within r of that
    divider's line and inside its slit."""
    s = sim.snapshot()
    r, W, S, K = sim.system.r, sim.system.W, sim.system.S, sim.K
    x, z = s.x.to_numpy(), s.z.to_numpy()
    tol = 1e-9 * r
    dx = x[:, None] - x[None, :]
    if sim.ring:
        dx -= K * W * np.round(dx / (K * W))
    d2 = dx ** 2 + (z[:, None] - z[None, :]) ** 2
    np.fill_diagonal(d2, np.inf)
    assert np.sqrt(d2.min()) > 2 * r - tol
    assert z.min() > r - tol
    lo = (s.side.to_numpy() - K / 2) * W
    hi = lo + W
    assert np.all((x > lo - tol) & (x < hi + tol))
    chan = s.chan.to_numpy() > 0
    inner = chan | (x < lo + r - tol) | (x > hi - r + tol)
    assert np.array_equal(inner, chan)  # only channel discs come within r of a boundary
    d = s.chan.to_numpy()[chan] - 1
    heights = np.array(sim.heights)
    assert np.all(np.abs(z[chan] - heights[d]) < S / 2 + tol)
    line = (d + 1 - K / 2) * W  # the divider's line, the seam at -K W / 2 or K W / 2
    off = np.abs(x[chan] - line)
    if sim.ring:
        off = np.minimum(off, np.abs(np.abs(x[chan]) - K * W / 2))
    assert np.all(off < r + tol)
    assert np.array_equal(np.bincount(s.side, minlength=K), sim.n_k)


@pytest.mark.parametrize("ring", [False, True])
def test_no_overlap_and_the_books_balance(ring):
    """4e5 events of a dense, driven, inelastic gas in three narrow compartments, the
    engine checking after EVERY event all discs against all others and the walls
    (check=2); independent checks of the snapshot every 1e5 events; N conserved, and the
    occupations moved by the crossings alone."""
    heights = [0.05, 0.06, 0.045] if ring else [0.05, 0.06]
    sim = Simulation(SYSTEM, 60, heights, K=3, ring=ring, rng=11, check=2, tc=1e-6,
                     sample_dt=0.0)
    n0 = sim.n_k
    for _ in range(4):
        sim.step(100_000)
        assert_state_ok(sim)
        assert sim.n_k.sum() == 60
    assert sim.violations == 0
    assert sim.max_overlap < 1e-9 * SYSTEM.r
    offsets = sim.max_slit_offsets
    assert offsets.shape == (len(heights),)
    assert np.all(offsets > 0) and np.all(offsets < SYSTEM.S / 2)  # every slit used, inside
    assert sim.counts["slit_crossing"] > 1000
    # divider d moves discs between d and d + 1 (mod 3): in minus out balances each n_k
    c = sim._s.crossed.sum(axis=2)  # (divider, out of its low / high compartment)
    moved = np.zeros(3, np.int64)
    for d in range(len(heights)):
        a, b = d, (d + 1) % 3
        moved[a] += c[d, 1] - c[d, 0]
        moved[b] += c[d, 0] - c[d, 1]
    assert np.array_equal(sim.n_k, n0 + moved)


@pytest.mark.parametrize("ring", [False, True])
def test_ledgers_exact(ring):
    """Sawtooth floor, e = 0.9, three compartments: energy change = floor input -
    collisional loss; floor + slit-edge impulse - N g t = change of total vertical
    momentum; side-wall and divider-face impulse = change of total horizontal momentum
    (pairs conserve it, also through a ring's seam); all to 1e-9 relative."""
    system = System(r=0.01, e=0.9, v_b=0.149, W=0.3, S=0.04)
    sim = Simulation(system, 150, 0.12, K=3, ring=ring, rng=4, sample_dt=0.0)
    sim.run(collisions=20_000, progress=False)
    sim.reset_averages()
    s0 = sim.snapshot()
    sim.run(collisions=100_000, progress=False)
    led, s1 = sim.ledger, sim.snapshot()
    assert led["collisional_loss"] > 0 and led["edge_impulse"] != 0.0
    assert led["energy_change"] == pytest.approx(
        led["floor_energy_in"] - led["collisional_loss"], abs=1e-9 * led["floor_energy_in"])
    assert s1.vz.sum() - s0.vz.sum() == pytest.approx(
        led["floor_impulse"] + led["edge_impulse"] - sim.N * system.g * led["time"],
        abs=1e-9 * led["floor_impulse"])
    assert s1.vx.sum() - s0.vx.sum() == pytest.approx(
        led["wall_impulse_x"] + led["slit_impulse_x"], abs=1e-9 * np.abs(s1.vx).sum())
    assert sim.counts["slit_crossing"] > 0
    if ring:
        assert sim.counts["side_wall"] == 0


def test_energy_conserved_elastic_static_floor_ring():
    system = System(r=0.01, e=1.0, W=0.3, S=0.04)
    sim = Simulation(system, 200, 0.1, K=4, ring=True, rng=3, static_floor=True, T0=0.05,
                     sample_dt=0.0)
    e0 = sim.energy()
    sim.run(collisions=100_000, progress=False)
    assert abs(sim.energy() - e0) < 1e-9 * e0
    assert sim.max_slit_offsets.min() > 0  # all four slits, the seam's included


def test_equilibrium_effusion_per_slit_and_equal_occupations():
    """e = 1, static floor, slits at two different heights: crossings out of each
    compartment through each slit per unit time against S n_k(h_d) sqrt(T / 2 pi)
    (n_k integrated over the slit from the measured profile; T = (E/N - g r) / 2 exact
    for the ideal gas, see test_particles_equilibrium) within 5 %, and the mean
    occupation of every compartment N/3 within 4 batch-means standard errors (10 batches
    of 100 time units, ~6 relaxation times of the occupations each): the slit heights set
    the exchange rates, not the equilibrium."""
    system = System(r=0.001, e=1.0, W=0.4, S=0.05)
    N, heights, dz = 450, (0.1, 0.175), 0.025
    sim = Simulation(system, N, list(heights), K=3, rng=9, static_floor=True, T0=0.2,
                     sample_dt=0.05, cell_size=0.05, grid_height=1.0, profile_dz=dz,
                     profile_height=1.0)
    E = sim.energy()
    T = (E / N - system.g * system.r) / 2
    sim.run(t=50.0, progress=False)
    sim.reset_averages()
    t0 = sim.t
    sim.run(t=1000.0, progress=False)
    p = sim.profiles()
    span = sim.ledger["time"]
    out = sim._s.crossed.sum(axis=2)
    for d, h in enumerate(heights):
        in_slit = p[(p.z > h - system.S / 2) & (p.z < h + system.S / 2)]
        for way, k in enumerate((d, d + 1)):
            n_slit = in_slit[in_slit.compartment == k].n.sum() * dz  # = S n_k(h) to O(S^2)
            assert len(in_slit[in_slit.compartment == k]) == 2  # two bins tile the slit
            rate = out[d, way] / span
            print(f"slit {d} out of {k}: {rate:.4g} against {n_slit * np.sqrt(T / (2 * np.pi)):.4g}")
            assert out[d, way] > 4000  # Poisson error < 1.6 %: a 5 % test that can fail
            assert rate == pytest.approx(n_slit * np.sqrt(T / (2 * np.pi)), rel=0.05), (d, k)
    occ = sim.occupations
    occ = occ[occ.t >= t0].iloc[:20000]
    assert len(occ) == 20000
    for k in range(3):
        b = occ[f"N_{k}"].to_numpy().reshape(10, -1).mean(axis=1)
        m, se = b.mean(), b.std(ddof=1) / np.sqrt(10)
        print(f"<N_{k}> = {m:.2f} +- {se:.2f} (N/3 = {N / 3:g})")
        assert se < 0.02 * N / 3
        assert abs(m - N / 3) < 4 * se, (k, m, se)
    # the exact occupation times agree with the samples and add up to the elapsed time
    ot = sim.occupation_time()
    for k in range(3):
        g = ot[ot.compartment == k]
        assert g.time.sum() == pytest.approx(span, rel=1e-12)
        mean = (g.N_k * g.time).sum() / g.time.sum()
        assert mean == pytest.approx(occ[f"N_{k}"].mean(), abs=1.0)


def test_crossing_tables_of_three_compartments():
    """The tables of K = 3: per slit and side the attempts add up to the crossings the
    engine counted, each emitter's times to the elapsed time; the pooled rows are the
    sums; the pair-resolved table, summed over the receiver's occupation, gives the
    per-emitter table (two bookkeepings of the same crossings), and its times add up to
    the elapsed time per slit."""
    system = System(r=0.01, e=0.9, v_b=0.149, W=0.2, S=0.1)
    sim = Simulation(system, 60, [0.25, 0.3], K=3, rng=5, sample_dt=0.0,
                     T0=system.T_inf(60 / 0.2 / 3))
    assert sim.info["pair_rates"] is True
    sim.run(t=2.0, progress=False)
    sim.reset_averages()
    c0 = sim.counts["slit_crossing"]
    sim.run(t=30.0, progress=False)
    span = sim.ledger["time"]
    df = sim.crossings()
    assert set(df.columns) >= {"slit", "compartment", "side", "N_side", "F", "F_err"}
    per = df[df.slit >= 0]
    assert per.crossings.sum() == sim.counts["slit_crossing"] - c0 > 100
    for (d, side), g in per.groupby(["slit", "side"]):
        assert g.time.sum() == pytest.approx(span, rel=1e-12)
        assert set(g.compartment) == {d if side == "left" else d + 1}
    both = df[df.slit == -1].set_index("N_side")
    sums = per.groupby("N_side")[["crossings", "time"]].sum()
    assert np.array_equal(both.crossings.to_numpy(), sums.crossings.to_numpy())
    np.testing.assert_allclose(both.time.to_numpy(), sums.time.to_numpy(), rtol=1e-12)
    pair = sim.crossings(pair=True)
    assert (pair.N_side + pair.N_other <= 60).all()
    for (d, side), g in pair.groupby(["slit", "side"]):
        assert g.time.sum() == pytest.approx(span, rel=1e-12)
        marg = g.groupby("N_side")[["crossings", "time"]].sum()
        one = per[(per.slit == d) & (per.side == side)].set_index("N_side")
        assert np.array_equal(marg.crossings.to_numpy(), one.crossings.to_numpy())
        np.testing.assert_allclose(marg.time.to_numpy(), one.time.to_numpy(), rtol=1e-9)
    with pytest.raises(ValueError, match="pair"):
        Simulation(system, 60, 0.3, K=3, pair_rates=False, rng=1).crossings(pair=True)


def test_defaults_and_equivalences():
    """A row of two compartments is the two-compartment box (mode, trajectory); one
    height for all equals the same height per divider; the initial counts default to
    as even as possible."""
    system = System(W=0.3)
    a = Simulation(system, 41, 0.5, rng=2, sample_dt=0.5)
    b = Simulation(system, 41, 0.5, K=2, mode="compartments", rng=2, sample_dt=0.5)
    for s in (a, b):
        s.run(t=3.0, progress=False)
    assert b.mode == "two-compartment"
    pd.testing.assert_frame_equal(a.snapshot(), b.snapshot(), check_exact=True)
    c = Simulation(system, 41, 0.5, K=3, rng=2, sample_dt=0.5)
    d = Simulation(system, 41, [0.5, 0.5], K=3, rng=2, sample_dt=0.5)
    assert c.n_k.tolist() == [14, 14, 13] and c.info["n_initial"] == [14, 14, 13]
    assert c.h == d.h == 0.5 and c.heights == (0.5, 0.5)
    for s in (c, d):
        s.run(t=3.0, progress=False)
    pd.testing.assert_frame_equal(c.snapshot(), d.snapshot(), check_exact=True)
    pd.testing.assert_frame_equal(c.occupations, d.occupations, check_exact=True)
    assert c.mode == "compartments" and not c.ring
    np.testing.assert_allclose(c.dividers, [-0.15, 0.15], atol=1e-15)
    with pytest.raises(ValueError, match="occupations"):
        c.eps
    e = Simulation(system, 40, (0.5, 0.6, 0.7), K=3, ring=True, n_initial=(40, 0, 0), rng=1)
    assert e.n_k.tolist() == [40, 0, 0] and e.heights == (0.5, 0.6, 0.7)


@pytest.mark.parametrize("kwargs,name", [
    (dict(K=1), "K"), (dict(K=2.5), "K"), (dict(K=0), "K"), (dict(K="3"), "K"),
    (dict(K=2, ring=True), "ring"), (dict(K=3, mode="two-compartment"), "K"),
    (dict(mode="column", K=3), "K"), (dict(K=3, h=[0.3]), "h"),
    (dict(K=3, h=[0.3, 0.01]), "h"), (dict(K=3, h=[0.3, np.inf]), "h"),
    (dict(K=3, ring=True, h=[0.3, 0.3]), "h"), (dict(K=3, n_initial=[10, 10, 10]), "n_initial"),
    (dict(K=3, n_initial=[40, -5, 5]), "n_initial"), (dict(K=3, n_initial=[20, 20]), "n_initial"),
    (dict(K=3, n_left=20), "n_left"), (dict(K=3, window=(10, 30)), "window"),
    (dict(K=2, pair_rates=True), "pair_rates"), (dict(K=3, pair_rates="yes"), "pair_rates"),
])
def test_bad_compartment_settings_are_refused(kwargs, name):
    args = dict(h=0.3)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        Simulation(SYSTEM, 40, args.pop("h"), **args)
