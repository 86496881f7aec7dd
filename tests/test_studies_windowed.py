"""The rate table of the ensemble method (analysis.studies.windowed.ensemble_rates):
from synthetic replica blocks with Poisson jumps at known, asymmetric rates it recovers
F(n_side) (mirror bookkeeping: left emits at n_left = n_side, right at N - n_side) with
a calibrated batch-means error; the [windowed] settings refuse a burn-in as long as the
run."""

import numpy as np
import pytest

from analysis.scene import resolve, validate
from analysis.studies.windowed import ensemble_rates
from reduced.theory.models import TabulatedFlux


def _blocks(F, N, n_blocks, rng):
    """(n_blocks, 3, N + 1): time at n_left, up-jumps (right emits F(N - n)), down-jumps
    (left emits F(n)); weighted counts like the ensemble's (a weight of 1/50)."""
    n = np.arange(N + 1)
    t = rng.uniform(0.5, 1.5, (n_blocks, N + 1)) * np.exp(-0.5 * ((n - N / 2) / (N / 5)) ** 2) * 400.0
    w = 1.0 / 50
    up = rng.poisson(F[N - n] * t) * w
    down = rng.poisson(F[n] * t) * w
    return np.stack([t * w, up, down], axis=1)


def test_ensemble_rates_recover_known_rates_with_calibrated_errors():
    N = 60
    n = np.arange(N + 1)
    F = 0.5 + 0.02 * n  # rising with n_side: the mirror bookkeeping matters
    F[0] = 0.0
    rng = np.random.default_rng(4)
    results = [{"blocks": _blocks(F, N, 10, rng)} for _ in range(3)]
    tab = ensemble_rates(results, N).set_index("N_side")
    use = tab[tab.attempts >= 100]
    assert len(use) > 40
    z = (use.F - F[use.index]) / use.F_err
    assert np.abs(z).max() < 4.0
    assert 0.6 < np.mean(z ** 2) < 1.5  # 30 batches: the error is neither optimistic nor inflated
    assert (use.batches == 30).all()
    # a wrong mirror would give F(N - n_side): far off at the ends
    assert abs(use.F.iloc[-1] - F[use.index[-1]]) < 4 * use.F_err.iloc[-1]


def test_burn_in_must_be_shorter_than_the_run():
    with pytest.raises(ValueError, match="ensemble_burn"):
        resolve({"windowed": {"method": "ensemble", "ensemble_iterations": 100, "ensemble_burn": 100}})
    with pytest.raises(ValueError, match="method"):
        validate({"name": "t", "outputs": ["crosscheck"], "windowed": {"method": "umbrella"}},
                 outputs_known={"crosscheck"})


class _Recorder:
    """A stand-in for the scene context: runs no discs, answers every ensemble task with
    synthetic blocks whose rate is the task's height, so a table tells where its
    replicas came from."""

    cache = None

    def __init__(self, N):
        self.N, self.args = N, []

    def map(self, func, args, desc=None):
        self.args = list(args)
        return [{"blocks": _blocks(np.full(self.N + 1, a[2]), self.N, 5, np.random.default_rng(a[12])),
                 "cpu_time": 1.0} for a in self.args]


@pytest.mark.parametrize("focus, expected", [([], [2, 2, 2, 2]), ([0.7, 0.8], [2, 5, 5, 2])])
def test_ensemble_focus_sets_the_replicas_per_height_and_each_table_gets_its_own(focus, expected):
    from analysis.studies.windowed import _measure_ensemble, ensemble_replicas
    from reduced import System

    hs, N = [0.6, 0.7, 0.8, 0.95], 40
    w = resolve({"windowed": {"method": "ensemble", "ensemble_focus": focus, "ensemble_focus_replicas": 5}})["windowed"]
    assert ensemble_replicas(hs, w) == expected
    ctx = _Recorder(N)
    m = _measure_ensemble(ctx, System(W=0.8), N, hs, w, 7, 1e-5, None)
    tables = m.tables
    assert [sum(a[2] == h for a in ctx.args) for h in hs] == expected
    assert [m.cpu_time[h] for h in hs] == expected
    # 5 blocks a replica; from 5 replicas on, each replica is one batch
    assert [m.batches[h][0].shape for h in hs] == [(r if r >= 5 else 5 * r, N + 1) for r in expected]
    # the first 2 replicas of height i are children 2 i + k (the plain layout of 2 per
    # height), a focus height's further ones have spawn key (i, k): more focus replicas
    # keep the ones already run
    keys = [(a[2], a[12].spawn_key) for a in ctx.args]
    assert keys == [(h, (2 * i + k,) if k < 2 else (i, k)) for i, h in enumerate(hs) for k in range(expected[i])]
    assert all(a[12].entropy == np.random.SeedSequence(7).entropy for a in ctx.args)
    for h in hs:  # ~2e5 synthetic jumps per table: the pooled rate is h to <1 %, the heights 14-25 % apart
        tab = tables[h]
        assert len(tab) == N + 1
        assert np.average(tab.F, weights=tab.time) == pytest.approx(h, rel=0.03)


