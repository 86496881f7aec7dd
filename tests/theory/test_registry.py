"""The theory registry: one name per theory for flux, tables, flux models, bifurcation and
critical height; a theory registered by another module works everywhere at once."""

import numpy as np
import pytest

from reduced import System
from reduced.theory import registry as theories
from reduced.theory.bifurcation import bifurcation_diagram, critical_height
from reduced.theory.flux import HydroFlux, flux_table, log_slit_flux
from reduced.theory.models import SimplifiedFlux
from reduced.theory.profile import ConstantTemperatureProfile

NBAR = 225.0


@pytest.fixture
def isothermal_copy():
    """A theory registered from outside: the constant-temperature column under a new name."""
    def profile(system, nbar_side, *, q_second_term=True):
        return ConstantTemperatureProfile(system, nbar_side)

    t = theories.register(theories.Theory("isothermal-copy", profile, "test copy of the simplified theory"))
    yield t.name
    del theories.THEORIES[t.name]


def test_both_theories_are_registered_under_one_vocabulary():
    assert set(theories.THEORIES) >= {"full", "simplified"}
    with pytest.raises(ValueError, match="theory must be one of 'full', 'simplified'"):
        theories.get("constant-T")


def test_a_registered_theory_reaches_flux_bifurcation_and_critical_height(isothermal_copy):
    s = System()
    nb = np.array([20.0, 112.5, 200.0])
    np.testing.assert_array_equal(log_slit_flux(s, nb, 0.9, theory=isothermal_copy),
                                  log_slit_flux(s, nb, 0.9, theory="simplified"))
    # its bifurcation goes through a flux table and Brent's method, the simplified one is
    # exact (x = tanh(mu x / 4)): the two must agree on every state
    hs = np.array([0.6, 1.0, 1.4])
    got = bifurcation_diagram(s, NBAR, hs, theory=isothermal_copy, cache=False)
    ref = bifurcation_diagram(s, NBAR, hs, theory="simplified")
    assert len(got) == len(ref)
    np.testing.assert_allclose(got.eps, ref.eps, atol=1e-9)
    assert (got.stable.to_numpy() == ref.stable.to_numpy()).all()
    # the slope column is Delta'(eps) in both (the simplified one was Delta'/2)
    np.testing.assert_allclose(got.slope, ref.slope, rtol=1e-5, atol=1e-6)
    assert critical_height(s, NBAR, theory=isothermal_copy) == pytest.approx(
        critical_height(s, NBAR, theory="simplified"), rel=1e-7)
    # and the hopping chain's flux model: HydroFlux with this theory is the constant-T flux
    m = HydroFlux(s, 40, 0.9, theory=isothermal_copy, cache=False)
    ref_model = SimplifiedFlux(40, s.mu(0.9, 40 / s.W))
    n = np.arange(1, 41.0)
    d = m.log_rate(n) - ref_model.log_rate(n)  # equal up to the rate unit F0
    np.testing.assert_allclose(d, np.log(s.F0), rtol=1e-12)


def test_a_coupled_theory_gives_isolated_columns_one_sided_and_its_pair_flux_with_the_other_load():
    with pytest.raises(ValueError, match="coupled but gives no"):
        theories.register(theories.Theory("coupled-test", lambda *a, **k: None, "test", coupled=True,
                                          log_flux_pair=lambda *a, **k: 0.0))
    full = theories.THEORIES["full"]

    def pair(system, nbar_from, nbar_to, h, *, q_second_term=True):  # the receiver adds to the flux
        return log_slit_flux(system, nbar_from, h) + 0.01 * nbar_to

    t = theories.register(theories.Theory("coupled-test", full.profile, "test", coupled=True,
                                          log_flux_pair=pair, flux_model=lambda *a, **k: None))
    try:
        iso = log_slit_flux(System(), 10.0, 0.5, theory=t.name)
        assert iso == log_slit_flux(System(), 10.0, 0.5)  # the isolated column: the full theory's profile
        both = log_slit_flux(System(), 10.0, 0.5, theory=t.name, nbar_other=30.0)
        assert both == pytest.approx(iso + 0.3, rel=1e-14)
        tab = flux_table(System(), np.linspace(1, 4, 4), 0.5, theory=t.name, cache=False)
        np.testing.assert_allclose(tab.log_flux[:, 0], log_slit_flux(System(), np.linspace(1, 4, 4), 0.5))
    finally:
        del theories.THEORIES[t.name]
    with pytest.raises(ValueError, match="already registered"):
        theories.register(theories.THEORIES["full"])
