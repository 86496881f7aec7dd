"""Hostile input for the chain, Langevin, switching, estimator, recording and splitting
entry points: each parameter of each call, replaced by any hostile value
(``tests/hostile.py``), gives a NaN-free result or a ValueError/TypeError naming the
parameter, within the time limit; never another exception, a hang or a NaN."""

from hypothesis import given
import numpy as np
import pytest

from reduced import rare as splitting
from reduced.chain import gillespie, langevin
from reduced.chain.exact.asymptotics import hysteresis_threshold
from reduced.chain.exact.reference import exact_value
from reduced.chain.langevin import SDETable
from reduced.core import estimators, msm, recording, switching
from reduced.theory.models import SimplifiedFlux

from ..hostile import HOSTILE, case_meets_contract, hostile_values, meets_contract, small_limits

M = SimplifiedFlux(12, 6.0)
TABLE = SDETable.from_model(M, 64)
TABS = gillespie.chain_tables(M)
EVENTS = switching.switching_entries([0.0, 0.3, -0.3, 0.3, 0.0], [0.0, 1.0, 2.0, 3.5, 4.0], 0.2)
EPS = np.random.default_rng(0).uniform(-0.5, 0.5, (2, 100))
MSM = msm.markov_model([[0, 1, 1, 2, 1, 0, 1, 2, 2, 1, 0]], 1)


def _call(f):
    return lambda **kw: f(**kw)


