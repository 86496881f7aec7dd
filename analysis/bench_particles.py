"""Benchmark of the event-driven engine (``sanddemon bench particles``).

Prints, for N = 360 in the paper's geometry (W = 1.6, h = 0.9, r = 0.01, e = 0.95,
v_b = 0.149), for N = 10^4 in a box wide enough for the same Nbar = N / W = 225, and for
K = 3 compartments of the paper's width W = 1.6 holding N = 540 (180 per compartment on
average, as in the paper's box; slits at h = 0.9): pair collisions per second
(single-threaded, so per core), all events per second, the time of the first
(compiling or cache-loading) call, and memory per particle (for K = 3 mostly the
pair-resolved rate tables, 3 (N + 1)^2 numbers per slit).
Each case starts at the constant-temperature estimate T_inf and runs a warm-up into its
steady state (the wide box takes about 40 time units to heat its upper layers, and the
slower events of that state are the ones to time), then is timed over a fixed number
of pair collisions in five equal chunks. The rates printed are the median chunk with
the slowest and fastest in brackets: on a shared virtual machine a single timing of the
same deterministic work varies by 10-20%.

``--profile`` prints instead, for each warmed-up case, where the event loop's time goes
(``Simulation.profile``): ns per event and share of the total for each event kind
(its handling and its own prediction), the partners' re-predictions, the queue and the
rest of the loop, and the share of full predictions that were wasted.

Deterministic counts: ``--save-warm DIR`` writes the three warmed-up cases as checkpoints
(``warm<N>.npz``, ``warm<N>k3.npz``),
``--replay CHECKPOINT --collisions K`` only loads one and runs K pair collisions, so that
``valgrind --tool=cachegrind --branch-sim=yes`` of two replays (K1 < K2) gives the
instructions and branch mispredictions per pair collision as the difference over
K2 - K1 (run one replay under valgrind first: numba compiles again for valgrind's CPU).
"""

import time

import numpy as np

from particles import Simulation
from reduced import System

from .cli import bench_parser, positive_int

_BOOKKEEPING_ONLY = ("tc_elastic", "cutoff_elastic", "grazing")  # not separate events


def _events(counts):
    return sum(v for k, v in counts.items() if k not in _BOOKKEEPING_ONLY)


