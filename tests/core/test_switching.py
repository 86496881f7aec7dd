"""Switching entries, residences and the mean first-passage time read off them, on
hand-made trajectories (exact values), against the loop oracle ``tests/naive.py``
(``residences_loop``) on drawn ones, and against the chain's exact MFPT (4 SE, fixed seed)."""

import math
import warnings

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from scipy.optimize import brentq

from reduced.chain import exact, gillespie
from reduced.chain.exact.asymptotics import hysteresis_threshold, stable_asymmetry
from reduced.core import switching
from reduced.core.switching import (
    SwitchingEvents,
    mean_first_passage_time,
    mfpt,
    residence_times,
    residences,
    residences_of,
    survival_function,
    switching_entries,
    threshold_counts,
)
from reduced.theory.models import SimplifiedFlux

from ..naive import residences_loop

PROPERTIES = settings(derandomize=True, database=None, deadline=None, max_examples=300)


def test_hysteresis_on_a_hand_made_trajectory():
    eps = [0.0, 0.3, 0.1, -0.1, 0.25, -0.3, -0.05, 0.31, 0.0, -0.26]
    ev = switching_entries(eps, np.arange(10.0), 0.25)
    # enters +1 at t=1; the dip to -0.1 is not an exit; 0.25 re-enters nothing;
    # -0.3 enters -1 at t=5; +0.31 enters +1 at t=7; -0.26 enters -1 at t=9
    assert np.array_equal(ev.t[0], [1.0, 5.0, 7.0, 9.0])
    assert np.array_equal(ev.state[0], [1, -1, 1, -1])
    assert np.array_equal(residence_times(ev), [4.0, 2.0, 2.0])
    assert np.array_equal(residence_times(ev, state=1), [4.0, 2.0])
    assert np.array_equal(residence_times(ev, state=-1), [2.0])


def test_two_replicas_and_censoring():
    eps = np.array([[0.3, -0.3, 0.3, 0.3], [0.0, 0.0, -0.4, 0.0]])
    ev = switching_entries(eps, [0.0, 0.5, 1.5, 2.0], 0.2)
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
    ev = switching_entries(res.eps, res.t, res.switching.eps_in - 1e-12)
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
        switching_entries([0.1, 0.2], [0, 1], 0.6)
    with pytest.raises(ValueError, match="t must"):
        switching_entries([0.1, 0.2], [0, 1, 2], 0.1)
    with pytest.raises(ValueError, match="at least 2"):
        mean_first_passage_time([1.0])
    with pytest.raises(ValueError, match="state"):
        residence_times(switching_entries([0.1, 0.2], [0, 1], 0.1), state=0)


def test_residences_on_a_hand_made_trajectory():
    x = [0.0, 0.3, 0.1, -0.1, 0.25, -0.3, -0.05, 0.31, 0.0, -0.26]
    r = residences(x, np.arange(10.0), -0.25, 0.25)
    # entries at t = 1 (+1), 5 (-1), 7 (+1), 9 (-1); the last residence is censored at t = 9
    assert np.array_equal(r.start, [1.0, 5.0, 7.0, 9.0]) and np.array_equal(r.end, [5.0, 7.0, 9.0, 9.0])
    assert np.array_equal(r.state, [1, -1, 1, -1]) and np.array_equal(r.censored, [False, False, False, True])
    assert np.array_equal(r.duration, [4.0, 2.0, 2.0, 0.0]) and np.array_equal(r.times(), [4.0, 2.0, 2.0])
    assert np.array_equal(r.times(state=-1), [2.0]) and (r.lower, r.upper, r.t_end) == (-0.25, 0.25, 9.0)
    # a state held at the first sample is not an entry: the time before the first entry is no residence
    r = residences([0.3, 0.4, -0.3, 0.0], [0.0, 1.0, 2.0, 4.0], -0.2, 0.2)
    assert np.array_equal(r.start, [2.0]) and np.array_equal(r.censored, [True]) and r.duration[0] == 2.0
    assert residences([0.0, 0.1, -0.1], [0.0, 1.0, 2.0], -0.2, 0.2).start.size == 0


def test_residences_of_counts_compare_exactly_on_the_grid():
    n = [15, 24, 20, 6, 7, 24]
    r = residences(n, [0.0, 1.0, 2.0, 3.0, 4.0, 4.5], 6, 24, bounds=(0, 30))
    assert np.array_equal(r.start, [1.0, 3.0, 4.5]) and np.array_equal(r.state, [1, -1, 1])


def _oracle_columns(x, t, lower, upper):
    rows = residences_loop(list(x), list(t), lower, upper)
    cols = [np.array([row[k] for row in rows]) for k in range(4)]
    return cols if rows else [np.empty(0)] * 4


