"""Private numba kernels: log-space convolutions and the law of the largest occupation.

Plain arrays in, no validation (``law.py`` validates and allocates).

``log_convolve(la, lb, n_out, cut, sym)`` returns ``out[n] = log sum_i exp(la[i] + lb[n-i])``.
Terms more than ``cut`` below the largest term of their sum are dropped, each then
contributes less than exp(-cut) of the sum, so with ``cut >= 40 + log(n_terms)`` the
result is the correctly summed one to double precision. To find the large terms without
visiting every pair, both sequences are cut into blocks of ``_B`` with their block
maxima: a block of i whose bound ``max la[block] + max lb[partner blocks]`` lies below
(largest term - cut) is skipped. The bound is exact, so nothing is assumed about the
shape of the sequences (they need not be log-concave; clustered laws are not).
"""

import math

import numpy as np
from numba import njit

_B = 32


@njit(cache=True)
def _block_max(a):
    nb = (a.size + _B - 1) // _B
    out = np.full(nb, -np.inf)
    for i in range(a.size):
        I = i // _B
        if a[i] > out[I]:
            out[I] = a[i]
    return out


@njit(cache=True)
def log_convolve(la, lb, n_out, cut, sym):
    """``out[n] = log sum_{i+j=n} exp(la[i] + lb[j])`` for n < n_out; ``sym`` means
    ``lb is la``, and only i <= j is visited (the pairs i < j count twice)."""
    na, nb = la.size, lb.size
    ma = _block_max(la)
    mb = _block_max(lb)
    ub = np.empty(ma.size)
    out = np.empty(n_out)
    ln2 = math.log(2.0)
    for n in range(n_out):
        lo = max(0, n - nb + 1)
        hi = min(n, na - 1)
        if sym:
            hi = min(hi, n // 2)
        if lo > hi:
            out[n] = -np.inf
            continue
        I0, I1 = lo // _B, hi // _B
        best, Ibest = -np.inf, I0
        for I in range(I0, I1 + 1):
            imin = max(lo, I * _B)
            imax = min(hi, I * _B + _B - 1)
            u = ma[I] + max(mb[(n - imax) // _B], mb[(n - imin) // _B])
            if sym:
                u += ln2
            ub[I] = u
            if u > best:
                best, Ibest = u, I
        if best == -np.inf:
            out[n] = -np.inf
            continue
        # the largest term: first in the most promising block, then in every block that
        # could still hold a term within cut of it
        m = -np.inf
        for i in range(max(lo, Ibest * _B), min(hi, Ibest * _B + _B - 1) + 1):
            m = max(m, la[i] + lb[n - i])
        thr = m - cut
        for I in range(I0, I1 + 1):
            if ub[I] > thr:
                for i in range(max(lo, I * _B), min(hi, I * _B + _B - 1) + 1):
                    m = max(m, la[i] + lb[n - i])
        if m == -np.inf:
            out[n] = -np.inf
            continue
        thr = m - cut
        s = 0.0
        for I in range(I0, I1 + 1):
            if ub[I] > thr:
                for i in range(max(lo, I * _B), min(hi, I * _B + _B - 1) + 1):
                    t = la[i] + lb[n - i]
                    if t > thr:
                        e = math.exp(t - m)
                        s += 2.0 * e if (sym and 2 * i != n) else e
        out[n] = m + math.log(s)
    return out


@njit(cache=True)
def compensated_cumsum(x):
    """Cumulative sum with Kahan compensation (error ~ 1 ulp of the running sum instead
    of ~ n ulp): ``log w(n) = -sum_{m<=n} log F(m)`` reaches 1e5 at N = 1e4."""
    out = np.empty(x.size)
    s, c = 0.0, 0.0
    for i in range(x.size):
        y = x[i] - c
        t = s + y
        c = (t - s) - y
        s = t
        out[i] = s
    return out


@njit(cache=True)
def max_law_dp(f, lw, lbinom, N, K, m0, cut, out):
    """Law of max_k N_k below N/2 by the recursion over the truncation level M.

    ``f[p, n]`` holds ``log [z^n] A_m(z)^p`` at level m = m0 on entry, with
    ``A_m(z) = sum_{n<=m} w(n) z^n``; p = 0..K-1. For M = m0+1 .. N//2 it writes into
    ``out[M]`` the unnormalized ``log P(max = M) = log sum_{r>=1} C(K,r) w(M)^r
    [z^(N-rM)] A_{M-1}^(K-r)`` (r compartments at the maximum M, the rest below it) and
    raises the level by one: ``A_M^p = sum_r C(p,r) (w(M) z^M)^r A_{M-1}^(p-r)``, in place
    from high p to low so that lower powers still hold level M-1. Entries f[p, n] are
    kept only for n <= N - (K-p)(M+1), the largest any later step reads.
    """
    tr = np.empty(K + 1)
    for M in range(m0 + 1, N // 2 + 1):
        mx = -np.inf
        for r in range(1, K + 1):
            rem = N - r * M
            if rem < 0:
                tr[r] = -np.inf
                continue
            tr[r] = lbinom[K, r] + r * lw[M] + f[K - r, rem]
            mx = max(mx, tr[r])
        if mx == -np.inf:
            out[M] = -np.inf
        else:
            s = 0.0
            for r in range(1, K + 1):
                if tr[r] > -np.inf:
                    s += math.exp(tr[r] - mx)
            out[M] = mx + math.log(s)
        if M == N // 2:
            break
        for p in range(K - 1, 1, -1):
            n_hi = N - (K - p) * (M + 1)
            for n in range(M, n_hi + 1):
                old = f[p, n]
                mx = old
                for r in range(1, p + 1):
                    if r * M > n:
                        tr[r] = -np.inf
                        continue
                    t = lbinom[p, r] + r * lw[M] + f[p - r, n - r * M]
                    tr[r] = t
                    if t > mx:
                        mx = t
                if mx == -np.inf:
                    continue
                thr = mx - cut
                # most new terms are negligible against the old value: no exp then
                any_new = False
                for r in range(1, p + 1):
                    if tr[r] > thr:
                        any_new = True
                if not any_new:
                    continue
                s = 0.0
                if old > thr:
                    s += math.exp(old - mx)
                for r in range(1, p + 1):
                    if tr[r] > thr:
                        s += math.exp(tr[r] - mx)
                f[p, n] = mx + math.log(s)
        f[1, M] = lw[M]
    return out
