"""Tests of reduced.chain.exact.birth_death: the stationary law and mean first-passage
times against linear-algebra oracles in float64 and 60-digit decimal (tests/naive.py),
a first-step recursion, and the WKB growth at N = 1e6; underflowing rates and broken
models are never silent."""

import math

import numpy as np
import pytest

from reduced.chain import exact as ex
from reduced.theory.models import FluxModel, SimplifiedFlux

from ... import naive
from .states import mode_and_centre


class _Broken(FluxModel):
    """A model that underflows to log F = -inf at n = 5 (or returns NaN)."""

    def __init__(self, N, bad):
        self.N, self.bad = N, bad

    def _log_rate(self, n):
        out = 2 * np.log(n)
        return np.where(np.isclose(n, 5), self.bad, out)


# ---------------------------------------------------------------- stationary law

@pytest.mark.parametrize("N,mu", [(1, 3.0), (2, 20.0), (7, 0.0), (12, 4.5)])
def test_stationary_matches_nullspace_oracle(N, mu):
    m = SimplifiedFlux(N, mu)
    pi = ex.stationary_distribution(m)
    ref = naive.stationary(m)
    np.testing.assert_allclose(pi, ref, rtol=1e-10, atol=1e-300)
    assert pi.sum() == pytest.approx(1.0, abs=1e-14)


@pytest.mark.parametrize("N,mu", [(2, 20.0), (30, 0.0), (30, 8.0), (30, 20.0)])
def test_stationary_matches_decimal_oracle(N, mu):
    # float64 elimination is already off by 1e-8 at N = 30, mu = 8; 60 digits are not
    pi = ex.stationary_distribution(SimplifiedFlux(N, mu))
    ref = naive.stationary_decimal(N, mu)
    np.testing.assert_allclose(pi, ref, rtol=1e-12, atol=1e-300)


def test_global_balance():
    m = SimplifiedFlux(200, 6.0)
    pi = ex.stationary_distribution(m)
    Q = naive.generator(m)
    scale = np.abs(pi[:, None] * Q).sum(axis=0)  # size of the terms in each balance
    assert np.all(np.abs(pi @ Q) <= 1e-12 * scale + 1e-300)


def test_moments_against_oracle():
    m = SimplifiedFlux(30, 8.0)
    pi = naive.stationary_decimal(30, 8.0)
    eps = np.arange(31) / 30 - 0.5
    w = np.where(eps > 0, pi, 0.0)
    w[15] = pi[15] / 2  # the documented convention: n = N/2 counts half in each well
    mean = (w @ eps) / w.sum()
    var = (w @ (eps - mean) ** 2) / w.sum()
    got = ex.well_moments(m, side=+1)
    assert got.n_wells == 2 and got.weight == pytest.approx(0.5, rel=1e-12)
    assert got.mean == pytest.approx(mean, rel=1e-10)
    assert got.var == pytest.approx(var, rel=1e-9)
    assert ex.well_moments(m, side=-1).mean == pytest.approx(-mean, rel=1e-10)
    st = ex.stationary_moments(m)
    assert st.mean_abs == pytest.approx(pi @ np.abs(eps), rel=1e-10)
    assert st.fourth == pytest.approx(pi @ eps**4, rel=1e-10)
    # a single well below mu = 4: mean 0 and the whole chain; deep bistability: U -> 2/3
    one = ex.well_moments(SimplifiedFlux(30, 2.0))
    assert one.n_wells == 1 and abs(one.mean) < 1e-14 and one.weight == pytest.approx(1.0)
    assert ex.stationary_moments(SimplifiedFlux(2000, 12.0)).binder == pytest.approx(2 / 3, abs=1e-4)


# ---------------------------------------------------------------- exact MFPT

@pytest.mark.parametrize("N,mu,i,j", [
    (1, 2.0, 0, 1), (10, 6.0, 8, 5), (20, 8.0, 18, 3), (25, 3.0, 1, 20), (30, 4.5, 15, 29)])
def test_mfpt_matches_linear_solve(N, mu, i, j):
    m = SimplifiedFlux(N, mu)
    ref = naive.mfpt(m, i, j)
    assert ex.mfpt(m, i, j) == pytest.approx(ref, rel=1e-9)


