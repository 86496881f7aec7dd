import math

import numpy as np
import pytest
from scipy.integrate import quad

from reduced import System
from reduced.theory.profile import ProfileError, constant_temperature_profile, solve_profile

CASES = [(0.95, 200.0), (0.95, 10.0), (0.5, 50.0), (0.9, 400.0), (0.99, 1000.0), (0.9999, 1.0)]


@pytest.mark.parametrize("e,nbar", CASES)
def test_mass_and_energy_balance_by_quadrature(e, nbar):
    s = System(e=e)
    p = solve_profile(s, nbar)
    H = p.T_top / s.g  # scale height of the isothermal top
    z_end = p.z_range[1] + 60 * H
    mass = quad(p.n, 0, p.z_range[1], limit=500, epsabs=0, epsrel=1e-12)[0] + \
        quad(p.n, p.z_range[1], z_end, limit=200, epsabs=0, epsrel=1e-12)[0]
    assert mass == pytest.approx(nbar, rel=1e-8)
    n0, T0 = float(p.n(0.0)), float(p.T(0.0))
    Q = n0 * (s.v_b * T0 + math.sqrt(2 / math.pi) * s.v_b**2 * math.sqrt(T0))  # eq. (Q)

    def loss(z):
        return s.D * p.n(z) ** 2 * p.T(z) ** 1.5

    dissipated = quad(loss, 0, p.z_range[1], limit=500, epsabs=0, epsrel=1e-12)[0] + \
        quad(loss, p.z_range[1], z_end, limit=200, epsabs=0, epsrel=1e-12)[0]
    assert dissipated == pytest.approx(Q, rel=1e-8)


@pytest.mark.parametrize("e,nbar", CASES)
def test_profile_solves_the_differential_equations(e, nbar):
    """Central differences of the public callables against eqs. (equ) and (bound)."""
    s = System(e=e)
    p = solve_profile(s, nbar)
    H = p.T0 / s.g
    z = np.linspace(0.05, 3.0, 12) * min(H, p.z_range[1] / 3)
    d = 1e-4 * H
    dp = (p.p(z + d) - p.p(z - d)) / (2 * d)
    np.testing.assert_allclose(dp, -s.g * p.n(z), rtol=1e-5)
    dT = (p.T(z + d) - p.T(z - d)) / (2 * d)
    np.testing.assert_allclose(p.q(z), -s.kappa * np.sqrt(p.T(z)) * dT, rtol=3e-5, atol=3e-5 * p.Q)  # dT is ill-conditioned when T is flat
    dq = (p.q(z + d) - p.q(z - d)) / (2 * d)
    np.testing.assert_allclose(dq, -s.D * p.n(z) ** 2 * p.T(z) ** 1.5, rtol=3e-5)
    np.testing.assert_allclose(p.p(z), p.n(z) * p.T(z), rtol=1e-12)
    # floor: p(0) = g Nbar and q(0) = Q; top: q -> 0, T -> T_top
    assert float(p.p(0.0)) == pytest.approx(s.g * nbar, rel=1e-9)
    n0, T0 = float(p.n(0.0)), float(p.T(0.0))
    assert float(p.q(0.0)) == pytest.approx(n0 * (s.v_b * T0 + math.sqrt(2 / math.pi) * s.v_b**2 * T0**0.5), rel=1e-9)
    z_far = p.z_range[1] + 5 * p.T_top / s.g
    assert float(p.q(z_far)) < 1e-12 * p.Q
    assert float(p.T(z_far)) == pytest.approx(p.T_top, rel=1e-10)


def test_without_second_term_energy_input_is_v_b_n_T():
    s = System()
    p = solve_profile(s, 200, q_second_term=False)
    assert float(p.q(0.0)) == pytest.approx(float(p.n(0.0)) * s.v_b * float(p.T(0.0)), rel=1e-9)


def test_constant_temperature_profile_is_eq_const():
    s = System()
    c = constant_temperature_profile(s, 200)
    T_inf = (2 * s.v_b / (4 * math.sqrt(math.pi) * s.r * (1 - s.e) * 200)) ** 2
    z = np.linspace(0, 2, 7)
    np.testing.assert_allclose(c.T(z), T_inf, rtol=1e-14)
    np.testing.assert_allclose(c.n(z), s.g * 200 / T_inf * np.exp(-s.g * z / T_inf), rtol=1e-13)
    assert quad(c.n, 0, np.inf)[0] == pytest.approx(200, rel=1e-9)


def _gap(e, nbar=200.0):
    s = System(e=e)
    full, const = solve_profile(s, nbar), constant_temperature_profile(s, nbar)
    H = const.T0 / s.g
    return quad(lambda z: abs(full.n(z) - const.n(z)), 0, 40 * H, limit=400)[0] / nbar


def test_full_profile_tends_to_constant_temperature_as_e_to_1():
    gaps = [_gap(e) for e in (0.9, 0.99, 0.999, 0.9999)]
    assert all(a > b for a, b in zip(gaps, gaps[1:])), gaps
    assert gaps[-1] < 1e-3
    # the approach is linear in 1 - e (lambda ~ 1 - e)
    assert gaps[-2] / gaps[-1] == pytest.approx(10, rel=0.1)


def test_solver_is_accurate_or_refuses_across_the_range():
    """Nbar from 1 to 1e4 and e from 0.5 to 0.9999: an accurate profile or a clear error."""
    for e in (0.5, 0.8, 0.95, 0.9999):
        s = System(e=e)
        for nbar in (1.0, 30.0, 1e3, 1e4):
            try:
                p = solve_profile(s, nbar)
            except ProfileError as err:
                assert "lambda" in str(err)
                continue
            assert p.success and p.mass_residual < 1e-7 and p.energy_residual < 1e-7
            # what z cannot resolve is the lid, whose mass is p(z_top)/g by force balance
            top = p.z_range[1]
            resolved = quad(p.n, 0, top, limit=500, epsrel=1e-10)[0]
            if p.lid_mass > 0:
                assert resolved + p.lid_mass * nbar == pytest.approx(nbar, rel=1e-6)
                with pytest.raises(ValueError, match="lid"):
                    p.n(top * 1.01)
            assert np.all(np.isfinite(p.n(np.linspace(0, top, 50))))


@pytest.mark.parametrize("nbar", [0.0, -5.0, float("nan")])
def test_invalid_nbar(nbar):
    with pytest.raises(ValueError, match="nbar"):
        solve_profile(System(), nbar)


def test_elastic_discs_are_refused():
    with pytest.raises(ValueError, match="e must be < 1"):
        solve_profile(System(e=1.0), 100)


def test_negative_height_is_refused():
    with pytest.raises(ValueError, match="z"):
        solve_profile(System(), 100).n(-0.1)
