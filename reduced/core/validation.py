"""Argument checks shared by every public entry point of ``reduced`` and ``particles``.

Each check returns the cleaned value or raises ``ValueError`` whose message names the
parameter, the allowed range and what it got. The rules are the same everywhere:

- a real number is any finite int or float (numpy scalars included), never a bool,
  a string or an array;
- an integer is an int, a numpy integer, or a finite float with an integral value
  (``3.0`` is accepted as 3, ``3.5`` and ``True`` are not);
- an array is converted to float and must be finite;
- a choice is one of a fixed tuple of strings (a method registry's keys).

:func:`check_memory` and :func:`check_work` refuse a call whose arrays or expected
number of events would not fit the machine or a human life time, before anything is
allocated; their limits come from ``$SANDDEMON_MAX_MEMORY`` (bytes) and
``$SANDDEMON_MAX_WORK`` (events or steps) when set.
"""

import math
import numbers
import os

import numpy as np

MAX_WORK = 1e15  # events or steps of one call: ~4 months at 1e8 per second


def _show(value, limit=60):
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _is_real_scalar(value):
    if isinstance(value, np.ndarray):  # a 0-d array of numbers counts as a scalar
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def real(name, value, *, lo=None, hi=None, lo_open=False, hi_open=False):
    """A finite real number within the optional bounds, as float."""
    if not _is_real_scalar(value):
        raise ValueError(f"{name} must be a finite real number, got {_show(value)}")
    try:
        x = float(value)
    except OverflowError:  # an int beyond the float range
        x = math.inf if value > 0 else -math.inf
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite real number, got {_show(value)}")
    if lo is not None and (x <= lo if lo_open else x < lo) or hi is not None and (x >= hi if hi_open else x > hi):
        raise ValueError(f"{name} must lie in {_interval(lo, hi, lo_open, hi_open)}, got {_show(value)}")
    return x


def _interval(lo, hi, lo_open, hi_open):
    left = "(-inf" if lo is None else ("(" if lo_open else "[") + f"{lo:g}"
    right = "inf)" if hi is None else f"{hi:g}" + (")" if hi_open else "]")
    return f"{left}, {right}"


def positive(name, value):
    """A finite real number > 0."""
    return real(name, value, lo=0.0, lo_open=True)


def nonnegative(name, value):
    """A finite real number >= 0."""
    return real(name, value, lo=0.0)


def probability(name, value):
    """A real number in the open interval (0, 1)."""
    return real(name, value, lo=0.0, hi=1.0, lo_open=True, hi_open=True)


def integer(name, value, *, lo=None, hi=None):
    """An integer within the optional bounds ``lo <= value <= hi``, as int."""
    if isinstance(value, (numbers.Integral, np.integer)) and not isinstance(value, (bool, np.bool_)):
        k = int(value)
    elif _is_real_scalar(value) and math.isfinite(float(value)) and float(value).is_integer():
        k = int(value)
    else:
        raise ValueError(f"{name} must be an integer{_int_bounds(lo, hi)}, got {_show(value)}")
    if (lo is not None and k < lo) or (hi is not None and k > hi):
        raise ValueError(f"{name} must be an integer{_int_bounds(lo, hi)}, got {_show(value)}")
    return k


def _int_bounds(lo, hi):
    if lo is not None and hi is not None:
        return f" in [{lo}, {hi}]"
    if lo is not None:
        return f" >= {lo}"
    if hi is not None:
        return f" <= {hi}"
    return ""


def flag(name, value):
    """A bool (numpy bools included)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {_show(value)}")
    return bool(value)


def choice(name, value, choices):
    """One of ``choices`` (strings); the message lists them."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}, got {_show(value)}")
    return value


