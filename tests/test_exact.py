"""Tests of reduced.chain.exact, each against something independent of the code under test:
linear-algebra oracles (float64 and 60-digit decimal, tests/naive.py), an ODE
integration of the Fokker-Planck double integral, closed forms derived by hand for the
simplified model, and asymptotic relations between the different references."""

import math

import numpy as np
import pytest

from reduced.chain import exact as ex
from reduced.theory.models import FluxModel, SimplifiedFlux

from . import naive


def _mode_and_centre(m):
    eps_m = ex.fixed_points(m)[-1].eps
    return int(round(m.N * (0.5 + eps_m))), m.N // 2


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
        n, c = _mode_and_centre(m)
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


class _Broken(FluxModel):
    """A model that underflows to log F = -inf at n = 5 (or returns NaN)."""

    def __init__(self, N, bad):
        self.N, self.bad = N, bad

    def _log_rate(self, n):
        out = 2 * np.log(n)
        return np.where(np.isclose(n, 5), self.bad, out)


@pytest.mark.parametrize("bad", [-np.inf, np.inf])
def test_broken_model_is_not_silent(bad):
    with pytest.raises(FloatingPointError):
        ex.log_stationary_distribution(_Broken(10, bad))
    with pytest.raises(FloatingPointError):
        ex.log_mfpt(_Broken(10, bad), 0, 10)


# ---------------------------------------------------------------- fixed points, linear noise

@pytest.mark.parametrize("mu", [0.0, 3.0, 4.3, 6.0, 12.0, 20.0])
def test_fixed_points_solve_the_tanh_equation(mu):
    fps = ex.fixed_points(SimplifiedFlux(100, mu))
    assert len(fps) == (3 if mu > 4 else 1)
    for p in fps:  # x = tanh(mu x / 4) with x = 2 eps (derived by hand from a(eps) = 0)
        x = 2 * p.eps
        assert x == pytest.approx(math.tanh(mu * x / 4), abs=1e-13)
        assert p.stable == (mu < 4 or p.eps != 0.0)


@pytest.mark.parametrize("mu", [0.0, 1.0, 3.0, 3.9])
def test_linear_noise_below_4_is_exact_closed_form(mu):
    # around eps = 0: a'(0) = -2N e^{-mu/4}(1 - mu/4), b^2(0) = e^{-mu/4}/2
    N = 500
    v = ex.linear_noise_variance(SimplifiedFlux(N, mu))
    assert v * 2 * N * (4 - mu) == pytest.approx(1.0, rel=1e-9)
    assert v == pytest.approx(ex.leading_order_variance(N, mu), rel=1e-9)


def test_linear_noise_approaches_exact_well_variance():
    errs = []
    for N in (100, 1000, 10_000, 100_000):
        m = SimplifiedFlux(N, 6.0)
        errs.append(abs(ex.linear_noise_variance(m) / ex.well_moments(m).var - 1))
    assert all(b < a / 5 for a, b in zip(errs, errs[1:]))  # ~1/N
    assert errs[-1] < 1e-4
    m = SimplifiedFlux(100_000, 2.0)  # the symmetric side too
    assert ex.linear_noise_variance(m) == pytest.approx(ex.well_moments(m).var, rel=1e-4)


def test_paper_formula_is_the_limit_at_mu_4_plus():
    gaps = []
    for d in (1e-1, 1e-2, 1e-3, 1e-4):
        m = SimplifiedFlux(1000, 4 + d)
        ratio = ex.linear_noise_variance(m) * 4 * 1000 * d
        assert ratio == pytest.approx(ex.linear_noise_variance(m) / ex.paper_std(1000, 4 + d) ** 2)
        gaps.append(abs(ratio - 1))
        eps_star = ex.fixed_points(m)[-1].eps
        assert eps_star / math.sqrt(3 * d / 16) == pytest.approx(1, abs=d)
    assert all(b < a / 5 for a, b in zip(gaps, gaps[1:])) and gaps[-1] < 1e-4


def test_linear_noise_rejects_critical_point():
    with pytest.raises(FloatingPointError, match="diverges"):
        ex.linear_noise_variance(SimplifiedFlux(100, 4.0))


# ---------------------------------------------------------------- barriers

