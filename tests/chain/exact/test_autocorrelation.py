"""Tests of reduced.chain.exact.autocorrelation: integrated autocorrelation times against
the dense generator (and 80-digit decimal where the tails are far below rounding), the
increment-variance ratio against expm and the Ehrenfest chain's closed form."""


import numpy as np
import pytest

from reduced.chain import exact as ex
from reduced.theory.models import SimplifiedFlux

from ... import naive


def test_integrated_autocorrelation_time_against_the_generator():
    """tau = int C(t) dt / C(0) from the dense generator: C(t) = f' P diag(pi) exp(Qt) f,
    integrated as -f' diag(pi) Q^+ f (pseudo-inverse on the mean-zero subspace)."""
    import scipy.linalg

    from reduced.chain.exact import integrated_autocorrelation_time
    for N, mu in ((12, 3.0), (20, 5.0), (25, 6.5)):
        m = SimplifiedFlux(N, mu)
        ld, lu = m.log_rates()
        Q = np.zeros((N + 1, N + 1))
        for n in range(N + 1):
            if n < N:
                Q[n, n + 1] = np.exp(lu[n])
            if n > 0:
                Q[n, n - 1] = np.exp(ld[n])
            Q[n, n] = -Q[n].sum()
        pi = scipy.linalg.null_space(Q.T)[:, 0]
        pi /= pi.sum()
        for obs, f in (("eps", np.arange(N + 1) / N - 0.5), ("abs_eps", np.abs(np.arange(N + 1) / N - 0.5))):
            fc = f - pi @ f
            g = np.linalg.lstsq(-Q, fc, rcond=None)[0]  # -Q g = fc, g defined up to a constant
            tau = (pi * fc) @ g / (pi @ fc**2)
            assert integrated_autocorrelation_time(m, obs) == pytest.approx(tau, rel=1e-8)


def test_increment_variance_ratio_against_expm_and_the_ehrenfest_chain():
    """R(dt) = Var[n(t+dt) - n(t)] / (nu dt) from the dense generator's matrix exponential
    (C(dt) = sum_i pi_i (n_i - m) (exp(Q dt) (n - m))_i, Var = 2 (C(0) - C(dt))); the
    Ehrenfest chain F(n) = lam n, whose autocovariance is exactly C(0) exp(-2 lam t), so
    R = (1 - exp(-2 lam dt)) / (2 lam dt); and R -> 1 as dt -> 0 (the Dirichlet form of
    n is nu / 2), at a clustered mu too (a slow switching mode of large weight)."""
    import scipy.linalg

    from reduced.theory.models import TabulatedFlux
    dts = np.array([0.01, 0.3, 2.0, 10.0])
    for N, mu in ((12, 3.0), (20, 6.0), (25, 9.0)):
        m = SimplifiedFlux(N, mu)
        Q = naive.generator(m)
        pi = naive.stationary(m)
        n = np.arange(N + 1.0)
        x = n - pi @ n
        nu = pi @ -np.diag(Q)
        ref = [2 * (pi @ x**2 - (pi * x) @ scipy.linalg.expm(Q * t) @ x) / (nu * t) for t in dts / N**2]
        np.testing.assert_allclose(ex.increment_variance_ratio(m, dts / N**2), ref, rtol=1e-7)
        assert ex.increment_variance_ratio(m, 1e-9 / N**2) == pytest.approx(1.0, rel=1e-6)
    N, lam = 100, 0.7
    k = np.arange(1, N + 1.0)
    ehrenfest = TabulatedFlux(N, k, lam * k)
    np.testing.assert_allclose(ex.increment_variance_ratio(ehrenfest, dts),
                               (1 - np.exp(-2 * lam * dts)) / (2 * lam * dts), rtol=1e-10)


def test_autocorrelation_time_is_accurate_when_the_tails_are_far_below_rounding():
    """At N = 200, mu = 2 the chain's end states weigh ~1e-40 of its centre: a sum of
    pi (f - <f>) from the bottom leaves a rounding residue there that, divided by pi(n),
    used to dominate tau. Oracle: the same summation-by-parts formula in 80-digit decimal
    arithmetic from the exact rates."""
    from decimal import Decimal, localcontext

    from reduced.chain.exact import integrated_autocorrelation_time
    N, mu = 200, 2.0
    m = SimplifiedFlux(N, mu)
    with localcontext() as ctx:
        ctx.prec = 80
        F = [Decimal(0)] + [Decimal(n) ** 2 * (-Decimal(mu) * (Decimal(n) / N) ** 2).exp() for n in range(1, N + 1)]
        pi = [Decimal(1)]
        for n in range(N):
            pi.append(pi[-1] * F[N - n] / F[n + 1])  # detailed balance
        Z = sum(pi)
        pi = [p / Z for p in pi]
        f = [Decimal(n) / N - Decimal("0.5") for n in range(N + 1)]
        mean = sum(p * x for p, x in zip(pi, f))
        var = sum(p * (x - mean) ** 2 for p, x in zip(pi, f))
        S, tau = Decimal(0), Decimal(0)
        for n in range(N):
            S += pi[n] * (f[n] - mean)
            tau += S * S / (pi[n] * F[N - n])
        tau = float(tau / var)
    assert float(pi[0] / pi[N // 2]) < 1e-30
    assert integrated_autocorrelation_time(m, "eps") == pytest.approx(tau, rel=1e-10)
