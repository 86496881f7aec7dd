"""The disc rate tables of particles.rates on synthetic data of known rates: the ensemble's
table from replica blocks with Poisson jumps at known, asymmetric rates recovers F(n_side)
(mirror bookkeeping: left emits at n_left = n_side, right at N - n_side) with a calibrated
batch-means error; the delete-one jackknife over batches carries the correlation between
neighbouring rates that resampling each rate alone misses."""

import numpy as np
import pandas as pd
import pytest

from particles.rates import MIN_BATCHES, batch_rates, ensemble_rates, jackknife, resampled, windowed_model
from reduced.chain import exact
from reduced.theory.models import TabulatedFlux


def synthetic_blocks(F, N, n_blocks, rng):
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
    blocks = [synthetic_blocks(F, N, 10, rng) for _ in range(3)]
    tab = ensemble_rates(blocks, N).set_index("N_side")
    use = tab[tab.attempts >= 100]
    assert len(use) > 40
    z = (use.F - F[use.index]) / use.F_err
    assert np.abs(z).max() < 4.0
    assert 0.6 < np.mean(z ** 2) < 1.5  # 30 batches: the error is neither optimistic nor inflated
    assert (use.batches == 30).all()
    # a wrong mirror would give F(N - n_side): far off at the ends
    assert abs(use.F.iloc[-1] - F[use.index[-1]]) < 4 * use.F_err.iloc[-1]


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
    N = 40
    x = np.arange(N + 1) / N
    F = 2.0 * (N * x) ** 2 * np.exp(-3.0 * x ** 2)  # mu = 3: one state, <|eps|> set by the rates' slope

    def mean_abs(table):
        return exact.stationary_moments(windowed_model(table, N)).mean_abs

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
    exact_value = exact.stationary_moments(TabulatedFlux(N, np.arange(1.0, N + 1), F[1:])).mean_abs
    assert abs(np.mean(values) - exact_value) < 3 * spread / np.sqrt(len(values))


def test_the_jackknife_works_with_as_few_batches_as_a_table_needs():
    """Five replicas are five batches, the fewest an ensemble rate needs: leaving one out
    must not empty the table (crosscheck with ensemble_replicas = 5 failed so), and the
    jackknife of a rate is its batch-means error."""
    N = 40
    x = np.arange(N + 1) / N
    F = 2.0 * (N * x) ** 2 * np.exp(-3.0 * x ** 2)
    batches = _correlated_batches(F, N, MIN_BATCHES, np.random.default_rng(5))
    table = batch_rates(*batches, N)
    assert len(table) > 30
    k = 20
    value, se = jackknife(batches, N, lambda tab: float(tab.set_index("N_side").F[k]))
    row = table.set_index("N_side").loc[k]
    assert value == row.F
    # the delete-one jackknife of a ratio estimator is its batch-means error to O(1/m)
    assert se == pytest.approx(row.F_err, rel=0.2)   # measured 0.95-1.14 over five seeds


def test_windows_cover_every_occupation_once_from_their_centres():
    """Every n_left in N - N//2 .. N - n_min is read from exactly one window, from at
    least ``margin`` states off any window edge inside the box, in windows of exactly
    ``width`` states."""
    from particles.rates import windows

    for N, width, margin, n_min in ((180, 15, 5, 1), (41, 7, 3, 0), (10, 11, 5, 1), (2, 3, 1, 1)):
        read = []
        for lo, hi, c_lo, c_hi in windows(N, width, margin, n_min):
            assert hi - lo + 1 == width and 0 <= lo <= c_lo <= c_hi <= hi <= N
            inner = [e for e in (lo, hi) if 0 < e < N]  # the box's own walls reflect nothing
            assert all(abs(c - e) >= margin for c in (c_lo, c_hi) for e in inner)
            read += range(c_lo, c_hi + 1)
        assert read == list(range(N - N // 2, N - n_min + 1))


@pytest.mark.parametrize("args, name", [
    ((10, 10, 5), "width"),   # no centre left: looped for ever
    ((10, 9, 5), "margin"),   # 2 margin > width
    ((10, 12, 1), "width"),   # wider than the box
    ((10, 5, 2, 6), "n_min"),
    ((1, 2, 0), "N"),
    ((10, 5.5, 2), "width"),
])
def test_impossible_window_layouts_are_refused(args, name):
    from particles.rates import windows

    with pytest.raises(ValueError, match=name):
        windows(*args)


def test_short_or_malformed_batches_are_refused_by_name():
    """Issue 24: batch_rates and the jackknife over input shorter than N + 1 raised
    IndexError; the jackknife of one batch has nothing to leave out."""
    N = 10
    rng = np.random.default_rng(0)
    a, t = rng.uniform(1.0, 2.0, (6, N + 1)), rng.uniform(1.0, 2.0, (6, N + 1))
    assert len(batch_rates(a, t, N)) == N + 1
    for args, name in (((a[:, :3], t[:, :3], N), "a"), ((a, t[:, :-1], N), "t"), ((a, -t, N), "t"),
                       ((a[0], t[0], N), "a"), ((a, t, 0), "N")):
        with pytest.raises(ValueError, match=name):
            batch_rates(*args)
    for batches, name in (((a[:1], t[:1]), "batches"), ((a[:, :3], t[:, :3]), "batches"), ((a,), "batches")):
        with pytest.raises(ValueError, match=name):
            jackknife(batches, N, lambda tab: float(tab.F.sum()))
    with pytest.raises(TypeError, match="statistic"):
        jackknife((a, t), N, 3.0)
    with pytest.raises(ValueError, match="blocks"):
        ensemble_rates([np.ones((2, 3, N + 1))], N + 1)


def test_windowed_model_refuses_occupations_beyond_N():
    """Issue 24: a rate table reaching N_side > N crashed; a compartment holds at most N."""
    N = 10
    n = np.arange(1, 16)
    table = pd.DataFrame({"N_side": n, "F": n ** 2.0, "attempts": 100})
    with pytest.raises(ValueError, match="N_side"):
        windowed_model(table, N)
    model = windowed_model(table[table.N_side <= N], N)
    assert model.log_rate(5.0) == pytest.approx(2.0 * np.log(5.0), rel=1e-12)  # the table's own F = n^2
    with pytest.raises(ValueError, match="rng"):
        resampled(table.assign(F_err=1.0), 7)
    with pytest.raises(ValueError, match="table"):
        windowed_model(table.drop(columns="attempts"), N)


def test_passage_rate_counts_every_jump_of_n_left_over_the_elapsed_time(warm_discs):
    """After a reset, the passages per unit time of a free run are its slit books' every
    crossing (both directions, the raw books rather than the table) over the simulated
    time since the reset (the clock rather than the books' occupation times)."""
    from particles.rates import passage_rate

    sim = warm_discs(30, 0.2, 1.0)
    sim.reset_averages()
    t0 = sim.t
    sim.run(t=40.0, progress=False)
    nu = passage_rate(sim.crossings())
    _, crossed = sim.slit_books()
    assert nu == pytest.approx(crossed.sum() / (sim.t - t0), rel=1e-9)
    assert crossed.sum() > 20  # the run has passages to count
    with pytest.raises(ValueError, match="crossings"):
        passage_rate(sim.crossings().drop(columns="time"))
    with pytest.raises(ValueError, match="crossings"):
        passage_rate(sim.crossings().iloc[:0])
