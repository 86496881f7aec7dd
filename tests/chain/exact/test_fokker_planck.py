"""Tests of reduced.chain.exact.fokker_planck: drift and noise against the paper's eqs.
(dte), (xi), the mean first-passage double integral against an ODE integration, the
stationary density against the chain near mu = 4, and the quadrature's convergence at
large N."""

import math

import numpy as np
import pytest

from reduced.chain import exact as ex
from reduced.theory.models import SimplifiedFlux

from ... import naive
from .states import mode_and_centre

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
    n, c = mode_and_centre(m)
    expected = N * (ex.wkb_barrier(m) - ex.fp_barrier(m))  # ~122
    assert d[c] - d[n] == pytest.approx(expected, abs=1.0)


def test_fp_and_chain_mfpt_agree_at_small_barrier_and_split_at_large_N():
    m = SimplifiedFlux(100, 4.5)
    n, c = mode_and_centre(m)
    assert ex.log_mfpt(m, n, c) == pytest.approx(ex.log_fp_mfpt(m, n / 100 - 0.5, 0.0), abs=0.01)
    gaps = []
    for N in (100, 200, 400):
        m = SimplifiedFlux(N, 8.0)
        n, c = mode_and_centre(m)
        gaps.append(ex.log_mfpt(m, n, c) - ex.log_fp_mfpt(m, n / N - 0.5, 0.0))
    assert gaps[0] > 5 and gaps[1] > gaps[0] and gaps[2] > gaps[1]
    slope = (gaps[2] - gaps[1]) / 200
    dd = ex.wkb_barrier(m) - ex.fp_barrier(m)
    assert slope == pytest.approx(dd, rel=0.02)  # the Langevin error is exp(N (dS - dS_FP))


def test_fp_mfpt_large_N_follows_fp_barrier():
    # log T_FP(N) = N dS_FP + O(log N), at N = 1e5 (log T ~ 2e4)
    vals = []
    for N in (50_000, 100_000):
        m = SimplifiedFlux(N, 6.0)
        e = ex.fixed_points(m)[-1].eps
        vals.append(ex.log_fp_mfpt(m, e, 0.0))
        assert vals[-1] == pytest.approx(ex.log_kramers_mfpt(m), abs=1e-3)
    assert vals[1] - vals[0] == pytest.approx(50_000 * ex.fp_barrier(m), abs=2.0)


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
