import numpy as np
import pytest

from reduced.theory.models import SimplifiedFlux, TabulatedFlux


def test_simplified_flux_is_N2_g():
    m = SimplifiedFlux(50, 6.0)
    n = np.arange(51)
    x = n / 50
    with np.errstate(divide="ignore"):
        expected = np.log(50**2 * x**2 * np.exp(-6.0 * x**2))
    np.testing.assert_allclose(m.log_rate(n)[1:], expected[1:], rtol=1e-12, atol=1e-14)
    assert m.log_rate(0) == -np.inf
    down, up = m.log_rates()
    np.testing.assert_array_equal(up, down[::-1])


def test_tabulated_flux_reproduces_its_data_and_continues_as_n_squared():
    n = np.arange(2, 41, dtype=float)
    F = 3.0 * n**2 * np.exp(-5.0 * (n / 40) ** 2)
    t = TabulatedFlux(40, n, F)
    np.testing.assert_allclose(t.log_rate(n), np.log(F), rtol=1e-13)
    # below the data: F(2) (n/2)^2
    np.testing.assert_allclose(t.log_rate(np.array([0.5, 1.0])), np.log(F[0] * (np.array([0.5, 1.0]) / 2) ** 2), rtol=1e-13)
    # between the data: close to the smooth function it samples
    m = np.array([2.5, 17.5, 39.5])
    np.testing.assert_allclose(t.log_rate(m), np.log(3.0 * m**2 * np.exp(-5.0 * (m / 40) ** 2)), atol=2e-3)


@pytest.mark.parametrize("args,match", [((0, 1.0), "N"), ((2.5, 1.0), "N"), ((10, -1.0), "mu"), ((10, float("nan")), "mu")])
def test_simplified_flux_rejects_bad_parameters(args, match):
    with pytest.raises(ValueError, match=match):
        SimplifiedFlux(*args)


def test_rates_outside_0_N_are_refused():
    with pytest.raises(ValueError, match="n must"):
        SimplifiedFlux(10, 5.0).log_rate(11)
    with pytest.raises(ValueError, match="n"):
        SimplifiedFlux(10, 5.0).log_rate(-1)
    with pytest.raises(ValueError, match="F"):
        TabulatedFlux(10, [1.0, 2.0], [1.0, -1.0])
