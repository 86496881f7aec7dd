"""Transport coefficients of inelastic hard discs: limits and published closed forms."""

import math

import numpy as np
import pytest

from reduced.theory.granular import transport as tr
from reduced.theory.granular.eos import compressibility, contact_value


def test_elastic_dilute_limit():
    assert tr.sonine_a2(1.0) == 0.0
    assert tr.cooling_rate(0.0, 1.0) == 0.0
    assert tr.conductivity(0.0, 1.0) == pytest.approx(1.0, abs=1e-15)
    assert tr.density_coefficient(0.0, 1.0) == 0.0


@pytest.mark.parametrize("alpha", [0.5, 0.7, 0.9, 0.95, 0.99])
def test_a2_van_noije_ernst_d2(alpha):
    # a2 = 16 (1-a)(1-2a^2) / (9 + 24 d - a (41 - 8 d) + 30 (1-a) a^2) at d = 2
    expect = 16 * (1 - alpha) * (1 - 2 * alpha**2) / (57 - 25 * alpha + 30 * (1 - alpha) * alpha**2)
    assert tr.sonine_a2(alpha) == pytest.approx(expect, rel=1e-13)


@pytest.mark.parametrize("phi", [0.0, 0.05, 0.1, 0.2, 0.3, 0.45])
def test_elastic_enskog_conductivity_is_gass(phi):
    # Gass (1971), first Sonine Enskog conductivity of elastic hard discs
    chi = contact_value(phi)
    gass = 1 / chi + 3 * phi + (9 / 4 + 4 / math.pi) * chi * phi**2
    assert tr.conductivity(phi, 1.0) == pytest.approx(gass, rel=1e-13)
    assert tr.density_coefficient(phi, 1.0) == pytest.approx(0.0, abs=1e-15)


def test_cooling_rate_matches_the_papers_D_to_first_order():
    # n T zeta = 4 sqrt(pi) r n^2 T^(3/2) zeta*, the paper's D = 4 sqrt(pi) r (1-e):
    # zeta* = (1 - e) (1 + O(1 - e)) in the dilute limit
    for eps in (1e-3, 1e-4):
        ratio = tr.cooling_rate(0.0, 1 - eps) / eps
        assert ratio == pytest.approx(1.0, abs=3 * eps)


def test_dilute_brey_dufty_kim_santos_d2():
    # BDKS at d = 2, written out: zeta* = (1 - a^2)(1 + 3 a2/16)/2,
    # nu_2* = (1+a)/2 [1/2 + 15 (1-a)/8 + (14 - 6a) a2/512],
    # kappa* = (1 + 2 a2) / (2 (nu_2* - 2 zeta*)), mu* = 2 (zeta* kappa* + a2/2)/(2 nu_2* - 3 zeta*)
    for a in (0.6, 0.8, 0.95):
        a2 = tr.sonine_a2(a)
        z = (1 - a * a) * (1 + 3 * a2 / 16) / 2
        nu = (1 + a) / 2 * (0.5 + 15 * (1 - a) / 8 + (14 - 6 * a) * a2 / 512)
        k = (1 + 2 * a2) / (2 * (nu - 2 * z))
        m = 2 * (z * k + a2 / 2) / (2 * nu - 3 * z)
        assert tr.cooling_rate(0.0, a) == pytest.approx(z, rel=1e-13)
        assert tr.conductivity(0.0, a) == pytest.approx(k, rel=1e-13)
        assert tr.density_coefficient(0.0, a) == pytest.approx(m, rel=1e-13)


def _gd99_d3(phi, chi, a):
    """Garzo-Dufty's d = 3 expressions as coded in MFIX (kinetic theory GD_99), typed anew."""
    c = 32 * (1 - a) * (1 - 2 * a * a) / (81 - 17 * a + 30 * a * a * (1 - a))
    zeta = 5 / 12 * chi * (1 - a * a) * (1 + 3 * c / 32)
    nu_k = chi / 3 * (1 + a) * (1 + 33 / 16 * (1 - a) + (19 - 3 * a) / 1024 * c)
    p = 1 + 2 * (1 + a) * phi * chi
    kk = 2 / 3 * (1 + 0.5 * (1 + p) * c + 3 / 5 * phi * chi * (1 + a) ** 2
                  * (2 * a - 1 + (0.5 * (1 + a) - 5 / (3 * (1 + a))) * c)) / (nu_k - 2 * zeta)
    kappa = kk * (1 + 6 / 5 * phi * chi * (1 + a)) + 256 / 25 * phi**2 / math.pi * chi * (1 + a) * (1 + 7 / 32 * c)
    mu_dilute = 2 * (zeta * kk + c / 3) / (2 * nu_k - 3 * zeta)
    return c, zeta, kappa, mu_dilute


@pytest.mark.parametrize("a", [0.6, 0.8, 0.95])
@pytest.mark.parametrize("phi", [0.0, 0.1, 0.25])
def test_d_dimensional_reading_reproduces_gd99_at_d3(a, phi):
    chi = float(contact_value(phi))
    c, zeta, kappa, mu_dilute = _gd99_d3(phi, chi, a)
    assert tr._c(a, 3) == pytest.approx(c, rel=1e-13)
    assert tr.zeta_star(phi, a, 3) == pytest.approx(zeta, rel=1e-13)
    assert tr.kappa_star(phi, a, 3) == pytest.approx(kappa, rel=1e-12)
    if phi == 0.0:
        assert tr.mu_star(phi, a, 3) == pytest.approx(mu_dilute, rel=1e-12)


def test_coefficients_are_positive_over_the_validity_range():
    phi = np.linspace(0.0, 0.5, 26)
    for a in (0.5, 0.75, 0.95, 0.999):
        assert np.all(tr.cooling_rate(phi, a) > 0)
        assert np.all(tr.conductivity(phi, a) > 0)
        assert np.all(tr.density_coefficient(phi, a) > 0)
        # the column equations divide by kappa* Z - mu* (Z = dln p/dln n); the dilute top
        # needs kappa* > mu*
        Z = compressibility(phi, a)
        assert np.all(tr.conductivity(phi, a) * Z > tr.density_coefficient(phi, a))
        assert tr.conductivity(0.0, a) > tr.density_coefficient(0.0, a)
