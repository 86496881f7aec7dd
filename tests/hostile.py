"""The contract of every public entry point under hostile input, and the values to try.

For each parameter of a call, any finite or non-finite float, int, string, bool, None or
array must give either a result free of NaN or a ``ValueError``/``TypeError`` whose message
names that parameter; never another exception, a hang or a silent NaN. Tests combine a
valid baseline call with one parameter replaced by a drawn value (:func:`hostile_values`)
and hand the call to :func:`meets_contract`.

Hypothesis runs derandomized (a fixed sequence of examples) so the suite stays
deterministic; the memory and work limits of ``reduced.core.validation`` are lowered for the
test process so that a value which implies an absurd run is refused in milliseconds
rather than attempted.
"""

import dataclasses
import math
import signal

from hypothesis import HealthCheck, settings, strategies as st
import numpy as np

# derandomized: the same examples every run; no example database on disk
settings.register_profile("hostile", derandomize=True, database=None, deadline=None, max_examples=60,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
HOSTILE = settings.get_profile("hostile")

SPECIAL_FLOATS = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e-300, -1e-300, 1e300, -1e300,
                  5e-324, 1.5, 0.5, 2.0**53 + 1]
SPECIAL_OTHER = [0, -1, 1, 2, 10**30, -(10**30), True, False, None, "abc", "", "1.0", [1.0, 2.0], [],
                 np.array([[1.0, 2.0]]), np.array([math.nan]), np.int64(3), np.float64("nan"), object()]


def hostile_values():
    """A strategy over the hostile values: the special cases above, then any float
    (NaN and infinities included), big and small ints, short strings, small arrays."""
    return st.one_of(
        st.sampled_from(SPECIAL_FLOATS + SPECIAL_OTHER),
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(min_value=-(10**20), max_value=10**20),
        st.text(max_size=4),
        st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=3),
    )


class Planted:
    """A crafted pickle's payload: unpickling it creates the file ``marker`` (as a planted
    cache entry could run any command). A test places ``pickle.dumps(Planted(marker))``
    where a file is read and asserts that ``marker`` never appears."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return open, (self.marker, "w")


class Hang(Exception):
    """A call outlived its time limit."""


def _alarm(signum, frame):
    raise Hang()


def _nan_free(value, where="result", depth=0):
    """Raise AssertionError if a NaN hides in ``value`` (floats, arrays, dataclasses,
    tuples, lists, dicts; DataFrames are checked column by column)."""
    if depth > 4 or value is None:
        return
    if isinstance(value, (bool, np.bool_, str, bytes)):
        return
    if isinstance(value, (float, np.floating)):
        assert not math.isnan(value), f"NaN in {where}"
    elif isinstance(value, np.ndarray):
        if value.dtype.kind in "fc":
            assert not np.any(np.isnan(value)), f"NaN in {where}"
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            if f.repr:
                _nan_free(getattr(value, f.name), f"{where}.{f.name}", depth + 1)
    elif isinstance(value, dict):
        for k, v in value.items():
            _nan_free(v, f"{where}[{k!r}]", depth + 1)
    elif isinstance(value, (tuple, list)):
        for i, v in enumerate(value[:50]):
            _nan_free(v, f"{where}[{i}]", depth + 1)
    elif hasattr(value, "select_dtypes"):  # a pandas DataFrame
        num = value.select_dtypes("number")
        assert not num.isna().to_numpy().any(), f"NaN in {where}"


def meets_contract(call, name, *, seconds=20.0, check=None):
    """Run ``call()`` once and assert the contract for the parameter ``name``.

    Returns the result, or None if the call refused. ``check`` (optional) maps the
    result to the part that must be NaN-free (default: all of it). A call that uses more
    than ``seconds`` of this process's CPU time counts as a hang: CPU time, not wall time,
    so that a loaded machine does not make a slow call look hung (numba compilation
    included)."""
    old = signal.signal(signal.SIGPROF, _alarm)
    signal.setitimer(signal.ITIMER_PROF, seconds)
    try:
        out = call()
    except (ValueError, TypeError) as err:
        msg = str(err)
        assert name in msg, f"the error for a bad {name} does not name it: {type(err).__name__}: {msg}"
        return None
    except Hang:
        raise AssertionError(f"the call with this {name} did not return within {seconds} s") from None
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0.0)
        signal.signal(signal.SIGPROF, old)
    _nan_free(out if check is None else check(out))
    return out


def case_meets_contract(cases, entry, name, value):
    """:func:`meets_contract` for ``cases[entry] = (function, baseline keyword arguments)``
    with the argument ``name`` replaced by ``value``."""
    f, kw = cases[entry]
    return meets_contract(lambda: f(**{**kw, name: value}), name)


def small_limits(monkeypatch, memory=2**28, work=2e7):
    """Lower the memory (bytes) and work (events or steps) one call may take, for
    hostile-input tests: a value that implies an absurd run is refused at once."""
    monkeypatch.setenv("SANDDEMON_MAX_MEMORY", str(memory))
    monkeypatch.setenv("SANDDEMON_MAX_WORK", str(work))
