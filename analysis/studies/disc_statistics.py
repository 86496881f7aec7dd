"""Estimators on disc runs: moments of eps with their errors, the integrated
autocorrelation time (``reduced.core.estimators.integrated_time``), the measured slit flux,
the chain fed by it, the variance of the increments of n_left against the slit passages
(the Markov assumption at short lags), and the finite-N critical height from the Binder
cumulant.

**Critical heights at finite N.** The theories' h_c is where the symmetric state loses
stability. For finite N we use the height at which the Binder cumulant
``U = 1 - <eps^4> / (3 <eps^2>^2)`` of eps crosses ``U* = 1 - Gamma(1/4)^2 / (12
Gamma(3/4)^2) = 0.2705``, its value for the critical law ``p ~ exp(-c x^4)`` of the
simplified model at mu = 4 (any c; docs/physics.md, 'The critical point'): U rises from
about 0 (one Gaussian peak) to about 2/3 (two sharp peaks). It needs no switching: runs
that stay in one state give the same moments of eps^2 and eps^4.
"""

import math

import numpy as np

from particles.rates import passage_rate
from reduced.chain import exact
from reduced.chain.exact.critical import BINDER_LIMIT
from reduced.core.estimators import batch_means, increment_ratio, integrated_time, jackknife_error
from reduced.theory.flux import flux_table
from reduced.theory.models import TabulatedFlux


