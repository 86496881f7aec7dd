"""The ``variance`` scene: where the paper's std(eps) = [4N(mu-4)]^(-1/2) holds.

The paper (after eq. mu) gives the within-state std of eps as ``[4N(mu-4)]^(-1/2)``.
docs/physics.md ('Fluctuations and the variance formula'): it is the leading order near mu = 4 of the linear-noise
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
  ``1 / (N (ell'(x_l) + ell'(x_r)))`` (``reduced.chain.exact.linear_noise_variance``) departs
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

from reduced.chain import exact, gillespie, langevin
from reduced.chain.exact.critical import C_QUARTIC
from reduced.chain.exact.reference import exact_value
from reduced.core.estimators import batch_means
from reduced.theory.models import SimplifiedFlux

from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
from .common import relaxation_time


def _mu_rule(v):
    if not v["mu_max"] > v["mu_min"]:
        return f"mu_max must exceed mu_min, got mu_min = {v['mu_min']!r}, mu_max = {v['mu_max']!r}"
    return None


_ABOVE_4 = dict(lo=4.0, lo_open=True)
register_section("variance", {
    "N": Field("list", [50, 100, 200, 500, 1000, 2000, 5000, 10000], "N of the exact table",
               item=Field("int", lo=2, hi=10**8)),
    "mu_min": Field("float", 4.001, "smallest mu of the exact table", **_ABOVE_4),
    "mu_max": Field("float", 8.0, "largest mu of the exact table", **_ABOVE_4),
    "n_mu": Field("int", 48, "mu values, spaced geometrically in mu - 4", lo=2, hi=100_000),
    "sim_N": Field("list", [100, 1000, 10000], "N of the simulated points", item=Field("int", lo=2, hi=10**8)),
    "sim_mu": Field("list", [4.2, 4.5, 5.0, 6.0, 8.0], "mu of the simulated points", item=Field("float", **_ABOVE_4)),
    "n_relax": Field("float", 20000.0, "length of each simulated run, in linear relaxation times", lo=20.0),
    "n_replicas": Field("int", 2, "replicas per simulated point", lo=1, hi=1000),
    "dt_relax": positive_float(0.05, "Langevin time step, in relaxation times", hi=0.5),
    "tolerance": positive_float(0.05, "relative distance from the formula that counts as 'holds'"),
    "seed": seed_field(6),
}, "the paper's std(eps) = [4N(mu-4)]^(-1/2) against the exact chain and simulations", rules=[_mu_rule])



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
        lp = si * x * x - C_QUARTIC * x ** 4  # p(x) ~ exp(s x^2 - (8/3) x^4), x = N^(1/4) eps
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
    v = settings["variance"]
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
    v = settings["variance"]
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


@stage("variance_window", reads=("variance.tolerance",), needs=("variance_exact",))
def _variance_window(settings, deps, ctx):
    return validity_window(deps["variance_exact"]["table"], settings["variance"]["tolerance"])
