"""The built-in scenes with the disc simulation: quick variants end to end, physics
checks on their tables, and resumption of an interrupted disc run."""

import numpy as np
import pandas as pd
import pytest

from analysis import run as run_mod
from analysis import tasks
from particles import Simulation
from reduced import System


def _quick(name, tmp_path):
    out = tmp_path / name
    rec = run_mod.run_scene(name, out, quick=True, cache=tmp_path / "cache", max_workers=1, progress=False)
    return out, rec


def test_fig2_simulated_column_integrates_to_nbar(tmp_path):
    out, _ = _quick("fig2", tmp_path)
    df = pd.read_csv(out / "profiles_discs.csv")
    assert {"z", "n_sim", "T_sim", "n_full", "T_full", "n_const"} <= set(df.columns)
    dz = df.z.iloc[1] - df.z.iloc[0]
    assert df.n_sim.sum() * dz == pytest.approx(320 / 1.6, rel=1e-9)  # every disc is binned
    # above the dense bottom layer the simulated column is close to the full theory
    mid = df[(df.z > 0.15) & (df.z < 0.6)]
    assert np.all(np.abs(mid.T_sim / mid.T_full - 1) < 0.2)
    assert (out / "fig2_profiles_discs.png").stat().st_size > 0


def test_fig3_tables_and_critical_heights(tmp_path):
    out, rec = _quick("fig3", tmp_path)
    discs_t = pd.read_csv(out / "fig3_discs.csv")
    assert {"h", "mean_abs", "mean_abs_se", "binder", "binder_se", "std_within", "pair_collisions"} <= set(discs_t.columns)
    assert np.all(discs_t.mean_abs_se > 0) and np.all(discs_t.pair_collisions > 0)
    hop = pd.read_csv(out / "fig3_hopping.csv")
    crit = pd.read_csv(out / "fig3_critical.csv").set_index("source").h_c
    # the exact hopping chain: |eps| grows with h and, far above h_c, approaches the
    # full theory's stable root (N = 360 is large)
    assert np.all(np.diff(hop.mean_abs) > -1e-12)
    full = pd.read_csv(out / "bifurcation.csv")
    top = full[(full.theory == "full") & (full.eps > 0) & full.stable & (full.h > 1.2)]
    h = top.h.iloc[0]
    assert np.interp(h, hop.h, hop.mean_abs) == pytest.approx(top.eps.iloc[0], abs=0.01)
    # the finite-N (Binder) critical height of the chain is close to the theory's
    assert crit["hopping chain, paper's rates (exact, Binder)"] == pytest.approx(crit["full theory"], rel=0.05)
    assert crit["simplified theory"] < crit["full theory"]
    # the granular and windowed chains at the disc heights: an exact law each (Binder cumulant
    # between the Gaussian 0 and the two-peak 2/3, |eps| growing with h)
    chains = pd.read_csv(out / "fig3_chains.csv")
    assert set(chains.rates) == {"granular", "windowed"}
    for _, g in chains.groupby("rates"):
        g = g.sort_values("h")
        assert g.binder.between(-0.01, 2 / 3).all() and np.all(np.diff(g.mean_abs) > 0)
    # the windowed chain carries its rates' errors, and the report compares it with the
    # discs height by height
    win = chains[chains.rates == "windowed"]
    assert np.all(np.isfinite(win.mean_abs_se)) and np.all(win.mean_abs_se > 0)
    assert "<|eps|> of the windowed chain against the discs" in (out / "report.md").read_text()


def test_fig4_compares_three_dynamics(tmp_path):
    out, _ = _quick("fig4", tmp_path)
    df = pd.read_csv(out / "fig4_eps.csv")
    assert set(df.source) == {"discs", "hopping model", "Langevin (weak2)"}
    # the discs and the chain move whole discs: eps = n_left / N - 1/2 with n_left an integer
    counts = (df[df.source != "Langevin (weak2)"].eps + 0.5) * 180
    assert np.allclose(counts, np.round(counts), rtol=0, atol=1e-9)
    # the reflected Langevin path stays in the box and is continuous-valued
    lan = df[df.source == "Langevin (weak2)"].eps
    assert lan.abs().max() <= 0.5 and not np.allclose((lan + 0.5) * 180, np.round((lan + 0.5) * 180))
    text = (out / "report.md").read_text()
    assert "W = 0.8" in text and "Nbar = N/W = 225" in text


