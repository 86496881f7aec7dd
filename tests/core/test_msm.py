"""Lag-time Markov models (reduced.core.msm) on trajectories of a known discrete-time
birth-death chain drawn with numpy: the estimated matrix, implied timescales and MFPT
against the exact ones (its matrix, its eigenvalues, the birth-death sums for the MFPT)
within a stated number of standard errors at a fixed seed; the reversible estimate
against a general-purpose optimiser of the likelihood."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from reduced.core import msm

M = 12  # states 0..M-1


def _chain():
    """A birth-death chain with a slow mode: Metropolis moves in a double well of depth 3
    with minima at 2 and 9, so that pi_k up_k = pi_{k+1} down_{k+1}."""
    k = np.arange(M + 2) - 1.0
    U = 3.0 * (((k - 5.5) / 3.5) ** 2 - 1.0) ** 2
    up = 0.45 * np.minimum(1.0, np.exp(U[1:-1] - U[2:]))
    down = 0.45 * np.minimum(1.0, np.exp(U[1:-1] - U[:-2]))
    up[-1], down[0] = 0.0, 0.0
    T = np.diag(1.0 - up - down) + np.diag(up[:-1], 1) + np.diag(down[1:], -1)
    return up, down, T


def _stationary(up, down):
    lp = np.concatenate([[0.0], np.cumsum(np.log(up[:-1]) - np.log(down[1:]))])
    p = np.exp(lp - lp.max())
    return p / p.sum()


def _mfpt_up(up, down, a, b):
    """Exact mean steps from a to b > a: sum_{k=a}^{b-1} (sum_{l<=k} pi_l) / (pi_k up_k)
    (the birth-death sums, independent of the linear solve)."""
    p = _stationary(up, down)
    return sum(p[:k + 1].sum() / (p[k] * up[k]) for k in range(a, b))


def _draw(T, n_replicas, n_steps, rng):
    """Trajectories of the chain with transition matrix T, started from its stationary law."""
    cum = np.cumsum(T, axis=1)
    up, down = np.diag(T, 1), np.diag(T, -1)
    x = np.empty((n_replicas, n_steps), dtype=np.int64)
    x[:, 0] = rng.choice(M, n_replicas, p=_stationary(np.append(up, 0.0), np.insert(down, 0, 0.0)))
    for t in range(1, n_steps):
        u = rng.random(n_replicas)
        x[:, t] = (u[:, None] > cum[x[:, t - 1]]).sum(axis=1)
    return x


@pytest.fixture(scope="module")
def runs():
    up, down, T = _chain()
    return up, down, T, _draw(T, 40, 5000, np.random.default_rng(11))


def test_estimated_matrix_within_its_errors(runs):
    """Every element of the reversible estimate at lag 1 lies within 4 SE
    (sqrt(T (1 - T) / C_i), the multinomial error) of the exact matrix; detailed balance
    holds to rounding."""
    up, down, T, x = runs
    m = msm.markov_model(x, lag=1)
    assert m.states.tolist() == list(range(M))
    ci = m.counts.sum(axis=1)
    se = np.sqrt(T * (1.0 - T) / ci[:, None])
    nz = T > 0
    assert np.all(np.abs(m.transition - T)[nz] < 4.0 * se[nz]), np.max(np.abs(m.transition - T)[nz] / se[nz])
    assert np.all(m.transition[~nz] == 0.0)
    flow = m.stationary[:, None] * m.transition
    assert np.max(np.abs(flow - flow.T)) < 1e-15


def test_implied_timescales_and_mfpt_against_the_exact_chain(runs):
    """For a Markov chain the implied timescale does not depend on the lag: at lags 1 and
    4 it agrees with -1 / ln lambda_1 of the exact matrix, and the MFPT from 0 into M - 1
    at lag 1 with the birth-death sums, each within 4 SE (the spread over 10 independent
    groups of replicas). The MFPT of the exact matrix equals the sums to rounding."""
    up, down, T, x = runs
    lam = np.sort(np.linalg.eigvals(T).real)[::-1]
    t1 = -1.0 / math.log(lam[1])
    ref = _mfpt_up(up, down, 0, M - 1)
    exact = msm.MarkovModel(states=np.arange(M), transition=T, stationary=_stationary(up, down), counts=T, lag=1,
                            dt=1.0, reversible=True)
    assert exact.mfpt(0, M - 1) == pytest.approx(ref, rel=1e-10)
    assert exact.implied_timescales(1)[0] == pytest.approx(t1, rel=1e-10)
    groups = np.split(x, 10)
    for lag in (1, 4):
        its = np.array([msm.markov_model(g, lag).implied_timescales(1)[0] for g in groups])
        whole = msm.markov_model(x, lag).implied_timescales(1)[0]
        assert abs(whole - t1) < 4.0 * its.std(ddof=1) / math.sqrt(its.size), (lag, whole, t1)
    mf = np.array([msm.markov_model(g, 1).mfpt(0, M - 1) for g in groups])
    whole = msm.markov_model(x, 1, dt=0.5).mfpt(0, M - 1)
    assert abs(whole / 0.5 - ref) < 4.0 * mf.std(ddof=1) / math.sqrt(mf.size), (whole / 0.5, ref)
    assert t1 > 20.0 and ref > 100.0  # a slow mode: the test has something to find


def test_core_set_model_recovers_the_residence_mfpt(runs):
    """With cores at both ends, the two-state core-set model's MFPT from the lower core
    to the upper one is the mean time from entering the lower core (at state 1) to
    reaching state M - 2: within 4 SE of the birth-death sums."""
    up, down, T, x = runs
    cores = [(0, 1), (M - 2, M - 1)]
    ref = _mfpt_up(up, down, 1, M - 2)
    groups = np.split(x, 10)
    mf = np.array([msm.markov_model(msm.milestones(g, cores), 1).mfpt(0, 1) for g in groups])
    whole = msm.markov_model(msm.milestones(x, cores), 1).mfpt(0, 1)
    assert abs(whole - ref) < 4.0 * mf.std(ddof=1) / math.sqrt(mf.size), (whole, ref)


def test_chapman_kolmogorov_of_a_markov_chain(runs):
    """A Markov chain passes its own Chapman-Kolmogorov test: on both halves of the
    states, T(2)^k and T(2 k) agree within 4 of the test's errors for k = 2, 5, 10."""
    x = runs[3]
    ck = msm.chapman_kolmogorov(x, 2, [2, 5, 10], [range(M // 2), range(M // 2, M)])
    assert np.all(np.abs(ck.predicted - ck.estimated) < 4.0 * ck.stderr), (ck.predicted, ck.estimated, ck.stderr)
    assert np.all(ck.predicted < 0.999) and np.all(ck.stderr > 0)


def test_reversible_estimate_is_the_likelihood_maximum():
    """Against scipy's optimiser of sum C_ij log T_ij over reversible T (T = x / x_i with x
    symmetric, positive): the same matrix to 1e-5; detailed balance to rounding; for
    symmetric counts the estimate is C_ij / C_i."""
    C = np.array([[30.0, 5.0, 1.0, 0.0], [9.0, 12.0, 4.0, 2.0], [0.0, 7.0, 20.0, 3.0], [0.0, 1.0, 6.0, 9.0]])
    T, pi = msm.reversible_transition_matrix(C)
    flow = pi[:, None] * T
    assert np.max(np.abs(flow - flow.T)) < 1e-16
    np.testing.assert_allclose(T.sum(axis=1), 1.0, rtol=1e-14)
    iu = np.triu_indices(4)
    mask = (C + C.T)[iu] > 0

    def minus_log_likelihood(theta):
        x = np.zeros((4, 4))
        x[iu[0][mask], iu[1][mask]] = np.exp(theta)
        x = x + np.triu(x, 1).T
        return -np.sum(C[C > 0] * np.log((x / x.sum(axis=1, keepdims=True))[C > 0]))

    best = minimize(minus_log_likelihood, np.zeros(mask.sum()), method="BFGS", options=dict(gtol=1e-10))
    x = np.zeros((4, 4))
    x[iu[0][mask], iu[1][mask]] = np.exp(best.x)
    x = x + np.triu(x, 1).T
    np.testing.assert_allclose(T, x / x.sum(axis=1, keepdims=True), atol=1e-5)
    S = C + C.T
    Ts, _ = msm.reversible_transition_matrix(S)
    np.testing.assert_allclose(Ts, S / S.sum(axis=1, keepdims=True), rtol=1e-12, atol=1e-15)


def test_active_set_counts_and_milestones_of_known_paths():
    """Hand-counted transitions of a short path; the active set is the strongly connected
    set with the most transitions; the last core visited, samples before the first
    core dropped."""
    C = msm.transition_counts([[0, 1, 1, 2, 1], [3, 3]], lag=1, n_states=5)
    expected = np.zeros((5, 5), dtype=int)
    expected[0, 1] = expected[1, 1] = expected[1, 2] = expected[2, 1] = expected[3, 3] = 1
    np.testing.assert_array_equal(C, expected)
    assert msm.transition_counts([[0, 1, 1, 2, 1]], lag=2).tolist() == [[0, 1, 0], [0, 1, 1], [0, 0, 0]]
    # 0 is left but never re-entered, 1 <-> 2 and a separate 3 <-> 4 with fewer
    # transitions; 5 is entered but never left
    C = np.zeros((6, 6))
    C[0, 1], C[1, 2], C[2, 1], C[3, 4], C[4, 3], C[2, 5] = 3, 5, 5, 1, 1, 1
    assert msm.active_set(C).tolist() == [1, 2]
    got = msm.milestones([[4, 0, 3, 5, 7, 4, 2, 6], [3, 4]], [(0, 1), (5, 7)])
    assert [g.tolist() for g in got] == [[0, 0, 1, 1, 1, 1, 1], []]


def test_bootstrap_error_of_a_mean():
    """For 200 independent pieces of 50 standard normals the bootstrap error of the
    pooled mean is 1 / sqrt(10000) within 15 % (fixed seed)."""
    pieces = list(np.random.default_rng(4).standard_normal((200, 50)))
    whole, se, values = msm.bootstrap(pieces, lambda p: np.concatenate(p).mean(), 400, rng=2)
    assert whole == pytest.approx(np.concatenate(pieces).mean(), rel=1e-12)
    assert se == pytest.approx(0.01, rel=0.15) and values.shape == (400,)


@pytest.mark.parametrize("call, name", [
    (lambda: msm.transition_counts([[0, -1, 2]], 1), "trajectories"),
    (lambda: msm.transition_counts([[0, 1, 2]], 0), "lag"),
    (lambda: msm.transition_counts([[0, 1, 2]], 0.5), "lag"),
    (lambda: msm.transition_counts([[0, 1]], 3), "trajectories"),
    (lambda: msm.transition_counts([], 1), "trajectories"),
    (lambda: msm.transition_counts([[0, 1, 5]], 1, n_states=3), "n_states"),
    (lambda: msm.reversible_transition_matrix(np.zeros((3, 3))), "counts"),
    (lambda: msm.reversible_transition_matrix([[1.0, -1.0], [1.0, 1.0]]), "counts"),
    (lambda: msm.reversible_transition_matrix([[1.0, 0.0], [0.0, 1.0]]), "counts"),
    (lambda: msm.reversible_transition_matrix([[2.0, 1.0], [0.0, 1.0]]), "counts"),
    (lambda: msm.chapman_kolmogorov([[0, 1, 0, 1]], 1, [5], [[0]]), "multiples"),
    (lambda: msm.chapman_kolmogorov([[0, 1, 0, 1]], 1, [1], [[7]]), "sets"),
    (lambda: msm.reversible_transition_matrix([[1.0, np.nan], [1.0, 1.0]]), "counts"),
    (lambda: msm.markov_model([[0, 1, 0, 1]], 1, dt=0.0), "dt"),
    (lambda: msm.markov_model([[0, 1, 0, 1]], 1).mfpt(0, 7), "target"),
    (lambda: msm.markov_model([[0, 1, 0, 1]], 1).mfpt([0, 1], 1), "source and target"),
    (lambda: msm.milestones([[0, 1, 2]], [(2, 3), (0, 1)]), "cores"),
    (lambda: msm.milestones([[0, 1, 2]], [(0, 2, 3)]), "cores"),
    (lambda: msm.chapman_kolmogorov([[0, 1, 0, 1]], 1, [0], [[0]]), "multiples"),
    (lambda: msm.chapman_kolmogorov([[0, 1, 0, 1]], 1, [1], []), "sets"),
    (lambda: msm.bootstrap([[0, 1]], len), "trajectories"),
    (lambda: msm.bootstrap([[0], [1]], len, rng=-1), "rng"),
])
def test_refusals_name_the_parameter(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_increment_ratio_of_a_model_is_the_chains_exact_one():
    """A model whose matrix is the hopping chain's exp(L tau) (scipy's expm of the
    generator) has the chain's R(k tau) (reduced.chain.exact.increment_variance_ratio,
    a spectral formula) to 1e-8 relative, nu the chain's mean jump rate."""
    from scipy.linalg import expm

    from reduced.chain import exact
    from reduced.theory.models import SimplifiedFlux

    chain = SimplifiedFlux(30, 5.0)
    ld, lu = (np.exp(a) for a in chain.log_rates())
    up, down = lu.copy(), ld.copy()
    up[-1], down[0] = 0.0, 0.0
    L = np.diag(up[:-1], 1) + np.diag(down[1:], -1) - np.diag(up + down)
    pi = np.exp(exact.log_stationary_distribution(chain))
    pi /= pi.sum()
    tau = 0.05
    m = msm.MarkovModel(states=np.arange(31), transition=expm(L * tau), stationary=pi, counts=L, lag=1, dt=tau,
                        reversible=True)
    ks = np.array([1, 4, 16, 64])
    np.testing.assert_allclose(m.increment_ratio(pi @ (up + down), ks[::-1])[::-1],
                               exact.increment_variance_ratio(chain, tau * ks), rtol=1e-8)
    with pytest.raises(ValueError, match="nu"):
        m.increment_ratio(0.0, [1])
    with pytest.raises(ValueError, match="multiples"):
        m.increment_ratio(1.0, [0])


def test_chapman_kolmogorov_sees_a_hidden_slow_variable():
    """The test has power: n hops on 0..M-1 at a rate set by a hidden two-state variable
    (fast or slow) that flips with probability 0.01 per step. On (n, hidden) the process
    is Markov and T(1)^k agrees with T(k) within 4 errors; on n alone the model at lag 1
    mixes the two rates and misses the persistence that the data keep: more than 10
    errors off at k = 10 on both halves (13 at this seed; 0.5 on (n, hidden))."""
    rng = np.random.default_rng(8)
    R, S = 200, 3000
    hop = np.array([0.4, 0.02])  # per step, in either direction, for hidden = 0, 1
    n = np.full(R, M // 2)
    h = rng.integers(0, 2, R)
    xs = np.empty((R, S), dtype=np.int64)
    for t in range(S):
        xs[:, t] = n * 2 + h
        u = rng.random(R)
        step = np.where(u < hop[h], -1, np.where(u < 2 * hop[h], 1, 0))
        n = np.clip(n + step, 0, M - 1)
        h = np.where(rng.random(R) < 0.01, 1 - h, h)
    lower = [s for s in range(2 * M) if s // 2 < M // 2]
    upper = [s for s in range(2 * M) if s // 2 >= M // 2]
    full = msm.chapman_kolmogorov(xs, 1, [5, 10], [lower, upper])
    assert np.all(np.abs(full.predicted - full.estimated) < 4.0 * full.stderr)
    alone = msm.chapman_kolmogorov(xs // 2, 1, [5, 10], [range(M // 2), range(M // 2, M)])
    assert np.all(np.abs(alone.predicted - alone.estimated)[:, 1] > 10.0 * alone.stderr[:, 1]), alone


def test_history_augmented_mfpt_does_not_depend_on_the_lag(runs):
    """The history-augmented estimate of the MFPT from {0, 1} into {M-2, M-1} (and back)
    agrees with the birth-death sums from the entry state (1, or M - 2) within 4 SE at
    lag 1 and at lag 40, where the plain model's linear solve, which sees the passage
    only every 40 steps, is more than 4 SE too long (errors: the spread over 10
    independent groups)."""
    up, down, _, x = runs
    ref = _mfpt_up(up, down, 1, M - 2)  # = the way back, by the chain's symmetry
    groups = np.split(x, 10)
    for lag in (1, 40):
        per = np.array([msm.history_mfpt(g, lag, (0, 1), (M - 2, M - 1)) for g in groups])
        whole = np.array(msm.history_mfpt(x, lag, (0, 1), (M - 2, M - 1)))
        se = per.std(axis=0, ddof=1) / math.sqrt(len(groups))
        assert np.all(np.abs(whole - ref) < 4.0 * se), (lag, whole, ref, se)
        assert msm.history_mfpt(x, lag, (M - 2, M - 1), (0, 1)) == pytest.approx(whole[::-1], rel=1e-9)
    plain = np.array([msm.markov_model(g, 40).mfpt(1, [M - 2, M - 1]) for g in groups])
    whole = msm.markov_model(x, 40).mfpt(1, [M - 2, M - 1])
    assert whole - ref > 4.0 * plain.std(ddof=1) / math.sqrt(plain.size), (whole, ref)
    with pytest.raises(ValueError, match="source"):
        msm.history_mfpt(x, 1, (0, 1, 2), (M - 2, M - 1))
    with pytest.raises(ValueError, match="trajectories"):
        msm.history_mfpt([np.zeros(50, dtype=int)] * 2, 1, (0, 1), (M - 2, M - 1))
