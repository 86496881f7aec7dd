"""Hostile input for every public entry point of ``particles`` (the contract of
``tests/hostile.py``): each parameter in turn gets any float, int, string, bool, None or
array while the others stay valid; the call returns a NaN-free result or raises a
ValueError/TypeError naming that parameter, within the time limit. Tiny N and short
runs keep it to a few seconds; the memory and work limits are lowered so that a value
implying an absurd run is refused at once."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from particles import CheckpointError, ParticleDynamics, Simulation, rates
from reduced import System
from tests.hostile import HOSTILE, case_meets_contract, hostile_values, meets_contract, small_limits

SYSTEM = System(r=0.01, e=0.9, v_b=0.149, W=0.2, S=0.1)
FEW = settings(HOSTILE, max_examples=25)


def _build(**changes):
    args = dict(system=SYSTEM, N=12, h=0.3, rng=1, sample_dt=0.05)
    args.update(changes)
    return Simulation(args.pop("system"), args.pop("N"), args.pop("h"), **args)


def _observed(sim):
    """What a user reads after a short stretch of events (must be NaN-free)."""
    sim.step(300)
    return dict(t=sim.t, energy=sim.energy(), snapshot=sim.snapshot(),
                eps=sim.eps if sim.K < 3 else None, occupations=sim.occupations,
                counts=sim.counts, crossings=sim.crossings(), ledger=sim.ledger,
                occupation_time=sim.occupation_time())


@pytest.fixture(scope="module")
def warm():
    sim = _build()
    sim.run(t=1.0, progress=False)
    return sim


@pytest.mark.parametrize("name", ["system", "N", "h", "mode", "rng", "tc", "v_elastic",
                                  "n_left", "T0", "static_floor", "sample_dt", "profile_dz",
                                  "profile_height", "grid_height", "cell_size", "check",
                                  "window", "K", "ring", "n_initial", "pair_rates"])
@FEW
@given(value=hostile_values())
def test_constructor(monkeypatch, name, value):
    small_limits(monkeypatch, work=2e6)
    meets_contract(lambda: _observed(_build(**{name: value})), name)


@pytest.mark.parametrize("name", ["h", "n_initial", "ring", "pair_rates", "K"])
@FEW
@given(value=hostile_values())
def test_constructor_of_three_compartments(monkeypatch, name, value):
    small_limits(monkeypatch, work=2e6)
    args = dict(K=3, N=12, h=[0.3, 0.35])
    args[name] = value
    meets_contract(lambda: _observed(_build(**args)), name)


@FEW
@given(value=hostile_values())
def test_set_h_stop_when_and_pair_tables(monkeypatch, value):
    small_limits(monkeypatch, work=2e6)
    sim = _build(K=3, h=[0.3, 0.35])
    sim.run(t=0.2, progress=False)
    meets_contract(lambda: (sim.set_h(value), sim.heights, _observed(sim)), "h")
    meets_contract(lambda: (sim.run(t=0.05, stop_when=value, progress=False), sim.t),
                   "stop_when")
    meets_contract(lambda: sim.crossings(pair=value), "pair")


@pytest.mark.parametrize("name", ["t", "collisions", "until", "n_left_range", "progress",
                                  "checkpoint", "checkpoint_every"])
@FEW
@given(value=hostile_values())
def test_run(monkeypatch, tmp_path, warm, name, value):
    small_limits(monkeypatch, work=2e6)
    monkeypatch.chdir(tmp_path)  # a string that is a valid file name is written here
    sim = warm.copy()
    args = {} if name in ("t", "collisions", "until") else dict(t=0.05)
    args[name] = value
    if name != "progress":
        args.setdefault("progress", False)

    def call():
        sim.run(**args)
        return dict(t=sim.t, energy=sim.energy(), eps=sim.eps, ledger=sim.ledger)
    meets_contract(call, name)


@FEW
@given(value=hostile_values())
def test_step_window_copy(monkeypatch, warm, value):
    small_limits(monkeypatch, work=2e6)
    sim = warm.copy()
    meets_contract(lambda: (sim.step(value), sim.energy()), "events")

    def set_window():
        sim.window = value
        return sim.window
    meets_contract(set_window, "window")
    meets_contract(lambda: sim.copy(history=value).t, "history")


@FEW
@given(value=hostile_values())
def test_perturb_velocities(monkeypatch, warm, value):
    small_limits(monkeypatch, work=2e6)
    sim = warm.copy()
    meets_contract(lambda: (sim.perturb_velocities(value, 1e-6), sim.energy()), "rng")
    gen = np.random.default_rng(0)
    meets_contract(lambda: (sim.perturb_velocities(gen, value), sim.energy(), _observed(sim)),
                   "relative")


@FEW
@given(value=hostile_values())
def test_save_and_load_paths(monkeypatch, tmp_path, warm, value):
    monkeypatch.chdir(tmp_path)
    meets_contract(lambda: warm.save(value), "path")
    if isinstance(value, str) and value and (tmp_path / value).is_file():
        assert Simulation.load(value).t == warm.t
    elif not isinstance(value, str):
        meets_contract(lambda: Simulation.load(value), "path")


@settings(HOSTILE, max_examples=40)
@given(content=st.binary(max_size=600))
def test_load_refuses_any_bytes(tmp_path_factory, content):
    p = tmp_path_factory.mktemp("junk") / "junk.npz"
    p.write_bytes(content)
    with pytest.raises(CheckpointError):
        Simulation.load(p)


@pytest.mark.parametrize("name", ["simulation", "check_dt", "decorrelation", "perturbation",
                                  "max_time"])
@FEW
@given(value=hostile_values())
def test_particle_dynamics(monkeypatch, warm, name, value):
    small_limits(monkeypatch, work=2e6)
    args = dict(simulation=warm, check_dt=0.1, decorrelation=1.0, perturbation=1e-9,
                max_time=10.0)
    args[name] = value

    def call():
        dyn = ParticleDynamics(args.pop("simulation"), args.pop("check_dt"), **args)
        trials = dyn.run_until(dyn.take([warm], [0]), -0.2, 0.2, np.random.default_rng(0))
        return trials.elapsed, trials.max_order
    meets_contract(call, name)


_N_RATES = 10
_RNG = np.random.default_rng(0)
_A, _T = _RNG.uniform(1.0, 2.0, (6, _N_RATES + 1)), _RNG.uniform(1.0, 2.0, (6, _N_RATES + 1))
_TABLE = pd.DataFrame({"N_side": np.arange(1, _N_RATES + 1), "F": np.arange(1.0, _N_RATES + 1) ** 2,
                       "F_err": 0.1, "attempts": 100})
RATES = {
    "windows": (rates.windows, dict(N=20, width=7, margin=2, n_min=1)),
    "batch_rates": (rates.batch_rates, dict(a=_A, t=_T, N=_N_RATES)),
    "jackknife": (rates.jackknife, dict(batches=(_A, _T), N=_N_RATES, statistic=lambda tab: float(tab.F.sum()))),
    "ensemble_rates": (rates.ensemble_rates, dict(blocks=[_RNG.uniform(1.0, 2.0, (4, 3, _N_RATES + 1))] * 2,
                                                  N=_N_RATES)),
    "windowed_model": (lambda **kw: rates.windowed_model(**kw).log_rates(), dict(table=_TABLE, N=_N_RATES)),
    "resampled": (rates.resampled, dict(table=_TABLE, rng=np.random.default_rng(1))),
}
RATE_PAIRS = [(entry, name) for entry, (_, kw) in RATES.items() for name in kw]


@pytest.mark.parametrize("entry, name", RATE_PAIRS, ids=[f"{e}:{n}" for e, n in RATE_PAIRS])
@FEW
@given(value=hostile_values())
def test_rates(monkeypatch, entry, name, value):
    small_limits(monkeypatch)
    case_meets_contract(RATES, entry, name, value)


@pytest.mark.parametrize("name", ["window", "centre", "target", "chunk", "t_max"])
@FEW
@given(value=hostile_values())
def test_window_chunks(monkeypatch, warm, name, value):
    small_limits(monkeypatch, work=2e6)
    args = dict(window=(0, 12), centre=(5, 7), target=1, chunk=0.05, t_max=0.1)
    args[name] = value
    meets_contract(lambda: rates.window_chunks(warm.copy(), **args), name)
