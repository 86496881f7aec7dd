"""The weighted ensemble (reduced.rare.weighted_ensemble) against exact stationary distributions:
a birth-death chain whose tails fall to 1e-9 (where a free run of the same cost never
goes) and a chain with a hidden variable (the occupation alone not Markov), whose
marginal is solved exactly; resampling conserves the weight of every bin."""

import numpy as np
import pytest

from reduced.rare.weighted_ensemble import _resample, run_ensemble


class ChainWalker:
    """A plain Gillespie walker on n = 0..N with a hidden two-state variable s: from
    (n, s) up at up[s][n], down at down[s][n]; s flips at ``flip`` and an up (down)
    jump sets s = 1 (0) with probability ``carry``. With carry = 0 and equal rows it is
    a birth-death chain."""

    def __init__(self, n, s, up, down, flip, carry, rng):
        self.n, self.s = n, s
        self.up, self.down, self.flip, self.carry = up, down, flip, carry
        self.rng = rng

    def advance(self, tau):
        size = self.up.shape[1]
        time, ups, downs = np.zeros(size), np.zeros(size), np.zeros(size)
        t = 0.0
        while True:
            u, d = self.up[self.s, self.n], self.down[self.s, self.n]
            a = u + d + self.flip
            dt = self.rng.exponential(1.0 / a)
            if t + dt >= tau:
                time[self.n] += tau - t
                return time, ups, downs
            time[self.n] += dt
            t += dt
            x = self.rng.random() * a
            if x < u:
                ups[self.n] += 1
                self.n += 1
                if self.rng.random() < self.carry:
                    self.s = 1
            elif x < u + d:
                downs[self.n] += 1
                self.n -= 1
                if self.rng.random() < self.carry:
                    self.s = 0
            else:
                self.s = 1 - self.s

    def branch(self, rng):
        return ChainWalker(self.n, self.s, self.up, self.down, self.flip, self.carry,
                           np.random.default_rng(rng.integers(2 ** 63)))


def exact_marginal(up, down, flip, carry):
    """Stationary distribution of n from the generator of (n, s), solved densely."""
    size = up.shape[1]
    idx = lambda n, s: 2 * n + s  # noqa: E731
    Q = np.zeros((2 * size, 2 * size))
    for n in range(size):
        for s in (0, 1):
            i = idx(n, s)
            if n + 1 < size and up[s, n] > 0:
                Q[i, idx(n + 1, 1)] += up[s, n] * carry
                Q[i, idx(n + 1, s)] += up[s, n] * (1 - carry)
            if n > 0 and down[s, n] > 0:
                Q[i, idx(n - 1, 0)] += down[s, n] * carry
                Q[i, idx(n - 1, s)] += down[s, n] * (1 - carry)
            Q[i, idx(n, 1 - s)] += flip
    np.fill_diagonal(Q, 0.0)
    np.fill_diagonal(Q, -Q.sum(axis=1))
    A = np.vstack([Q.T, np.ones(2 * size)])
    b = np.zeros(2 * size + 1)
    b[-1] = 1.0
    p = np.linalg.lstsq(A, b, rcond=None)[0]
    return p.reshape(size, 2).sum(axis=1)


def ehrenfest(N, r):
    n = np.arange(N + 1, dtype=float)
    up, down = r * (N - n), r * n
    return np.vstack([up, up]), np.vstack([down, down])


