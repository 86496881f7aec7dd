"""Benchmark of the event-driven engine (``sanddemon bench particles``).

Prints, for N = 360 in the paper's geometry (W = 1.6, h = 0.9, r = 0.01, e = 0.95,
v_b = 0.149) and for N = 10^4 in a box wide enough for the same Nbar = N / W = 225:
pair collisions per second (single-threaded, so per core), all events per second,
the time of the first (compiling or cache-loading) call, and memory per particle.
Each case starts at the constant-temperature estimate T_inf, runs a warm-up, then is
timed over a fixed number of pair collisions.
"""

import argparse
import time

from particles import Simulation
from reduced import System

_BOOKKEEPING_ONLY = ("tc_elastic", "cutoff_elastic", "grazing")  # not separate events


def _events(counts):
    return sum(v for k, v in counts.items() if k not in _BOOKKEEPING_ONLY)


def bench_case(N, W, *, h=0.9, collisions=1_000_000, warmup=200_000, seed=1):
    """Time one case; returns a dict of the measured rates."""
    system = System(r=0.01, e=0.95, v_b=0.149, g=1.0, W=W, S=0.1)
    T0 = system.T_inf(N / W / 2)
    t0 = time.perf_counter()
    sim = Simulation(system, N, h, rng=seed, T0=T0, sample_dt=0.1)
    setup = time.perf_counter() - t0
    sim.run(collisions=warmup, progress=False)
    c0, wall0, t_sim0 = sim.counts, time.perf_counter(), sim.t
    sim.run(collisions=collisions, progress=False)
    wall = time.perf_counter() - wall0
    c1 = sim.counts
    pairs = c1["pair"] - c0["pair"]
    return {"N": N, "W": W, "setup_s": setup, "wall_s": wall,
            "pairs_per_s": pairs / wall, "events_per_s": (_events(c1) - _events(c0)) / wall,
            "sim_time": sim.t - t_sim0, "bytes_per_particle": sim.memory_bytes() / N,
            "cell_size": sim.info["cell_size"],
            "stale_fraction": (c1["stale"] - c0["stale"]) / (_events(c1) - _events(c0))}


def compile_time():
    """Seconds for the first call into the kernels (numba compile, or cache load)."""
    t0 = time.perf_counter()
    sim = Simulation(System(), 20, 0.9, rng=0)
    sim.run(collisions=10, progress=False)
    return time.perf_counter() - t0


def main(argv=None):
    p = argparse.ArgumentParser(prog="sanddemon bench particles", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--collisions", type=int, default=1_000_000,
                   help="timed pair collisions per case (default 1e6)")
    p.add_argument("--warmup", type=int, default=200_000,
                   help="pair collisions before timing (default 2e5)")
    p.add_argument("--large-N", type=int, default=10_000, help="N of the wide case")
    args = p.parse_args(argv)
    print(f"first call (numba compile or cache load): {compile_time():.2f} s")
    results = []
    for N in (360, args.large_N):
        W = N / 225.0 if N != 360 else 1.6
        res = bench_case(N, W, collisions=args.collisions, warmup=args.warmup)
        results.append(res)
        print(f"N={N:>6} W={W:7.2f} (cell {res['cell_size']:.3f}): "
              f"{res['pairs_per_s']:.3g} pair collisions/s/core, "
              f"{res['events_per_s']:.3g} events/s, "
              f"{res['bytes_per_particle']:.0f} B/particle, "
              f"stale {100 * res['stale_fraction']:.1f}% of events, "
              f"{args.collisions:.3g} collisions in {res['wall_s']:.1f} s wall "
              f"= {res['sim_time']:.3g} simulated time units")
    return results


if __name__ == "__main__":
    main()