def test_crosscheck_table(tmp_path):
    out, _ = _quick("crosscheck", tmp_path)
    df = pd.read_csv(out / "crosscheck.csv")
    assert df.model.nunique() == 5
    assert df.model.str.contains("granular").sum() == 1 * df.h.nunique()
    assert df.model.str.contains("windowed").sum() == 1 * df.h.nunique()  # no other label says "windowed"
    flux = pd.read_csv(out / "crosscheck_flux.csv")
    assert set(flux.route) == {"paper's theory", "granular theory", "windowed discs", "free discs (same runs)"}
    win = flux[flux.route == "windowed discs"]
    assert (win.F > 0).all() and (win.F_err > 0).all() and win.N_side.is_unique
    for col in ("disc_mean_abs", "disc_mean_abs_se", "model_mean_abs", "z_mean_abs", "disc_std", "model_std", "z_std",
                "disc_tau_int"):
        assert np.all(np.isfinite(df[col])), col
    hop = df[df.model.str.startswith("chain")]
    assert np.all(np.isfinite(hop.model_tau_int)) and np.all(hop.model_tau_int > 0)
    # a reversible chain's increment-variance ratio is below 1 and falls with the lag
    # (C(t) is a sum of decaying exponentials); the discs' is measured with an error
    mem = pd.read_csv(out / "crosscheck_memory.csv")
    assert set(mem.h) == set(df.h)
    for _, g in mem.groupby("h"):
        for col in ("windowed_chain_R", "paper_chain_R"):
            assert np.all(g[col] <= 1.0) and np.all(np.diff(g[col].to_numpy()) < 0), col
        assert np.all(g.disc_R > 0) and np.all(g.disc_R_se > 0)
    # the paper's hopping chain and its diffusion agree closely on <|eps|> (large N)
    hyd = df.set_index("model").model_mean_abs
    assert hyd["chain, paper's hydrodynamic rates"] == pytest.approx(hyd["Langevin, paper's rates (Fokker-Planck)"],
                                                                     rel=0.02)


def _task(tmp_path):
    s = System(W=0.4)
    seed = np.random.SeedSequence(3).spawn(1)[0]
    args = (s.params(), 24, 0.6, 5.0, 20.0, 0.5, 1e-5, None, seed, str(tmp_path / "c"))
    done, ckpt = tasks.task_cache(str(tmp_path / "c"), "disc-run", {
        "system": s.params(), "N": 24, "h": 0.6, "t_warmup": 5.0, "t_run": 20.0, "sample_dt": 0.5,
        "tc": 1e-5, "v_elastic": None, "seed": [seed.entropy, list(seed.spawn_key)]}, "analysis.tasks")
    return s, seed, args, done, ckpt


def test_an_interrupted_disc_run_resumes_and_finished_runs_are_kept(tmp_path, monkeypatch):
    s, seed, args, done, ckpt = _task(tmp_path)
    whole = tasks.disc_run(args[:-1] + (None,))  # no cache: one uninterrupted run
    # an interrupted run: its checkpoint written half-way through the warm-up
    sim = Simulation(s, 24, 0.6, rng=seed, tc=1e-5, sample_dt=0.5, T0=s.T_inf(24 / 0.4 / 2))
    sim.run(until=2.5, progress=False)
    sim.save(ckpt)
    resumed = tasks.disc_run(args)
    np.testing.assert_array_equal(resumed["eps"], whole["eps"])
    assert not ckpt.exists() and done.exists()
    # a finished run is loaded, not run again
    monkeypatch.setattr("particles.Simulation", None)
    again = tasks.disc_run(args)
    np.testing.assert_array_equal(again["eps"], whole["eps"])


@pytest.mark.parametrize("stop", [5.0, 12.5], ids=["end-of-warm-up", "mid-run"])
def test_a_run_killed_at_any_point_resumes_to_the_same_tables(tmp_path, stop):
    """Killed right after the warm-up's last checkpoint (before the averages were reset),
    or in the measurement: the resumed run gives the uninterrupted run's eps and
    crossings exactly."""
    s, seed, args, done, ckpt = _task(tmp_path)
    whole = tasks.disc_run(args[:-1] + (None,))
    sim = Simulation(s, 24, 0.6, rng=seed, tc=1e-5, sample_dt=0.5, T0=s.T_inf(24 / 0.4 / 2))
    sim.run(until=5.0, progress=False)
    if stop > 5.0:
        sim.reset_averages()
        sim.run(until=stop, progress=False)
    sim.save(ckpt)
    resumed = tasks.disc_run(args)
    np.testing.assert_array_equal(resumed["eps"], whole["eps"])
    pd.testing.assert_frame_equal(resumed["crossings"], whole["crossings"])


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty"])
def test_a_damaged_checkpoint_is_discarded_and_the_task_restarted(tmp_path, damage):
    s, seed, args, done, ckpt = _task(tmp_path)
    whole = tasks.disc_run(args[:-1] + (None,))
    sim = Simulation(s, 24, 0.6, rng=seed, tc=1e-5, sample_dt=0.5, T0=s.T_inf(24 / 0.4 / 2))
    sim.run(until=2.5, progress=False)
    sim.save(ckpt)
    blob = ckpt.read_bytes()
    ckpt.write_bytes({"truncated": blob[: len(blob) // 2], "garbage": b"\x00\x13 not a checkpoint",
                      "empty": b""}[damage])
    with pytest.warns(RuntimeWarning, match="discarding the unreadable checkpoint"):
        redone = tasks.disc_run(args)
    np.testing.assert_array_equal(redone["eps"], whole["eps"])
    assert done.exists() and not ckpt.exists()
