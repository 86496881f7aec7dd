"""Switching-time estimators on hand-made trajectories and simulated ones."""

import numpy as np
import pytest
from scipy.optimize import brentq

from reduced.chain import gillespie
from reduced.chain.exact.asymptotics import hysteresis_threshold, stable_asymmetry
from reduced.core.switching import mean_first_passage_time, residence_times, survival_function, switching_times
from reduced.theory.models import SimplifiedFlux


def test_hysteresis_on_a_hand_made_trajectory():
    eps = [0.0, 0.3, 0.1, -0.1, 0.25, -0.3, -0.05, 0.31, 0.0, -0.26]
    ev = switching_times(eps, np.arange(10.0), 0.25)
    # enters +1 at t=1; the dip to -0.1 is not an exit; 0.25 re-enters nothing;
    # -0.3 enters -1 at t=5; +0.31 enters +1 at t=7; -0.26 enters -1 at t=9
    assert np.array_equal(ev.t[0], [1.0, 5.0, 7.0, 9.0])
    assert np.array_equal(ev.state[0], [1, -1, 1, -1])
    assert np.array_equal(residence_times(ev), [4.0, 2.0, 2.0])
    assert np.array_equal(residence_times(ev, state=1), [4.0, 2.0])
    assert np.array_equal(residence_times(ev, state=-1), [2.0])


def test_two_replicas_and_censoring():
    eps = np.array([[0.3, -0.3, 0.3, 0.3], [0.0, 0.0, -0.4, 0.0]])
    ev = switching_times(eps, [0.0, 0.5, 1.5, 2.0], 0.2)
    # the state held at t = 0 is not an entry (its start is unknown)
    assert np.array_equal(ev.count, [2, 1])
    assert np.array_equal(residence_times(ev), [1.0])  # replica 2: censored only


def test_mean_first_passage_time_of_exponential_times():
    x = np.random.default_rng(0).exponential(3.0, 20_000)
    est = mean_first_passage_time(x)
    assert abs(est.mfpt - 3.0) < 3 * est.stderr
    assert abs(est.stderr - 3.0 / np.sqrt(x.size)) < 0.05 * est.stderr
    t, p = survival_function(x)
    assert abs(np.interp(3.0, t, p) - np.exp(-1)) < 0.01
    t, p = survival_function([3.0, 1.0, 2.0])  # P(T > t) at the sorted times
    assert np.array_equal(t, [1.0, 2.0, 3.0]) and np.allclose(p, [2 / 3, 1 / 3, 0.0])


@pytest.mark.parametrize("mu", [4.02, 5.0, 8.0])
def test_stable_asymmetry_is_the_root_of_the_paper_bracket(mu):
    g = lambda x: x * x * np.exp(-mu * x * x)
    root = brentq(lambda e: g(0.5 - e) - g(0.5 + e), 1e-3, 0.4999)
    e = stable_asymmetry(SimplifiedFlux(100, mu))
    assert abs(e - root) < 1e-10
    if mu < 4.05:  # the paper's leading order just above the pitchfork
        assert abs(e / np.sqrt(3 * (mu - 4) / 16) - 1) < 0.01
    assert hysteresis_threshold(SimplifiedFlux(100, mu)) == pytest.approx(e / 2)


def test_no_asymmetric_state_below_the_pitchfork():
    assert stable_asymmetry(SimplifiedFlux(100, 3.5)) is None
    res = gillespie.simulate(SimplifiedFlux(50, 3.5), 5.0, 0.5, rng=1)
    assert res.switching is None and np.all(res.n[:, 0] == 25)  # the default start: N // 2


def test_on_the_fly_events_agree_with_sampled_trajectories():
    # the SSA dates entries at the jump; a trajectory sampled every 0.0005 (1/20 of the
    # mean holding time) dates them at the next sample, or later when the first visit
    # to the threshold is shorter than the sampling interval (rare): same entries and
    # states, sampled dates never early, at most 2% of them more than one interval late
    m = SimplifiedFlux(30, 4.5)
    res = gillespie.simulate(m, 400.0, 0.0005, n_replicas=2, rng=9)
    ev = switching_times(res.eps, res.t, res.switching.eps_in - 1e-12)
    late = []
    for r in range(2):
        assert ev.t[r].size == res.switching.t[r].size > 50
        assert np.array_equal(ev.state[r], res.switching.state[r])
        d = ev.t[r] - res.switching.t[r]
        assert np.all(d >= 0)
        late.append(d > 0.0005 + 1e-9)
    assert np.concatenate(late).mean() <= 0.02


def test_validation():
    with pytest.raises(ValueError, match="eps_in"):
        switching_times([0.1, 0.2], [0, 1], 0.6)
    with pytest.raises(ValueError, match="t must"):
        switching_times([0.1, 0.2], [0, 1, 2], 0.1)
    with pytest.raises(ValueError, match="at least 2"):
        mean_first_passage_time([1.0])
    with pytest.raises(ValueError, match="state"):
        residence_times(switching_times([0.1, 0.2], [0, 1], 0.1), state=0)