def _assert_matches_the_oracle(r, x, t, lower, upper):
    start, end, state, censored = _oracle_columns(x, t, lower, upper)
    assert np.array_equal(r.start, start) and np.array_equal(r.end, end)
    assert np.array_equal(r.state, state) and np.array_equal(r.censored, censored)


def test_residences_agree_with_the_loop_oracle_across_chunks():
    # longer than one chunk of 2**20 samples: the state is carried across chunk boundaries
    rng = np.random.default_rng(4)
    x = np.clip(np.cumsum(rng.normal(0.0, 0.02, 2**20 + 5000)), -0.5, 0.5)
    t = np.cumsum(rng.uniform(0.5, 1.5, x.size))
    r = residences(x, t, -0.1, 0.15)
    assert r.start.size > 100
    _assert_matches_the_oracle(r, x, t, -0.1, 0.15)


@st.composite
def _trajectories(draw):
    n = draw(st.integers(1, 60))
    x = draw(st.lists(st.sampled_from([-0.5, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.5])
                      | st.floats(-0.5, 0.5), min_size=n, max_size=n))
    dt = draw(st.lists(st.floats(1e-3, 10.0), min_size=n, max_size=n))
    lower = draw(st.sampled_from([-0.5, -0.2, -0.1, 0.0]))
    upper = draw(st.sampled_from([0.05, 0.2, 0.3, 0.5]))
    return np.array(x), np.cumsum(dt), lower, upper


@PROPERTIES
@given(_trajectories())
def test_residence_properties(case):
    x, t, lower, upper = case
    r = residences(x, t, lower, upper)
    _assert_matches_the_oracle(r, x, t, lower, upper)
    if r.start.size:
        # the durations cover the time from the first entry to the last sample
        assert math.isclose(r.duration.sum(), t[-1] - r.start[0], rel_tol=1e-12, abs_tol=1e-12)
        assert np.all(r.state[1:] != r.state[:-1])  # states alternate
        assert np.array_equal(r.censored, np.arange(r.start.size) == r.start.size - 1)  # only the last
        at = x[np.searchsorted(t, r.start)]  # each entry is a sample at or past its state's threshold
        assert np.all(np.where(r.state == 1, at >= upper, at <= lower))
        assert np.all(r.end[:-1] == r.start[1:]) and r.end[-1] == t[-1]
    # the entries of switching_entries (symmetric thresholds) start the same residences
    if lower == -upper and upper < 0.5:
        ev = switching_entries(x, t, upper)
        assert np.array_equal(ev.t[0], r.start) and np.array_equal(ev.state[0], r.state)
        assert np.array_equal(residences_of(ev).duration, r.duration)


def test_residences_of_recorded_entries_and_a_full_buffer():
    ev = SwitchingEvents(0.2, (np.array([1.0, 3.0, 4.0]), np.array([2.0])), (np.array([1, -1, 1], np.int8),
                                                                                    np.array([-1], np.int8)), 10.0)
    r = residences_of(ev)
    assert np.array_equal(r.start, [1.0, 3.0, 4.0, 2.0]) and np.array_equal(r.end, [3.0, 4.0, 10.0, 10.0])
    assert np.array_equal(r.replica, [0, 0, 0, 1]) and np.array_equal(r.censored, [False, False, True, True])
    assert (r.lower, r.upper) == (-0.2, 0.2) and np.array_equal(residence_times(ev), [2.0, 1.0])
    # an overflowed buffer may have lost the entry that ended the last residence: left out
    lost = residences_of(SwitchingEvents(0.2, ev.t, ev.state, 10.0, complete=False))
    assert np.array_equal(lost.start, [1.0, 3.0]) and not lost.censored.any()
    assert np.array_equal(lost.times(), residence_times(ev))