@pytest.mark.parametrize("mu", [4.5, 6.0, 10.0, 20.0])
def test_wkb_barrier_closed_form(mu):
    # int_0^e* [2 ln((1-2e)/(1+2e)) + 2 mu e] de, by hand
    e = ex.fixed_points(SimplifiedFlux(50, mu))[-1].eps
    closed = mu * e**2 - (1 - 2 * e) * math.log1p(-2 * e) - (1 + 2 * e) * math.log1p(2 * e)
    dS = ex.wkb_barrier(SimplifiedFlux(50, mu))
    assert dS == pytest.approx(closed, rel=1e-9)
    assert ex.fp_barrier(SimplifiedFlux(50, mu)) < dS


def test_wkb_barrier_is_the_chains_log_pi_drop():
    # log pi(well) - log pi(saddle) = N dS + c + o(1), c = O(1) (about 2.44 at mu = 6)
    drops = []
    for N in (50_000, 100_000):
        m = SimplifiedFlux(N, 6.0)
        lp = ex.log_stationary_distribution(m)
        n, c = _mode_and_centre(m)
        drops.append(lp[n] - lp[c] - N * ex.wkb_barrier(m))
    assert abs(drops[0]) < 5 and drops[1] == pytest.approx(drops[0], abs=1e-3)


def test_barriers_merge_near_mu_4():
    rel = [1 - ex.fp_barrier(SimplifiedFlux(10, mu)) / ex.wkb_barrier(SimplifiedFlux(10, mu))
           for mu in (8.0, 5.0, 4.2)]
    assert rel[0] > rel[1] > rel[2] > 0 and rel[2] < 1e-3


# ---------------------------------------------------------------- Fokker-Planck

def _ode_fp_mfpt(m, x0, y):
    a = lambda e: float(ex.drift(m, e))  # noqa: E731
    b2 = lambda e: float(ex.noise_squared(m, e))  # noqa: E731
    return naive.fp_mfpt(a, b2, x0, y)


@pytest.mark.parametrize("N,mu,x0,y", [
    (20, 5.0, -0.3, 0.0), (40, 4.5, -0.2, 0.1), (30, 2.0, 0.0, 0.4), (50, 8.0, 0.45, -0.1)])
def test_fp_mfpt_matches_ode_oracle(N, mu, x0, y):
    m = SimplifiedFlux(N, mu)
    assert ex.fp_mfpt(m, x0, y) == pytest.approx(_ode_fp_mfpt(m, x0, y), rel=1e-9)


def test_drift_and_noise_are_the_papers():
    N, mu = 50, 6.0
    m = SimplifiedFlux(N, mu)
    e = np.linspace(-0.5, 0.5, 11)
    g = lambda x: x**2 * np.exp(-mu * x**2)  # noqa: E731
    np.testing.assert_allclose(ex.drift(m, e), N * (g(0.5 - e) - g(0.5 + e)), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ex.noise_squared(m, e), g(0.5 - e) + g(0.5 + e), rtol=1e-12)


