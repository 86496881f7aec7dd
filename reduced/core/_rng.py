"""Private numba random-number kernels shared by the Gillespie and Langevin kernels.

The generator is xoshiro256** (Blackman & Vigna 2018), carried as four uint64 scalars
that every function takes and returns, so that LLVM keeps the state in registers inside
the hot loops. Each replica owns one state, seeded from ``SeedSequence.generate_state``
by :func:`seed_states`; kernels are therefore deterministic given their state arrays and
independent of how replicas are scheduled on threads.

Variates written here (no external code): open-interval uniforms, normals by a
256-layer ziggurat (Marsaglia & Tsang 2000) with Marsaglia's exponential tail, and
Poisson numbers by multiplication (small mean) or Hormann's transformed rejection PTRS
(1993, mean >= 10).
"""

import math

from numba import njit, uint64
import numpy as np
from scipy.optimize import brentq
from scipy.special import erfc

# the generator's shifts, multipliers and masks as uint64, so that no arithmetic mixes types
_U17, _U45, _U19, _U7, _U57, _U11, _U12, _U5, _U9, _M8, _U8, _U1 = (
    uint64(k) for k in (17, 45, 19, 7, 57, 11, 12, 5, 9, 255, 8, 1))
_TWO_M53 = 1.0 / 9007199254740992.0
_TWO_M52 = 1.0 / 4503599627370496.0


def seed_states(seqs):
    """One xoshiro256** state (4 uint64) per SeedSequence, as an (n, 4) array."""
    st = np.empty((len(seqs), 4), dtype=np.uint64)
    for i, s in enumerate(seqs):
        w = s.generate_state(4, np.uint64)
        if not np.any(w):  # the all-zero state is the generator's one fixed point
            w[0] = 1
        st[i] = w
    return st


@njit(cache=True)
def next_u64(s0, s1, s2, s3):
    """xoshiro256**: returns (output, new state)."""
    x = s1 * _U5
    r = ((x << _U7) | (x >> _U57)) * _U9
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = (s3 << _U45) | (s3 >> _U19)
    return r, s0, s1, s2, s3


@njit(cache=True)
def uniform(s0, s1, s2, s3):
    """Uniform on the open interval (0, 1): 53 bits plus one half ulp, never 0 or 1."""
    r, s0, s1, s2, s3 = next_u64(s0, s1, s2, s3)
    return (float(r >> _U11) + 0.5) * _TWO_M53, s0, s1, s2, s3


# --- ziggurat tables for the standard normal -------------------------------------------
_NLAYER = 256


def _zig_build(r, n=_NLAYER):
    """Layer edges x[0..n] for f(x) = exp(-x^2/2): x[1] = r, equal areas v per layer,
    x[0] = v / f(r) the width of the base strip (rectangle plus tail)."""
    f = lambda x: math.exp(-0.5 * x * x)
    v = r * f(r) + math.sqrt(math.pi / 2) * erfc(r / math.sqrt(2))
    x = np.zeros(n + 1)
    x[0], x[1] = v / f(r), r
    for i in range(1, n - 1):
        y = f(x[i]) + v / x[i]
        if y >= 1.0:
            return x, 1.0 - y  # ran out of height: r too small
        x[i + 1] = math.sqrt(-2.0 * math.log(y))
    return x, 1.0 - (f(x[n - 1]) + v / x[n - 1])


def _zig_tables():
    r = brentq(lambda r: _zig_build(r)[1], 3.0, 4.0, xtol=1e-15)
    x, _ = _zig_build(r)
    x[_NLAYER] = 0.0
    return x, np.exp(-0.5 * x * x)


ZIG_X, ZIG_F = _zig_tables()


@njit(cache=True)
def three_point(s0, s1, s2, s3, sq3):
    """The weak schemes' increment: +-sq3 with probability 1/6 each, else 0
    (sq3 = sqrt(3 dt): mean 0, variance dt, fourth moment 3 dt^2 as a Gaussian's)."""
    u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
    return (-sq3 if u < 1.0 / 6.0 else (sq3 if u > 5.0 / 6.0 else 0.0)), s0, s1, s2, s3


@njit(cache=True)
def normal(s0, s1, s2, s3, zx, zf):
    """Standard normal by the ziggurat; ``zx, zf`` are ``ZIG_X, ZIG_F``."""
    while True:
        r, s0, s1, s2, s3 = next_u64(s0, s1, s2, s3)
        i = int(r & _M8)
        neg = (r >> _U8) & _U1
        u = float(r >> _U12) * _TWO_M52  # [0, 1), bits disjoint from i and the sign
        x = u * zx[i]
        if x < zx[i + 1]:  # inside the layer's core rectangle: ~99% of draws
            return (-x if neg else x), s0, s1, s2, s3
        if i == 0:  # base strip beyond r: Marsaglia's tail method
            rr = zx[1]
            while True:
                a, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
                b, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
                a = -math.log(a) / rr
                b = -math.log(b)
                if 2.0 * b > a * a:
                    x = rr + a
                    return (-x if neg else x), s0, s1, s2, s3
        w, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
        if zf[i] + w * (zf[i + 1] - zf[i]) < math.exp(-0.5 * x * x):  # the wedge
            return (-x if neg else x), s0, s1, s2, s3


@njit(cache=True)
def poisson(lam, s0, s1, s2, s3):
    """Poisson(lam) for lam >= 0."""
    if lam < 10.0:
        if lam <= 0.0:
            return 0, s0, s1, s2, s3
        lim = math.exp(-lam)
        k = 0
        p = 1.0
        while True:
            u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            p *= u
            if p <= lim:
                return k, s0, s1, s2, s3
            k += 1
    # PTRS, Hormann (1993), Insurance Math. Econom. 12, 39: transformed rejection with
    # a squeeze; exact for lam >= 10.
    slam = math.sqrt(lam)
    loglam = math.log(lam)
    b = 0.931 + 2.53 * slam
    a = -0.059 + 0.02483 * b
    inv_alpha = 1.1239 + 1.1328 / (b - 3.4)
    vr = 0.9277 - 3.6224 / (b - 2.0)
    while True:
        u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
        v, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
        u -= 0.5
        us = 0.5 - abs(u)
        k = math.floor((2.0 * a / us + b) * u + lam + 0.43)
        if us >= 0.07 and v <= vr:
            return int(k), s0, s1, s2, s3
        if k < 0.0 or (us < 0.013 and v > us):
            continue
        if (math.log(v) + math.log(inv_alpha) - math.log(a / (us * us) + b)
                <= -lam + k * loglam - math.lgamma(k + 1.0)):
            return int(k), s0, s1, s2, s3


@njit(cache=True)
def _fill(state, what, lam, out):
    """Test helper: fill out[i, :] from replica state i; what 0 u64-as-float of the top
    53 bits, 1 uniform, 2 normal, 3 Poisson(lam)."""
    for i in range(out.shape[0]):
        s0, s1, s2, s3 = state[i, 0], state[i, 1], state[i, 2], state[i, 3]
        for j in range(out.shape[1]):
            if what == 0:
                r, s0, s1, s2, s3 = next_u64(s0, s1, s2, s3)
                out[i, j] = float(r >> _U11)
            elif what == 1:
                out[i, j], s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            elif what == 2:
                out[i, j], s0, s1, s2, s3 = normal(s0, s1, s2, s3, ZIG_X, ZIG_F)
            else:
                k, s0, s1, s2, s3 = poisson(lam, s0, s1, s2, s3)
                out[i, j] = k
        state[i, 0], state[i, 1], state[i, 2], state[i, 3] = s0, s1, s2, s3