@pytest.mark.parametrize("N,mu,i,j", [
    (2, 20.0, 2, 0), (2, 20.0, 0, 1), (30, 20.0, 30, 0), (30, 20.0, 0, 30), (24, 12.0, 3, 21),
    (30, 0.0, 30, 0)])
def test_log_mfpt_matches_60_digit_elimination(N, mu, i, j):
    m = SimplifiedFlux(N, mu)
    assert ex.log_mfpt(m, i, j) == pytest.approx(naive.log_mfpt_decimal(N, mu, i, j), abs=1e-10)


@pytest.mark.parametrize("N,mu,i,j", [
    (400, 20.0, 400, 0), (400, 20.0, 0, 200), (2000, 6.0, 1500, 1000), (2, 20.0, 1, 2),
    # rates down to exp(-2000): they underflow double precision, the log answers must not
    (30, 2000.0, 1, 29), (30, 2000.0, 29, 15)])
def test_log_mfpt_matches_first_step_recursion(N, mu, i, j):
    m = SimplifiedFlux(N, mu)
    ref = naive.log_mfpt_first_step_decimal(N, mu, i, j)
    assert ex.log_mfpt(m, i, j) == pytest.approx(ref, rel=1e-13, abs=1e-12)


def test_underflowing_rates_give_finite_logs():
    m = SimplifiedFlux(400, 20.0)
    lp = ex.log_stationary_distribution(m)
    assert np.all(np.isfinite(lp)) and lp.min() < -1000  # pi(N/2) ~ 1e-600
    lt = ex.log_mfpt(m, 400, 0)
    assert math.isfinite(lt) and lt > 1400
    with pytest.raises(FloatingPointError, match="log_mfpt"):
        ex.mfpt(m, 400, 0)
    big = SimplifiedFlux(30, 2000.0)
    assert np.all(np.isfinite(ex.log_stationary_distribution(big)))


@pytest.mark.parametrize("mu", [6.0, 20.0])
def test_mfpt_at_a_million_grows_with_the_wkb_barrier(mu):
    # log T = N dS + O(log N): the difference between N = 1e6 and 5e5 is 5e5 dS + O(1),
    # with log T ~ 1e5..1e6 (far beyond double precision as a plain number)
    dS = ex.wkb_barrier(SimplifiedFlux(10, mu))  # per particle, independent of N here
    lts = []
    for N in (500_000, 1_000_000):
        m = SimplifiedFlux(N, mu)
        n, c = mode_and_centre(m)
        lts.append(ex.log_mfpt(m, N - n, c))
        assert math.isfinite(lts[-1])
        assert abs(lts[-1] - N * dS) < 3 * math.log(N)
    assert abs((lts[1] - lts[0]) - 500_000 * dS) < 2.0


def test_mfpt_symmetry_and_trivial_cases():
    m = SimplifiedFlux(40, 6.0)
    assert ex.log_mfpt(m, 5, 30) == pytest.approx(ex.log_mfpt(m, 35, 10), rel=1e-13)
    assert ex.mfpt(m, 7, 7) == 0.0
    # passing through: T(a -> c) = T(a -> b) + T(b -> c) for a < b < c
    assert ex.mfpt(m, 3, 30) == pytest.approx(ex.mfpt(m, 3, 17) + ex.mfpt(m, 17, 30), rel=1e-12)


@pytest.mark.parametrize("e0,e1,i,j", [(0.3, -0.3, 16, 4), (-0.27, 0.22, 4, 15), (0.5, -0.5, 20, 0),
                                        (0.1, 0.1, 12, 12)])
def test_mfpt_in_eps_is_the_passage_between_the_regions_edges(e0, e1, i, j):
    # N = 20: the region eps <= -0.27 ends at n = 4 (4/20 - 1/2 = -0.3), eps >= 0.22 begins
    # at n = 15; the counts are written out here, the times come from the linear solve
    m = SimplifiedFlux(20, 5.0)
    assert ex.passage_counts(20, eps_start=e0, eps_target=e1) == (i, j)
    ref = naive.mfpt(m, i, j) if i != j else 0.0
    assert ex.mfpt(m, eps_start=e0, eps_target=e1) == pytest.approx(ref, rel=1e-9)
    assert ex.log_mfpt(m, eps_start=e0, eps_target=e1) == ex.log_mfpt(m, i, j)


