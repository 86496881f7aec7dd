"""Benchmark of the stochastic reduced models: SSA events/s, Langevin path-steps/s, the
ratio to sdeint in the same run, and the within-well std of eps against CPU time.

Run ``python -m analysis.bench_stochastic [--quick]``. Throughputs are per core (one
numba thread, one replica, best of 3 runs, process CPU time) and for the whole machine
(all threads, several replicas, wall time); the sdeint rates are single runs;
first-call times (compilation, or loading numba's cache) are reported separately.
The exact values of the error table are computed here: the chain's by detailed balance
and the diffusion's from its Fokker-Planck stationary density, both in log space.
"""

import argparse
import time

import numba
import numpy as np

from reduced import gillespie, langevin
from reduced.models import SimplifiedFlux

N, MU = 200, 6.0


def chain_well_std(model):
    """std of eps over the upper well (eps > 0) of the chain's stationary law:
    pi(n+1)/pi(n) = F(N-n)/F(n+1) (detailed balance, NOTES.md), in log space."""
    ld = model.log_rate(np.arange(model.N + 1, dtype=float))
    lp = np.concatenate([[0.0], np.cumsum(ld[::-1][:-1] - ld[1:])])
    e = np.arange(model.N + 1) / model.N - 0.5
    return _well_std(e, lp)


def fp_well_std(model, n=400_001):
    """std of eps over eps > 0 of the Fokker-Planck stationary density
    p ~ exp(int 2a/b^2) / b^2 (zero-flux, reflecting ends), trapezoid rule."""
    e = np.linspace(0.0, 0.5, n)[1:-1]
    Fl = np.exp(model.log_rate(model.N * (0.5 + e)))  # NOTES.md: the Ito SDE's a and b
    Fr = np.exp(model.log_rate(model.N * (0.5 - e)))
    a, b = (Fr - Fl) / model.N, np.sqrt(Fl + Fr) / model.N
    f = 2 * a / b**2
    phi = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(e))])
    return _well_std(e, phi - 2 * np.log(b))


def _well_std(e, logp):
    m = e > 0
    w = np.exp(logp[m] - logp[m].max())
    w /= w.sum()
    mean = (w * e[m]).sum()
    return np.sqrt((w * (e[m] - mean) ** 2).sum())


