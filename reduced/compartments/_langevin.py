"""Private numba integrator of the Langevin equation on K compartments (``langevin.py``
validates and documents). Plain arrays in, no validation.

The state of a replica is the real composition x[0..K-1] (sum N). Slit s joins a =
src[s] and b = dst[s]; its flux F_s(n) is read by linear interpolation from row
``row[s]`` of ``tab`` (shape (n_models, M + 1, 2): F at n_i = i N / M and the
difference to the next point). One Euler-Maruyama step computes every slit's transfer
a -> b from the state at the step's start,

    d_s = [F_s(x_a) - F_s(x_b)] dt + sqrt(F_s(x_a) + F_s(x_b)) z_s,

subtracts it from x_a and adds it to x_b (so sum x changes only by rounding), then
reflects: a compartment left at -e < 0 is set to +e and the 2 e it gained are taken
from its neighbours (through its slits) in proportion to what each holds, so none of
them goes below 0 (for K = 2 this is the mirror n -> -n of the two-compartment
integrator); if they hold less than 2 e (empty neighbours of an emptied compartment,
a few discs in all), from every occupied compartment in proportion. A state nothing can
pay for counts as ``escaped``: an unstable step, the wrapper raises.

One replica per prange iteration with its own xoshiro256** stream (or the injected
increments ``dW[r, step, s]``), so the numbers do not depend on the threads; chunks of
at most ``budget`` steps per replica and call, carrying the state in ``x`` and
:data:`CARRY`, so chunk boundaries change no number. The kernel takes the slits and
their flux tables as one :data:`Slits`, the run as the two-compartment integrator's
``Steps`` and its samples' ``Recording``.
"""

from collections import namedtuple
import math

from numba import njit, prange
import numpy as np

from reduced.core._recording import SAMPLES, column, tally
from reduced.chain._langevin import grid_cell
from reduced.core._rng import ZIG_F, ZIG_X, normal

CARRY = np.dtype([("j", np.int64), ("k", np.int64), ("countdown", np.int64), ("reflections", np.int64),
                  ("escaped", np.int64), ("block", np.int64)], align=True)
PASSES = 8  # reflection passes before a step counts as escaped

Slits = namedtuple("Slits", "tab row src dst N dt")
"""The flux tables, each slit's model row and its two compartments, N (a float) and
the step dt."""


@njit(inline="always")
def _flux(tab, m, M, scale, n):
    """F of model row m at the real count n (clamped into [0, N]; scale = M / N)."""
    i, f = grid_cell(n * scale, M)
    return tab[m, i, 0] + f * tab[m, i, 1]


@njit(cache=True)
def _reflect(x, src, dst):
    """Reflect the negative compartments of x (see the module docstring). Returns
    (reflections made, whether x is inside the simplex)."""
    K = x.shape[0]
    n_sl = src.shape[0]
    made = 0
    for _ in range(PASSES):
        inside = True
        for k in range(K):
            if x[k] < 0.0:
                inside = False
                e = -x[k]
                held = 0.0  # what the neighbours hold
                for s in range(n_sl):
                    if src[s] == k and x[dst[s]] > 0.0:
                        held += x[dst[s]]
                    elif dst[s] == k and x[src[s]] > 0.0:
                        held += x[src[s]]
                x[k] = e
                if held >= 2.0 * e:
                    f = 2.0 * e / held
                    for s in range(n_sl):
                        if src[s] == k and x[dst[s]] > 0.0:
                            x[dst[s]] -= f * x[dst[s]]
                        elif dst[s] == k and x[src[s]] > 0.0:
                            x[src[s]] -= f * x[src[s]]
                else:  # neighbours nearly empty too: from every occupied compartment
                    held = 0.0
                    for q in range(K):
                        if q != k and x[q] > 0.0:
                            held += x[q]
                    if not held >= 2.0 * e:
                        return made, False
                    f = 2.0 * e / held
                    for q in range(K):
                        if q != k and x[q] > 0.0:
                            x[q] -= f * x[q]
                made += 1
        if inside:
            return made, True
    return made, False


@njit(cache=True)
def _sample(mode, r, k, xr, N, rec, b):
    """Keep sample k of replica r: the composition (``out[r, k, :]``) or, reduced, the
    cluster fraction max_k x_k / N in the histogram and block sums (``reduced.core.recording``).
    Called, not inlined, so the recording stays out of the step loop."""
    if mode == SAMPLES:
        for q in range(xr.shape[0]):
            rec.out[r, k, q] = xr[q]
        return b
    m = xr[0]
    for q in range(1, xr.shape[0]):
        m = max(m, xr[q])
    c = m / N
    return tally(r, k, c, column(rec.edges, c), rec, b)


@njit(cache=True, parallel=True)
def em(carry, x, state, slits, steps, rec):
    """Up to ``steps.budget`` of the n_steps Euler-Maruyama steps per replica; sample k
    is the composition at step k * stride (:func:`_sample`). Returns the replicas not
    finished."""
    left = 0
    for r in prange(carry.shape[0]):
        left += _em_chunk(r, carry, x, state, slits, steps, rec)
    return left


@njit(cache=True)
def _em_chunk(r, carry, x, state, slits, steps, rec):
    """One replica's chunk of :func:`em`; returns 1 if it is not finished. A function of
    its own, not inlined into the prange loop (there, numba 0.68 can lose writes to
    arrays read from a bundle: ``reduced.compartments._gillespie._tau_chunk``)."""
    tab, row, src, dst, N, dt = slits
    mode, n_steps, stride = rec.mode, steps.n_steps, steps.stride
    M = tab.shape[1] - 1
    scale = M / N
    n_sl = src.shape[0]
    K = x.shape[1]
    sq = math.sqrt(dt)
    cr = carry[r]
    j0, k, c, nref, esc, b = cr.j, cr.k, cr.countdown, cr.reflections, cr.escaped, cr.block
    if j0 >= n_steps:
        return 0
    xr = x[r]
    d = np.empty(n_sl)
    s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
    if k == 0:
        b = _sample(mode, r, 0, xr, N, rec, b)
        k = 1
    j1 = min(n_steps, j0 + steps.budget)
    for i in range(j0, j1):
        for s in range(n_sl):
            if steps.use_dw:
                z = steps.dW[r, i, s]
            else:
                g, s0, s1, s2, s3 = normal(s0, s1, s2, s3, ZIG_X, ZIG_F)
                z = g * sq
            fa = _flux(tab, row[s], M, scale, xr[src[s]])
            fb = _flux(tab, row[s], M, scale, xr[dst[s]])
            d[s] = (fa - fb) * dt + math.sqrt(max(fa + fb, 0.0)) * z
        for s in range(n_sl):
            xr[src[s]] -= d[s]
            xr[dst[s]] += d[s]
        for q in range(K):
            if xr[q] < 0.0:
                made, ok = _reflect(xr, src, dst)
                nref += made
                if not ok:
                    esc += 1
                break
        c -= 1
        if c == 0:
            b = _sample(mode, r, k, xr, N, rec, b)
            k += 1
            c = stride
    cr.j, cr.k, cr.countdown, cr.reflections, cr.escaped, cr.block = j1, k, c, nref, esc, b
    state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3
    return 1 if j1 < n_steps else 0
