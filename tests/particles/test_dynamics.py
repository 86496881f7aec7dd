"""The disc-simulation adapter of the splitting estimator (particles.dynamics):
branching needs the velocity perturbation (the engine is deterministic), the
perturbation leaves energy and positions alone, and FFS on the engine agrees with
direct first passages of the same engine."""

import math

import numpy as np
import pytest

from particles.dynamics import ParticleDynamics
from reduced import rare

N, W, H = 20, 0.1, 0.5


def _state(sim):
    snap = sim.snapshot()
    return snap[["x", "z"]].to_numpy(), snap[["vx", "vz"]].to_numpy()


def test_copies_are_deterministic_and_perturbed_copies_diverge(template):
    dyn0 = ParticleDynamics(template, 0.5, perturbation=0.0)
    a, b = dyn0.take([template], [0, 0])
    for s in (a, b):
        dyn0.perturb(s, np.random.default_rng(0))
        s.run(t=20.0, progress=False)
    assert np.array_equal(_state(a)[0], _state(b)[0])  # no randomness: identical futures

    dyn = ParticleDynamics(template, 0.5, perturbation=1e-9)
    c, d = dyn.take([template], [0, 0])
    x0, v0 = _state(c)
    rng = np.random.default_rng(1)
    dyn.perturb(c, rng)
    x1, v1 = _state(c)
    assert np.allclose(x1, x0, rtol=0, atol=1e-12)  # positions untouched
    assert np.sum(v1 ** 2) == pytest.approx(np.sum(v0 ** 2), rel=1e-12)  # kinetic energy kept
    assert 0 < np.abs(v1 - v0).max() < 1e-7
    dyn.perturb(d, rng)
    for s in (c, d):
        s.run(t=20.0, progress=False)
    assert np.abs(_state(c)[0] - _state(d)[0]).max() > 1e-3  # chaos: the kick grew


def test_ffs_on_the_engine_agrees_with_direct_first_passages(template):
    # a short passage in a monostable state (eps from -0.2 to 0.2, T ~ 18): cheap to
    # simulate directly, so the splitting machinery (interfaces, resampling, perturbed
    # branching, long basin trajectories for the flux) is checked against brute force
    A, B = -0.2, 0.2
    dyn = ParticleDynamics(template, 0.1, decorrelation=2.0)
    direct = rare.direct_mfpt(dyn, A, B, n_runs=300, rng=4)
    r = rare.splitting_mfpt(dyn, A, B, n_trials=40, n_pilot=40, n_replicas=10, rng=5, progress=False)
    # the pilot places the inner interfaces at rare-ish steps; the last stage ends at
    # B, which is given, so its probability can be anything
    assert r.interfaces.size >= 2 and np.all(r.p_cond[:-1] < 0.5)
    diff = r.mfpt - direct.mfpt
    assert abs(diff) < 3.0 * math.hypot(r.stderr, direct.stderr)
    assert r.rel_stderr < 0.3 and direct.stderr < 0.1 * direct.mfpt


def test_adapter_validation(template):
    with pytest.raises(ValueError, match="check_dt"):
        ParticleDynamics(template, 0.0)
    with pytest.raises(ValueError, match="perturbation"):
        ParticleDynamics(template, 0.1, perturbation=-1.0)
    with pytest.raises(ValueError, match="eps_start"):
        rare.splitting_mfpt(ParticleDynamics(template, 0.1), progress=False)


def test_run_until_returns_the_plain_tuple_of_the_contract(template):
    """The splitting contract (duck-typed): run_until returns (states, elapsed, code,
    max_order, work); each state ends on the crossing that decides its code."""
    dyn = ParticleDynamics(template, 0.5)
    assert not isinstance(dyn, rare.Dynamics)
    n0 = template.n_left
    lo, hi = (n0 - 2) / N - 0.5, (n0 + 2) / N - 0.5
    states, elapsed, code, max_order, work = dyn.run_until(dyn.take([template], [0, 0, 0]), lo, hi,
                                                           np.random.default_rng(2))
    assert len(states) == 3 and work > 0 and np.all(elapsed > 0)
    for s, c, m in zip(states, code, max_order):
        assert c in (0, 1)
        assert s.n_left == (n0 + 2 if c == 1 else n0 - 2)
        assert m >= s.n_left / N - 0.5 and m <= hi
