"""The examples in the docstrings run and print what they say (every first-party module
whose source holds one)."""

import doctest
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MODULES = sorted(
    ".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
    for pkg in ("reduced", "particles", "analysis") for p in (ROOT / pkg).rglob("*.py")
    if ">>> " in p.read_text())


def test_there_are_examples():
    assert {"reduced.core.estimators", "reduced.theory.granular", "particles"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS, verbose=False)
    assert result.attempted > 0 and result.failed == 0, result
