import math

import pytest

from reduced import System


def test_defaults_are_the_papers():
    s = System()
    assert (s.r, s.e, s.v_b, s.g, s.W) == (0.01, 0.95, 0.149, 1.0, 1.6)


def test_derived_coefficients_match_the_paper():
    s = System()
    assert s.kappa == pytest.approx(math.pi ** -0.5 / 0.01, rel=1e-15)
    assert s.D == pytest.approx(4 * math.pi ** 0.5 * 0.01 * 0.05, rel=1e-15)
    # eq. (mu) with the Fig. 3 numbers, and eq. (const)
    assert s.mu(0.9, 225) == pytest.approx(4 * math.pi * 0.9 * 1e-4 * 0.05**2 * 225**2 / 0.149**2, rel=1e-14)
    assert s.T_inf(200) == pytest.approx((2 * 0.149 / (4 * math.pi ** 0.5 * 0.01 * 0.05 * 200)) ** 2, rel=1e-14)


@pytest.mark.parametrize("field,value", [("r", 0.0), ("r", -1.0), ("e", 0.0), ("e", 1.5), ("e", -0.1),
                                         ("v_b", 0.0), ("g", -1.0), ("W", 0.0), ("S", 0.0), ("S", -0.1),
                                         ("r", float("nan")), ("S", float("inf"))])
def test_invalid_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        System(**{field: value})


def test_elastic_discs_have_no_stationary_temperature():
    s = System(e=1.0)
    assert s.mu(1.0, 100) == 0.0
    with pytest.raises(ValueError, match="e must be < 1"):
        s.T_inf(100)


@pytest.mark.parametrize("call", [lambda s: s.mu(-0.1, 10), lambda s: s.mu(1.0, 0.0), lambda s: s.T_inf(-3)])
def test_invalid_arguments(call):
    with pytest.raises(ValueError, match="h|nbar"):
        call(System())
