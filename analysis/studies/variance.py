"""The ``variance`` scene: where the paper's std(eps) = [4N(mu-4)]^(-1/2) holds.

The paper (after eq. mu) gives the within-state std of eps as ``[4N(mu-4)]^(-1/2)``.
NOTES.md ("Fluctuations"): it is the leading order near mu = 4 of the linear-noise
(Gaussian) approximation around the asymmetric fixed point. It fails on both sides:

- towards mu = 4 at fixed N (the critical region mu - 4 ~ N^(-1/2)), where the two
  wells merge and the Gaussian picture breaks down. In the scaling variables
  ``x = N^(1/4) eps``, ``s = sqrt(N) (mu - 4)`` the stationary law tends to
  ``p(x) ~ exp(s x^2 - (8/3) x^4)`` (from ``ln pi(n+1)/pi(n) = u(eps)``,
  ``u = 2 mu eps - 4 artanh(2 eps) = 2 (mu-4) eps - (32/3) eps^3 + ...``; see
  ``analysis.studies.critical``), so the ratio
  ``R = std * sqrt(4N(mu-4)) = 2 sqrt(s) std_x(s)`` is a function of s alone there,
  tending to 1 as s -> infinity and to 0 as s -> 0;
- away from mu = 4 at any N, where the exact linear-noise variance
  ``1 / (N (ell'(x_l) + ell'(x_r)))`` (``reduced.exact.linear_noise_variance``) departs
  from its leading order.

So at fixed N the formula holds in a window ``N^(-1/2) << mu - 4 << 1`` that opens as
N grows. The scene computes R from the exact chain (``well_moments``, halves), the
Fokker-Planck density, the linear-noise approximation, and simulations of the hopping
model (Gillespie SSA) and the Langevin equation (weak order 2 scheme) with batch-means
standard errors, and reports the computed 5% window for every N.
"""

import math

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from reduced import exact, gillespie, langevin
from reduced.estimators import batch_means, exact_value
from reduced.models import SimplifiedFlux

from ..report import save_figure
from ..scene import POS, SEED, Field, register_section
from ..stages import output, stage
from .common import list_of, relaxation_time

DEFAULTS = dict(N=[50, 100, 200, 500, 1000, 2000, 5000, 10000], mu_min=4.001, mu_max=8.0, n_mu=48,
                sim_N=[100, 1000, 10000], sim_mu=[4.2, 4.5, 5.0, 6.0, 8.0], n_relax=20000.0,
                n_replicas=2, dt_relax=0.05, tolerance=0.05, seed=6)
register_section("variance", {
    "N": Field("list"), "mu_min": Field("float", lo=4.0, lo_open=True), "mu_max": Field("float", lo=4.0, lo_open=True),
    "n_mu": Field("int", lo=2), "sim_N": Field("list"), "sim_mu": Field("list"),
    "n_relax": Field("float", lo=20.0), "n_replicas": Field("int", lo=1), "dt_relax": Field("float", **POS, hi=0.5),
    "tolerance": Field("float", **POS), "seed": SEED})

QUARTIC = 8.0 / 3.0  # p(x) ~ exp(s x^2 - QUARTIC x^4), x = N^(1/4) eps


def variance_settings(settings):
    v = DEFAULTS | settings.get("variance", {})
    v["N"] = list_of("variance", "N", v["N"], int, lo=2)
    v["sim_N"] = list_of("variance", "sim_N", v["sim_N"], int, lo=2)
    v["sim_mu"] = list_of("variance", "sim_mu", v["sim_mu"], float, lo=4.0, lo_open=True)
    if v["mu_max"] <= v["mu_min"]:
        raise ValueError("variance.mu_max must exceed variance.mu_min")
    return v


def mu_grid(v):
    """mu - 4 spaced geometrically from mu_min - 4 to mu_max - 4 (the critical region
    needs many decades)."""
    return 4.0 + np.geomspace(v["mu_min"] - 4.0, v["mu_max"] - 4.0, v["n_mu"])


