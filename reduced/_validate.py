"""Input checks shared by the public functions: each raises ``ValueError`` naming
the parameter and the range it must lie in."""

import math

import numpy as np


def finite(name, value):
    """Return ``value`` as float, or raise if it is not a finite real number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite real number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    return x


def positive(name, value):
    x = finite(name, value)
    if x <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return x


def nonnegative(name, value):
    x = finite(name, value)
    if x < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return x


def in_half_open(name, value, lo, hi):
    """``lo < value <= hi``."""
    x = finite(name, value)
    if not lo < x <= hi:
        raise ValueError(f"{name} must lie in ({lo}, {hi}], got {value!r}")
    return x


def array(name, value, *, lo=None, lo_open=True, ndim_max=1):
    """Return a finite float array of at most ``ndim_max`` dimensions, optionally
    bounded below by ``lo`` (strictly if ``lo_open``)."""
    a = np.asarray(value, dtype=float)
    if a.ndim > ndim_max:
        raise ValueError(f"{name} must have at most {ndim_max} dimension(s), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if lo is not None:
        bad = a <= lo if lo_open else a < lo
        if np.any(bad):
            op = ">" if lo_open else ">="
            raise ValueError(f"{name} must be {op} {lo}, got {a[bad].ravel()[:3]!r}")
    return a
