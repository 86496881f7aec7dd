"""The ``critical`` scene: fluctuations at the pitchfork mu = 4 and their N -> infinity
limits.

Critical stationary law (derivation). For the simplified model the log-ratio of the
rates is, with W+(n) = F(N-n), W-(n) = F(n), F(n) = N^2 g(n/N), g(x) = x^2 e^{-mu x^2},

    u(eps) = ln W+/W- = 2 ln((1-2eps)/(1+2eps)) + 2 mu eps
           = 2 (mu - 4) eps - (32/3) eps^3 - (128/5) eps^5 - ...

Detailed balance, ``ln pi(n+1) - ln pi(n) = u(eps_n) + O(1/N)`` with d eps = 1/N, sums to
``ln pi = N int_0^eps u = N [(mu-4) eps^2 - (8/3) eps^4 + O(eps^6)] + (smooth prefactor)``.
At mu = 4 the quadratic term vanishes; in ``x = N^(1/4) eps`` the exponent is
``-(8/3) x^4 + O(N^(-1/2) x^6)`` and the prefactor is ``1 + O(eps^2) = 1 + O(N^(-1/2))``, so

    p(x) -> exp(-c x^4) / Z,   c = 8/3,   Z = 2 Gamma(1/4) / (4 c^(1/4)).

The Fokker-Planck density has the same limit (its exponent is N int 2 tanh(u/2) = N int u
+ O(N u^3), and b^2 is smooth). Moments, from ``int_0^inf x^k e^{-c x^4} dx =
Gamma((k+1)/4) / (4 c^((k+1)/4))``::

    sqrt(N) <eps^2> -> <x^2> = Gamma(3/4) / (Gamma(1/4) sqrt(c)) = sqrt(3/8) Gamma(3/4)/Gamma(1/4)
                     = 0.206975...
    <x^4> = 1 / (4 c),
    Binder U = 1 - <eps^4> / (3 <eps^2>^2) -> 1 - Gamma(1/4)^2 / (12 Gamma(3/4)^2) = 0.270520...

Both approach their limits with corrections O(N^(-1/2)) (the next order in eps^2).

Relaxation time. The chain's generator Q (Q[n, n+1] = W+(n), Q[n, n-1] = W-(n)) is
similar, through D = diag(pi)^(1/2), to the symmetric tridiagonal matrix with
off-diagonal ``sqrt(W+(n) W-(n+1))``; its eigenvalues are 0 > -lambda_1 > ..., and the
relaxation time is ``tau = 1/lambda_1`` (the slowest, odd, mode), computed exactly by
``scipy.linalg.eigh_tridiagonal``. Scaling: at mu = 4, near eps = 0, the Langevin
drift is a = (W+ - W-)/N = W u / N = -(32/3) (W/N) eps^3 and b^2 = 2 W / N^2, W = F(N/2);
with x = N^(1/4) eps and the time ``s = r_1 N^(-1/2) t`` (r_1 = F(N/2)/(N/2), the hop rate
of one disc) the Langevin equation becomes ``dx = -(16/3) x^3 ds + dB_s``, whose generator
``(1/2) d^2/dx^2 - (16/3) x^3 d/dx`` has a spectral gap lambda_s (computed here by a fine
detailed-balance discretization). Hence critical slowing down

    r_1 tau -> N^(1/2) / lambda_s,

i.e. tau grows like N^(1/2) in units of the single-disc hop time 1/r_1 (away from
mu = 4 it stays O(1): the linear rate is |a'| = r_1 (4 - mu) below, ~ 2 r_1 (mu - 4) above
the pitchfork, to leading order).
"""

import math

import numpy as np
import pandas as pd
from scipy.linalg import eigh_tridiagonal

from reduced.chain import exact, gillespie
from reduced.chain.exact.critical import BINDER_LIMIT, C_QUARTIC, X2_LIMIT, X4_LIMIT
from reduced.core.estimators import batch_means
from reduced.theory.models import SimplifiedFlux

from ..scene import Field, register_section, seed_field
from ..stages import stage
from .common import per_particle_hop_rate

register_section("critical", {
    "N": Field("list", [16, 32, 64, 128, 256, 512, 1024, 4096, 16384, 65536, 262144, 1048576], "N of the exact table",
               item=Field("int", lo=4, hi=10**8)),
    "sim_N": Field("list", [64, 256], "N of the Gillespie checks", item=Field("int", lo=4, hi=10**7)),
    "sim_relax": Field("float", 4000.0, "length of each Gillespie run, in exact relaxation times", lo=40.0),
    "n_replicas": Field("int", 2, "replicas per Gillespie check", lo=1, hi=1000),
    "seed": seed_field(8),
}, "the critical point mu = 4: moments, Binder cumulant and relaxation time against N")


def spectral_gap(model):
    """lambda_1 of the chain's generator: the smallest nonzero rate, exactly, from the
    symmetrized tridiagonal generator (log-space off-diagonals, so any N)."""
    ld, lu = model.log_rates()
    N = model.N
    off = np.exp(0.5 * (lu[:-1] + ld[1:]))  # sqrt(W+(n) W-(n+1))
    diag = -(np.exp(lu) + np.exp(ld))
    w = eigh_tridiagonal(diag, off, eigvals_only=True, select="i", select_range=(N - 1, N))
    return float(w[1] - w[0])