def test_fp_density_normalized_and_close_to_chain_near_mu_4():
    N = 10_000
    m = SimplifiedFlux(N, 4.2)
    eps = np.arange(N + 1) / N - 0.5
    d = ex.fp_log_stationary_density(m, eps) - (ex.log_stationary_distribution(m) + math.log(N))
    w = ex.well_moments(m)
    near = np.abs(np.abs(eps) - abs(w.mean)) < 2 * w.std
    assert np.abs(d[near]).max() < 1e-4
    assert abs(d[N // 2]) < 1e-2  # at the saddle, still close (tiny barrier)
    assert d[0] > 100  # but the tails differ: the diffusion overweights the walls
    # normalization, by Simpson's rule on a fine grid of the public density (bimodal
    # case, peaks of width ~0.02 resolved by 400 points each)
    from scipy.integrate import simpson
    x = np.linspace(-0.5, 0.5, 20_001)
    p = ex.fp_stationary_density(SimplifiedFlux(1000, 6.0), x)
    assert simpson(p, x=x) == pytest.approx(1.0, rel=1e-9)


def test_fp_density_saddle_excess_is_the_barrier_difference():
    N = 1000
    m = SimplifiedFlux(N, 8.0)
    eps = np.arange(N + 1) / N - 0.5
    d = ex.fp_log_stationary_density(m, eps) - (ex.log_stationary_distribution(m) + math.log(N))
    n, c = _mode_and_centre(m)
    expected = N * (ex.wkb_barrier(m) - ex.fp_barrier(m))  # ~122
    assert d[c] - d[n] == pytest.approx(expected, abs=1.0)


def test_fp_and_chain_mfpt_agree_at_small_barrier_and_split_at_large_N():
    m = SimplifiedFlux(100, 4.5)
    n, c = _mode_and_centre(m)
    assert ex.log_mfpt(m, n, c) == pytest.approx(ex.log_fp_mfpt(m, n / 100 - 0.5, 0.0), abs=0.01)
    gaps = []
    for N in (100, 200, 400):
        m = SimplifiedFlux(N, 8.0)
        n, c = _mode_and_centre(m)
        gaps.append(ex.log_mfpt(m, n, c) - ex.log_fp_mfpt(m, n / N - 0.5, 0.0))
    assert gaps[0] > 5 and gaps[1] > gaps[0] and gaps[2] > gaps[1]
    slope = (gaps[2] - gaps[1]) / 200
    dd = ex.wkb_barrier(m) - ex.fp_barrier(m)
    assert slope == pytest.approx(dd, rel=0.02)  # the Langevin error is exp(N (dS - dS_FP))


def test_kramers_approaches_fp_mfpt():
    errs = []
    for N in (100, 1000, 10_000):
        m = SimplifiedFlux(N, 5.0)
        e = ex.fixed_points(m)[-1].eps
        errs.append(abs(ex.log_kramers_mfpt(m) - ex.log_fp_mfpt(m, e, 0.0)))
    assert all(b < a / 5 for a, b in zip(errs, errs[1:])) and errs[-1] < 1e-3
    m = SimplifiedFlux(10_000, 5.0)
    assert ex.log_kramers_mfpt(m, "other_well") == pytest.approx(ex.log_kramers_mfpt(m) + math.log(2))


def test_fp_mfpt_large_N_follows_fp_barrier():
    # log T_FP(N) = N dS_FP + O(log N), at N = 1e5 (log T ~ 2e4)
    vals = []
    for N in (50_000, 100_000):
        m = SimplifiedFlux(N, 6.0)
        e = ex.fixed_points(m)[-1].eps
        vals.append(ex.log_fp_mfpt(m, e, 0.0))
        assert vals[-1] == pytest.approx(ex.log_kramers_mfpt(m), abs=1e-3)
    assert vals[1] - vals[0] == pytest.approx(50_000 * ex.fp_barrier(m), abs=2.0)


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


@pytest.mark.parametrize("N,mu,x0,y", [(100_000, 6.0, 0.3, 0.46), (100_000, 20.0, 0.499, -0.499)])
def test_fp_quadrature_is_converged_at_large_N(N, mu, x0, y):
    # error control: finer panels and a wider relevance cutoff change nothing; without
    # the panel refinement the first case is off by 0.05 in log T (by 8 at N = 1e6)
    m = SimplifiedFlux(N, mu)
    from reduced.chain.exact import _quadrature as quad
    d = quad.Diffusion(m)
    if y < x0:
        x0, y = -x0, -y
    fine = quad.log_fp_mfpt_up(d, x0, y, max_dphi=2.0, cutoff=150.0)
    assert ex.log_fp_mfpt(m, x0, y) == pytest.approx(fine, abs=1e-7)
    assert quad.log_normalization(d) == pytest.approx(quad.log_normalization(d, 1.0, 200.0), abs=1e-9)


def test_integrated_autocorrelation_time_against_the_generator():
    """tau = int C(t) dt / C(0) from the dense generator: C(t) = f' P diag(pi) exp(Qt) f,
    integrated as -f' diag(pi) Q^+ f (pseudo-inverse on the mean-zero subspace)."""
    import scipy.linalg

    from reduced.chain.exact import integrated_autocorrelation_time
    for N, mu in ((12, 3.0), (20, 5.0), (25, 6.5)):
        m = SimplifiedFlux(N, mu)
        ld, lu = m.log_rates()
        Q = np.zeros((N + 1, N + 1))
        for n in range(N + 1):
            if n < N:
                Q[n, n + 1] = np.exp(lu[n])
            if n > 0:
                Q[n, n - 1] = np.exp(ld[n])
            Q[n, n] = -Q[n].sum()
        pi = scipy.linalg.null_space(Q.T)[:, 0]
        pi /= pi.sum()
        for obs, f in (("eps", np.arange(N + 1) / N - 0.5), ("abs_eps", np.abs(np.arange(N + 1) / N - 0.5))):
            fc = f - pi @ f
            g = np.linalg.lstsq(-Q, fc, rcond=None)[0]  # -Q g = fc, g defined up to a constant
            tau = (pi * fc) @ g / (pi @ fc**2)
            assert integrated_autocorrelation_time(m, obs) == pytest.approx(tau, rel=1e-8)


def test_increment_variance_ratio_against_expm_and_the_ehrenfest_chain():
    """R(dt) = Var[n(t+dt) - n(t)] / (nu dt) from the dense generator's matrix exponential
    (C(dt) = sum_i pi_i (n_i - m) (exp(Q dt) (n - m))_i, Var = 2 (C(0) - C(dt))); the
    Ehrenfest chain F(n) = lam n, whose autocovariance is exactly C(0) exp(-2 lam t), so
    R = (1 - exp(-2 lam dt)) / (2 lam dt); and R -> 1 as dt -> 0 (the Dirichlet form of
    n is nu / 2), at a clustered mu too (a slow switching mode of large weight)."""
    import scipy.linalg

    from reduced.theory.models import TabulatedFlux
    dts = np.array([0.01, 0.3, 2.0, 10.0])
    for N, mu in ((12, 3.0), (20, 6.0), (25, 9.0)):
        m = SimplifiedFlux(N, mu)
        Q = naive.generator(m)
        pi = naive.stationary(m)
        n = np.arange(N + 1.0)
        x = n - pi @ n
        nu = pi @ -np.diag(Q)
        ref = [2 * (pi @ x**2 - (pi * x) @ scipy.linalg.expm(Q * t) @ x) / (nu * t) for t in dts / N**2]
        np.testing.assert_allclose(ex.increment_variance_ratio(m, dts / N**2), ref, rtol=1e-7)
        assert ex.increment_variance_ratio(m, 1e-9 / N**2) == pytest.approx(1.0, rel=1e-6)
    N, lam = 100, 0.7
    k = np.arange(1, N + 1.0)
    ehrenfest = TabulatedFlux(N, k, lam * k)
    np.testing.assert_allclose(ex.increment_variance_ratio(ehrenfest, dts),
                               (1 - np.exp(-2 * lam * dts)) / (2 * lam * dts), rtol=1e-10)


def test_critical_constants_are_moments_of_the_quartic_law():
    """exp(-(8/3) x^4) integrated by quadrature, and the exact chain at mu = 4 and large N
    (corrections O(N^-1/2))."""
    from scipy.integrate import quad
    m = [quad(lambda x, k=k: x**k * math.exp(-8 / 3 * x**4), 0, math.inf, epsabs=0, epsrel=1e-13)[0]
         for k in (0, 2, 4)]
    x2, x4 = m[1] / m[0], m[2] / m[0]
    assert ex.X2_LIMIT == pytest.approx(x2, rel=1e-11)
    assert ex.X4_LIMIT == pytest.approx(x4, rel=1e-11)
    assert ex.BINDER_LIMIT == pytest.approx(1 - x4 / (3 * x2**2), rel=1e-11)
    N = 1_000_000
    st = ex.stationary_moments(SimplifiedFlux(N, 4.0))
    assert st.binder == pytest.approx(ex.BINDER_LIMIT, abs=20 / math.sqrt(N))


def test_autocorrelation_time_is_accurate_when_the_tails_are_far_below_rounding():
    """At N = 200, mu = 2 the chain's end states weigh ~1e-40 of its centre: a sum of
    pi (f - <f>) from the bottom leaves a rounding residue there that, divided by pi(n),
    used to dominate tau. Oracle: the same summation-by-parts formula in 80-digit decimal
    arithmetic from the exact rates."""
    from decimal import Decimal, localcontext

    from reduced.chain.exact import integrated_autocorrelation_time
    N, mu = 200, 2.0
    m = SimplifiedFlux(N, mu)
    with localcontext() as ctx:
        ctx.prec = 80
        F = [Decimal(0)] + [Decimal(n) ** 2 * (-Decimal(mu) * (Decimal(n) / N) ** 2).exp() for n in range(1, N + 1)]
        pi = [Decimal(1)]
        for n in range(N):
            pi.append(pi[-1] * F[N - n] / F[n + 1])  # detailed balance
        Z = sum(pi)
        pi = [p / Z for p in pi]
        f = [Decimal(n) / N - Decimal("0.5") for n in range(N + 1)]
        mean = sum(p * x for p, x in zip(pi, f))
        var = sum(p * (x - mean) ** 2 for p, x in zip(pi, f))
        S, tau = Decimal(0), Decimal(0)
        for n in range(N):
            S += pi[n] * (f[n] - mean)
            tau += S * S / (pi[n] * F[N - n])
        tau = float(tau / var)
    assert float(pi[0] / pi[N // 2]) < 1e-30
    assert integrated_autocorrelation_time(m, "eps") == pytest.approx(tau, rel=1e-10)
