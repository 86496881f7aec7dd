"""Slow, plainly correct oracles for the hopping chain and its diffusion approximation,
for small chains (N <= 30 or so where a dense generator is built).

They share no code with ``reduced``: the generator matrix is built from the rates and
its linear systems are solved, in float64 with numpy or in 60-digit decimal arithmetic
(Gaussian elimination with partial pivoting) for rates spanning many decades; the
Fokker-Planck mean first-passage time is its textbook double integral integrated as an
ODE; the SSA is a plain Python loop.
"""

from decimal import Decimal, localcontext
import math

import numpy as np
from scipy.integrate import solve_ivp


def rates(model):
    """(down, up) rates over n = 0..N: W-(n) = F(n), W+(n) = F(N-n), plain exp of the
    model's log rates."""
    n = np.arange(model.N + 1, dtype=float)
    return np.exp(model.log_rate(n)), np.exp(model.log_rate(model.N - n))


def generator(model):
    """Dense generator Q (rows sum to 0) of the chain n -> n-1 at F(n), n -> n+1 at F(N-n)."""
    down, up = rates(model)
    N = model.N
    Q = np.zeros((N + 1, N + 1))
    for n in range(N + 1):
        if n > 0:
            Q[n, n - 1] = down[n]
        if n < N:
            Q[n, n + 1] = up[n]
        Q[n, n] = -Q[n].sum()
    return Q


def stationary(model):
    """pi with pi Q = 0 and sum(pi) = 1: one balance equation replaced by normalization."""
    Q = generator(model)
    A = Q.T.copy()
    A[-1, :] = 1.0
    rhs = np.zeros(len(Q))
    rhs[-1] = 1.0
    return np.linalg.solve(A, rhs)


def stationary_log(model):
    """log pi by detailed balance, pi(n+1)/pi(n) = up(n)/down(n+1), in log space (for
    large N where the generator is too big or its entries underflow)."""
    ld = model.log_rate(np.arange(model.N + 1, dtype=float))
    lu = ld[::-1]
    lp = np.concatenate([[0.0], np.cumsum(lu[:-1] - ld[1:])])
    lp -= lp.max()
    return lp - np.log(np.exp(lp).sum())


def mfpt(model, start, target):
    """Mean hitting time of ``target`` from ``start``: solve Q_sub tau = -1 on the other
    states (for a birth-death chain, also the time to reach the set beyond ``target``)."""
    Q = generator(model)
    keep = [k for k in range(len(Q)) if k != target]
    tau = np.linalg.solve(Q[np.ix_(keep, keep)], -np.ones(len(keep)))
    return 0.0 if start == target else tau[keep.index(start)]


def fp_mfpt(a, b2, x0, y):
    """Fokker-Planck mean first-passage time from x0 to y of dx = a dt + sqrt(b2) dW on
    [-1/2, 1/2] with reflecting walls. Upward (y > x0, reflection at -1/2) the textbook
    double integral is integrated as an ODE system with DOP853 (tight tolerances):
    psi' = 2a/b^2, M' = 2 exp(psi)/b^2, T' = exp(-psi) M; psi(-1/2) = M(-1/2) = 0, T
    counted from x0. Downward through the mirror x -> -x (drift -a(-x), noise b2(-x)).
    Plain exponentials: for small N only."""
    if y < x0:
        return fp_mfpt(lambda e: -a(-e), lambda e: b2(-e), -x0, -y)

    def rhs(z, s):
        psi, M = s[0], s[1]
        return [2 * a(z) / b2(z), 2 * np.exp(psi) / b2(z), np.exp(-psi) * M]

    opts = dict(method="DOP853", rtol=1e-12, atol=1e-14)
    first = solve_ivp(rhs, (-0.5, x0), [0.0, 0.0, 0.0], **opts)
    psi, M = first.y[0, -1], first.y[1, -1]
    second = solve_ivp(rhs, (x0, y), [psi, M, 0.0], **opts)
    return second.y[2, -1]


def _solve_decimal(A, b):
    n = len(b)
    M = [row[:] + [b[i]] for i, row in enumerate(A)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(M[r][c]))
        M[c], M[p] = M[p], M[c]
        for r in range(c + 1, n):
            f = M[r][c] / M[c][c]
            if f != 0:
                for k in range(c, n + 1):
                    M[r][k] -= f * M[c][k]
    x = [Decimal(0)] * n
    for r in range(n - 1, -1, -1):
        s = M[r][n] - sum(M[r][k] * x[k] for k in range(r + 1, n))
        x[r] = s / M[r][r]
    return x