CASES = {
    "gillespie.simulate": (gillespie.simulate, dict(
        model=M, t_end=2.0, dt_sample=0.5, n_replicas=2, n0=None, rng=1, method="ssa", eps_in="auto",
        tau_error=0.03, max_switches=None, record="samples", progress=False)),
    "gillespie.simulate/tau-leap": (gillespie.simulate, dict(
        model=SimplifiedFlux(2000, 6.0), t_end=0.02, dt_sample=0.002, rng=1, method="tau-leap", tau_error=0.03,
        record=recording.Histogram(n_blocks=2), progress=False)),
    "gillespie.chain_tables": (gillespie.chain_tables, dict(model=M)),
    "gillespie.leap_lengths": (gillespie.leap_lengths, dict(tabs=TABS, tau_error=0.03)),
    "langevin.simulate": (langevin.simulate, dict(
        model=M, t_end=0.2, dt=0.01, dt_sample=0.05, method="em", n_replicas=2, eps0=None, rng=1, dW=None,
        eps_in="auto", n_grid=2**10, max_switches=None, record="samples", progress=False)),
    "SDETable.from_model": (SDETable.from_model, dict(model=M, n_grid=64)),
    "SDETable.from_functions": (SDETable.from_functions, dict(
        drift=lambda e: -e, noise=lambda e: 0.1 + 0.0 * e, n_grid=64, source="OU")),
    "SDETable": (SDETable, dict(a=np.zeros(5), b=np.ones(5), source=None)),
    "SDETable.__call__": (_call(TABLE), dict(eps=0.1)),
    "SDETable.interpolation_error": (TABLE.interpolation_error, dict(n_test=101)),
    "recording.Histogram": (recording.Histogram, dict(n_blocks=4, discard=0, bins=16)),
    "switching.switching_entries": (switching.switching_entries, dict(eps=[0.0, 0.3, -0.3], t=[0.0, 1.0, 2.0],
                                                                     eps_in=0.2)),
    "switching.residences": (switching.residences, dict(x=[0.0, 0.3, -0.3, 0.4], t=[0.0, 1.0, 2.0, 2.5], lower=-0.2,
                                                        upper=0.2, bounds=(-0.5, 0.5))),
    "switching.residences_of": (switching.residences_of, dict(events=EVENTS)),
    "switching.mfpt": (switching.mfpt, dict(residences=EVENTS, state=None, probabilities=[0.5])),
    "switching.Residences.times": (switching.residences_of(EVENTS).times, dict(state=1)),
    "switching.residence_times": (switching.residence_times, dict(events=EVENTS, state=None)),
    "switching.mean_first_passage_time": (switching.mean_first_passage_time, dict(times=[1.0, 2.0, 3.0])),
    "switching.survival_function": (switching.survival_function, dict(times=[1.0, 2.0])),
    "asymptotics.hysteresis_threshold": (hysteresis_threshold, dict(model=M, fraction=0.5)),
    "switching.threshold_counts": (switching.threshold_counts, dict(N=12, eps_in=0.2)),
    "estimators.batch_means": (estimators.batch_means, dict(eps=EPS, name="second_moment", n_batches=5,
                                                            discard=0)),
    "estimators.mfpt_estimate": (estimators.mfpt_estimate, dict(switching=EVENTS)),
    "estimators.integrated_time": (estimators.integrated_time, dict(x=EPS, dt=0.5, c=5.0)),
    "estimators.jackknife_error": (estimators.jackknife_error, dict(left_out=[1.0, 2.0, 4.0])),
    "estimators.increment_ratio": (estimators.increment_ratio, dict(
        paths=[np.cumsum(np.sign(EPS[0])), np.cumsum(np.sign(EPS[1]))], dt=[0.1, 0.1], nu=[10.0, 10.0],
        lags=[1, 3], pieces=5)),
    "msm.transition_counts": (msm.transition_counts, dict(trajectories=[[0, 1, 1, 2, 1, 0]], lag=1, n_states=None)),
    "msm.markov_model": (msm.markov_model, dict(trajectories=[[0, 1, 1, 2, 1, 0, 1]], lag=1, dt=0.5, reversible=True,
                                               n_states=None)),
    "msm.reversible_transition_matrix": (msm.reversible_transition_matrix, dict(
        counts=[[3.0, 1.0], [2.0, 5.0]], tol=1e-12, max_iterations=1000)),
    "msm.milestones": (msm.milestones, dict(trajectories=[[0, 3, 5, 2]], cores=[(0, 1), (4, 5)])),
    "msm.chapman_kolmogorov": (msm.chapman_kolmogorov, dict(
        trajectories=[[0, 1, 1, 2, 1, 0, 1, 2, 2, 1, 0]], lag=1, multiples=[2], sets=[[0], [2]], dt=1.0,
        reversible=True)),
    "msm.history_mfpt": (msm.history_mfpt, dict(trajectories=[[0, 1, 2, 3, 2, 1, 0, 1, 2, 3, 3, 2, 0]], lag=1,
                                                source=(0, 0), target=(3, 3), dt=0.5)),
    "msm.MarkovModel.mfpt": (MSM.mfpt, dict(source=0, target=[2])),
    "msm.MarkovModel.implied_timescales": (MSM.implied_timescales, dict(k=1)),
    "msm.MarkovModel.increment_ratio": (MSM.increment_ratio, dict(nu=2.0, multiples=[1, 3])),
    "msm.bootstrap": (msm.bootstrap, dict(trajectories=[[0, 1], [1, 2], [2]], statistic=lambda p: float(len(p[0])),
                                          n_resamples=10, rng=1)),
    "estimators.slow_dynamics": (estimators.slow_dynamics, dict(
        paths=[np.tile([0, 1, 2, 3, 2, 1], 40), np.tile([3, 2, 1, 0, 1, 2], 40)], dt=0.5, nu=2.0, N=3, lower=0,
        upper=3, lag_times=[0.5, 1.0], probabilities=[0.5])),
    "reference.exact_value": (exact_value, dict(model=M, name="mfpt", of="chain", eps_in=0.2)),
    "splitting.splitting_mfpt": (splitting.splitting_mfpt, dict(
        dynamics=M, eps_start=None, eps_target=None, n_trials=20, n_replicas=2, p_target=0.2, n_pilot=100,
        interfaces=None, lambda0=None, cpu_budget=None, max_trajectories=None, rel_error=None,
        max_interfaces=500, rng=1, progress=False)),
    "splitting.direct_mfpt": (splitting.direct_mfpt, dict(dynamics=M, eps_start=None, eps_target=None, n_runs=10,
                                                         rng=1)),
    "splitting.ChainDynamics": (splitting.ChainDynamics, dict(model=M, max_events=10**6)),
    "splitting.LangevinDynamics": (splitting.LangevinDynamics, dict(model=M, dt=1e-3, method="em", n_grid=2**10,
                                                                   max_steps=10**6)),
}

# the tau-leap baseline exists for the parameters it exercises differently
ONLY = {"gillespie.simulate/tau-leap": ("tau_error", "record", "t_end", "dt_sample")}

PAIRS = [(entry, name) for entry, (_, kw) in CASES.items() for name in kw
         if entry not in ONLY or name in ONLY[entry]]


def test_every_baseline_meets_the_contract(monkeypatch):
    small_limits(monkeypatch)
    for entry, (f, kw) in CASES.items():
        assert meets_contract(lambda: f(**kw), "-") is not None, entry


@pytest.mark.parametrize("entry, name", PAIRS, ids=[f"{e}:{n}" for e, n in PAIRS])
@HOSTILE
@given(value=hostile_values())
def test_hostile_value(entry, name, value, monkeypatch):
    small_limits(monkeypatch)
    case_meets_contract(CASES, entry, name, value)
