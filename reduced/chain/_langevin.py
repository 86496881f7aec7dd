"""Private numba integrators of the scalar Ito SDE d eps = a(eps) dt + b(eps) dW on
[-1/2, 1/2] with reflection at both ends (``langevin.py`` validates and documents;
docs/physics.md, 'The Langevin equation').

a and b come as one table ``tab`` of shape (M+1, 4) on the grid eps_i = -1/2 + i/M:
columns (a_i, a_{i+1} - a_i, b_i, b_{i+1} - b_i), read by linear interpolation (one
cache line per lookup). Arguments outside [-1/2, 1/2] (intermediate stages) are clamped.
The table, the step and the scheme travel as one :data:`Sde` (:func:`sde` builds it),
which the splitting kernels (``reduced.rare._trials``) step with too; a run's steps,
stride, chunk budget and injected increments as one :data:`Steps`.

One replica per prange iteration, its own xoshiro256** stream, so results do not depend
on the number of threads. With ``use_dw`` the Gaussian increments come from ``dW``.
:func:`integrate` runs in chunks of at most ``budget`` steps per replica, carrying each
replica's state (a row of :data:`CARRY` and its generator state) from call to call, so
chunk boundaries change no number.
"""

from collections import namedtuple
import math

from numba import njit, prange
import numpy as np

from reduced.core._recording import HISTOGRAM, SAMPLES, column, keep
from reduced.core._rng import ZIG_F, ZIG_X, normal, three_point
from reduced.core._switching import enter, initial_states

EM, WEAK2 = 0, 1

# what a replica carries from one kernel call to the next
CARRY = np.dtype([("x", np.float64), ("j", np.int64), ("k", np.int64), ("countdown", np.int64),
                  ("well", np.int64), ("switches", np.int64), ("reflections", np.int64),
                  ("block", np.int64), ("escaped", np.int64)], align=True)


Sde = namedtuple("Sde", "tab dt scheme sq sq3")
"""The equation and its scheme: the packed table, the step dt, EM or WEAK2, sqrt(dt) and
sqrt(3 dt)."""
Steps = namedtuple("Steps", "n_steps stride budget use_dw dW")
"""A run: its steps, a sample every ``stride`` of them, at most ``budget`` per replica and
call, and the injected increments ``dW`` (used if ``use_dw``)."""


def sde(tab, dt, scheme):
    """The :data:`Sde` of table ``tab`` stepped by ``scheme`` with step dt (Python's
    sqrt is numba's, correctly rounded, so the numbers are those of the kernel's own)."""
    return Sde(tab, float(dt), int(scheme), math.sqrt(dt), math.sqrt(3.0 * dt))


def new_carry(x0, e_in, stride):
    """Rows of :data:`CARRY` for replicas starting at x0 (step 0, nothing sampled yet)."""
    c = np.zeros(x0.shape[0], dtype=CARRY)
    c["x"] = x0
    c["countdown"] = stride
    c["well"] = initial_states(x0, -e_in, e_in)
    return c


@njit(inline="always")
def grid_cell(s, M):
    """(i, f): the cell i in 0..M-1 of a grid of M cells holding the scaled coordinate s
    (clamped into [0, M]), and s's offset f = s - i in it (1 at the top end)."""
    if s < 0.0:
        s = 0.0
    elif s > M:
        s = float(M)
    i = int(s)
    if i >= M:
        i = M - 1
    return i, s - i


@njit(cache=True)
def _lookup(tab, M, x):
    """Linear interpolation of (a, b) at x, clamped into [-1/2, 1/2]."""
    i, f = grid_cell((x + 0.5) * M, M)
    return tab[i, 0] + f * tab[i, 1], tab[i, 2] + f * tab[i, 3]


@njit(cache=True)
def _reflect(x):
    if x > 0.5:
        x = 1.0 - x
    elif x < -0.5:
        x = -1.0 - x
    return x


@njit(cache=True)
def weak2_step(tab, M, x, z, dt, sq):
    """One step of Platen's explicit weak order 2 scheme (Kloeden & Platen 15.1.1) from
    x with increment z (sq = sqrt(dt)), before reflection."""
    a, b = _lookup(tab, M, x)
    base = x + a * dt
    au, _ = _lookup(tab, M, base + b * z)
    _, bp = _lookup(tab, M, base + b * sq)
    _, bm = _lookup(tab, M, base - b * sq)
    return (x + 0.5 * (au + a) * dt + 0.25 * (bp + bm + 2.0 * b) * z
            + 0.25 * (bp - bm) * (z * z - dt) / sq)


