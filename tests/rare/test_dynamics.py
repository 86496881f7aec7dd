"""The contract of reduced.rare.dynamics: the chain and Langevin dynamics run their trials
in chunks without changing a number, and any object with the required methods (no
subclass, plain tuples) drives the estimators to the chain adapter's numbers, the
optional methods taking the defaults of ``Dynamics``."""

import numpy as np
import pytest

from reduced import rare
from reduced.chain import exact
from reduced.core.system import count_at_least, count_at_most
from reduced.rare import dynamics as sdyn
from reduced.theory.models import SimplifiedFlux


@pytest.mark.parametrize("make", [lambda: sdyn.ChainDynamics(SimplifiedFlux(30, 6.0)),
                                  lambda: sdyn.LangevinDynamics(SimplifiedFlux(30, 6.0), 2e-3, method="weak2")])
def test_splitting_lanes_in_chunks_give_the_same_trials(make, monkeypatch):
    dyn = make()

    def batch():
        st = dyn.streams(np.random.SeedSequence(4))
        return dyn.run_until(dyn.initial(0.0, 150), -0.3, 0.3, st)  # from the saddle: both ways

    ref = batch()
    monkeypatch.setattr(sdyn, "CHUNK", 3 * sdyn.N_LANES)  # 3 events or steps per lane and call
    cut = batch()
    for a, b in zip(ref, cut):
        assert np.array_equal(a, b)
    assert np.sum(ref.code == 1) > 20 and np.sum(ref.code == 0) > 20 and ref.work > 10 * 150


class _Minimal:
    """The five required methods, delegated to ``inner`` (returning a plain tuple)."""

    def __init__(self, inner):
        self.inner = inner

    def initial(self, eps, size):
        return self.inner.initial(eps, size)

    def order(self, states):
        return self.inner.order(states)

    def take(self, states, idx):
        return self.inner.take(states, idx)

    def streams(self, seq):
        return self.inner.streams(seq)

    def run_until(self, states, lo, hi, streams):
        return tuple(self.inner.run_until(states, lo, hi, streams))


class Duck(_Minimal):
    """The required methods and the optional ones the chain adapter has."""

    def __init__(self, inner):
        super().__init__(inner)
        self.model, self.resolution = inner.model, inner.resolution

    def snap_up(self, eps):
        return self.inner.snap_up(eps)


def test_a_duck_typed_dynamics_returning_a_tuple_is_enough():
    """The splitting contract needs no subclass: a wrapper object with the five methods,
    returning plain tuples, gives the chain adapter's numbers."""
    inner = sdyn.ChainDynamics(SimplifiedFlux(30, 6.0))
    assert not isinstance(Duck(inner), sdyn.Dynamics)
    a = rare.splitting_mfpt(inner, n_trials=100, n_replicas=3, rng=5, progress=False)
    b = rare.splitting_mfpt(Duck(inner), n_trials=100, n_replicas=3, rng=5, progress=False)
    assert a.log_mfpt == b.log_mfpt and np.array_equal(a.interfaces, b.interfaces)
    assert a.dynamics == "ChainDynamics" and b.dynamics == "Duck"


def test_a_duck_typed_dynamics_may_omit_the_optional_methods():
    """Only the five required methods: the optional ones (snap_up, expected_work, ...)
    take the defaults of Dynamics. direct_mfpt then gives the chain adapter's numbers bit
    for bit (expected_work only guards the call), and splitting_mfpt on continuous
    interfaces the exact chain's mean first-passage time within 4 standard errors."""
    m = SimplifiedFlux(30, 6.0)
    inner = sdyn.ChainDynamics(m)
    A, B = -0.3, 0.3
    a = rare.direct_mfpt(inner, A, B, n_runs=50, rng=3)
    b = rare.direct_mfpt(_Minimal(inner), A, B, n_runs=50, rng=3)
    assert a.mfpt == b.mfpt and a.stderr == b.stderr
    r = rare.splitting_mfpt(_Minimal(inner), A, B, n_trials=200, n_replicas=4, rng=6, progress=False)
    exact_T = exact.mfpt(m, count_at_most(30, A), count_at_least(30, B))
    assert abs(r.mfpt - exact_T) < 4 * r.stderr, (r.mfpt, r.stderr, exact_T)
