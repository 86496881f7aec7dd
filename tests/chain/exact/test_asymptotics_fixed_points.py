"""Stable states for any mu (the well may sit within double precision of the wall), one
stability rule for a root and its mirror, and linear-noise messages that give the real
reason. References: the simplified model's fixed-point equation solved by hand in the
gap coordinate d = 1/2 - eps*, and its stiffness in closed form."""

import math

import numpy as np
import pytest

from reduced.chain import exact as ex
from reduced.chain import gillespie
from reduced.chain.exact.asymptotics import stable_asymmetry
from reduced.theory.models import FluxModel, SimplifiedFlux


def _gap(mu):
    """d = 1/2 - eps* of the simplified model: x = 2 eps* solves artanh(x) = mu x / 4, i.e.
    ln((1-d)/d) = mu (1 - 2d) / 2; solved by fixed-point iteration on ln d (contracting
    for large mu: d ~ exp(-mu/2))."""
    ld = -mu / 2
    for _ in range(200):
        d = math.exp(ld)
        ld = math.log1p(-d) - mu * (1 - 2 * d) / 2
    return ld


def _stiffness(mu, d):
    # ell(x) = log F(N x) = 2 log(N x) - mu x^2: s = ell'(1 - d) + ell'(d)
    return 2 / (1 - d) - 2 * mu * (1 - d) + 2 / d - 2 * mu * d


@pytest.mark.parametrize("mu", [40.0, 50.0, 80.0, 200.0, 1000.0])
def test_the_well_is_found_in_log_space_for_any_mu(mu):
    m = SimplifiedFlux(30, mu)
    p = max(ex.fixed_points(m), key=lambda q: q.eps)
    ld = _gap(mu)
    assert p.stable
    assert p.log_gap == pytest.approx(ld, rel=1e-5 if mu < 76 else 1e-12)
    assert p.at_wall == (0.5 - math.exp(ld) == 0.5)
    assert p.eps == 0.5 - math.exp(ld) or abs(p.eps - (0.5 - math.exp(ld))) <= 2 * np.spacing(0.5)
    # the stiffness at the gap the point reports
    assert p.stiffness == pytest.approx(_stiffness(mu, math.exp(p.log_gap)), rel=1e-8)
    assert stable_asymmetry(m) == p.eps


def test_large_mu_starts_in_the_well_not_at_the_unstable_centre():
    m = SimplifiedFlux(30, 200.0)
    assert stable_asymmetry(m) == 0.5
    assert ex.well_moments(m).mean == pytest.approx(0.5, abs=1e-12)
    r = gillespie.simulate(m, 50.0, 1.0, n_replicas=2, rng=4)
    np.testing.assert_array_equal(r.eps, 0.5)  # all discs on one side, where the exact law sits


def test_a_well_beyond_the_double_range_is_the_wall_reported_as_such():
    p = max(ex.fixed_points(SimplifiedFlux(30, 3000.0)), key=lambda q: q.eps)
    assert (p.eps, p.stable, p.at_wall, p.log_gap, p.stiffness) == (0.5, True, True, -math.inf, math.inf)
    assert ex.linear_noise_variance(SimplifiedFlux(30, 3000.0)) == 0.0
    with pytest.raises(ValueError, match="wall"):
        ex.log_kramers_mfpt(SimplifiedFlux(30, 3000.0))


class _Marginal(FluxModel):
    """log F(N x) = 2 log x + phi(x - 1/2), phi chosen so that u(eps) = ln(W+/W-) =
    -eps (eps^2 - a^2)^3 - delta eps (eps^2 - a^2): a zero at eps = a with stiffness
    -u'(a) = 2 a^2 delta, tiny against the derivative terms for small delta."""

    def __init__(self, N, a, delta):
        self.N, self.a, self.delta = N, a, delta

    def _log_rate(self, n):
        x = n / self.N
        y = x - 0.5
        a, d = self.a, self.delta
        phi = np.log((0.5 - y) / (0.5 + y)) + 0.5 * (y * (y * y - a * a) ** 3 + d * y * (y * y - a * a))
        return 2 * np.log(n) + phi


@pytest.mark.parametrize("delta,stable", [(1e-9, False), (1e-2, True)])
def test_a_root_and_its_mirror_share_one_stability_rule(delta, stable):
    fps = ex.fixed_points(_Marginal(100, 0.3, delta))
    pair = [p for p in fps if abs(abs(p.eps) - 0.3) < 1e-6]
    assert len(pair) == 2
    assert pair[0].stiffness == pytest.approx(2 * 0.3**2 * delta, rel=1e-2)
    assert [p.stable for p in pair] == [stable, stable]


def test_linear_noise_inside_a_well_narrower_than_an_ulp():
    m = SimplifiedFlux(30, 50.0)
    p = max(ex.fixed_points(m), key=lambda q: q.eps)
    v = ex.linear_noise_variance(m)
    assert v == pytest.approx(1 / (30 * _stiffness(50.0, math.exp(_gap(50.0)))), rel=1e-5)
    assert ex.linear_noise_variance(m, p.eps) == v  # the double it reports is accepted
    assert ex.linear_noise_variance(m, p) == v


def test_linear_noise_messages_give_the_reason():
    with pytest.raises(FloatingPointError, match="critical point"):
        ex.linear_noise_variance(SimplifiedFlux(100, 4.0))
    # strongly bistable: a value, not a complaint about a critical point
    v = ex.linear_noise_variance(SimplifiedFlux(30, 200.0))
    assert v == pytest.approx(1 / (30 * _stiffness(200.0, math.exp(_gap(200.0)))), rel=1e-9)
    assert ex.linear_noise_variance(SimplifiedFlux(30, 200.0), 0.5) == v
    with pytest.raises(ValueError, match="not a fixed point.*ln\\(W\\+/W-\\)"):
        ex.linear_noise_variance(SimplifiedFlux(30, 5.0), 0.3)
    with pytest.raises(ValueError, match="is the wall"):
        ex.linear_noise_variance(SimplifiedFlux(30, 5.0), 0.5)
    with pytest.raises(FloatingPointError, match="not linearly stable"):
        ex.linear_noise_variance(SimplifiedFlux(30, 5.0), 0.0)
