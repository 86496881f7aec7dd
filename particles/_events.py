"""Exact event times for free flight under gravity (numba kernels, no validation).

Between events a disc moves on the parabola ``x(t) = x0 + vx t``,
``z(t) = z0 + vz t - g t^2 / 2``. Every function returns the time from now until
the event, ``inf`` if it never happens, and ``0`` when round-off has already carried
the disc a hair past the boundary while it still moves outwards (so it is handled at
once instead of being lost).
"""

import math

import numpy as np
from numba import njit

INF = np.inf


@njit(cache=True, error_model="numpy", _nrt=False)
def pair_time(dx, dz, dvx, dvz, sigma2):
    """Time until two discs at separation (dx, dz), relative velocity (dvx, dvz), reach
    distance sqrt(sigma2). Gravity acts on both alike, so the relative motion is straight
    and this is the usual quadratic; the root is taken in the cancellation-free form
    c / (-b + sqrt(b^2 - a c))."""
    b = dx * dvx + dz * dvz
    c = dx * dx + dz * dz - sigma2
    a = dvx * dvx + dvz * dvz
    disc = b * b - a * c
    # Computed in full and selected without branching: whether a neighbour approaches
    # (b < 0) is a coin flip that the branch predictor lost about half the time. For
    # b < 0 the denominator is > 0; c <= 0 (round-off overlap while approaching) gives
    # a root <= 0, i.e. collide now. Values for b >= 0 are discarded.
    dt = max(c / (-b + math.sqrt(max(disc, 0.0))), 0.0)
    return dt if (b < 0.0) & (disc >= 0.0) else INF


@njit(cache=True, error_model="numpy", _nrt=False)
def fall_time(d, vz, g):
    """Time until the disc comes down to a level a height ``d`` below it (d >= 0).
    Gravity always brings it back, so this is finite."""
    if d <= 0.0:
        if vz <= 0.0:
            return 0.0
        d = 0.0  # on the level moving up: the next time down
    q = math.sqrt(vz * vz + 2.0 * g * d)
    if vz > 0.0:
        return (vz + q) / g
    return 2.0 * d / (q - vz)  # the other root's form, free of cancellation for vz < 0


@njit(cache=True, error_model="numpy", _nrt=False)
def rise_time(d, vz, g):
    """Time until the disc rises to a level a height ``d`` above it, ``inf`` if its
    parabola stays below."""
    if d <= 0.0:
        return 0.0 if vz > 0.0 else INF
    if vz <= 0.0:
        return INF
    disc = vz * vz - 2.0 * g * d
    if disc < 0.0:
        return INF
    return 2.0 * d / (vz + math.sqrt(disc))


@njit(cache=True, error_model="numpy", _nrt=False)
def line_time(d, v):
    """Time to cover the distance ``d`` at the speed ``v > 0`` towards a vertical line."""
    if d <= 0.0:
        return 0.0
    return d / v
