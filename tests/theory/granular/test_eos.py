"""Equation of state of the granular theory against independent hard-disc results."""

import math

import numpy as np
import pytest

from reduced.theory.granular.eos import compressibility, contact_value, pressure_factor

# Reduced virial coefficients B_k / B_2^(k-1) of hard discs: B3 exact (4/3 - sqrt(3)/pi),
# B4 exact, B5..B10 by Clisby and McCoy, J. Stat. Phys. 122, 15 (2006), Table 3.
VIRIAL = [0.78200443, 0.53223180, 0.33355604, 0.1988425, 0.1148728, 0.0649930, 0.0362193,
          0.0199537]


def virial_Z(phi):
    """Compressibility factor of elastic hard discs from the virial series (B2 rho = 2 phi);
    the truncation error is below 1e-4 for phi <= 0.3."""
    x = 2.0 * phi
    return 1.0 + x + sum(b * x ** (k + 2) for k, b in enumerate(VIRIAL))


def test_third_virial_coefficient_is_exact():
    assert VIRIAL[0] == pytest.approx(4.0 / 3.0 - math.sqrt(3.0) / math.pi, rel=1e-7)


@pytest.mark.parametrize("phi", [0.01, 0.05, 0.1, 0.2, 0.3])
def test_henderson_against_the_hard_disc_virial_series(phi):
    # Henderson's EOS is known to be accurate to a few 1e-3 in the dilute and moderately
    # dense fluid; its own expansion has b3 = 3.125 (exact 3.128) and b4 = 4.25 (4.258)
    Z = pressure_factor(phi, 1.0)
    assert Z == pytest.approx(virial_Z(phi), rel=2e-3)


def test_henderson_closed_form():
    phi = np.linspace(0.0, 0.6, 13)
    assert np.allclose(pressure_factor(phi, 1.0), (1 + phi**2 / 8) / (1 - phi) ** 2, rtol=1e-14)
    assert contact_value(0.0) == 1.0


def test_inelastic_pressure_is_enskog():
    # p* = 1 + (1 + alpha) phi chi: between the dilute gas and the elastic discs
    phi = 0.2
    chi = contact_value(phi)
    for alpha in (0.5, 0.9, 0.95):
        assert pressure_factor(phi, alpha) == pytest.approx(1 + (1 + alpha) * phi * chi, rel=1e-14)


@pytest.mark.parametrize("phi", [1e-4, 0.1, 0.3, 0.45])
def test_compressibility_is_dlnp_dlnn(phi):
    # against a centred finite difference of ln(phi p*)
    alpha, eps = 0.95, 1e-6
    f = lambda x: math.log(x * pressure_factor(x, alpha))
    fd = (f(phi * (1 + eps)) - f(phi * (1 - eps))) / (math.log(1 + eps) - math.log(1 - eps))
    assert compressibility(phi, alpha) == pytest.approx(fd, rel=1e-7)


def test_refuses_unphysical_area_fraction():
    for bad in (-0.1, 1.0, 1.5, math.nan):
        with pytest.raises(ValueError, match="phi"):
            contact_value(bad)
