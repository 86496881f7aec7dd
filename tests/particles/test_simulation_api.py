"""Public contract of particles.Simulation: validation, tables, checkpoints."""

import numpy as np
import pandas as pd
import pytest

from particles import Simulation
from reduced import System

SYSTEM = System(r=0.01, e=0.9, v_b=0.149, W=0.4, S=0.04)


@pytest.mark.parametrize("kwargs,name", [
    (dict(N=0), "N"), (dict(N=2.5), "N"), (dict(h=-1.0), "h"), (dict(h=0.02), "h"),
    (dict(mode="three"), "mode"), (dict(tc=-1.0), "tc"), (dict(v_elastic=np.nan), "v_elastic"),
    (dict(n_left=100), "n_left"), (dict(cell_size=0.01), "cell_size"),
    (dict(check=3), "check"), (dict(T0=0.0), "T0"), (dict(T0="hot"), "T0"),
    (dict(N="many"), "N"), (dict(sample_dt=-0.1), "sample_dt"),
])
def test_validation_names_parameter(kwargs, name):
    args = dict(N=50, h=0.12)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        Simulation(SYSTEM, args.pop("N"), args.pop("h"), **args)
    with pytest.raises(ValueError, match="system"):
        Simulation({"r": 0.01}, 10, 0.1)


def test_run_needs_a_target_and_counts_collisions():
    sim = Simulation(SYSTEM, 60, 0.12, rng=1)
    with pytest.raises(ValueError, match="t"):
        sim.run()
    sim.run(collisions=1234, progress=False)
    assert sim.counts["pair"] == 1234
    t = sim.t
    sim.run(t=0.5, progress=False)
    assert sim.t == pytest.approx(t + 0.5, abs=1e-12)


def test_seed_is_recorded_and_reproducible():
    a = Simulation(SYSTEM, 60, 0.12, rng=42)
    b = Simulation(SYSTEM, 60, 0.12, rng=np.random.SeedSequence(42))
    c = Simulation(SYSTEM, 60, 0.12, rng=43)
    assert a.info["seed"]["entropy"] == 42
    pd.testing.assert_frame_equal(a.snapshot(), b.snapshot())
    assert not np.allclose(a.snapshot().x, c.snapshot().x)
    g = np.random.default_rng(5)
    d = Simulation(SYSTEM, 60, 0.12, rng=g)
    assert "generator_state" in d.info["seed"]


def test_checkpoint_resume_is_exact(tmp_path):
    """Run 2 + 2 time units with a save/load in between: identical to 4 in one go."""
    a = Simulation(SYSTEM, 80, 0.12, rng=7)
    a.run(t=2.0, progress=False)
    path = tmp_path / "ck.npz"
    a.save(path)
    b = Simulation.load(path)
    a.run(t=2.0, progress=False)
    b.run(t=2.0, progress=False)
    pd.testing.assert_frame_equal(a.snapshot(), b.snapshot(), check_exact=True)
    pd.testing.assert_frame_equal(a.eps, b.eps, check_exact=True)
    pd.testing.assert_frame_equal(a.profiles(), b.profiles(), check_exact=True)
    assert a.counts == b.counts
    assert a.ledger == b.ledger
    assert b.info["N"] == 80 and b.system == SYSTEM


def test_run_writes_checkpoint_and_resumes_until(tmp_path):
    path = tmp_path / "run.npz"
    a = Simulation(SYSTEM, 40, 0.12, rng=2)
    a.run(until=1.0, progress=False, checkpoint=path)
    b = Simulation.load(path)
    assert b.t == a.t == 1.0 and b.counts == a.counts
    a.run(until=3.0, progress=False)
    b.run(until=3.0, progress=False, checkpoint=path)
    b.run(until=2.0, progress=False)  # already there: nothing to do
    pd.testing.assert_frame_equal(a.snapshot(), b.snapshot(), check_exact=True)
    with pytest.raises(ValueError, match="until"):
        b.run(t=1.0, until=5.0)


