"""The gallery's scripts parse, and none holds a merge conflict marker: sphinx-gallery
runs them only when the docs are built, so the suite would not see a broken one (a
merge once left markers in ``plot_fig4_chain.py``). Running them is the docs build's job."""

import ast
import pathlib
import re

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).parents[1] / "docs" / "examples").glob("*.py"))
MARKER = re.compile(r"^(<<<<<<<|>>>>>>>|=======$)", re.M)


def test_there_are_examples():
    assert len(EXAMPLES) >= 5


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_parses_without_conflict_markers(path):
    text = path.read_text()
    assert not MARKER.search(text), f"{path.name} holds a merge conflict marker"
    ast.parse(text, filename=str(path))
