"""Benchmark of the hydrodynamic theory: time per profile, per 200-point flux table and per
50-point bifurcation diagram (no cache). Nothing here is compiled with numba; the first
call (imports, SciPy's lazy set-up) is reported separately as warm-up."""

import statistics
import time

import numpy as np

from reduced import System
from reduced.theory.bifurcation import bifurcation_diagram
from reduced.theory.flux import flux_table
from reduced.theory.profile import solve_profile

from .cli import bench_parser


def timed(f, repeat):
    """(median, best) wall time of ``repeat`` calls of f."""
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), min(ts)


def main(argv=None):
    bench_parser("hydro", __doc__).parse_args(argv)
    s = System()
    t = time.perf_counter()
    solve_profile(s, 200.0)
    print(f"warm-up (first profile, imports):   {1e3 * (time.perf_counter() - t):8.2f} ms")
    print("profile (paper parameters, median and best of 20):")
    for nbar in (1.0, 30.0, 200.0, 1000.0):
        med, best = timed(lambda: solve_profile(s, nbar), 20)
        p = solve_profile(s, nbar)
        print(f"  Nbar = {nbar:7.1f}  lambda = {p.lam:9.3g}  {1e3 * med:7.2f} ms  (best {1e3 * best:.2f})"
              f"  mass residual {p.mass_residual:.1e}  energy residual {p.energy_residual:.1e}")
    for e, nbar in ((0.5, 1e4), (0.9999, 1.0)):
        se = System(e=e)
        med, _ = timed(lambda: solve_profile(se, nbar), 5)
        p = solve_profile(se, nbar)
        print(f"  extreme e = {e}, Nbar = {nbar:g}: {1e3 * med:7.2f} ms  lid mass {p.lid_mass:.2g}")
    nb = np.linspace(1.0, 400.0, 200)
    med, best = timed(lambda: flux_table(s, nb, np.linspace(0.0, 1.5, 16), cache=False), 3)
    print(f"flux table, 200 Nbar_side x 16 h:   {med:8.3f} s  (best {best:.3f})")
    hs = np.linspace(0.3, 1.5, 50)
    med, best = timed(lambda: bifurcation_diagram(s, 225.0, hs, cache=False), 2)
    print(f"bifurcation diagram, 50 h (full):   {med:8.3f} s  (best {best:.3f}; includes its 400-point table)")
    med, best = timed(lambda: bifurcation_diagram(s, 225.0, hs), 2)
    print(f"  same, table from the cache:       {med:8.3f} s")
    med, best = timed(lambda: bifurcation_diagram(s, 225.0, hs, theory="simplified"), 5)
    print(f"bifurcation diagram, 50 h (simplified): {1e3 * med:6.2f} ms")


if __name__ == "__main__":
    main()
