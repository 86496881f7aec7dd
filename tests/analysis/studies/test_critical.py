"""The critical scene: mu = 4 and the limits of the critical stationary law."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import quad

from analysis.studies import critical
from reduced.theory.models import SimplifiedFlux


@pytest.fixture(scope="module")
def out(quick_scene):
    return quick_scene("critical")


def test_limits_agree_with_a_quadrature_of_the_quartic_law():
    z = quad(lambda x: math.exp(-8 / 3 * x ** 4), -np.inf, np.inf)[0]
    m2 = quad(lambda x: x ** 2 * math.exp(-8 / 3 * x ** 4), -np.inf, np.inf)[0] / z
    m4 = quad(lambda x: x ** 4 * math.exp(-8 / 3 * x ** 4), -np.inf, np.inf)[0] / z
    assert critical.X2_LIMIT == pytest.approx(m2, rel=1e-10)
    assert critical.X4_LIMIT == pytest.approx(m4, rel=1e-10)
    assert critical.BINDER_LIMIT == pytest.approx(1 - m4 / (3 * m2 ** 2), rel=1e-10)


def test_moments_approach_their_limits_monotonically_like_N_to_minus_half(out):
    t = pd.read_csv(out / "critical_exact.csv").sort_values("N")
    for col, lim in (("sqrtN_m2", critical.X2_LIMIT), ("binder", critical.BINDER_LIMIT),
                     ("tau_hops_over_sqrtN", 1 / critical.quartic_gap())):
        d = (t[col] - lim).to_numpy()
        assert np.all(d > 0) and np.all(np.diff(d) < 0), col
        assert d[-1] < 0.03 * lim, col
    fit = pd.read_csv(out / "critical_limits.csv").set_index("quantity")
    assert np.allclose(fit.measured_exponent, -0.5, atol=0.05)


def test_relaxation_time_grows_like_sqrt_N_in_hop_times(out):
    t = pd.read_csv(out / "critical_exact.csv").sort_values("N").tail(3)
    slope = np.polyfit(np.log(t.N), np.log(t.tau_hops), 1)[0]
    assert slope == pytest.approx(0.5, abs=0.05)


@pytest.mark.parametrize("N,mu", [(12, 4.0), (30, 5.5)])
def test_spectral_gap_against_dense_eigenvalues(N, mu):
    m = SimplifiedFlux(N, mu)
    ld, lu = m.log_rates()
    Q = np.diag(np.exp(lu[:-1]), 1) + np.diag(np.exp(ld[1:]), -1)
    Q -= np.diag(Q.sum(axis=1))
    w = np.sort(np.linalg.eigvals(Q).real)
    assert critical.spectral_gap(m) == pytest.approx(-w[-2], rel=1e-9)


def test_gillespie_check_of_the_critical_second_moment(out):
    sim = pd.read_csv(out / "critical_sim.csv")
    assert len(sim) and (sim.z.abs() < 3).all()