def array(name, value, *, lo=None, hi=None, lo_open=False, hi_open=False, ndim=None, ndim_max=None,
          min_size=None, shape=None):
    """A finite float array (a copy only if conversion needs one) with optional bounds on
    its values, its number of dimensions, its size or its exact shape."""
    if isinstance(value, (str, bytes)) or value is None:
        raise ValueError(f"{name} must be an array of finite real numbers, got {_show(value)}")
    try:
        raw = np.asarray(value)
        a = None if raw.dtype.kind == "c" else np.asarray(raw, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be an array of finite real numbers, got {_show(value)}") from None
    if a is None:  # numpy would drop the imaginary parts with a warning only
        raise ValueError(f"{name} must hold real numbers, not complex ones, got {_show(value)}")
    if a.dtype.kind != "f":
        raise ValueError(f"{name} must be an array of finite real numbers, got {_show(value)}")
    if raw.dtype.kind == "b":
        raise ValueError(f"{name} must hold real numbers, not booleans, got {_show(value)}")
    if ndim is not None and a.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {a.shape}")
    if ndim_max is not None and a.ndim > ndim_max:
        raise ValueError(f"{name} must have at most {ndim_max} dimension(s), got shape {a.shape}")
    if shape is not None and a.shape != tuple(shape):
        raise ValueError(f"{name} must have shape {tuple(shape)}, got {a.shape}")
    if min_size is not None and a.size < min_size:
        raise ValueError(f"{name} must hold at least {min_size} value(s), got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {_show(value)}")
    bad = np.zeros(a.shape, dtype=bool)
    if lo is not None:
        bad |= (a <= lo) if lo_open else (a < lo)
    if hi is not None:
        bad |= (a >= hi) if hi_open else (a > hi)
    if np.any(bad):
        raise ValueError(f"{name} must lie in {_interval(lo, hi, lo_open, hi_open)}, got "
                         f"{_show(a[bad].ravel()[:3].tolist())}")
    return a


def integer_array(name, value, *, lo=None, hi=None, shape=None):
    """An int64 array whose entries are integers (integral floats accepted)."""
    if isinstance(value, (str, bytes)) or value is None:
        raise ValueError(f"{name} must be an array of integers, got {_show(value)}")
    raw = np.asarray(value)
    if raw.dtype.kind == "b" or raw.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be an array of integers, got {_show(value)}")
    if raw.dtype.kind == "f" and not (np.all(np.isfinite(raw)) and np.all(raw == np.round(raw))):
        raise ValueError(f"{name} must hold integers, got {_show(value)}")
    if raw.dtype.kind == "f" and raw.size and np.max(np.abs(raw)) >= 2.0**62:
        raise ValueError(f"{name} is out of the integer range, got {_show(value)}")
    a = raw.astype(np.int64)
    if shape is not None and a.shape != tuple(shape):
        raise ValueError(f"{name} must have shape {tuple(shape)}, got {a.shape}")
    bad = np.zeros(a.shape, dtype=bool)
    if lo is not None:
        bad |= a < lo
    if hi is not None:
        bad |= a > hi
    if np.any(bad):
        raise ValueError(f"{name} must hold integers{_int_bounds(lo, hi)}, got {a[bad].ravel()[:3].tolist()}")
    return a


def instance(name, value, kind, what=None):
    """``value`` if it is an instance of ``kind`` (a class or tuple of classes)."""
    if not isinstance(value, kind):
        raise ValueError(f"{name} must be {what or _kind_name(kind)}, got {_show(value)}")
    return value


def _kind_name(kind):
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return " or ".join(f"a {k.__module__}.{k.__qualname__}" for k in kinds)


def flux_model(name, model):
    """A flux model: ``.N`` (an integer >= 1) and callable ``.log_rate`` and ``.log_rates``
    (``reduced.theory.models.FluxModel``); returns ``N``."""
    N = getattr(model, "N", None)
    if not (callable(getattr(model, "log_rate", None)) and callable(getattr(model, "log_rates", None))):
        raise ValueError(f"{name} must be a flux model with .N, .log_rate(n) and .log_rates() "
                         f"(reduced.theory.models.FluxModel), got {_show(model)}")
    return integer(f"{name}.N", N, lo=1)


# -- what a call implies -----------------------------------------------------------------

def environment_limit(variable, unit):
    """The number in the environment variable ``variable`` (a limit in ``unit``), or None
    when it is unset or empty. ValueError naming the variable unless it is a positive
    finite number (``8e9``, ``2000000000``, surrounding blanks ignored)."""
    text = os.environ.get(variable, "")
    if not text.strip():
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"${variable} must be a positive finite number of {unit} (such as 8e9), "
                         f"got {_show(text)}; unset it for the default")
    return value


def memory_limit():
    """Bytes one call may allocate: ``$SANDDEMON_MAX_MEMORY`` if set, else half the
    machine's physical memory (16 GiB where it cannot be read)."""
    env = environment_limit("SANDDEMON_MAX_MEMORY", "bytes")
    if env is not None:
        return env
    try:
        return 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return 16.0 * 2**30


def check_memory(nbytes, what, hint=""):
    """Refuse a call whose arrays would need ``nbytes`` (a float: it may exceed any int)
    beyond :func:`memory_limit`; ``what`` names the parameters responsible."""
    limit = memory_limit()
    if not nbytes <= limit:
        whose = ("$SANDDEMON_MAX_MEMORY" if environment_limit("SANDDEMON_MAX_MEMORY", "bytes") is not None
                 else "half the machine's memory; $SANDDEMON_MAX_MEMORY sets another limit")
        raise ValueError(f"{what} needs {_bytes(nbytes)} of memory, more than the {_bytes(limit)} allowed "
                         f"({whose})" + (f"; {hint}" if hint else ""))


def check_work(units, what, hint="", default=MAX_WORK):
    """Refuse a call expected to take more than ``$SANDDEMON_MAX_WORK`` events or time
    steps (``default`` when unset, :data:`MAX_WORK` unless the caller has a faster route
    to its answer and refuses sooner); ``what`` names the parameters responsible."""
    limit = environment_limit("SANDDEMON_MAX_WORK", "events or steps")
    limit = default if limit is None else limit
    if not units <= limit:
        raise ValueError(f"{what} implies about {units:.3g} events or steps, more than the {limit:.3g} one call "
                         f"may take ($SANDDEMON_MAX_WORK sets another limit)" + (f"; {hint}" if hint else ""))


def _bytes(n):
    for unit, size in (("EiB", 2**60), ("PiB", 2**50), ("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.3g} B"


__all__ = ["real", "positive", "nonnegative", "probability", "integer", "flag", "choice", "array",
           "integer_array", "instance", "flux_model", "environment_limit", "memory_limit", "check_memory",
           "check_work", "MAX_WORK"]