def batch_var(eps, n_batches=40):
    """Variance of eps with the batch-means standard error (batches along time, each
    pooled over replicas)."""
    b = np.array([x.var() for x in np.array_split(eps, n_batches, axis=1)])
    return b.mean(), b.std(ddof=1) / np.sqrt(n_batches)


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
    gillespie.simulate(m, 1.0, 0.5, rng=0)
    gillespie.simulate(m, 1.0, 0.5, rng=0, method="tau-leap")
    out["ssa_first_call_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    langevin.simulate(m, 0.01, 1e-3, 1e-2, rng=0)
    langevin.simulate(m, 0.01, 1e-3, 1e-2, rng=0, method="weak2")
    out["langevin_first_call_s"] = time.perf_counter() - t0

    t_ssa = 2e4 if quick else 1.5e5
    rs = [_one_thread(lambda: gillespie.simulate(m, t_ssa, 10.0, rng=1)) for _ in range(3)]
    out["ssa_events"] = int(rs[0].events.sum())
    out["ssa_per_core"] = max(r.events.sum() / r.cpu_time for r in rs)  # best of 3
    k = numba.get_num_threads()
    r = gillespie.simulate(m, t_ssa / k, 10.0, n_replicas=4 * k, rng=2)
    out["ssa_all"] = r.events.sum() / r.wall_time

    big = SimplifiedFlux(100_000, MU)
    r = _one_thread(lambda: gillespie.simulate(big, 0.2 if quick else 1.0, 1e-4, rng=3,
                                               method="tau-leap", tau_error=0.03))
    out["tau_leap_events_per_s"] = r.events.sum() / r.cpu_time
    out["tau_leap_events_per_leap"] = r.events.sum() / r.leaps.sum()

    t_l = 200.0 if quick else 1000.0
    for meth in ("em", "weak2"):
        rs = [_one_thread(lambda: langevin.simulate(m, t_l, 1e-4, 0.01, method=meth, rng=4))
              for _ in range(3)]
        out[f"{meth}_per_core"] = max(r.steps / r.cpu_time for r in rs)  # best of 3
        r = langevin.simulate(m, t_l / k, 1e-4, 0.01, method=meth, n_replicas=4 * k, rng=5)
        out[f"{meth}_all"] = r.steps * 4 * k / r.wall_time
    n_sd = 500 if quick else 3000
    for meth, ours in (("sdeint-euler", "em"), ("sdeint-sri2", "weak2")):
        r = langevin.simulate(m, n_sd * 1e-4, 1e-4, 1e-4 * 10, method=meth, rng=6)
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
    """Within-well variance of eps, N = 200, mu = 6: each method's estimate against the exact
    value of ITS model (SSA: the chain; Langevin: the Fokker-Planck density), with the
    batch-means standard error apart from the error, and the CPU time at which the
    sampling error would let the estimate reach 1%: cpu * (2 SE / (1% - |bias|))^2."""
    m = SimplifiedFlux(N, MU)
    s_chain, s_fp = chain_well_std(m), fp_well_std(m)
    T = 4e3 if quick else 1e5
    rows = []
    runs = [("ssa", None)] + [("em", d) for d in (4e-3, 2e-3, 1e-3, 5e-4)] + \
           [("weak2", d) for d in (2e-2, 1e-2, 5e-3)]
    for meth, dt in runs:
        k = numba.get_num_threads()
        if meth == "ssa":
            r = gillespie.simulate(m, T / k, 0.04, n_replicas=k, rng=10)
            exact = s_chain**2
        else:
            r = langevin.simulate(m, T / k, dt, 0.04, method=meth, n_replicas=k, rng=11)
            exact = s_fp**2
        est, se = batch_var(r.eps[:, 40:])
        err = est / exact - 1
        rse = se / exact
        room = 0.01 - abs(err)
        t1 = r.cpu_time * (2 * rse / room) ** 2 if room > 0 else np.inf
        rows.append((meth, dt, r.cpu_time, est, err, rse, t1))
    return s_chain, s_fp, rows


def main(argv=None):
    p = argparse.ArgumentParser(prog="bench_stochastic", description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="short runs (noisier numbers)")
    args = p.parse_args(argv)
    print(f"# stochastic benchmark: SimplifiedFlux N={N}, mu={MU}; numba threads = "
          f"{numba.get_num_threads()}; {time.strftime('%Y-%m-%d %H:%M:%S')}")
    o = throughput(args.quick)
    print(f"first call (compilation, or numba cache load when warm): gillespie ssa+tau-leap {o['ssa_first_call_s']:.2f} s, "
          f"langevin em+weak2 {o['langevin_first_call_s']:.2f} s (excluded below)")
    print(f"SSA events/s per core      {o['ssa_per_core']:.3g}   ({o['ssa_events']:.3g} events, CPU time)")
    print(f"SSA events/s all threads   {o['ssa_all']:.3g}   (wall time)")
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
    s_chain, s_fp, rows = error_table(args.quick)
    print(f"\nwithin-well std(eps): exact chain {s_chain:.6f}, exact Fokker-Planck {s_fp:.6f}"
          f" (paper's leading order [4N(mu-4)]^-1/2 = {(4 * N * (MU - 4)) ** -0.5:.6f})")
    print("within-well var(eps) against CPU time (error: relative, on the variance)")
    print(f"{'method':8s}{'dt':>9s}{'cpu_s':>8s}{'var':>12s}{'error':>9s}{'samp.SE':>9s}{'cpu_s@1%':>10s}")
    for meth, dt, cpu, est, err, rse, t1 in rows:
        d = "-" if dt is None else f"{dt:.0e}"
        t1s = "never" if not np.isfinite(t1) else f"{t1:.3g}"
        print(f"{meth:8s}{d:>9s}{cpu:8.2f}{est:12.4e}{err:+9.2%}{rse:9.2%}{t1s:>10s}")
    print("error = estimate/exact - 1 (exact of the method's own model); samp.SE = "
          "batch-means standard error; cpu_s@1% = CPU time at which error + 2 SE < 1%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