def test_mfpt_between_the_hysteresis_thresholds_in_eps_and_in_counts():
    from reduced.core.switching import threshold_counts

    for N, eps_in in ((30, 0.13), (101, 0.2), (40, 0.125)):
        lo, hi = threshold_counts(N, eps_in)
        assert ex.passage_counts(N, eps_start=eps_in, eps_target=-eps_in) == (hi, lo)
        assert ex.passage_counts(N, eps_start=-eps_in, eps_target=eps_in) == (lo, hi)


def test_the_former_keywords_warn_and_one_pair_is_required():
    m = SimplifiedFlux(10, 5.0)
    with pytest.warns(DeprecationWarning, match="'start' was renamed 'n_start'"):
        assert ex.mfpt(m, start=2, n_target=8) == ex.mfpt(m, 2, 8)
    with pytest.warns(DeprecationWarning, match="'target' was renamed 'n_target'"):
        assert ex.log_mfpt(m, 2, target=8) == ex.log_mfpt(m, n_start=2, n_target=8)
    with pytest.raises(TypeError, match="one pair"):
        ex.mfpt(m, 2, 8, eps_start=0.1, eps_target=0.2)
    with pytest.raises(TypeError, match="one pair"):
        ex.mfpt(m)
    with pytest.raises(TypeError, match="both 'start'"):
        ex.mfpt(m, start=2, n_start=2, n_target=8)
    with pytest.raises(ValueError, match="n_target"):
        ex.mfpt(m, 2)
    with pytest.raises(ValueError, match="eps_target"):
        ex.mfpt(m, eps_start=0.1, eps_target=0.6)


# ---------------------------------------------------------------- input checks

def test_bad_inputs_raise_naming_the_parameter():
    m = SimplifiedFlux(10, 5.0)
    for kw, val in [("start", -1), ("start", 11), ("start", 2.5), ("start", True)]:
        with pytest.raises(ValueError, match=kw):
            ex.log_mfpt(m, val, 3)
    with pytest.raises(ValueError, match="target"):
        ex.mfpt(m, 3, 12)
    with pytest.raises(ValueError, match="eps_target"):
        ex.log_fp_mfpt(m, 0.1, 0.7)
    with pytest.raises(ValueError, match="eps_grid"):
        ex.fp_stationary_density(m, [0.0, np.nan])
    with pytest.raises(ValueError, match="side"):
        ex.well_moments(m, side=0)
    with pytest.raises(ValueError, match="mu"):
        ex.paper_std(100, 3.0)
    with pytest.raises(ValueError, match="monostable"):
        ex.wkb_barrier(SimplifiedFlux(10, 3.0))
    with pytest.raises(ValueError, match="target"):
        ex.log_kramers_mfpt(m, target="elsewhere")


@pytest.mark.parametrize("bad", [-np.inf, np.inf])
def test_broken_model_is_not_silent(bad):
    with pytest.raises(FloatingPointError):
        ex.log_stationary_distribution(_Broken(10, bad))
    with pytest.raises(FloatingPointError):
        ex.log_mfpt(_Broken(10, bad), 0, 10)


def test_only_the_model_interface_is_used():
    # a tabulated copy of the simplified model (through its values at integer n) gives
    # the same chain: nothing in reduced.chain.exact's chain part knows the formula
    from reduced.theory.models import TabulatedFlux
    s = SimplifiedFlux(60, 7.0)
    n = np.arange(1, 61.0)
    tab = TabulatedFlux(60, n, np.exp(s.log_rate(n)))
    np.testing.assert_allclose(ex.log_stationary_distribution(tab),
                               ex.log_stationary_distribution(s), rtol=1e-12, atol=1e-12)
    assert ex.log_mfpt(tab, 50, 10) == pytest.approx(ex.log_mfpt(s, 50, 10), rel=1e-12)
    assert ex.well_moments(tab).var == pytest.approx(ex.well_moments(s).var, rel=1e-12)
