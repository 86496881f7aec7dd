"""The timed event loop: it runs the same events as the plain one, and its table adds
up to the engine's own counters."""

import numpy as np
import pandas as pd
import pytest

from particles import Simulation
from particles.profiling import EVENT_NAMES, EventProfile
from reduced import System

SYSTEM = System(r=0.01, e=0.9, v_b=0.149, W=0.4, S=0.04)


@pytest.fixture(scope="module")
def profiled():
    sim = Simulation(SYSTEM, 60, 0.12, rng=4, sample_dt=0.2, window=(28, 32))
    sim.run(collisions=2000, progress=False)
    plain = sim.copy(history=True)
    before = (sim.counts, sim.reflections)
    prof = sim.profile(3000)
    return sim, plain, before, prof


def test_the_timed_loop_runs_the_same_events(profiled):
    """Profiling is observation only: the profiled run and a plain run of the same
    collisions from the same state agree bit for bit."""
    sim, plain, _, _ = profiled
    plain.run(collisions=3000, progress=False)
    pd.testing.assert_frame_equal(sim.snapshot(), plain.snapshot(), check_exact=True)
    pd.testing.assert_frame_equal(sim.eps, plain.eps, check_exact=True)
    assert sim.counts == plain.counts and sim.ledger == plain.ledger


def test_counts_and_shares_add_up(profiled):
    """Each kind's events are the engine's counter increments; every pair collision
    re-predicts its partner; the shares of the parts sum to one. The run is held in a
    narrow window, so that reflections at the slit occur too."""
    sim, _, (before, refl), prof = profiled
    after = sim.counts
    after["reflections"], before["reflections"] = sim.reflections, refl
    t = prof.table
    parts = {"divider_face": ("divider_bounce", "slit_entry"),
             "slit_line": ("slit_crossing", "reflections")}
    for name in EVENT_NAMES:
        keys = parts.get(name, (name,))
        assert t.loc[name, "events"] == sum(after[k] - before[k] for k in keys), name
    assert t.loc["divider_face", "events"] > 0 and t.loc["slit_line", "events"] > 0
    assert prof.pair_collisions == after["pair"] - before["pair"] == 3000
    assert prof.repredictions == prof.pair_collisions
    assert sim.reflections > refl
    assert t["share"].sum() == pytest.approx(1.0, rel=1e-12)
    assert np.all(t["share"] >= 0)
    seen = t[t["events"] > 0]
    assert np.all(np.isfinite(seen["ns_per_event"])) and np.all(seen["ns_per_event"] > 0)
    full = t["events"][list(EVENT_NAMES)].sum() - t.loc["cell_crossing", "events"] + prof.repredictions
    assert t.loc["stale", "events"] <= prof.wasted <= full
    assert prof.wasted_share == pytest.approx(prof.wasted / full)
    assert prof.ticks_per_s > 0 and prof.wall_s > 0
    assert "wasted full predictions" in str(prof)


def test_bad_requests_are_refused():
    sim = Simulation(SYSTEM, 60, 0.12, rng=4)
    with pytest.raises(ValueError, match="collisions"):
        sim.profile(0)
    with pytest.raises(ValueError, match="N >= 2"):
        Simulation(SYSTEM, 1, 0.12, rng=4).profile(10)
    with pytest.raises(ValueError, match="timed run"):
        EventProfile.from_counters(np.zeros(40, np.int64), 1.0)