@njit(inline="always")
def increment(sde, s0, s1, s2, s3):
    """The scheme's own Wiener increment over one step: Gaussian for EM, three-point for
    WEAK2. Returns (z, new generator state)."""
    if sde.scheme == EM:
        g, s0, s1, s2, s3 = normal(s0, s1, s2, s3, ZIG_X, ZIG_F)
        return g * sde.sq, s0, s1, s2, s3
    return three_point(s0, s1, s2, s3, sde.sq3)


@njit(inline="always")
def step(sde, x, z):
    """One step of the scheme from x with increment z, reflected into [-1/2, 1/2].
    Returns (new x, whether it was reflected)."""
    tab = sde.tab
    M = tab.shape[0] - 1
    if sde.scheme == EM:
        a, b = _lookup(tab, M, x)
        y = x + a * sde.dt + b * z
    else:
        y = weak2_step(tab, M, x, z, sde.dt, sde.sq)
    if y > 0.5 or y < -0.5:
        return _reflect(y), True
    return y, False


@njit(cache=True, parallel=True)
def integrate(carry, state, sde, steps, rec, sw):
    """Up to ``steps.budget`` of the n_steps steps of ``sde.scheme`` (EM or WEAK2) per
    replica; sample k is eps at step k * stride. Returns the number of replicas not
    finished.

    EM: X' = X + a dt + b dW.
    WEAK2: Platen's explicit weak order 2.0 scheme (Kloeden & Platen, Numerical
    Solution of SDEs, eq. 15.1.1), derivative-free:
        U = X + a dt + b dW,  U+- = X + a dt +- b sqrt(dt),
        X' = X + (a(U) + a) dt/2 + (b(U+) + b(U-) + 2b) dW/4
               + (b(U+) - b(U-)) (dW^2 - dt) / (4 sqrt(dt)),
    with three-point increments dW in {-1, 0, 1} sqrt(3 dt) (probabilities 1/6, 2/3,
    1/6; they match the Gaussian moments to the order the scheme needs) unless use_dw.
    """
    left = 0
    for r in prange(carry.shape[0]):
        if rec.mode == SAMPLES:
            left += _samples_chunk(r, carry, state, sde, steps, rec, sw)
        else:
            left += _histogram_chunk(r, carry, state, sde, steps, rec, sw)
    return left


# One compiled replica loop per recording mode, without reference counting (numba's
# _nrt=False: a chunk allocates nothing; with it on, EM lost ~20 % per step): the mode is
# then a constant and the other mode's arrays leave the step loop (measured with
# cachegrind: with the mode a variable and the sample kept inside the step loop, EM took
# 174 instead of 158 instructions per step).
@njit(cache=True, _nrt=False)
def _samples_chunk(r, carry, state, sde, steps, rec, sw):
    return _chunk(r, SAMPLES, carry, state, sde, steps, rec, sw)


@njit(cache=True, _nrt=False)
def _histogram_chunk(r, carry, state, sde, steps, rec, sw):
    return _chunk(r, HISTOGRAM, carry, state, sde, steps, rec, sw)


@njit(inline="always")
def _chunk(r, mode, carry, state, sde, steps, rec, sw):
    """One replica's chunk of :func:`integrate`; returns 1 if it is not finished. The
    steps between two samples run in a loop of their own, with no sampling code in it."""
    dt, n_steps, stride = sde.dt, steps.n_steps, steps.stride
    cr = carry[r]
    x, j0, k, c, w, nsw, nref, b = cr.x, cr.j, cr.k, cr.countdown, cr.well, cr.switches, cr.reflections, cr.block
    esc = cr.escaped
    if j0 >= n_steps:
        return 0
    s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
    if k == 0:
        b = keep(mode, r, 0, x, column(rec.edges, x) if mode == HISTOGRAM else 0, rec, b)
        k = 1
    j1 = min(n_steps, j0 + steps.budget)
    j = j0
    while j < j1:
        j2 = min(j + c, j1)  # the steps up to the next sample (c of them) or the chunk's end
        for i in range(j, j2):
            if steps.use_dw:
                z = steps.dW[r, i]
            else:
                z, s0, s1, s2, s3 = increment(sde, s0, s1, s2, s3)
            x, hit = step(sde, x, z)
            nref += hit
            w, nsw = enter(x, sw, w, nsw, (i + 1) * dt, r)
        c -= j2 - j  # countdown to the next sample
        j = j2
        if c == 0:
            b = keep(mode, r, k, x, column(rec.edges, x) if mode == HISTOGRAM else 0, rec, b)
            if not abs(x) <= 0.5:  # past the far wall: an unstable step (simulate raises)
                esc += 1
            k += 1
            c = stride
    cr.x, cr.j, cr.k, cr.countdown, cr.well, cr.switches, cr.reflections, cr.block = x, j1, k, c, w, nsw, nref, b
    cr.escaped = esc
    state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3
    return 1 if j1 < n_steps else 0