def bench_case(N, W, *, K=2, h=0.9, collisions=1_000_000, warmup=1_000_000, seed=1, chunks=5):
    """Time one case; returns a dict of the measured rates (median over the chunks)."""
    t0 = time.perf_counter()
    sim = _case(N, W, K, h, seed)
    setup = time.perf_counter() - t0
    sim.run(collisions=warmup, progress=False)
    c0, t_sim0 = sim.counts, sim.t
    pairs, events, walls = [], [], []
    for _ in range(chunks):
        a, wall0 = sim.counts, time.perf_counter()
        sim.run(collisions=max(1, collisions // chunks), progress=False)
        walls.append(time.perf_counter() - wall0)
        b = sim.counts
        pairs.append((b["pair"] - a["pair"]) / walls[-1])
        events.append((_events(b) - _events(a)) / walls[-1])
    c1 = sim.counts
    return {"N": N, "W": W, "K": K, "setup_s": setup, "wall_s": float(np.sum(walls)),
            "pairs_per_s": float(np.median(pairs)), "pairs_per_s_min": min(pairs),
            "pairs_per_s_max": max(pairs), "events_per_s": float(np.median(events)),
            "sim_time": sim.t - t_sim0, "bytes_per_particle": sim.memory_bytes() / N,
            "cell_size": sim.info["cell_size"],
            "stale_fraction": (c1["stale"] - c0["stale"]) / (_events(c1) - _events(c0)),
            "cells_per_pair": (c1["cell_crossing"] - c0["cell_crossing"])
            / (c1["pair"] - c0["pair"])}


def compile_time():
    """Seconds for the first call into the kernels (numba compile, or cache load)."""
    t0 = time.perf_counter()
    sim = Simulation(System(), 20, 0.9, rng=0)
    sim.run(collisions=10, progress=False)
    return time.perf_counter() - t0


def _case(N, W, K, h, seed):
    """The case's simulation at its constant-temperature start."""
    system = System(r=0.01, e=0.95, v_b=0.149, g=1.0, W=W, S=0.1)
    return Simulation(system, N, h, K=K, rng=seed, T0=system.T_inf(N / W / K), sample_dt=0.1)


def warm_case(N, W, *, K=2, h=0.9, warmup=1_000_000, seed=1):
    """The warmed-up simulation that :func:`bench_case` times."""
    sim = _case(N, W, K, h, seed)
    sim.run(collisions=warmup, progress=False)
    return sim


def cases(large_N):
    """(N, W, K) of the benchmark's cases."""
    return [(360, 1.6, 2), (large_N, large_N / 225.0, 2), (540, 1.6, 3)]


def replay(path, collisions):
    """Load a checkpoint and run ``collisions`` pair collisions (for instruction counts)."""
    sim = Simulation.load(path)
    sim.run(collisions=collisions, progress=False)
    print(f"replayed {collisions} pair collisions of N = {sim.N} to t = {sim.t!r}")
    return sim


def main(argv=None):
    p = bench_parser("particles", __doc__)
    p.add_argument("--collisions", type=positive_int, default=1_000_000,
                   help="timed pair collisions per case (default 1e6)")
    p.add_argument("--warmup", type=positive_int, default=1_000_000,
                   help="pair collisions before timing (default 1e6)")
    p.add_argument("--large-N", type=positive_int, default=10_000, help="N of the wide case")
    p.add_argument("--save-warm", metavar="DIR", help="write the warmed-up cases to DIR/warm<N>.npz")
    p.add_argument("--replay", metavar="CHECKPOINT", help="load CHECKPOINT, run --collisions, print")
    p.add_argument("--profile", action="store_true",
                   help="instead of the rates, the time per event kind and phase of each "
                        "warmed-up case (the timed loop, over --collisions)")
    args = p.parse_args(argv)
    if args.replay:
        replay(args.replay, args.collisions)
        return []
    if args.save_warm:
        from pathlib import Path
        for N, W, K in cases(args.large_N):
            path = Path(args.save_warm) / f"warm{N}{'' if K == 2 else f'k{K}'}.npz"
            warm_case(N, W, K=K, warmup=args.warmup).save(path)
            print(f"wrote {path}")
        return []
    if args.profile:
        out = []
        for N, W, K in cases(args.large_N):
            prof = warm_case(N, W, K=K, warmup=args.warmup).profile(args.collisions)
            print(f"N={N} K={K} W={W:.2f}, after {args.warmup:.3g} pair collisions of warm-up:")
            print(prof)
            out.append(prof)
        return out
    print(f"first call (numba compile or cache load): {compile_time():.2f} s")
    results = []
    for N, W, K in cases(args.large_N):
        res = bench_case(N, W, K=K, collisions=args.collisions, warmup=args.warmup)
        results.append(res)
        print(f"N={N:>6} K={K} W={W:7.2f} (cell {res['cell_size']:.3f}): "
              f"{res['pairs_per_s']:.3g} pair collisions/s/core "
              f"[{res['pairs_per_s_min']:.3g}, {res['pairs_per_s_max']:.3g}], "
              f"{res['events_per_s']:.3g} events/s, "
              f"{res['cells_per_pair']:.1f} cell crossings per pair, "
              f"{res['bytes_per_particle']:.0f} B/particle, "
              f"stale {100 * res['stale_fraction']:.1f}% of events, "
              f"{args.collisions:.3g} collisions in {res['wall_s']:.1f} s wall "
              f"= {res['sim_time']:.3g} simulated time units")
    return results


if __name__ == "__main__":
    main()
