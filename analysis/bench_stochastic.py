"""Benchmark of the stochastic reduced models: SSA events/s, Langevin path-steps/s, the
ratio to sdeint in the same run, and the within-well std of eps against CPU time.

Run ``python -m analysis.bench_stochastic [--quick]``. Throughputs are per core (one
numba thread, one replica, best of 3 runs, process CPU time) and for the whole machine
(all threads, several replicas, wall time); the sdeint rates are single runs;
first-call times (compilation, or loading numba's cache) are reported separately.
The exact values of the error tables come from ``reduced.chain.exact`` (the chain's, and the
diffusion's Fokker-Planck ones) through ``analysis.work_precision``.
"""

import time

import numba
import numpy as np

from reduced.chain import gillespie, langevin
from reduced.compartments import compartments
from reduced.compartments.gillespie import simulate as simulate_k
from reduced.theory.models import SimplifiedFlux

from .cli import bench_parser
from .work_precision import error_vs_time

N, MU = 200, 6.0


def _one_thread(f):
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        return f()
    finally:
        numba.set_num_threads(old)


def throughput(quick):
    m = SimplifiedFlux(N, MU)
    out = {}
    t0 = time.perf_counter()
    gillespie.simulate(m, 1.0, 0.5, rng=0, progress=False)
    gillespie.simulate(m, 1.0, 0.5, rng=0, method="tau-leap", progress=False)
    out["ssa_first_call_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    langevin.simulate(m, 0.01, 1e-3, 1e-2, rng=0, progress=False)
    langevin.simulate(m, 0.01, 1e-3, 1e-2, rng=0, method="weak2", progress=False)
    out["langevin_first_call_s"] = time.perf_counter() - t0

    t_ssa = 2e4 if quick else 1.5e5
    rs = [_one_thread(lambda: gillespie.simulate(m, t_ssa, 10.0, rng=1, progress=False)) for _ in range(3)]
    out["ssa_events"] = int(rs[0].events.sum())
    out["ssa_per_core"] = max(r.events.sum() / r.cpu_time for r in rs)  # best of 3
    # record="histogram" at a sample every ~4 events: what reducing on the fly costs
    rs = [_one_thread(lambda: gillespie.simulate(m, t_ssa / 10, 0.01, rng=1, record="histogram", progress=False))
          for _ in range(3)]
    out["ssa_hist_per_core"] = max(r.events.sum() / r.cpu_time for r in rs)
    rs = [_one_thread(lambda: gillespie.simulate(m, t_ssa / 10, 0.01, rng=1, progress=False)) for _ in range(3)]
    out["ssa_dense_per_core"] = max(r.events.sum() / r.cpu_time for r in rs)
    k = numba.get_num_threads()
    r = gillespie.simulate(m, t_ssa / k, 10.0, n_replicas=4 * k, rng=2, progress=False)
    out["ssa_all"] = r.events.sum() / r.wall_time

    # K = 5 compartments in a row, N = 1000 (reduced.compartments.gillespie), mu = 10:
    # between the saddle-node (8.6) and the uniform state's instability (25), from the
    # uniform state (~2e5 events per time unit)
    c5 = compartments(5, SimplifiedFlux(1000, 10.0))
    simulate_k(c5, 1.0, 0.5, rng=0, progress=False)
    t_k = 100.0 if quick else 1000.0
    rs = [_one_thread(lambda: simulate_k(c5, t_k, 100.0, rng=1, progress=False)) for _ in range(3)]
    out["ssa_k5_events"] = int(rs[0].events.sum())
    out["ssa_k5_per_core"] = max(r.events.sum() / r.cpu_time for r in rs)  # best of 3

    big = SimplifiedFlux(100_000, MU)
    r = _one_thread(lambda: gillespie.simulate(big, 0.2 if quick else 1.0, 1e-4, rng=3,
                                               method="tau-leap", tau_error=0.03, progress=False))
    out["tau_leap_events_per_s"] = r.events.sum() / r.cpu_time
    out["tau_leap_events_per_leap"] = r.events.sum() / r.leaps.sum()

    t_l = 200.0 if quick else 1000.0
    for meth in ("em", "weak2"):
        rs = [_one_thread(lambda: langevin.simulate(m, t_l, 1e-4, 0.01, method=meth, rng=4, progress=False))
              for _ in range(3)]
        out[f"{meth}_per_core"] = max(r.steps / r.cpu_time for r in rs)  # best of 3
        r = langevin.simulate(m, t_l / k, 1e-4, 0.01, method=meth, n_replicas=4 * k, rng=5, progress=False)
        out[f"{meth}_all"] = r.steps * 4 * k / r.wall_time
    n_sd = 500 if quick else 3000
    for meth, ours in (("sdeint-euler", "em"), ("sdeint-sri2", "weak2")):
        r = langevin.simulate(m, n_sd * 1e-4, 1e-4, 1e-4 * 10, method=meth, rng=6, progress=False)
        out[f"{meth}_per_core"] = r.steps / r.cpu_time
        out[f"{ours}_over_{meth}"] = out[f"{ours}_per_core"] / out[f"{meth}_per_core"]
    out["sdeint-lean_per_core"] = _sdeint_lean(n_sd)
    out["em_over_sdeint-lean"] = out["em_per_core"] / out["sdeint-lean_per_core"]
    return out


def _sdeint_lean(n_steps, dt=1e-4):
    """sdeint.itoEuler with the leanest drift and noise (the paper's g in plain math,
    no model object): the fairest baseline for the ratio."""
    import math

    import sdeint

    g = lambda x: x * x * math.exp(-MU * x * x)
    f = lambda y, t: np.array([N * (g(0.5 - y[0]) - g(0.5 + y[0]))])
    G = lambda y, t: np.array([[math.sqrt(g(0.5 - y[0]) + g(0.5 + y[0]))]])
    tspan = np.linspace(0.0, n_steps * dt, n_steps + 1)
    dW = np.random.default_rng(0).normal(0.0, math.sqrt(dt), (n_steps, 1))
    c0 = time.process_time()
    sdeint.itoEuler(f, G, np.array([0.43]), tspan, dW=dW)
    return n_steps / (time.process_time() - c0)


def error_table(quick):
    """Within-well variance of eps, N = 200, mu = 6, and the mean first-passage time,
    N = 30, mu = 5: each method against the exact value of ITS model (SSA: the chain;
    Langevin: the Fokker-Planck diffusion), with the batch-means standard error apart
    from the error, and the CPU time at which the estimate would reach 1%:
    cpu * (2 SE / (1% - |bias|))^2 (``analysis.work_precision``)."""
    k = numba.get_num_threads()
    T = 4e3 if quick else 1e5
    runs = [("ssa", None, T / k)] + [("em", d, T / k) for d in (4e-3, 2e-3, 1e-3, 5e-4)] + \
           [("weak2", d, T / k) for d in (2e-2, 1e-2, 5e-3)]
    var = error_vs_time(SimplifiedFlux(N, MU), "well_std", runs, dt_sample=0.04, seed=10, n_replicas=k,
                        discard=40, n_batches=40)
    Tm = 2e4 if quick else 2e5
    runs = [("ssa", None, Tm / k)] + [("em", d, Tm / k) for d in (4e-3, 1e-3)] + \
           [("weak2", d, Tm / k) for d in (2e-2, 5e-3)]
    mf = error_vs_time(SimplifiedFlux(30, 5.0), "mfpt", runs, dt_sample=1.0, seed=11, n_replicas=k)
    return var, mf


def _print_table(df, square=False):
    print(f"{'method':8s}{'dt':>9s}{'cpu_s':>8s}{'estimate':>12s}{'error':>9s}{'samp.SE':>9s}{'cpu_s@1%':>10s}")
    for r in df.itertuples():
        est, exact, se = (r.estimate**2, r.exact_own**2, 2 * r.estimate * r.se) if square else \
            (r.estimate, r.exact_own, r.se)
        err, rse = est / exact - 1, se / exact
        room = 0.01 - abs(err)
        t1 = r.cpu_time * (2 * rse / room) ** 2 if room > 0 else np.inf
        d = "-" if not np.isfinite(r.dt) else f"{r.dt:.0e}"
        t1s = "never" if not np.isfinite(t1) else f"{t1:.3g}"
        print(f"{r.method:8s}{d:>9s}{r.cpu_time:8.2f}{est:12.4e}{err:+9.2%}{rse:9.2%}{t1s:>10s}")


def main(argv=None):
    p = bench_parser("stochastic", __doc__)
    p.add_argument("--quick", action="store_true", help="short runs (noisier numbers)")
    args = p.parse_args(argv)
    print(f"# stochastic benchmark: SimplifiedFlux N={N}, mu={MU}; numba threads = "
          f"{numba.get_num_threads()}; {time.strftime('%Y-%m-%d %H:%M:%S')}")
    o = throughput(args.quick)
    print(f"first call (compilation, or numba cache load when warm): gillespie ssa+tau-leap {o['ssa_first_call_s']:.2f} s, "
          f"langevin em+weak2 {o['langevin_first_call_s']:.2f} s (excluded below)")
    print(f"SSA events/s per core      {o['ssa_per_core']:.3g}   ({o['ssa_events']:.3g} events, CPU time)")
    print(f"SSA events/s all threads   {o['ssa_all']:.3g}   (wall time)")
    print(f"SSA events/s per core, a sample every ~4 events: record='samples' {o['ssa_dense_per_core']:.3g}, "
          f"record='histogram' {o['ssa_hist_per_core']:.3g}")
    print(f"SSA K=5 row, N=1000, mu=10: events/s per core {o['ssa_k5_per_core']:.3g}   "
          f"({o['ssa_k5_events']:.3g} events, CPU time, best of 3)")
    print(f"tau-leap N=1e5 SSA-equivalent events/s {o['tau_leap_events_per_s']:.3g}   per core, "
          f"{o['tau_leap_events_per_leap']:.0f} events/leap, tau_error 0.03")
    for meth in ("em", "weak2"):
        print(f"{meth:6s} path-steps/s per core {o[meth + '_per_core']:.3g}   all threads "
              f"{o[meth + '_all']:.3g}")
    for meth, ours in (("sdeint-euler", "em"), ("sdeint-sri2", "weak2")):
        print(f"{meth:12s} path-steps/s {o[meth + '_per_core']:.3g}   {ours} / {meth} = "
              f"{o[ours + '_over_' + meth]:.0f}x (same problem, same run)")
    print(f"sdeint-euler, lean f and G  {o['sdeint-lean_per_core']:.3g}   em / that = "
          f"{o['em_over_sdeint-lean']:.0f}x")
    var, mf = error_table(args.quick)
    s_chain, s_fp = var.exact_chain.iloc[0], var.exact_own.iloc[1]
    print(f"\nwithin-well std(eps), N={N}, mu={MU}: exact chain {s_chain:.6f}, exact Fokker-Planck {s_fp:.6f}"
          f" (paper's leading order [4N(mu-4)]^-1/2 = {(4 * N * (MU - 4)) ** -0.5:.6f})")
    print("within-well var(eps) against CPU time (error: relative, on the variance)")
    _print_table(var, square=True)
    print(f"\nmean first-passage time between the states, N=30, mu=5: exact chain {mf.exact_chain.iloc[0]:.4g}, "
          f"exact Fokker-Planck {mf.exact_own.iloc[1]:.4g}")
    _print_table(mf)
    print("error = estimate/exact - 1 (exact of the method's own model); samp.SE = "
          "batch-means standard error; cpu_s@1% = CPU time at which error + 2 SE < 1%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