def eps_statistics(runs):
    """Pooled statistics of eps after the warm-up. The errors of the means <|eps|> and
    <eps^2> are 2 tau Var / (total time) with the integrated autocorrelation time of
    |eps| and eps^2 (Sokal's window, :func:`reduced.core.estimators.integrated_time`: not
    biased low where batch means of blocks a few tau long are, and less noisy); those of
    the nonlinear statistics are batch means (the within-state std) and a jackknife over
    the same blocks (the Binder cumulant)."""
    eps = np.array([r["eps"][r["t"] >= r["t_warmup"]] for r in runs])
    n_b = max(4, min(20, eps.shape[1] // 10))
    dt = float(np.median(np.diff(runs[0]["t"])))
    a = np.abs(eps)
    tau_abs = integrated_time(a, dt=dt)
    mean_abs, se_abs = float(a.mean()), _mean_se(a, tau_abs.tau, dt)
    m2 = float(np.mean(eps**2))
    se2 = _mean_se(eps**2, integrated_time(eps**2, dt=dt).tau, dt)
    binder = 1.0 - np.mean(eps**4) / (3.0 * m2 * m2)
    binder_se = _binder_jackknife(np.array_split(eps, n_b, axis=1))
    folded = mean_abs > 3.0 * a.std()  # two separated states: fold them onto one
    within = batch_means(eps, "well_std" if folded else "std", n_batches=n_b)
    tau = tau_abs if folded else integrated_time(eps, dt=dt)
    return dict(mean_abs=mean_abs, mean_abs_se=se_abs, second=m2, second_se=se2, binder=binder,
                binder_se=binder_se, std_within=within[0],
                std_within_se=within[1], folded=bool(folded), samples=int(eps.size),
                tau_int=tau.tau, tau_int_rel_se=tau.rel_se, tau_int_converged=tau.converged,
                cpu_time=float(sum(r["cpu_time"] for r in runs)),
                pair_collisions=int(sum(r["counts"]["pair"] for r in runs)))


def _mean_se(x, tau, dt):
    """Standard error of the mean of samples x (replicas, samples) at spacing dt whose
    integrated autocorrelation time is tau."""
    return float(math.sqrt(2.0 * tau * x.var() / (x.size * dt)))


def _binder_jackknife(blocks):
    """Standard error of the pooled Binder cumulant by a delete-one jackknife over
    consecutive blocks of time (a block's own cumulant, from a few correlation times
    of data, is biased, so the spread of the blocks' cumulants is not the error of the
    pooled one)."""
    size = np.array([b.size for b in blocks], float)
    m2 = np.array([np.sum(b**2) for b in blocks])
    m4 = np.array([np.sum(b**4) for b in blocks])
    rest = size.sum() - size
    return float(jackknife_error(1.0 - ((m4.sum() - m4) / rest) / (3.0 * ((m2.sum() - m2) / rest) ** 2)))


def window_chain_statistics(flux, N):
    """Stationary <|eps|> and within-state std of the hopping chain fed by a measured
    flux, restricted to the window of states whose rates were both measured (reflecting
    at its ends): detailed balance pi(n+1)/pi(n) = F(N-n)/F(n+1) needs F at n+1 and N-n."""
    F = dict(zip(flux.N_side.astype(int), flux.F))
    n_ok = [n for n in range(N) if (n + 1) in F and (N - n) in F and F[n + 1] > 0 and F[N - n] > 0]
    if len(n_ok) < 3:
        return dict(mean_abs=np.nan, std_abs=np.nan, rms=np.nan, states=0, tau_abs=np.nan, tau_eps=np.nan)
    # the longest run of consecutive states around the most visited region
    runs, cur = [], [n_ok[0]]
    for n in n_ok[1:]:
        if n == cur[-1] + 1:
            cur.append(n)
        else:
            runs.append(cur)
            cur = [n]
    runs.append(cur)
    win = max(runs, key=len)
    n = np.arange(win[0], win[-1] + 2)
    lp = np.concatenate([[0.0], np.cumsum([math.log(F[N - k]) - math.log(F[k + 1]) for k in n[:-1]])])
    p = np.exp(lp - lp.max())
    p /= p.sum()
    eps = n / N - 0.5
    a = np.abs(eps)
    mean_abs = float(p @ a)
    log_up = np.array([math.log(F[N - k]) for k in n[:-1]] + [0.0])
    tau = {obs: exact.birth_death_autocorrelation_time(lp, log_up, f) for obs, f in (("abs", a), ("eps", eps))}
    return dict(mean_abs=mean_abs, std_abs=float(np.sqrt(p @ (a - mean_abs) ** 2)),
                rms=float(np.sqrt(p @ eps**2)), states=int(n.size), tau_abs=tau["abs"], tau_eps=tau["eps"])


def disc_increment_ratio(runs, lags):
    """The discs' R(dt) (``reduced.core.estimators.increment_ratio``) of disc runs after
    their warm-up, ``dt = lag * sample_dt`` for each lag, with nu the run's slit
    crossings per unit time: (R, SE), arrays over ``lags``."""
    paths, dts, nus = [], [], []
    for r in runs:
        keep = r["t"] >= r["t_warmup"]
        paths.append(r["N"] * np.asarray(r["eps"])[keep])
        dts.append(float(np.median(np.diff(r["t"][keep]))))
        nus.append(passage_rate(r["crossings"]))
    return increment_ratio(paths, dts, nus, lags)


def hydro_models(s, N, hs):
    """Hydrodynamic flux models at each h, from ONE cached flux table over (n, h): a
    profile gives the flux at every height, so each n is solved once for all h."""
    n = np.arange(1, N + 1, dtype=float)
    grid = np.unique(np.asarray(hs, dtype=float))  # the table wants increasing heights
    tab = flux_table(s, n / s.W, grid)
    models = {float(h): TabulatedFlux(N, n, np.exp(tab.log_flux[:, j])) for j, h in enumerate(grid)}
    return [models[float(h)] for h in hs]


def binder_crossing(h, U, target=BINDER_LIMIT):
    """First h where U crosses ``target`` upwards (linear interpolation), or NaN."""
    h, U = np.asarray(h), np.asarray(U)
    k = np.nonzero((U[:-1] < target) & (U[1:] >= target))[0]
    if k.size == 0:
        return np.nan
    i = k[0]
    return float(h[i] + (target - U[i]) * (h[i + 1] - h[i]) / (U[i + 1] - U[i]))