def test_mfpt_of_exponential_residences_and_its_quantiles():
    # a trajectory whose residences are drawn: Exp(mean 3), alternating states
    d = np.random.default_rng(1).exponential(3.0, 4001)
    t = np.concatenate([[0.0], np.cumsum(d)])
    x = np.where(np.arange(t.size) % 2 == 1, 0.3, -0.3)
    x[0] = 0.0
    r = residences(x, t, -0.2, 0.2)
    assert np.allclose(r.times(), d[1:], rtol=0.0, atol=1e-9)  # differences of the cumulated times
    est = mfpt(r, probabilities=[0.5, 0.9])
    assert est.count == 4000 and est.censored == 1 and est.method == "residence times"
    assert abs(est.mfpt - 3.0) < 4 * est.stderr
    # the exponential's quantile -3 ln(1 - p), with the standard error of a sample quantile,
    # sqrt(p (1 - p) / n) / f(q), f(q) = (1 - p) / 3 the density there
    for p, q in zip(est.probabilities, est.quantiles):
        se = math.sqrt(p * (1 - p) / est.count) / ((1 - p) / 3.0)
        assert abs(q + 3.0 * math.log(1 - p)) < 4 * se
    up, down = mfpt(r, state=1), mfpt(r, state=-1)
    # residence k (k = 1..4001) lasts d[k] and is in state +1 for odd k; the last one is censored
    assert (up.count, up.censored, down.count, down.censored) == (2000, 1, 2000, 0) and up.state == 1
    assert up.mfpt == pytest.approx(d[1:4000:2].mean(), rel=1e-10)
    assert down.mfpt == pytest.approx(d[2::2].mean(), rel=1e-10)


def test_mfpt_of_a_sampled_chain_trajectory_is_the_exact_mfpt_between_the_thresholds():
    # SimplifiedFlux(30, 4.5) switches every ~4 time units; sampled every 1e-3 (a tenth of
    # the mean holding time), entries are dated late by less than that at both ends
    m = SimplifiedFlux(30, 4.5)
    run = gillespie.simulate(m, 3000.0, 1e-3, rng=3, eps_in="auto")
    n_lo, n_hi = threshold_counts(m.N, run.switching.eps_in)
    r = residences(run.n[0], run.t, n_lo, n_hi, bounds=(0, m.N))
    T = exact.mfpt(m, n_hi, n_lo)  # from n_left = n_hi to n_left <= n_lo
    assert T == pytest.approx(exact.mfpt(m, n_lo, n_hi), rel=1e-10)  # the mirror image
    for state in (None, 1, -1):
        est = mfpt(r, state)
        assert est.count > 250 and abs(est.mfpt - T) < 4 * est.stderr, (state, est.mfpt, T, est.stderr)
    # the entries the SSA recorded at every jump: the samples miss a few visits to a
    # threshold shorter than the sampling interval followed by a quick recrossing (4 of 738
    # here), which merges three residences into one
    recorded = residences_of(run.switching).times().size
    assert 0 <= recorded - r.times().size <= 0.01 * recorded
    assert mfpt(run.switching).mfpt == pytest.approx(mfpt(r).mfpt, rel=0.02)


def test_residences_validation():
    with pytest.raises(ValueError, match="lower and upper"):
        residences([0.0, 0.1], [0, 1], 0.2, -0.2)
    with pytest.raises(ValueError, match="upper"):
        residences([0.0, 0.1], [0, 1], -0.2, 0.6)
    with pytest.raises(ValueError, match="x must"):
        residences([0.0, np.nan], [0, 1], -0.2, 0.2)
    with pytest.raises(ValueError, match="x must"):
        residences([[0.0, 0.1]], [0, 1], -0.2, 0.2)
    with pytest.raises(ValueError, match="x must"):
        residences([0.0, 0.7], [0, 1], -0.2, 0.2)
    with pytest.raises(ValueError, match="t must be increasing"):
        residences([0.0, 0.1, 0.2], [0, 1, 1], -0.2, 0.2)
    with pytest.raises(ValueError, match="t must be 1-D"):
        residences([0.0, 0.1], [0, 1, 2], -0.2, 0.2)
    with pytest.raises(ValueError, match="bounds"):
        residences([0.0, 0.1], [0, 1], -0.2, 0.2, bounds=(1, 0))
    r = residences([0.0, 0.3, -0.3], [0, 1, 2], -0.2, 0.2)
    with pytest.raises(ValueError, match="at least 2 completed"):
        mfpt(r)
    with pytest.raises(ValueError, match="state"):
        mfpt(r, state=2)
    with pytest.raises(ValueError, match="probabilities"):
        mfpt(r, probabilities=[1.5])
    with pytest.raises(ValueError, match="residences"):
        mfpt([1.0, 2.0])


def test_the_former_names_warn_and_give_the_new_results():
    eps, t = [0.0, 0.3, -0.3, 0.3], [0.0, 1.0, 2.0, 3.0]
    with pytest.warns(DeprecationWarning, match="switching_times was renamed switching_entries"):
        old = switching.switching_times(eps, t, 0.2)
    new = switching_entries(eps, t, 0.2)
    assert np.array_equal(old.t[0], new.t[0]) and np.array_equal(old.state[0], new.state[0])
    with pytest.warns(DeprecationWarning, match="threshold_counts"):
        assert switching.threshold_states(30, 0.2) == threshold_counts(30, 0.2) == (9, 21)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        threshold_counts(30, 0.2)
