"""The Langevin integrators against exact solutions (OU, geometric Brownian motion),
exact discrete-time variances, sdeint on the same increments, and the Fokker-Planck
mean first-passage time."""

import numba
import numpy as np
import pytest

from reduced.chain import langevin
from reduced.chain.langevin import SDETable
from reduced.core.switching import mean_first_passage_time, residence_times
from reduced.theory.models import SimplifiedFlux

from .. import naive


def g(x, mu):
    return x * x * np.exp(-mu * x * x)


def paper_drift_noise(N, mu):
    """The paper's eqs. dte and xi with F0 = 1, written out independently."""
    a = lambda e: N * (g(0.5 - e, mu) - g(0.5 + e, mu))
    b = lambda e: np.sqrt(g(0.5 - e, mu) + g(0.5 + e, mu))
    return a, b


def test_table_is_the_paper_sde_to_interpolation_accuracy():
    m = SimplifiedFlux(200, 6.0)
    tab = SDETable.from_model(m)
    a, b = paper_drift_noise(200, 6.0)
    e = np.linspace(-0.499, 0.499, 7777)
    ta, tb = tab(e)
    assert np.abs(ta - a(e)).max() < 1e-7 * np.abs(a(e)).max()
    assert np.abs(tb - b(e)).max() < 1e-7 * np.abs(b(e)).max()
    assert max(tab.interpolation_error()) < 1e-7


def _ou_exact_fine(theta, sigma, x0, h, n_fine, n_paths, rng):
    """Exact OU on a fine grid given its Wiener increments: the step's stochastic
    integral I = int_0^h e^{-theta (h-u)} dW is c dW + sqrt(var_I - c^2 h) Z with
    c = cov(I, dW)/h (Gaussian conditioning), so X is exact in law jointly with W."""
    dWf = rng.normal(0.0, np.sqrt(h), (n_paths, n_fine))
    Z = rng.normal(size=(n_paths, n_fine))
    q = np.exp(-theta * h)
    var_I = (1 - q * q) / (2 * theta)
    c = (1 - q) / theta / h
    s = np.sqrt(var_I - c * c * h)
    x = np.full(n_paths, x0)
    for k in range(n_fine):
        x = q * x + sigma * (c * dWf[:, k] + s * Z[:, k])
    return x, dWf


def _strong_errors(table, x_T, dWf, T, levels, method, x0):
    errs = []
    for j in levels:  # dt = 2^j h: sum the fine increments
        R, nf = dWf.shape
        dW = dWf.reshape(R, nf >> j, 1 << j).sum(axis=2)
        dt = T / dW.shape[1]
        res = langevin.simulate(table, T, dt, T, method=method, n_replicas=R, eps0=x0, dW=dW, rng=0)
        assert np.all(res.reflections == 0)
        errs.append(np.sqrt(np.mean((res.eps[:, -1] - x_T) ** 2)))
    dts = T / (dWf.shape[1] >> np.array(levels))
    return dts, np.array(errs)


def test_ou_pathwise_strong_order_one():
    theta, sigma, x0, T = 2.0, 0.1, 0.2, 1.0
    rng = np.random.default_rng(17)
    x_T, dWf = _ou_exact_fine(theta, sigma, x0, 2.0**-12, 4096, 200, rng)
    table = SDETable.from_functions(lambda e: -theta * e, lambda e: sigma + 0 * e, n_grid=64)
    for method, lo, hi in (("em", 0.85, 1.2), ("weak2", 0.85, 1.3)):
        dts, err = _strong_errors(table, x_T, dWf, T, [8, 7, 6, 5], method, x0)
        slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
        assert lo < slope < hi, (method, slope, err)
        assert err[-1] < 2e-3


