"""Tests of reduced.chain.exact.asymptotics: fixed points against the tanh equation solved
by hand, the linear-noise variance against its closed form below mu = 4 and the exact
well variance above, the WKB barrier against its closed form and the chain's own log pi
drop, Kramers' time against the Fokker-Planck quadrature."""

import math

import pytest

from reduced.chain import exact as ex
from reduced.theory.models import SimplifiedFlux

from .states import mode_and_centre

# ---------------------------------------------------------------- fixed points, linear noise

@pytest.mark.parametrize("mu", [0.0, 3.0, 4.3, 6.0, 12.0, 20.0])
def test_fixed_points_solve_the_tanh_equation(mu):
    fps = ex.fixed_points(SimplifiedFlux(100, mu))
    assert len(fps) == (3 if mu > 4 else 1)
    for p in fps:  # x = tanh(mu x / 4) with x = 2 eps (derived by hand from a(eps) = 0)
        x = 2 * p.eps
        assert x == pytest.approx(math.tanh(mu * x / 4), abs=1e-13)
        assert p.stable == (mu < 4 or p.eps != 0.0)


@pytest.mark.parametrize("mu", [0.0, 1.0, 3.0, 3.9])
def test_linear_noise_below_4_is_exact_closed_form(mu):
    # around eps = 0: a'(0) = -2N e^{-mu/4}(1 - mu/4), b^2(0) = e^{-mu/4}/2
    N = 500
    v = ex.linear_noise_variance(SimplifiedFlux(N, mu))
    assert v * 2 * N * (4 - mu) == pytest.approx(1.0, rel=1e-9)
    assert v == pytest.approx(ex.leading_order_variance(N, mu), rel=1e-9)


def test_linear_noise_approaches_exact_well_variance():
    errs = []
    for N in (100, 1000, 10_000, 100_000):
        m = SimplifiedFlux(N, 6.0)
        errs.append(abs(ex.linear_noise_variance(m) / ex.well_moments(m).var - 1))
    assert all(b < a / 5 for a, b in zip(errs, errs[1:]))  # ~1/N
    assert errs[-1] < 1e-4
    m = SimplifiedFlux(100_000, 2.0)  # the symmetric side too
    assert ex.linear_noise_variance(m) == pytest.approx(ex.well_moments(m).var, rel=1e-4)


def test_paper_formula_is_the_limit_at_mu_4_plus():
    gaps = []
    for d in (1e-1, 1e-2, 1e-3, 1e-4):
        m = SimplifiedFlux(1000, 4 + d)
        ratio = ex.linear_noise_variance(m) * 4 * 1000 * d
        assert ratio == pytest.approx(ex.linear_noise_variance(m) / ex.paper_std(1000, 4 + d) ** 2)
        gaps.append(abs(ratio - 1))
        eps_star = ex.fixed_points(m)[-1].eps
        assert eps_star / math.sqrt(3 * d / 16) == pytest.approx(1, abs=d)
    assert all(b < a / 5 for a, b in zip(gaps, gaps[1:])) and gaps[-1] < 1e-4


def test_linear_noise_rejects_critical_point():
    with pytest.raises(FloatingPointError, match="diverges"):
        ex.linear_noise_variance(SimplifiedFlux(100, 4.0))


# ---------------------------------------------------------------- barriers

@pytest.mark.parametrize("mu", [4.5, 6.0, 10.0, 20.0])
def test_wkb_barrier_closed_form(mu):
    # int_0^e* [2 ln((1-2e)/(1+2e)) + 2 mu e] de, by hand
    e = ex.fixed_points(SimplifiedFlux(50, mu))[-1].eps
    closed = mu * e**2 - (1 - 2 * e) * math.log1p(-2 * e) - (1 + 2 * e) * math.log1p(2 * e)
    dS = ex.wkb_barrier(SimplifiedFlux(50, mu))
    assert dS == pytest.approx(closed, rel=1e-9)
    assert ex.fp_barrier(SimplifiedFlux(50, mu)) < dS


def test_wkb_barrier_is_the_chains_log_pi_drop():
    # log pi(well) - log pi(saddle) = N dS + c + o(1), c = O(1) (about 2.44 at mu = 6)
    drops = []
    for N in (50_000, 100_000):
        m = SimplifiedFlux(N, 6.0)
        lp = ex.log_stationary_distribution(m)
        n, c = mode_and_centre(m)
        drops.append(lp[n] - lp[c] - N * ex.wkb_barrier(m))
    assert abs(drops[0]) < 5 and drops[1] == pytest.approx(drops[0], abs=1e-3)


def test_barriers_merge_near_mu_4():
    rel = [1 - ex.fp_barrier(SimplifiedFlux(10, mu)) / ex.wkb_barrier(SimplifiedFlux(10, mu))
           for mu in (8.0, 5.0, 4.2)]
    assert rel[0] > rel[1] > rel[2] > 0 and rel[2] < 1e-3


def test_kramers_approaches_fp_mfpt():
    errs = []
    for N in (100, 1000, 10_000):
        m = SimplifiedFlux(N, 5.0)
        e = ex.fixed_points(m)[-1].eps
        errs.append(abs(ex.log_kramers_mfpt(m) - ex.log_fp_mfpt(m, e, 0.0)))
    assert all(b < a / 5 for a, b in zip(errs, errs[1:])) and errs[-1] < 1e-3
    m = SimplifiedFlux(10_000, 5.0)
    assert ex.log_kramers_mfpt(m, "other_well") == pytest.approx(ex.log_kramers_mfpt(m) + math.log(2))