def test_birth_death_chain():
    """Ehrenfest chain, N = 24: pi(n) = C(24, n) / 2^24. The ensemble's std of n is
    within 3 % of the exact one and ln pi within 0.4 wherever pi >= 1e-3 (spread over
    three seeds: 0.5 % and 0.13-0.21), every state with pi >= 1e-5 is visited, and its
    rates are the chain's."""
    N = 24
    up, down = ehrenfest(N, 0.1)
    walker = ChainWalker(N // 2, 0, up, down, 0.0, 0.0, np.random.default_rng(12))
    res = run_ensemble(walker, N, tau=1.0, iterations=3000, burn=200, bin_width=2, per_bin=4,
                       rng=np.random.default_rng(11))
    assert res.success, res.message
    from math import comb
    exact = np.array([comb(N, k) for k in range(N + 1)], float) / 2.0 ** N
    assert np.all(res.time[exact >= 1e-5] > 0)
    _assert_marginal(res.probability, exact)
    r = res.rates().set_index("n")
    inner = r[(r.index >= 8) & (r.index <= 16)]
    assert np.allclose(inner.F_up, up[0, inner.index], rtol=0.1)
    assert np.allclose(inner.F_down, down[0, inner.index], rtol=0.1)


def _assert_marginal(p, exact):
    """ln p within 0.4 of the exact marginal where that is >= 1e-3, the std within 3 %."""
    ok = exact >= 1e-3
    err = np.abs(np.log(p[ok]) - np.log(exact[ok]))
    assert err.max() < 0.4, err.max()
    n = np.arange(exact.size)
    std = [float(np.sqrt(q @ n ** 2 - (q @ n) ** 2)) for q in (p, exact)]
    assert std[0] == pytest.approx(std[1], rel=0.03)


def test_hidden_variable_marginal():
    """A hidden hot/cold flag set by the last jump and relaxing at rate 0.5: the hot
    side loses walkers faster, so n alone is not Markov. The ensemble's marginal of n
    agrees with the exact one (a dense solve of the (n, s) generator): std within 3 %,
    ln p within 0.4 where p >= 1e-3 (spread over three seeds: 1 % and 0.07-0.27)."""
    N = 40
    up, down = ehrenfest(N, 0.1)
    down = down * np.array([[1.0], [1.6]])  # s = 1: hot, emits 60 % faster
    up = up * np.array([[1.3], [1.0]])
    flip, carry = 0.5, 0.8
    exact = exact_marginal(up, down, flip, carry)
    walker = ChainWalker(N // 2, 0, up, down, flip, carry, np.random.default_rng(111))
    res = run_ensemble(walker, N, tau=1.0, iterations=3000, burn=200, bin_width=2, per_bin=4,
                       rng=np.random.default_rng(11))
    _assert_marginal(res.probability, exact)
    # the chain on n with rates conditioned on n alone (the Markov reduction that the
    # ensemble's own rates give) reproduces the marginal: flux balance of any path
    r = res.rates().set_index("n")
    m = np.arange(N // 2 - 8, N // 2 + 8)
    ratio = r.F_up[m].to_numpy() / r.F_down[m + 1].to_numpy()
    assert np.allclose(ratio, exact[m + 1] / exact[m], rtol=0.1)


def test_resampling_conserves_bin_weights():
    """Split and merge keep the weight of every bin (exactly, up to rounding) and hold
    per_bin walkers in each visited bin."""
    rng = np.random.default_rng(3)
    up, down = ehrenfest(20, 0.1)

    class W(ChainWalker):
        pass

    walkers = [W(int(n), 0, up, down, 0.0, 0.0, np.random.default_rng(int(n))) for n in rng.integers(0, 21, 37)]
    weights = rng.random(37)
    weights /= weights.sum()
    before = {}
    for w, x in zip(walkers, weights):
        before[w.n // 3] = before.get(w.n // 3, 0.0) + x
    out, x_out, splits, merges = _resample(walkers, weights, 3, 4, rng)
    after, count = {}, {}
    for w, x in zip(out, x_out):
        after[w.n // 3] = after.get(w.n // 3, 0.0) + x
        count[w.n // 3] = count.get(w.n // 3, 0) + 1
    assert before.keys() == after.keys()
    for b in before:
        assert after[b] == pytest.approx(before[b], rel=1e-12)
        assert count[b] == 4
    assert splits > 0 and merges > 0


@pytest.mark.parametrize("kw, match", [
    (dict(tau=0.0), "tau"), (dict(iterations=0), "iterations"), (dict(burn=10, iterations=10), "burn"),
    (dict(bin_width=0), "bin_width"), (dict(per_bin=0), "per_bin")])
def test_hostile_arguments(kw, match):
    up, down = ehrenfest(10, 0.1)
    walker = ChainWalker(5, 0, up, down, 0.0, 0.0, np.random.default_rng(1))
    args = dict(tau=1.0, iterations=20, burn=5, bin_width=2, per_bin=2, rng=np.random.default_rng(2)) | kw
    with pytest.raises(ValueError, match=match):
        run_ensemble(walker, 10, **args)


def test_a_walker_returning_nan_fails_the_result():
    up, down = ehrenfest(10, 0.1)

    class Bad(ChainWalker):
        def advance(self, tau):
            t, u, d = super().advance(tau)
            t[self.n] = np.nan
            return t, u, d

        def branch(self, rng):
            return Bad(self.n, self.s, self.up, self.down, self.flip, self.carry, np.random.default_rng(1))

    res = run_ensemble(Bad(5, 0, up, down, 0.0, 0.0, np.random.default_rng(1)), 10, tau=1.0, iterations=5, burn=1,
                       bin_width=2, per_bin=2, rng=np.random.default_rng(2), n_blocks=2)
    assert not res.success and "non-finite" in res.message
