"""Benchmark of the predictive rates (``sanddemon bench rates``): the CPU time of a windowed
rate table of the discs (N = 180, W = 0.8, h = 0.9: every occupation, aiming at 2%
relative error, on the local processes) and of the granular theory (one profile against
one profile of the paper's theory, and one coupled table over n = 0..N).

Goals (issue 13): the windowed table under 10 minutes on 2 cores; a granular profile at
most 5 times a profile of the paper's theory. The nearly empty compartments cannot reach
2%: held with one disc a compartment has no stationary rate (the lone disc gains the
floor's power v_b g for ever; docs/physics.md, 'The disc simulation'), and with a few
discs it settles only at temperatures ~ 1/n^2, where it rarely reaches the slit.
Both methods of the windowed table run:
runs held in windows (``reflect``) and the weighted ensemble (``ensemble``). The table prints, per occupation range,
the relative error reached (batch means) and how far from a window's edge the rates come.
"""

import time

from reduced import System
from reduced.theory.granular import solve_granular_profile, time_flux_table
from reduced.theory.profile import solve_profile

from .bench_hydro import timed
from .cli import bench_parser


def granular(repeat=20):
    s = System()
    solve_profile(s, 200.0)
    solve_granular_profile(s, 200.0)  # compile or load the kernel
    rows = []
    for nbar in (50.0, 200.0, 300.0):
        paper = timed(lambda: solve_profile(s, nbar), repeat)
        gran = timed(lambda: solve_granular_profile(s, nbar), repeat)
        rows.append((nbar, paper, gran))
    table = time_flux_table(System(W=0.8), 180, 0.9)
    return rows, table


def windowed(N=180, W=0.8, h=0.9, attempts=2500, t_max=20000.0, workers=2, seed=13, **more):
    """(table, wall s, CPU s of the runs, pair collisions) of one windowed table on
    ``workers`` processes; ``more`` sets further [windowed] keys (the method)."""
    from analysis.executors import executor
    from analysis.scene import resolve
    from analysis.stages import Context
    from analysis.studies.windowed import measure_rates

    w = resolve({"windowed": {"attempts": attempts, "t_max": t_max, **more}})["windowed"]
    t0 = time.perf_counter()
    with executor(max_workers=workers) as pool:
        m = measure_rates(Context(executor=pool, progress=False), System(W=W), N, [h], w, seed)
    return m.tables[h], time.perf_counter() - t0, m.cpu_time[h], m.pair_collisions


def main(argv=None):
    ap = bench_parser("rates", __doc__)
    ap.add_argument("--quick", action="store_true", help="a small windowed table (N = 60, fewer attempts)")
    args = ap.parse_args(argv)
    rows, table_s = granular(5 if args.quick else 20)
    print("granular theory (reduced.theory.granular) against the paper's theory (reduced.theory.profile), median and best of runs:")
    for nbar, (pm, pb), (gm, gb) in rows:
        print(f"  Nbar = {nbar:5.0f}: paper {1e3 * pm:6.2f} ms (best {1e3 * pb:.2f}), granular {1e3 * gm:6.2f} ms "
              f"(best {1e3 * gb:.2f}): ratio of medians {gm / pm:.2f}")
    print(f"  coupled granular table, N = 180, W = 0.8, h = 0.9 (91 pair solves): {table_s:.2f} s")
    N, attempts = (60, 400) if args.quick else (180, 2500)
    tab, wall, cpu, pairs = windowed(N=N, W=N / 225.0, attempts=attempts)
    print(f"windowed rate table, N = {N}, W = {N / 225.0:.3g}, h = 0.9, {attempts} attempts per side and occupation "
          f"wanted: {wall:.1f} s wall on 2 processes, {cpu:.1f} s CPU, {pairs:.3g} pair collisions")
    _errors(tab, N, edges=True)
    iters = 300 if args.quick else 2000
    tab, wall, cpu, _ = windowed(N=N, W=N / 225.0, method="ensemble", ensemble_iterations=iters)
    print(f"windowed rate table by the weighted ensemble, N = {N}, h = 0.9, 2 replicas of {iters} iterations "
          f"(bins of 5, 4 walkers each): {wall:.1f} s wall on 2 processes, {cpu:.1f} s CPU")
    _errors(tab, N, edges=False)
    return 0


def _errors(tab, N, edges):
    rel = tab.F_err / tab.F
    for lo, hi in ((0, N // 10), (N // 10, N // 2), (N // 2, N - N // 10), (N - N // 10, N + 1)):
        g = tab[(tab.N_side >= lo) & (tab.N_side < hi)]
        r = rel[g.index]
        if len(g):
            print(f"  N_side {lo:4d}-{hi - 1:4d}: relative SE median {r.median():.3f}, max {r.max():.3f}; "
                  f"{int((r <= 0.02).sum())} of {len(g)} at or below 2%"
                  + (f"; rates from the edge of a window: {int((g.edge_distance == 0).sum())}" if edges else ""))


if __name__ == "__main__":
    raise SystemExit(main())
