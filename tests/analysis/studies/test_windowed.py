"""The [windowed] stage (analysis.studies.windowed): its settings refuse a burn-in as long
as the run and a focus that is not a range; the ensemble's replicas per height and their
seeds, and one table per height, on synthetic blocks (no discs run)."""

import numpy as np
import pytest

from analysis.scene import resolve, validate
from analysis.studies.windowed import _measure_ensemble, ensemble_replicas  # registers [windowed]
from reduced import System
from tests.particles.test_rates import synthetic_blocks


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
        return [{"blocks": synthetic_blocks(np.full(self.N + 1, a[2]), self.N, 5, np.random.default_rng(a[12])),
                 "cpu_time": 1.0} for a in self.args]


@pytest.mark.parametrize("focus, expected", [([], [2, 2, 2, 2]), ([0.7, 0.8], [2, 5, 5, 2])])
def test_ensemble_focus_sets_the_replicas_per_height_and_each_table_gets_its_own(focus, expected):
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
