"""Tests of reduced.chain.exact.critical: the constants of the critical law are moments of
exp(-(8/3) x^4) by quadrature, and the exact chain at mu = 4 tends to them."""

import math

import pytest

from reduced.chain import exact as ex
from reduced.theory.models import SimplifiedFlux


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