def log_mfpt_decimal(N, mu, start, target, prec=60):
    """log of the MFPT of the simplified model F(n) = n^2 exp(-mu (n/N)^2), by a
    60-digit Gaussian elimination of the hitting-time equations."""
    with localcontext() as ctx:
        ctx.prec = prec
        F = _rates_decimal(N, mu)
        keep = [k for k in range(N + 1) if k != target]
        idx = {k: i for i, k in enumerate(keep)}
        A = [[Decimal(0)] * len(keep) for _ in keep]
        for n in keep:
            down, up = (F[n] if n > 0 else Decimal(0)), (F[N - n] if n < N else Decimal(0))
            A[idx[n]][idx[n]] = -(down + up)
            if n > 0 and n - 1 != target:
                A[idx[n]][idx[n - 1]] = down
            if n < N and n + 1 != target:
                A[idx[n]][idx[n + 1]] = up
        tau = _solve_decimal(A, [Decimal(-1)] * len(keep))
        return float(tau[idx[start]].ln())


def _rates_decimal(N, mu):
    mu_d, N_d = Decimal(repr(mu)), Decimal(N)
    return [Decimal(n) ** 2 * (-mu_d * (Decimal(n) / N_d) ** 2).exp() for n in range(N + 1)]


def stationary_decimal(N, mu, prec=60):
    """pi of the simplified model from the global balance equations pi Q = 0 (one of them
    replaced by sum(pi) = 1), by decimal Gaussian elimination; returned as floats."""
    with localcontext() as ctx:
        ctx.prec = prec
        F = _rates_decimal(N, mu)
        A = [[Decimal(0)] * (N + 1) for _ in range(N + 1)]  # A = Q^T
        for n in range(N + 1):
            down, up = (F[n] if n > 0 else Decimal(0)), (F[N - n] if n < N else Decimal(0))
            A[n][n] = -(down + up)
            if n > 0:
                A[n - 1][n] = down
            if n < N:
                A[n + 1][n] = up
        A[N] = [Decimal(1)] * (N + 1)
        pi = _solve_decimal(A, [Decimal(0)] * N + [Decimal(1)])
        return np.array([float(p) for p in pi])


def log_mfpt_first_step_decimal(N, mu, start, target, prec=60):
    """log MFPT of the simplified model by first-step analysis, in decimal arithmetic:
    the time d_k to go up from k to k+1 obeys d_k = 1/W+(k) + (W-(k)/W+(k)) d_{k-1}
    (d_0 = 1/W+(0)); downward likewise from n = N. Positive terms only, so it stays
    exact when the rates span thousands of decades (where elimination cancels)."""
    with localcontext() as ctx:
        ctx.prec = prec
        F = _rates_decimal(N, mu)
        up = [F[N - k] for k in range(N + 1)]
        down = F
        total = Decimal(0)
        if target > start:
            d = Decimal(0)
            for k in range(target):
                d = (1 + (down[k] * d if k > 0 else 0)) / up[k]
                if k >= start:
                    total += d
        elif target < start:
            d = Decimal(0)
            for k in range(N, target, -1):
                d = (1 + (up[k] * d if k < N else 0)) / down[k]
                if k <= start:
                    total += d
        return float(total.ln()) if total > 0 else -np.inf


def ssa_python(model, n0, uniforms, dt_sample, n_samples):
    """Plain SSA with one uniform per event (direction, then the same uniform rescaled
    within its branch for the holding time), consuming ``uniforms`` in order.
    Returns (samples of n at k dt_sample, event times, n after each event)."""
    down, up = rates(model)
    n, t, k, i = n0, 0.0, 0, 0
    out, times, states = [], [], []
    while True:
        u = uniforms[i]
        i += 1
        R = down[n] + up[n]
        p = up[n] / R
        if u < p:
            step, v = 1, u / p
        else:
            step, v = -1, (u - p) / (1 - p)
        t_new = t - math.log(v) / R
        while k < n_samples and k * dt_sample < t_new:
            out.append(n)
            k += 1
        if k >= n_samples:
            return np.array(out), np.array(times), np.array(states)
        t = t_new
        n += step
        times.append(t)
        states.append(n)


def residences_loop(x, t, lower, upper):
    """Residences of a sampled trajectory, one sample at a time: the state is +1 once
    x >= upper, -1 once x <= lower, kept in between; the state of the first sample is
    held without an entry; each entry starts a residence that the next entry ends, and
    the last one ends, censored, at the last sample. Returns a list of
    (start, end, state, censored)."""
    state = 1 if x[0] >= upper else (-1 if x[0] <= lower else 0)
    out = []
    for k in range(1, len(x)):
        now = 1 if x[k] >= upper else (-1 if x[k] <= lower else state)
        if now != state:
            if out:
                s, _, w, _ = out[-1]
                out[-1] = (s, t[k], w, False)
            out.append((t[k], t[-1], now, True))
            state = now
    return out