def quartic_gap(L=3.5, n=8000):
    """Spectral gap lambda_s of ``(1/2) d^2/dx^2 - (16/3) x^3 d/dx`` (stationary law
    exp(-(8/3) x^4)), from the symmetric detailed-balance discretization on [-L, L]:
    jump rates (1/2h^2) exp(-(V_j - V_i)/2), V = (8/3) x^4; error O(h^2) (checked by the
    caller against n/2)."""
    x = np.linspace(-L, L, n + 1)
    h = x[1] - x[0]
    V = C_QUARTIC * x ** 4
    up = 0.5 / h ** 2 * np.exp(-0.5 * (V[1:] - V[:-1]))    # i -> i+1
    down = 0.5 / h ** 2 * np.exp(-0.5 * (V[:-1] - V[1:]))  # i+1 -> i
    diag = np.zeros(n + 1)
    diag[:-1] -= up
    diag[1:] -= down
    off = np.sqrt(up * down)
    w = eigh_tridiagonal(diag, off, eigvals_only=True, select="i", select_range=(n - 1, n))
    return float(w[1] - w[0])


@stage("critical_exact", reads=("critical.N",))
def _critical_exact(settings, deps, ctx):
    v = settings["critical"]
    rows = []
    for N in v["N"]:
        m = SimplifiedFlux(N, 4.0)
        mom = exact.stationary_moments(m)
        r1 = per_particle_hop_rate(m)
        tau = 1.0 / spectral_gap(m)
        rows.append(dict(N=N, sqrtN_m2=math.sqrt(N) * mom.second, N_m4=N * mom.fourth, binder=mom.binder,
                         tau=tau, r1=r1, tau_hops=r1 * tau, tau_hops_over_sqrtN=r1 * tau / math.sqrt(N)))
    gaps = [quartic_gap(n=4000), quartic_gap(n=8000)]
    return {"table": pd.DataFrame(rows), "lambda_s": gaps[1], "lambda_s_error": abs(gaps[1] - gaps[0]) / 3.0}


@stage("critical_sim", reads=("critical.sim_N", "critical.sim_relax", "critical.n_replicas", "critical.seed"))
def _critical_sim(settings, deps, ctx):
    """Gillespie estimates of sqrt(N)<eps^2> and of N<eps^4> at mu = 4, runs of
    ``sim_relax`` exact relaxation times, batch-means errors."""
    v = settings["critical"]
    rows = []
    for k, N in enumerate(v["sim_N"]):
        m = SimplifiedFlux(N, 4.0)
        tau = 1.0 / spectral_gap(m)
        r = gillespie.simulate(m, v["sim_relax"] * tau, tau / 2, n_replicas=v["n_replicas"],
                               rng=np.random.SeedSequence([v["seed"], k]), n0=N // 2, eps_in=None)
        m2, se2 = batch_means(r.eps, "second_moment", n_batches=20, discard=20)
        mom = exact.stationary_moments(m)
        rows.append(dict(N=N, quantity="sqrtN_m2", estimate=math.sqrt(N) * m2, se=math.sqrt(N) * se2,
                         exact=math.sqrt(N) * mom.second, cpu_time=r.cpu_time))
    t = pd.DataFrame(rows)
    t["z"] = (t.estimate - t.exact) / t.se
    return t


def approach(table, column, limit):
    """Fit ``value - limit = a N^(-1/2)`` on the two largest N: a, and the measured
    exponent of the approach from the last three points."""
    g = table.sort_values("N")
    d = (g[column] - limit).to_numpy()
    N = g.N.to_numpy(dtype=float)
    a = d[-1] * math.sqrt(N[-1])
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.polyfit(np.log(N[-3:]), np.log(np.abs(d[-3:])), 1)[0]
    return a, p


@stage("critical_limits", needs=("critical_exact",))
def _critical_limits(settings, deps, ctx):
    """The N -> infinity limits beside the measured approach to them."""
    ce = deps["critical_exact"]
    t = ce["table"]
    limits = pd.DataFrame({"quantity": ["sqrtN_m2", "N_m4", "binder", "tau_hops_over_sqrtN"],
                           "limit": [X2_LIMIT, X4_LIMIT, BINDER_LIMIT, 1.0 / ce["lambda_s"]],
                           "formula": ["Gamma(3/4)/(Gamma(1/4) sqrt(8/3))", "3/32", "1 - Gamma(1/4)^2/(12 Gamma(3/4)^2)",
                                       "1/lambda_s, gap of (1/2)d2/dx2 - (16/3)x^3 d/dx"]})
    fits = [approach(t, q, lim) for q, lim in zip(limits.quantity, limits.limit)]
    limits["coefficient_of_N^-1/2"] = [f[0] for f in fits]
    limits["measured_exponent"] = [f[1] for f in fits]
    growth = np.polyfit(np.log(t.N.iloc[-3:]), np.log(t.tau_hops.iloc[-3:]), 1)[0]
    return {"limits": limits, "tau_growth_exponent": float(growth)}