def test_gbm_pathwise_strong_orders():
    # dX = alpha X dt + beta X dW: X_T = x0 exp((alpha - beta^2/2) T + beta W_T) exactly.
    alpha, beta, x0, T = -0.3, 0.4, 0.1, 1.0
    rng = np.random.default_rng(5)
    dWf = rng.normal(0.0, np.sqrt(2.0**-10), (400, 1024))
    x_T = x0 * np.exp((alpha - beta**2 / 2) * T + beta * dWf.sum(axis=1))
    table = SDETable.from_functions(lambda e: alpha * e, lambda e: np.abs(beta * e), n_grid=64)
    # EM: strong order 1/2 (no Milstein term); weak2 with Gaussian increments contains
    # it, so order 1
    for method, lo, hi in (("em", 0.35, 0.7), ("weak2", 0.8, 1.25)):
        dts, err = _strong_errors(table, x_T, dWf, T, [7, 6, 5, 4], method, x0)
        slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
        assert lo < slope < hi, (method, slope, err)


def _ou_stationary_ratio(method, dt, n_paths=50_000, seed=1):
    theta, sigma = 1.0, 0.1
    table = SDETable.from_functions(lambda e: -theta * e, lambda e: sigma + 0 * e, n_grid=64)
    # samples at t = 12.8, 14.4, ..., 32: the transient is e^-25 and successive squares
    # are correlated by e^-3.2 = 4%, so the 13 samples per path count as independent
    res = langevin.simulate(table, 32.0, dt, 1.6, method=method, n_replicas=n_paths, eps0=0.0, rng=seed)
    x = res.eps[:, 8:]
    v0 = sigma**2 / (2 * theta)
    r = np.mean(x * x) / v0  # the mean is exactly 0
    se = np.std(x * x, ddof=1) / np.sqrt(x.size) / v0
    return r, se


def _em_ratio(d):  # EM on OU: x' = (1 - d) x + sigma dW, theta = 1
    return 1.0 / (1.0 - d / 2)


def _weak2_ratio(d):  # Platen on OU: x' = (1 - d + d^2/2) x + (1 - d/2) sigma dW
    c = 1 - d + d * d / 2
    return 2 * d * (1 - d / 2) ** 2 / (1 - c * c)


@pytest.mark.parametrize("method, dts, ratio, order_range", [
    ("em", (0.4, 0.2, 0.1), _em_ratio, (0.8, 1.3)),
    ("weak2", (0.8, 0.4, 0.2), _weak2_ratio, (1.6, 2.6)),
])
def test_ou_stationary_variance_weak_order(method, dts, ratio, order_range):
    """The stationary variance of the scheme on OU, from 6.5e5 samples, equals
    the exact discrete-time value within 3 standard errors, and its bias against the
    continuous sigma^2/(2 theta) falls with the scheme's weak order."""
    bias = []
    for dt in dts:
        r, se = _ou_stationary_ratio(method, dt)
        assert abs(r - ratio(dt)) < 3 * se, (method, dt, r, ratio(dt), se)
        bias.append(abs(r - 1))
    order = np.polyfit(np.log(dts), np.log(bias), 1)[0]
    assert order_range[0] < order < order_range[1], (method, order, bias)


def test_against_sdeint_on_the_same_increments():
    m = SimplifiedFlux(40, 5.0)
    T, R = 0.5, 2
    rng = np.random.default_rng(3)
    dWf = rng.normal(0.0, np.sqrt(T / 512), (R, 512))
    dW4 = dWf.reshape(R, 128, 4).sum(axis=2)
    x0 = 0.3
    # Euler-Maruyama is the same recursion as sdeint.itoEuler: equal up to the table's
    # interpolation error (relative 3e-8)
    em = langevin.simulate(m, T, T / 512, T / 512, method="em", n_replicas=R, eps0=x0, dW=dWf)
    ref = langevin.simulate(m, T, T / 512, T / 512, method="sdeint-euler", n_replicas=R, eps0=x0, dW=dWf)
    assert np.abs(em.eps - ref.eps).max() < 1e-8
    # weak2 with Gaussian increments and SRI2 are both strongly of order 1 here: their
    # paths agree to O(dt), the difference shrinking ~4x when dt shrinks 4x
    diff = []
    for dW in (dW4, dWf):
        dt = T / dW.shape[1]
        w2 = langevin.simulate(m, T, dt, T / 128, method="weak2", n_replicas=R, eps0=x0, dW=dW)
        s2 = langevin.simulate(m, T, dt, T / 128, method="sdeint-sri2", n_replicas=R, eps0=x0, dW=dW, rng=1)
        diff.append(np.abs(w2.eps - s2.eps).max())
    assert diff[1] < diff[0] / 2.5 and diff[1] < 1e-3, diff


