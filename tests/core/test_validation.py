"""The limits a call may take from the environment (``$SANDDEMON_MAX_MEMORY``,
``$SANDDEMON_MAX_WORK``): a positive finite number, or one error that names the variable
and says what it accepts."""

import math

from hypothesis import given, strategies as st
import pytest

from reduced.core import validation
from tests.hostile import HOSTILE

VARIABLES = [("SANDDEMON_MAX_MEMORY", validation.memory_limit), ("SANDDEMON_MAX_WORK", None)]
BAD = ["abc", "-1", "0", "-0.0", "inf", "-inf", "nan", "1e400", "8 GB", "1,5", "0x10", "--5"]


def _work_limit_is(value):
    """True if check_work lets exactly ``value`` through and refuses just above it."""
    validation.check_work(value, "test")
    with pytest.raises(ValueError, match="SANDDEMON_MAX_WORK"):
        validation.check_work(value * (1.0 + 1e-12), "test")
    return True


@pytest.mark.parametrize("variable, limit", VARIABLES)
@pytest.mark.parametrize("text", BAD)
def test_a_bad_limit_names_the_variable_and_what_it_accepts(variable, limit, text, monkeypatch):
    monkeypatch.setenv(variable, text)
    call = limit or (lambda: validation.check_work(1.0, "test"))
    with pytest.raises(ValueError) as info:
        call()
    msg = str(info.value)
    assert f"${variable}" in msg and "positive finite number" in msg and repr(text) in msg, msg


@pytest.mark.parametrize("text, value", [("8e9", 8e9), (" 2000000000 ", 2e9), ("1.5e3", 1500.0), ("7", 7.0)])
def test_a_good_limit_is_the_number_written(text, value, monkeypatch):
    monkeypatch.setenv("SANDDEMON_MAX_MEMORY", text)
    monkeypatch.setenv("SANDDEMON_MAX_WORK", text)
    assert validation.memory_limit() == value
    assert _work_limit_is(value)


def test_an_unset_or_empty_variable_gives_the_default(monkeypatch):
    for text in (None, "", "   "):
        for variable, _ in VARIABLES:
            if text is None:
                monkeypatch.delenv(variable, raising=False)
            else:
                monkeypatch.setenv(variable, text)
        assert validation.environment_limit("SANDDEMON_MAX_MEMORY", "bytes") is None
        assert _work_limit_is(validation.MAX_WORK)
        assert 0.0 < validation.memory_limit() < math.inf


def test_a_refusal_under_a_set_limit_names_that_limit(monkeypatch):
    monkeypatch.setenv("SANDDEMON_MAX_MEMORY", "1000")
    validation.check_memory(1000.0, "n")
    with pytest.raises(ValueError, match=r"more than the 1e\+03 B allowed \(\$SANDDEMON_MAX_MEMORY\)"):
        validation.check_memory(1001.0, "n")


_TEXT = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=8)


@HOSTILE
@given(text=st.one_of(st.sampled_from(BAD), _TEXT, st.floats().map(repr)))
def test_any_text_is_a_positive_finite_limit_or_an_error_naming_the_variable(text, monkeypatch):
    monkeypatch.setenv("SANDDEMON_MAX_WORK", text)
    try:
        value = validation.environment_limit("SANDDEMON_MAX_WORK", "events or steps")
    except ValueError as err:
        assert "$SANDDEMON_MAX_WORK" in str(err)
        return
    assert value is None and not text.strip() or 0.0 < value < math.inf
