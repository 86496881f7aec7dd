"""Slow, plainly correct oracles for the hopping model and its diffusion approximation.

They share no code with ``reduced``: the generator matrix is built and solved with
dense numpy linear algebra, the Fokker-Planck formulas are integrated by the trapezoid
rule on a fine grid, the SSA is a plain Python loop.
"""

import math

import numpy as np


def rates(model):
    """(down, up) rates over n = 0..N, plain exp of the model's log rates."""
    n = np.arange(model.N + 1, dtype=float)
    down = np.exp(model.log_rate(n))
    up = np.exp(model.log_rate(model.N - n))
    return down, up


def generator(model):
    """Dense generator Q (rows sum to zero) of the birth-death chain."""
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
    """pi with pi Q = 0, sum pi = 1, by least squares on the augmented system."""
    Q = generator(model)
    A = np.vstack([Q.T, np.ones(Q.shape[0])])
    b = np.zeros(Q.shape[0] + 1)
    b[-1] = 1.0
    pi, *_ = np.linalg.lstsq(A, b, rcond=None)
    return pi


def stationary_log(model):
    """log pi by detailed balance, pi(n+1)/pi(n) = up(n)/down(n+1), in log space (for
    large N where the generator is too big or its entries underflow)."""
    ld = model.log_rate(np.arange(model.N + 1, dtype=float))
    lu = ld[::-1]
    lp = np.concatenate([[0.0], np.cumsum(lu[:-1] - ld[1:])])
    lp -= lp.max()
    return lp - np.log(np.exp(lp).sum())


def mfpt(model, start, target_max):
    """Mean time to reach {n <= target_max} from ``start``: solve -Q_TT tau = 1 on the
    transient states T = {n > target_max}."""
    Q = generator(model)
    T = np.arange(target_max + 1, model.N + 1)
    tau = np.linalg.solve(-Q[np.ix_(T, T)], np.ones(T.size))
    return tau[start - target_max - 1]


def fp_mfpt(a, b, x_start, x_target, n=200_001):
    """Fokker-Planck mean first-passage time from x_start down to x_target < x_start,
    reflecting at 1/2, for d x = a dt + b dW:
    T = int_{x_target}^{x_start} dy 2/(b^2 p)(y) ... written with psi = exp(int 2a/b^2):
    T = int_c^x dy / psi(y) int_y^{1/2} 2 psi(z) / b(z)^2 dz."""
    z = np.linspace(x_target, 0.5, n)
    h = z[1] - z[0]
    A, B = a(z), b(z)
    phi = np.concatenate([[0.0], np.cumsum(h * 0.5 * (2 * A[1:] / B[1:] ** 2 + 2 * A[:-1] / B[:-1] ** 2))])
    phi -= phi.max()
    f = 2.0 * np.exp(phi) / B**2
    # inner(y) = int_y^{1/2} f, by the trapezoid rule from the top
    seg = 0.5 * h * (f[1:] + f[:-1])
    inner = np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])
    g = inner * np.exp(-phi)
    m = z <= x_start + 0.5 * h
    zz, gg = z[m], g[m]
    return float(np.sum(0.5 * (gg[1:] + gg[:-1]) * np.diff(zz)))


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