def test_eps_sampling_and_profile_normalisation():
    """eps is sampled every sample_dt; the profile of each side integrates to
    <N_side>/W over the very same samples (every disc below profile_height)."""
    sim = Simulation(SYSTEM, 100, 0.12, rng=3, sample_dt=0.05, profile_height=20.0,
                     profile_dz=0.01)
    sim.run(t=5.0, progress=False)
    eps = sim.eps
    assert np.allclose(np.diff(eps.t), 0.05)
    assert eps.t.iloc[0] == 0.0 and len(eps) == 101
    assert np.all(eps.eps == eps.n_left / 100 - 0.5)
    p = sim.profiles()
    left = p[p.side == "left"].n.sum() * 0.01 * SYSTEM.W
    right = p[p.side == "right"].n.sum() * 0.01 * SYSTEM.W
    assert left == pytest.approx(eps.n_left.mean(), rel=1e-12)
    assert right == pytest.approx(100 - eps.n_left.mean(), rel=1e-12)
    hot = p[p.samples > 100]
    assert np.all(hot["T"] > 0) and np.all(np.isfinite(hot["T"]))


def test_column_mode_has_no_divider():
    sim = Simulation(SYSTEM, 60, 0.12, mode="column", rng=4)
    sim.run(t=3.0, progress=False)
    c = sim.counts
    assert c["divider_bounce"] == c["slit_crossing"] == c["slit_entry"] == 0
    assert len(sim.eps) == 0
    assert set(sim.profiles().side) == {"column"}
    s = sim.snapshot()
    assert s.x.min() >= SYSTEM.r * (1 - 1e-9) and s.x.max() <= SYSTEM.W - SYSTEM.r * (1 - 1e-9)


def test_crossings_table_books_balance():
    sim = Simulation(SYSTEM, 80, 0.12, rng=5)
    sim.run(t=2.0, progress=False)
    sim.reset_averages()
    c0 = sim.counts["slit_crossing"]
    sim.run(t=20.0, progress=False)
    df = sim.crossings()
    assert df[df.side == "both"].crossings.sum() == sim.counts["slit_crossing"] - c0 > 0
    for side, span in (("left", 20.0), ("right", 20.0), ("both", 40.0)):  # both sides exposed
        assert df[df.side == side].time.sum() == pytest.approx(span, rel=1e-12)
    both = df[df.side == "both"].set_index("N_side")
    left = df[df.side == "left"].set_index("N_side")
    right = df[df.side == "right"].set_index("N_side")
    k = both.index[both.crossings > 0][0]
    assert both.crossings[k] == left.crossings.get(k, 0) + right.crossings.get(k, 0)
    assert np.allclose(df.F_err, np.sqrt(df.crossings) / df.time)


def test_paper_profile_case_table():
    from particles import paper_profile_case
    df = paper_profile_case(t_warmup=2.0, t_average=10.0, progress=False, rng=1)
    assert list(df.columns[:3]) == ["z", "n", "T"]
    assert df.attrs["info"]["N"] == 320 and df.attrs["info"]["mode"] == "column"
    assert df.attrs["captured"] == pytest.approx(1.0)  # every disc below the profile top
    assert (df.n.sum() * 0.02) == pytest.approx(320 / 1.6)  # integral of n = Nbar


def test_step_counts_events_exactly_across_buffer_refills():
    """step(n) processes exactly n events even when the eps buffer (2^16 samples)
    fills on the way, and no sample is lost or doubled."""
    sim = Simulation(SYSTEM, 60, 0.12, rng=6, sample_dt=1e-4)
    sim.step(300_000)
    c = sim.counts
    assert sum(v for k, v in c.items()
               if k not in ("tc_elastic", "cutoff_elastic", "grazing")) == 300_000
    eps = sim.eps
    assert len(eps) > 1 << 16
    assert np.allclose(np.diff(eps.t), 1e-4)


def test_collapse_guards_recorded_and_effective():
    """tc and v_elastic are recorded; in a cold dense inelastic bed the TC model fires,
    and with tc = 0 it never does."""
    system = System(r=0.01, e=0.6, v_b=0.05, W=0.3, S=0.03)
    a = Simulation(system, 200, 0.1, rng=8, tc=1e-4, v_elastic=1e-3, sample_dt=0.0)
    a.run(collisions=50_000, progress=False)
    info = a.info
    assert info["tc"] == 1e-4 and info["v_elastic"] == 1e-3
    assert info["tc_elastic"] > 0 and info["tc_elastic"] == a.counts["tc_elastic"]
    b = Simulation(system, 200, 0.1, rng=8, tc=0.0, v_elastic=1e-3, sample_dt=0.0)
    b.run(collisions=50_000, progress=False)
    assert b.counts["tc_elastic"] == 0


