"""The disc walker of the weighted ensemble (particles.ensemble): it books the engine's
own occupation times and crossings, slit crossings alternate across every edge of
n_left (a conservation law of any path), and the ensemble's emission rates agree with
a free run's."""

import numpy as np
import pytest

from particles.ensemble import DiscWalker, weighted_ensemble

N, W, H = 20, 0.1, 0.5


def test_walker_books_the_engine_tables(template):
    sim = template.copy()
    time, up, down = DiscWalker(sim).advance(30.0)
    table = sim.crossings().set_index(["side", "N_side"])
    n = np.arange(N + 1)
    left = table.loc["left"].reindex(n, fill_value=0)
    right = table.loc["right"].reindex(n, fill_value=0)
    assert np.allclose(time, left.time.to_numpy())
    assert np.array_equal(down, left.crossings.to_numpy())
    assert np.array_equal(up, right.crossings.to_numpy()[::-1])  # right emits at N_side = N - n_left
    assert time.sum() == pytest.approx(30.0)
    # crossings of the edge n <-> n + 1 alternate in direction
    assert np.all(np.abs(up[:-1] - down[1:]) <= 1)
    assert up.sum() > 20


def test_ensemble_rates_agree_with_a_free_run(template):
    """Emission rates at the occupations a free run of 3000 time units visits often
    (>= 400 attempts, Poisson error <= 5 %) agree with the ensemble's within 12 %
    (about 2.5 SE of the two combined; three seeds gave at most 6.5 %); the weights
    stay on the simplex."""
    res = weighted_ensemble(template, tau=1.0, iterations=1000, burn=50, bin_width=2, per_bin=3, rng=5)
    assert res.success, res.message
    assert res.probability.sum() == pytest.approx(1.0)
    assert res.seed["entropy"] == 5
    free = template.copy()
    free.reset_averages()
    free.run(t=3000.0, progress=False)
    t = free.crossings()
    left = t[t.side == "left"].set_index("N_side")
    rates = res.rates().set_index("n")
    busy = [n for n in left.index if left.attempts[n] >= 400 and n in rates.index]
    assert len(busy) >= 5
    ratio = rates.F_down[busy].to_numpy() / left.F[busy].to_numpy()
    assert np.all(np.abs(ratio - 1.0) < 0.12), ratio


def test_same_seed_same_ensemble(template):
    a = weighted_ensemble(template, tau=0.5, iterations=20, burn=5, bin_width=2, per_bin=2, rng=9)
    b = weighted_ensemble(template, tau=0.5, iterations=20, burn=5, bin_width=2, per_bin=2, rng=9)
    assert np.array_equal(a.time, b.time) and a.splits == b.splits


def test_walker_refuses_a_window(template):
    sim = template.copy()
    sim.window = (8, 12)
    with pytest.raises(ValueError, match="without a window"):
        DiscWalker(sim)


@pytest.mark.parametrize("bad, match", [("not a simulation", "simulation"), (None, "simulation")])
def test_ensemble_refuses_what_is_not_a_simulation(bad, match):
    with pytest.raises(ValueError, match=match):
        weighted_ensemble(bad, iterations=2, burn=0)
