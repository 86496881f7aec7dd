import math

import numpy as np
import pytest

from reduced import System
from reduced.core import cache as disk_cache
from reduced.theory.flux import HydroFlux, flux_table, log_slit_flux, slit_flux
from reduced.theory.profile import solve_profile


def _constant_T_flux(s, nbar_side, nbar, h):
    """C Nbar_side^2 exp(-mu (Nbar_side/Nbar)^2) from the raw parameters (docs/physics.md, 'The slit flux')."""
    D = 4 * math.sqrt(math.pi) * s.r * (1 - s.e)
    C = s.S * s.g * D / (2 * math.sqrt(2 * math.pi) * s.v_b)
    mu = 4 * math.pi * s.g * h * s.r**2 * (1 - s.e) ** 2 * nbar**2 / s.v_b**2
    return C * nbar_side**2 * np.exp(-mu * (nbar_side / nbar) ** 2)


@pytest.mark.parametrize("e,h", [(0.95, 0.9), (0.7, 0.2), (0.999, 30.0)])
def test_constant_temperature_flux_is_the_closed_form(e, h):
    s = System(e=e, S=0.07)
    nb = np.array([3.0, 50.0, 112.5, 225.0])
    np.testing.assert_allclose(slit_flux(s, nb, h, theory="simplified"),
                               _constant_T_flux(s, nb, 225.0, h), rtol=1e-12)


def test_full_flux_is_effusion_from_the_profile():
    s = System()
    p = solve_profile(s, 140.0)
    for h in (0.0, 0.5, 3.0):
        expected = s.S * p.n(h) * math.sqrt(float(p.T(h)) / (2 * math.pi))
        assert slit_flux(s, 140.0, h) == pytest.approx(float(expected), rel=1e-12)


def test_flux_is_proportional_to_the_opening():
    a, b = System(S=0.05), System(S=0.15)
    assert slit_flux(b, 80.0, 0.7) / slit_flux(a, 80.0, 0.7) == pytest.approx(3.0, rel=1e-13)


def test_table_interpolates_and_differentiates_the_exact_flux():
    s = System()
    nb = np.linspace(5.0, 400.0, 200)
    tab = flux_table(s, nb, 0.9)
    x = np.array([7.3, 66.6, 141.1, 333.3])
    np.testing.assert_allclose(tab(x), slit_flux(s, x, 0.9), rtol=1e-7)
    d = 1e-4
    fd = (slit_flux(s, x * (1 + d), 0.9) - slit_flux(s, x * (1 - d), 0.9)) / (2 * d * x)
    np.testing.assert_allclose(tab.derivative(x), fd, rtol=1e-5)
    with pytest.raises(ValueError, match="nbar_side"):
        tab(401.0)


def test_two_dimensional_table_is_exact_at_its_heights():
    s = System()
    nb = np.geomspace(2.0, 300.0, 60)
    hs = np.linspace(0.0, 1.5, 31)
    tab = flux_table(s, nb, hs)
    x = np.array([3.3, 45.0, 210.0])
    np.testing.assert_allclose(tab(x, 0.75), slit_flux(s, x, 0.75), rtol=1e-4)
    np.testing.assert_allclose(tab.log_flux[:, 10], log_slit_flux(s, nb, hs[10]), rtol=1e-13)


def test_table_is_cached_and_a_corrupt_entry_is_recomputed(tmp_path):
    s = System()
    nb = np.linspace(10.0, 50.0, 8)
    first = flux_table(s, nb, 0.5, cache=tmp_path)
    assert not first.from_cache
    second = flux_table(s, nb, 0.5, cache=tmp_path)
    assert second.from_cache and second.solve_time == 0.0
    np.testing.assert_array_equal(first.log_flux, second.log_flux)
    # another parameter, another entry
    assert not flux_table(System(S=0.2), nb, 0.5, cache=tmp_path).from_cache
    entry = tmp_path / "flux" / f"{first.key}.npz"
    entry.write_bytes(b"not an npz file")
    third = flux_table(s, nb, 0.5, cache=tmp_path)
    assert not third.from_cache
    np.testing.assert_array_equal(third.log_flux, first.log_flux)
    assert disk_cache.load("flux", first.key, tmp_path) is not None


def test_hydro_flux_model_rates():
    s = System()
    m = HydroFlux(s, 60, 0.9)
    n = np.arange(0, 61)
    lr = m.log_rate(n)
    assert lr[0] == -np.inf
    np.testing.assert_allclose(lr[1:], log_slit_flux(s, n[1:] / s.W, 0.9), rtol=1e-12)
    down, up = m.log_rates()
    np.testing.assert_array_equal(up, down[::-1])
    with pytest.raises(ValueError, match="n must lie"):
        m.log_rate(61)


@pytest.mark.parametrize("kwargs,name", [(dict(nbar_side=-1.0, h=0.5), "nbar_side"),
                                         (dict(nbar_side=0.0, h=0.5), "nbar_side"),
                                         (dict(nbar_side=10.0, h=-0.1), "h")])
def test_invalid_flux_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        slit_flux(System(), **kwargs)


def test_unknown_theory():
    with pytest.raises(ValueError, match="theory"):
        slit_flux(System(), 10.0, 0.5, theory="magic")