def test_copy_continues_identically_and_perturbation_keeps_the_energy():
    import numpy as np
    from particles import Simulation
    from reduced import System
    s = System(W=0.3)
    sim = Simulation(s, 20, 0.5, rng=4, sample_dt=0.5)
    sim.run(t=5.0, progress=False)
    twin = sim.copy()
    sim.run(t=5.0, progress=False)
    twin.run(t=5.0, progress=False)
    assert twin.t == sim.t and twin.n_left == sim.n_left and twin.counts == sim.counts
    e0, n0 = sim.energy(), sim.n_left
    sim.perturb_velocities(np.random.default_rng(1), 1e-6)
    assert sim.energy() == pytest.approx(e0, rel=1e-12) and sim.n_left == n0
    with pytest.raises(ValueError, match="relative"):
        sim.perturb_velocities(np.random.default_rng(1), -1.0)


def test_run_stops_on_the_crossing_that_leaves_the_n_left_range():
    # oracle: single events until n_left leaves (lo, hi); the bounded run must end on
    # that same event, at the same time and state
    system = System(r=0.01, e=0.9, v_b=0.149, W=0.2, S=0.1)
    sim = Simulation(system, 40, 0.3, rng=11, sample_dt=0.0)
    sim.run(t=5.0, progress=False)
    n0 = sim.n_left
    lo, hi = n0 - 2, n0 + 2
    ref = sim.copy()
    while lo < ref.n_left < hi:
        ref.step(1)
    sim.run(t=1e6, n_left_range=(lo, hi), progress=False)
    assert sim.n_left == ref.n_left and sim.n_left in (lo, hi)
    assert sim.t == ref.t
    pd.testing.assert_frame_equal(sim.snapshot(), ref.snapshot(), check_exact=True)
    t = sim.t
    sim.run(t=1.0, n_left_range=(lo, hi), progress=False)  # already outside: no-op
    assert sim.t == t
    with pytest.raises(ValueError, match="n_left_range"):
        sim.run(t=1.0, n_left_range=(5, 5), progress=False)
    column = Simulation(system, 10, 0.3, mode="column", rng=1)
    with pytest.raises(ValueError, match="n_left_range"):
        column.run(t=1.0, n_left_range=(0, 10), progress=False)


@pytest.mark.parametrize("kwargs", [dict(), dict(K=3), dict(mode="column")])
def test_compartment_energies_partition_the_kinetic_energy(kwargs):
    """Independent of ``side``: compartments from the centres' x (k W - K W / 2 < x); the
    energies sum to the total energy; the counts are n_k."""
    sim = Simulation(SYSTEM, 60, 0.12, rng=11, **kwargs)
    sim.run(t=2.0, progress=False)
    df, s = sim.compartment_energies(), sim.snapshot()
    K = sim.K
    x0 = 0.0 if sim.mode == "column" else -K * SYSTEM.W / 2
    k = np.clip(np.floor((s.x - x0) / SYSTEM.W).astype(int), 0, K - 1)
    v2 = 0.5 * (s.vx ** 2 + s.vz ** 2)
    assert list(df.index) == list(range(K))
    assert np.array_equal(df.n, sim.n_k) and np.array_equal(df.n, np.bincount(k, minlength=K))
    for j in range(K):
        assert df.kinetic[j] == pytest.approx(v2[k == j].sum(), rel=1e-12)
        assert df.potential[j] == pytest.approx(SYSTEM.g * s.z[k == j].sum(), rel=1e-12)
    assert df.kinetic.sum() + df.potential.sum() == pytest.approx(sim.energy(), rel=1e-12)
    assert np.allclose(df["T"] * df.n, df.kinetic, rtol=1e-12)


def test_compartment_energies_of_an_empty_compartment_is_nan():
    sim = Simulation(SYSTEM, 30, 0.12, n_left=0, rng=3)
    df = sim.compartment_energies()
    assert df.n[0] == 0 and df.kinetic[0] == 0.0 and np.isnan(df["T"][0])
    assert df["T"][1] == pytest.approx(df.kinetic[1] / 30, rel=1e-12)