def scaling_limit(s, n_x=8001):
    """N -> infinity limit of R = std * sqrt(4N(mu-4)) at fixed s = sqrt(N)(mu-4):
    ``2 sqrt(s) std_x`` under ``p(x) ~ exp(s x^2 - (8/3) x^4)`` on x > 0 (one state)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    out = np.empty(s.size)
    for i, si in enumerate(s):
        x_peak = math.sqrt(max(si, 0.0) * 3.0 / 16.0)
        sd = 1.0 / math.sqrt(4.0 * si + 1.0)  # width of the peak (1/sqrt(4s) for large s)
        x = np.linspace(max(0.0, x_peak - 15.0 * sd), x_peak + 15.0 * sd + 2.5, n_x)
        lp = si * x * x - QUARTIC * x ** 4
        w = np.exp(lp - lp.max())
        w[0] *= 0.5  # trapezoid weights; x = 0 is the edge of the half line
        w /= w.sum()
        m = w @ x
        out[i] = 2.0 * math.sqrt(si) * math.sqrt(w @ (x - m) ** 2)
    return out


def _exact_row(N, mu):
    m = SimplifiedFlux(N, mu)
    chain = exact.well_moments(m, +1, split="halves").std
    fp = exact_value(m, "well_std", of="diffusion")
    lna = math.sqrt(exact.linear_noise_variance(m))
    paper = exact.paper_std(N, mu)
    return dict(N=N, mu=mu, s=math.sqrt(N) * (mu - 4.0), std_chain=chain, std_fp=fp, std_lna=lna,
                std_paper=paper, R_chain=chain / paper, R_fp=fp / paper, R_lna=lna / paper)


@stage("variance_exact", reads=("variance.N", "variance.mu_min", "variance.mu_max", "variance.n_mu"))
def _variance_exact(settings, deps, ctx):
    v = variance_settings({"variance": {k.split(".")[1]: val for k, val in settings.items()}})
    rows = [_exact_row(N, mu) for N in v["N"] for mu in mu_grid(v)]
    table = pd.DataFrame(rows)
    s = np.geomspace(table.s.min(), table.s.max(), 200)
    return {"table": table, "limit": pd.DataFrame({"s": s, "R_limit": scaling_limit(s)})}


def _sim_point(N, mu, v, seed):
    """Gillespie and Langevin (weak2) estimates of the within-state std at (N, mu).

    The std is estimated from |eps|: the chain is symmetric, so the law of |eps| is the
    law of eps in the upper half (``well_moments(split="halves")``), and runs that
    switch states still count. Runs last ``n_relax`` linear relaxation times and are
    sampled every half relaxation time; errors are batch means over 20 blocks."""
    m = SimplifiedFlux(N, mu)
    tau, _ = relaxation_time(m)
    t_end, dts = v["n_relax"] * tau, 0.5 * tau
    chain = exact.well_moments(m, +1, split="halves").std
    fp = exact_value(m, "well_std", of="diffusion")
    ss = np.random.SeedSequence([seed, N, int(round(mu * 1e6))]).spawn(2)
    rows = []
    r = gillespie.simulate(m, t_end, dts, n_replicas=v["n_replicas"], rng=ss[0], eps_in=None)
    est, se = batch_means(np.abs(r.eps), "well_std", n_batches=20, discard=20)
    rows.append(dict(method="gillespie", N=N, mu=mu, estimate=est, se=se, exact_own=chain, cpu_time=r.cpu_time))
    dt = v["dt_relax"] * tau
    dt = dts / math.ceil(dts / dt)  # a whole number of steps per sample
    r = langevin.simulate(m, t_end, dt, dts, method="weak2", n_replicas=v["n_replicas"], rng=ss[1], eps_in=None)
    est, se = batch_means(np.abs(r.eps), "well_std", n_batches=20, discard=20)
    rows.append(dict(method="langevin-weak2", N=N, mu=mu, estimate=est, se=se, exact_own=fp, cpu_time=r.cpu_time))
    for row in rows:
        row.update(s=math.sqrt(N) * (mu - 4.0), std_chain=chain, std_fp=fp, std_paper=exact.paper_std(N, mu),
                   tau=tau, t_end=t_end, z_own=(row["estimate"] - row["exact_own"]) / row["se"])
    return rows


@stage("variance_sim", reads=("variance.sim_N", "variance.sim_mu", "variance.n_relax", "variance.n_replicas",
                              "variance.dt_relax", "variance.seed"))
def _variance_sim(settings, deps, ctx):
    v = variance_settings({"variance": {k.split(".")[1]: val for k, val in settings.items()}})
    rows = [row for N in v["sim_N"] for mu in v["sim_mu"] for row in _sim_point(N, mu, v, v["seed"])]
    return pd.DataFrame(rows)


def validity_window(table, tolerance):
    """Per N, the range of the mu grid where the formula holds: the first run of
    grid points with |R_chain - 1| <= tolerance at or after the maximum of R (coming
    out of the critical region R overshoots 1 before settling; the crossing on the way
    up is not a window), extended below the maximum only if the maximum itself is in
    the band. NaN bounds if no such point."""
    rows = []
    for N, g in table.groupby("N"):
        g = g.sort_values("mu")
        R = g.R_chain.to_numpy()
        ok = np.abs(R - 1.0) <= tolerance
        peak = int(np.argmax(R))
        row = dict(N=N, R_max=R[peak], s_at_R_max=g.s.iloc[peak], mu_lo=np.nan, mu_hi=np.nan, s_lo=np.nan,
                   s_hi=np.nan, n_points=0, fails_below=bool(not ok[0]), fails_above=bool(not ok[-1]))
        inside = np.flatnonzero(ok[peak:])
        if inside.size:
            lo = hi = peak + int(inside[0])
            while hi < ok.size - 1 and ok[hi + 1]:
                hi += 1
            if lo == peak:
                while lo > 0 and ok[lo - 1]:
                    lo -= 1
            row.update(mu_lo=g.mu.iloc[lo], mu_hi=g.mu.iloc[hi], s_lo=g.s.iloc[lo], s_hi=g.s.iloc[hi],
                       n_points=hi - lo + 1)
        rows.append(row)
    return pd.DataFrame(rows)


@output("variance", needs=("variance_exact", "variance_sim"),
        doc="within-state std of eps against the paper's [4N(mu-4)]^(-1/2): exact chain, Fokker-Planck, "
            "linear noise, Gillespie and Langevin")
def _write_variance(values, out, settings):
    v = variance_settings(settings)
    table, limit = values["variance_exact"]["table"], values["variance_exact"]["limit"]
    sim = values["variance_sim"]
    win = validity_window(table, v["tolerance"])
    table.to_csv(out / "variance_exact.csv", index=False)
    limit.to_csv(out / "variance_scaling_limit.csv", index=False)
    sim.to_csv(out / "variance_sim.csv", index=False)
    win.to_csv(out / "variance_window.csv", index=False)

    fig = Figure(figsize=(8.5, 4.2), layout="constrained")
    ax = fig.subplots()
    ax.axhspan(1 - v["tolerance"], 1 + v["tolerance"], color="0.9", label=f"within {v['tolerance']:.0%}")
    colors = {}
    for N, g in table.groupby("N"):
        (line,) = ax.plot(g.s, g.R_chain, lw=1.2, label=f"N = {N} exact chain")
        colors[N] = line.get_color()
        ax.plot(g.s, g.R_fp, ls="--", lw=0.8, color=line.get_color())
    big = table[table.N == table.N.max()]
    ax.plot(big.s, big.R_lna, ls=":", color="k", lw=1.0, label=f"linear noise, N = {table.N.max()}")
    ax.plot(limit.s, limit.R_limit, color="k", lw=1.8, alpha=0.6, label="N -> inf, quartic scaling law")
    for meth, mk in (("gillespie", "o"), ("langevin-weak2", "s")):
        g = sim[sim.method == meth]
        ax.errorbar(g.s, g.estimate / g.std_paper, yerr=g.se / g.std_paper, fmt=mk, ms=4, mfc="none",
                    color="k", lw=0.8, label=meth)
    ax.set_xscale("log")
    ax.set_xlabel("sqrt(N) (mu - 4)")
    ax.set_ylabel("std(eps) * sqrt(4 N (mu - 4))")
    ax.set_ylim(0.0, 1.6)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("dashed: Fokker-Planck; paper's formula = 1", fontsize=9)
    files = ["variance_exact.csv", "variance_scaling_limit.csv", "variance_sim.csv", "variance_window.csv"]
    files += [p.name for p in save_figure(fig, out, "variance")]

    lines = [f"Ratio R = std(eps) / [4N(mu-4)]^(-1/2) of the exact within-state std (chain, halves) over "
             f"{table.N.nunique()} values of N and {table.mu.nunique()} of mu in [{table.mu.min():.4g}, "
             f"{table.mu.max():.4g}]. The paper's formula is within {v['tolerance']:.0%} of the exact std in "
             "(computed on the grid, `variance_window.csv`):", ""]
    for r in win.itertuples():
        head = f"- N = {r.N}: R peaks at {r.R_max:.3f} (sqrt(N)(mu-4) = {r.s_at_R_max:.3g}); "
        if np.isnan(r.mu_lo):
            lines.append(head + "the formula is within the tolerance nowhere past the peak on the grid")
        else:
            lines.append(head + f"within {v['tolerance']:.0%} for {r.mu_lo:.4g} <= mu <= {r.mu_hi:.4g}, i.e. "
                         f"{r.s_lo:.3g} <= sqrt(N)(mu-4) <= {r.s_hi:.3g} ({r.n_points} grid points"
                         + (": R only crosses the band)" if r.n_points == 1 else ")"))
    last = win.iloc[-1]
    if not np.isnan(last.mu_lo):
        lines += ["", f"At the largest N = {int(last.N)} the window is {last.s_lo:.3g} <= sqrt(N)(mu-4) (below: the "
                      f"critical region mu - 4 ~ N^(-1/2), where R overshoots and then falls towards 0) and "
                      f"mu - 4 <= {last.mu_hi - 4:.3g} (above: the nonlinearity of the drift, where the exact "
                      "linear-noise variance departs from its leading order)."]
    inside = np.abs(limit.R_limit.to_numpy() - 1) <= v["tolerance"]
    stays = np.flip(np.logical_and.accumulate(np.flip(inside)))  # within from here on
    if stays.any():
        lines.append(f"In the N -> infinity scaling limit p(x) ~ exp(s x^2 - (8/3) x^4) the ratio stays within "
                     f"{v['tolerance']:.0%} for s >= {limit.s[stays].min():.3g}; below, it first overshoots "
                     f"(max R = {limit.R_limit.max():.3f} at s = {limit.s[limit.R_limit.idxmax()]:.3g}: the two "
                     "states merge and the half-distribution broadens) and then falls to 0 as s -> 0.")
    z = sim.z_own.abs()
    lines += ["", f"Simulations ({len(sim)} estimates, {sim.N.nunique()} N x {sim.mu.nunique()} mu, "
                  f"{v['n_relax']:g} relaxation times x {v['n_replicas']} replicas each): |estimate - exact of "
                  f"their own model| / SE has median {z.median():.2f} and maximum {z.max():.2f} (Gillespie against "
                  "the chain, Langevin against the Fokker-Planck density)."]
    return files, "\n".join(lines)