@pytest.mark.parametrize("method, dt", [("em", 1e-3), ("weak2", 4e-3)])
def test_langevin_mfpt_against_fokker_planck(method, dt):
    N, mu = 30, 5.0
    m = SimplifiedFlux(N, mu)
    res = langevin.simulate(m, 5000.0, dt, 1.0, method=method, n_replicas=8, rng=21)
    ein = res.switching.eps_in
    est = mean_first_passage_time(residence_times(res.switching))
    a, b = paper_drift_noise(N, mu)
    exact = naive.fp_mfpt(a, lambda e: b(e) ** 2, ein, -ein)
    assert est.count > 1200
    assert abs(est.mfpt - exact) < 3 * est.stderr, (est, exact)


def test_same_seed_and_thread_independence():
    m = SimplifiedFlux(40, 4.5)
    kw = dict(method="weak2", n_replicas=5, rng=123)
    a = langevin.simulate(m, 20.0, 1e-3, 0.1, **kw)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        b = langevin.simulate(m, 20.0, 1e-3, 0.1, **kw)
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(a.eps, b.eps)
    assert all(np.array_equal(x, y) for x, y in zip(a.switching.t, b.switching.t))
    c = langevin.simulate(m, 20.0, 1e-3, 0.1, method="weak2", n_replicas=5, rng=124)
    assert not np.array_equal(a.eps, c.eps)


def test_reflection_is_the_mirror_image_at_the_wall():
    # no drift, unit noise: a step from 0.45 by dW = 0.1 lands at 0.55 and is reflected to
    # 1 - 0.55; from -0.45 by -0.2 to -0.65, reflected to -1 + 0.65 (weak2 reduces to
    # X + dW for constant coefficients, so both schemes take the same step)
    table = SDETable.from_functions(lambda e: 0.0 * e, lambda e: 1.0 + 0.0 * e, n_grid=8)
    for method in ("em", "weak2"):
        res = langevin.simulate(table, 1.0, 1.0, 1.0, method=method, n_replicas=2, eps0=[0.45, -0.45],
                                dW=[[0.1], [-0.2]], eps_in=None, progress=False)
        assert res.eps[0, 1] == 1.0 - (0.45 + 0.1) and res.eps[1, 1] == -1.0 - (-0.45 - 0.2)
        assert np.array_equal(res.reflections, [1, 1])
    # N = 2: the noise is as large as the interval; paths are reflected often
    res = langevin.simulate(SimplifiedFlux(2, 5.0), 50.0, 1e-2, 0.01, n_replicas=4, rng=2, progress=False)
    assert res.reflections.sum() > 100


def test_validation_messages():
    m = SimplifiedFlux(20, 5.0)
    with pytest.raises(ValueError, match="method"):
        langevin.simulate(m, 1.0, 0.01, 0.1, method="rk4")
    with pytest.raises(ValueError, match="integer multiple"):
        langevin.simulate(m, 1.0, 0.03, 0.1)
    with pytest.raises(ValueError, match="dW"):
        langevin.simulate(m, 1.0, 0.01, 0.1, n_replicas=2, dW=np.zeros((2, 7)))
    with pytest.raises(ValueError, match="eps0"):
        langevin.simulate(m, 1.0, 0.01, 0.1, eps0=0.7)


@pytest.mark.parametrize("N, mu, dt", [(400, 20.0, 1e-4), (10**6, 6.0, 1e-7)])
def test_extreme_inputs_finite_and_in_the_well(N, mu, dt):
    from reduced.chain.exact.asymptotics import stable_asymmetry
    m = SimplifiedFlux(N, mu)
    e = stable_asymmetry(m)
    res = langevin.simulate(m, 2000 * dt, dt, 100 * dt, method="weak2", n_replicas=2, rng=3)
    assert np.abs(res.eps - e).max() < 10 / np.sqrt(N)
