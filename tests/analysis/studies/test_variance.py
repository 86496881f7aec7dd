"""The variance scene: where the paper's std(eps) = [4N(mu-4)]^(-1/2) holds."""

import numpy as np
import pandas as pd
import pytest

from analysis.studies.variance import scaling_limit


@pytest.fixture(scope="module")
def out(quick_scene):
    return quick_scene("variance")


def test_exact_std_over_the_formula_tends_to_one_as_mu_to_4_at_large_N(out):
    t = pd.read_csv(out / "variance_exact.csv")
    # at fixed small mu - 4 the ratio approaches 1 as N grows (the window opens) ...
    mu = t.mu.unique()[np.argmin(np.abs(t.mu.unique() - 4.11))]
    dev = t[t.mu == mu].sort_values("N").R_chain.sub(1).abs().to_numpy()
    assert np.all(np.diff(dev) < 0) and dev[-1] < 0.05
    # ... and fails on both sides at the largest N: critical region and nonlinear drift
    big = t[t.N == t.N.max()].sort_values("mu")
    assert big.R_chain.iloc[0] < 0.5 and big.R_chain.iloc[-1] < 0.6
    win = pd.read_csv(out / "variance_window.csv").set_index("N")
    w = win.loc[t.N.max()]
    assert w.fails_below and w.fails_above and 4.0 < w.mu_lo < w.mu_hi < 5.0


def test_the_critical_region_collapses_onto_the_quartic_scaling_law(out):
    t = pd.read_csv(out / "variance_exact.csv")
    # at fixed s the corrections are O(mu - 4) = O(s / sqrt(N)): small for s < 8 at N = 1e4
    big = t[(t.N == t.N.max()) & (t.s < 8)]
    assert np.allclose(big.R_chain, scaling_limit(big.s.to_numpy()), atol=0.025)
    small = t[(t.N == t.N.min()) & (t.s < 8)]
    # the smallest N is visibly further from the limit: the collapse is an N -> inf statement
    assert np.abs(small.R_chain - scaling_limit(small.s.to_numpy())).max() > 0.05


def test_scaling_limit_is_one_deep_in_the_window():
    assert scaling_limit([1e4])[0] == pytest.approx(1.0, abs=1e-4)


def test_fokker_planck_and_linear_noise_join_the_chain_at_large_N(out):
    t = pd.read_csv(out / "variance_exact.csv")
    big = t[t.N == t.N.max()]
    assert np.allclose(big.std_fp, big.std_chain, rtol=1e-3)
    deep = big[big.s > 50]
    assert np.allclose(deep.std_lna, deep.std_chain, rtol=0.02)


def test_simulations_agree_with_their_own_exact_values(out):
    sim = pd.read_csv(out / "variance_sim.csv")
    assert set(sim.method) == {"gillespie", "langevin-weak2"}
    assert (sim.z_own.abs() < 3).all(), sim[["method", "N", "mu", "z_own"]]
    assert "within 5%" in (out / "report.md").read_text()