@pytest.mark.parametrize("focus", [[0.9, 0.7], [0.7], [0.6, 0.7, 0.8]])
def test_ensemble_focus_must_be_a_range(focus):
    with pytest.raises(ValueError, match="ensemble_focus"):
        resolve({"windowed": {"ensemble_focus": focus}})


def _correlated_batches(F, N, n_batches, rng, bin_width=8, spread=0.08):
    """Synthetic ensemble batches (attempts, time) indexed by n_side whose rates share a
    batch-to-batch fluctuation across each bin of ``bin_width`` occupations, as the
    walkers of one bin share their past."""
    n = np.arange(N + 1)
    t = rng.uniform(0.5, 1.5, (n_batches, N + 1)) * 40.0
    shared = np.exp(spread * rng.standard_normal((n_batches, N // bin_width + 1)))[:, n // bin_width]
    return rng.poisson(F * shared * t) / 50.0, t / 50.0


def test_the_jackknife_carries_the_correlation_between_neighbouring_rates():
    """Over independent synthetic data sets the spread of the chain's <|eps|> is the
    jackknife's error (calibrated within sampling error), while resampling each rate
    alone underestimates it: the rates of one bin err together."""
    from analysis.studies.crosscheck import static_statistics
    from analysis.studies.windowed import batch_rates, jackknife, resampled, windowed_model

    N = 40
    x = np.arange(N + 1) / N
    F = 2.0 * (N * x) ** 2 * np.exp(-3.0 * x ** 2)  # mu = 3: one state, <|eps|> set by the rates' slope

    def mean_abs(table):
        return static_statistics(windowed_model(table, N), False)[0]

    rng = np.random.default_rng(11)
    values, jk, single = [], [], []
    for _ in range(60):
        batches = _correlated_batches(F, N, 20, rng)
        value, se = jackknife(batches, N, mean_abs)
        table = batch_rates(*batches, N)
        values.append(float(value))
        jk.append(float(se))
        single.append(np.std([mean_abs(resampled(table, rng)) for _ in range(30)], ddof=1))
    spread = np.std(values, ddof=1)  # 60 data sets: known to ~9 %
    assert 0.75 < np.mean(jk) / spread < 1.3
    assert np.mean(single) / spread < 0.7
    exact_value = static_statistics(TabulatedFlux(N, np.arange(1.0, N + 1), F[1:]), False)[0]
    assert abs(np.mean(values) - exact_value) < 3 * spread / np.sqrt(len(values))


def test_the_jackknife_works_with_as_few_batches_as_a_table_needs():
    """Five replicas are five batches, the fewest an ensemble rate needs: leaving one out
    must not empty the table (crosscheck with ensemble_replicas = 5 failed so), and the
    jackknife of a rate is its batch-means error."""
    from analysis.studies.windowed import _MIN_BATCHES, batch_rates, jackknife

    N = 40
    x = np.arange(N + 1) / N
    F = 2.0 * (N * x) ** 2 * np.exp(-3.0 * x ** 2)
    batches = _correlated_batches(F, N, _MIN_BATCHES, np.random.default_rng(5))
    table = batch_rates(*batches, N)
    assert len(table) > 30
    k = 20
    value, se = jackknife(batches, N, lambda tab: float(tab.set_index("N_side").F[k]))
    row = table.set_index("N_side").loc[k]
    assert value == row.F
    # the delete-one jackknife of a ratio estimator is its batch-means error to O(1/m)
    assert se == pytest.approx(row.F_err, rel=0.2)   # measured 0.95-1.14 over five seeds
