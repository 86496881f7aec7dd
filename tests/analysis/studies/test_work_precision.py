"""The work-precision scene: error against CPU time, cheapest methods, weak orders."""

import pandas as pd
import pytest



@pytest.fixture(scope="module")
def out(quick_scene):
    return quick_scene("work-precision")


def test_measured_weak_orders_match_the_nominal_ones(out):
    fit = pd.read_csv(out / "weak_order_fit.csv").set_index("method")
    assert fit.loc["em", "measured_order"] == pytest.approx(1.0, abs=0.3)
    assert fit.loc["weak2", "measured_order"] == pytest.approx(2.0, abs=0.4)
    assert (fit.min_bias_over_se > 5).all()  # the biases are resolved, not noise


def test_every_method_is_in_the_table(out):
    t = pd.read_csv(out / "work_precision.csv")
    assert {"ssa", "tau-leap", "em", "weak2", "sdeint-euler", "sdeint-sri2"} <= set(t.method)
    assert set(t.regime) == {"stationary", "large-N", "switching"}
    ex = pd.read_csv(out / "work_precision_exact_cost.csv")
    assert set(ex.method) == {"exact-chain", "exact-diffusion"} and (ex.cpu_time > 0).all()


def test_the_exact_ssa_is_unbiased_against_the_chain(out):
    t = pd.read_csv(out / "work_precision.csv")
    ssa = t[t.method == "ssa"]
    assert (ssa.z.abs() < 3).all()


def test_cheapest_methods_did_reach_their_accuracy(out):
    t = pd.read_csv(out / "work_precision.csv")
    best = pd.read_csv(out / "work_precision_cheapest.csv")
    reached = best[best.method != "none"]
    assert len(reached)
    for r in reached.itertuples():
        g = t[(t.regime == r.regime)].dropna(subset=["se"])
        bound = (g.error_chain.abs() + 2 * g.se) / g.exact_chain.abs()
        ok = g[bound <= r.target]
        assert ok.cpu_time.min() == pytest.approx(r.cpu_time) and ok.loc[ok.cpu_time.idxmin(), "method"] == r.method
    assert "Cheapest" in (out / "report.md").read_text()
