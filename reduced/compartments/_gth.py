"""Private numba kernels: subtraction-free (GTH) elimination on a banded generator.

Grassmann, Taksar and Heyman's elimination (Oper. Res. 33, 1107 (1985)) eliminates the
states of a Markov chain one by one, from the last to the first; each step turns the
chain into the censored chain on the states left, whose rates are the old ones plus
``q_in q_nj / p_n`` (a detour through n), and its pivot ``p_n`` is recomputed as the sum
of the rates out of n instead of the diagonal minus something. Every operation adds or
multiplies positive numbers, so each component of the stationary law (and each mean
first-passage time) comes out with a relative error of a few ulp per step, however
metastable the chain: an LU solve of pi Q = 0 loses the far well once the spectral gap
falls below ~1e-16 of the rates.

Storage: ``band[i, j - i + w]`` holds the rate i -> j for |j - i| <= w (the diagonal
slot is unused). Eliminating n touches only the states in ``[lo[n], n)``, the envelope
(``lo`` is a suffix minimum of each state's lowest neighbour, so fill stays inside).
Plain arrays in, no validation (``lattice.py`` builds the band and checks its cost).
"""

import math

import numpy as np
from numba import njit


@njit(cache=True, fastmath=True)
def eliminate(band, w, lo, exit_rate, rhs):
    """Eliminate states S-1 .. 0 in place; return the pivots p_n (the rate out of n to
    the states below it plus ``exit_rate[n]``, the rate into an absorbing target).
    ``exit_rate`` and ``rhs`` are updated as the elimination redistributes them."""
    S = band.shape[0]
    piv = np.empty(S)
    for n in range(S - 1, -1, -1):
        a0 = lo[n]
        rown = band[n]
        s = exit_rate[n]
        for j in range(a0, n):
            s += rown[j - n + w]
        piv[n] = s
        if n == 0 or s == 0.0:
            continue
        seg = rown[a0 - n + w: w]
        en, bn = exit_rate[n], rhs[n]
        for i in range(a0, n):
            a = band[i, n - i + w]
            if a == 0.0:
                continue
            f = a / s
            rowi = band[i, a0 - i + w: n - i + w]
            for k in range(seg.size):
                rowi[k] += f * seg[k]
            exit_rate[i] += f * en
            rhs[i] += f * bn
    return piv


@njit(cache=True)
def stationary_log(band, w, lo, piv):
    """log pi (unnormalized, log pi_0 = 0) by back substitution after ``eliminate``
    with no exit: ``pi_n = sum_{i<n} pi_i q_in / p_n``, in log space (pi spans far more
    than the double range)."""
    S = band.shape[0]
    lp = np.empty(S)
    lp[0] = 0.0
    for n in range(1, S):
        a0 = lo[n]
        m = -np.inf
        for i in range(a0, n):
            q = band[i, n - i + w]
            if q > 0.0:
                m = max(m, lp[i] + math.log(q))
        s = 0.0
        for i in range(a0, n):
            q = band[i, n - i + w]
            if q > 0.0:
                s += math.exp(lp[i] + math.log(q) - m)
        lp[n] = m + math.log(s) - math.log(piv[n])
    return lp


@njit(cache=True)
def passage_times(band, w, lo, piv, rhs):
    """Mean first-passage times by back substitution after ``eliminate`` with the
    exit rates and rhs = 1: ``tau_n = (b_n + sum_{j<n} q_nj tau_j) / p_n``."""
    S = band.shape[0]
    tau = np.empty(S)
    for n in range(S):
        a0 = lo[n]
        s = rhs[n]
        for j in range(a0, n):
            s += band[n, j - n + w] * tau[j]
        tau[n] = s / piv[n]
    return tau
