"""The switching scene: mean first-passage times between the states."""

import numpy as np
import pandas as pd
import pytest



@pytest.fixture(scope="module")
def out(quick_scene):
    return quick_scene("switching")


def test_simulated_mfpts_agree_with_the_exact_ones_within_3_se(out):
    sim = pd.read_csv(out / "switching_sim.csv")
    assert set(sim.method) == {"gillespie", "langevin-weak2"}
    assert (sim["residences"] >= 50).all()  # min_switches
    assert (sim.z.abs() < 3).all(), sim[["N", "mu", "method", "z"]]


def test_only_points_with_frequent_switching_are_simulated(out):
    ex = pd.read_csv(out / "switching_exact.csv")
    sim = pd.read_csv(out / "switching_sim.csv")
    rare = ex[ex.log_mfpt_chain > np.log(1e9)]
    assert len(rare) and not sim.merge(rare[["N", "mu"]]).size


def test_langevin_misses_the_mfpt_by_a_factor_growing_like_the_barrier_gap(out):
    ex = pd.read_csv(out / "switching_exact.csv")
    g = ex[(ex.mu == 6.0) & (ex.N >= 40)].sort_values("N")  # small N: prefactor effects dominate
    assert np.all(np.diff(g.log_miss) > 0) and g.log_miss.iloc[-1] > np.log(2.0)
    growth = pd.read_csv(out / "switching_miss_growth.csv").set_index("mu")
    assert growth.loc[6.0, "slope"] == pytest.approx(growth.loc[6.0, "dS_minus_dS_fp"], rel=0.15)


def test_asymptotics_approach_the_exact_times_as_N_grows(out):
    ex = pd.read_csv(out / "switching_exact.csv")
    g = ex[ex.mu == 6.0].sort_values("N")
    for col, ref in (("log_mfpt_kramers", "log_mfpt_fp"), ("log_mfpt_wkb", "log_mfpt_chain")):
        err = (g[col] - g[ref]).abs().to_numpy()
        assert err[-1] < err[0] and err[-1] < 0.1


def test_residence_times_are_close_to_exponential_for_rare_switching(out):
    sv = pd.read_csv(out / "switching_survival.csv")
    assert np.abs(sv.survival - sv.exponential).max() < 0.1
