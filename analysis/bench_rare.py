"""Benchmark of the splitting estimator (``reduced.rare``): CPU time to reach a 10 %
relative error of the mean first-passage time of the chain at MFPTs of about 1e6, 1e12
and 1e20 (target: under a minute for 1e20 on one core).

Run ``python -m analysis.bench_rare [--quick] [--rel-error 0.1]``. Each case is the
simplified model at mu = 6 with the N whose exact MFPT (``reduced.chain.exact.mfpt``) is
nearest the target; forward flux sampling runs on one numba thread with
``n_trials="auto"`` and stops at the first replica count whose jackknife relative error
is below the target (a sequential stop; the table also shows the actual error against
the exact value, in units of the reported one). CPU time is process time and includes
the pilot. The brute-force column is what direct SSA would need for the same error:
1/rel_error^2 passages of T * <R> events each (<R> the mean total jump rate along a
short run) at the SSA rate measured in the same run.
"""

import math
import time

import numba
import numpy as np

from reduced import rare
from reduced.chain import exact, gillespie
from reduced.chain.exact.asymptotics import stable_asymmetry
from reduced.core.system import nearest_count
from reduced.theory.models import SimplifiedFlux

from .cli import bench_parser

MU = 6.0
TARGETS = (6, 12, 20)


def _states(m):
    nB = nearest_count(m.N, stable_asymmetry(m))
    return m.N - nB, nB


def case_for(log10_target, mu=MU):
    """The SimplifiedFlux(N, mu) whose exact MFPT is nearest 10**log10_target."""
    best = None
    for N in range(10, 600, 2):
        m = SimplifiedFlux(N, mu)
        lt = exact.log_mfpt(m, *_states(m)) / math.log(10)
        if best is None or abs(lt - log10_target) < abs(best[1] - log10_target):
            best = (m, lt)
        if lt > log10_target + 2:
            break
    return best


def ssa_rate(m):
    """(events per second on one core, mean total jump rate) from a short SSA run."""
    gillespie.simulate(m, 1e-6, 1e-6, rng=0, progress=False)
    ld, lu = m.log_rates()
    t = 2e7 / math.exp(np.logaddexp(ld, lu).max())  # ~1e7 events
    r = gillespie.simulate(m, t, t, rng=1, progress=False)
    return r.events.sum() / r.cpu_time, r.events.sum() / t


def run_case(log10_target, rel_error, seed):
    m, lt = case_for(log10_target)
    nA, nB = _states(m)
    rare.splitting_mfpt(SimplifiedFlux(20, MU), n_trials=10, n_replicas=2, rng=0, progress=False)  # warm
    r = rare.splitting_mfpt(m, rel_error=rel_error, rng=seed, progress=False)
    z = (math.exp(r.log_mfpt - lt * math.log(10)) - 1.0) / r.rel_stderr
    ev_s, rate = ssa_rate(m)
    brute = (1.0 / rel_error ** 2) * 10.0 ** lt * rate / ev_s
    return {"target": f"1e{log10_target}", "N": m.N, "log10_exact": lt, "log10_est": r.log_mfpt / math.log(10),
            "rel_se": r.rel_stderr, "z": z, "replicas": r.count, "n_trials": r.n_trials,
            "interfaces": r.interfaces.size, "events": r.work, "cpu_s": r.cpu_time,
            "events_per_s": r.work / r.cpu_time, "ssa_events_per_s": ev_s, "brute_force_cpu_s": brute}


def main(argv=None):
    ap = bench_parser("rare", __doc__)
    ap.add_argument("--quick", action="store_true", help="only 1e6 and 1e12")
    ap.add_argument("--rel-error", type=float, default=0.1, help="target relative error (default 0.1)")
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args(argv)
    if not 0.0 < args.rel_error < 1.0:
        ap.error(f"argument --rel-error: must lie in (0, 1), got {args.rel_error}")
    targets = TARGETS[:2] if args.quick else TARGETS
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    t0 = time.perf_counter()
    try:
        rows = [run_case(t, args.rel_error, args.seed) for t in targets]
    finally:
        numba.set_num_threads(old)
    print(f"splitting (FFS) on the chain, SimplifiedFlux(N, mu={MU:g}), one core, "
          f"stop at relative error {args.rel_error:g}")
    head = (f"{'MFPT':>6} {'N':>4} {'log10 T exact':>13} {'estimate':>9} {'rel SE':>7} {'z':>6} {'reps':>5} "
            f"{'trials':>6} {'ifaces':>6} {'events':>11} {'CPU s':>7} {'ev/s':>8} {'brute-force CPU s':>18}")
    print(head)
    for r in rows:
        print(f"{r['target']:>6} {r['N']:>4} {r['log10_exact']:>13.3f} {r['log10_est']:>9.3f} {r['rel_se']:>7.3f} "
              f"{r['z']:>6.2f} {r['replicas']:>5} {r['n_trials']:>6} {r['interfaces']:>6} {r['events']:>11.3e} "
              f"{r['cpu_s']:>7.2f} {r['events_per_s']:>8.2e} {r['brute_force_cpu_s']:>18.2e}")
    print(f"(wall time {time.perf_counter() - t0:.1f} s; SSA alone runs {rows[-1]['ssa_events_per_s']:.2e} events/s "
          f"here; z = (T/T_exact - 1) / rel SE)")
    return rows


if __name__ == "__main__":
    main()
