import os
import signal

import pytest

# A suite started in the background (nohup, '&' in a script, some CI runners) inherits
# SIGINT ignored, and so would every process the interruption tests start: they would
# wait for a Ctrl-C that cannot arrive. Handling it here makes the children's SIGINT
# default again (a handled signal is reset to the default across exec).
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    """Keep the disk cache of every test run private and empty at the start."""
    old = os.environ.get("SANDDEMON_CACHE")
    os.environ["SANDDEMON_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield
    if old is None:
        os.environ.pop("SANDDEMON_CACHE", None)
    else:
        os.environ["SANDDEMON_CACHE"] = old


@pytest.fixture(scope="session")
def quick_scene(tmp_path_factory):
    """``quick_scene(name)`` runs a built-in scene's quick variant into a fresh folder
    with its own cache, one worker, and returns the folder."""
    def run(name):
        from analysis.run import run_scene
        tmp = tmp_path_factory.mktemp(name)
        run_scene(name, tmp / "out", quick=True, cache=tmp / "cache", max_workers=1, progress=False)
        return tmp / "out"
    return run


@pytest.fixture(scope="session")
def warm_discs():
    """``warm_discs(N, W, h)``: a free two-compartment disc gas warmed up for 20 time
    units (seed 3, no eps samples); one run per (N, W, h), each call a fresh copy."""
    runs = {}

    def make(N, W, h):
        if (N, W, h) not in runs:
            import particles
            from reduced import System

            s = System(W=W)
            sim = particles.Simulation(s, N, h, rng=3, T0=s.T_inf(N / W / 2), sample_dt=0.0)
            sim.run(t=20.0, progress=False)
            runs[N, W, h] = sim
        return runs[N, W, h].copy()
    return make
