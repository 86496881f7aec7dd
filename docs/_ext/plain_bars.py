"""Absolute values in plain-text docstrings, as written (``|eps|``, ``|z - h|``).

The docstrings are written to read well in a terminal (``help()``), where ``|x|`` is the
absolute value; reStructuredText reads ``|x|`` as a substitution reference and fails the
build. This hook escapes such bars in running text before numpydoc and docutils see the
docstring, leaving inline literals, literal blocks and doctests untouched. It changes no
meaning: reStructuredText substitutions are not used anywhere in the docstrings.
"""

import re

# A substitution reference as docutils finds one: |, non-space ... non-space, |, not
# followed by _ (a reference) or by another bar.
_BARS = re.compile(r"(?<![\\|\w])\|(?=\S)([^|\n]*?\S)\|(?![_|\w])")
_LITERAL = re.compile(r"(``.+?``|`[^`]+`)")


def _escape_text(text):
    parts = _LITERAL.split(text)
    for i in range(0, len(parts), 2):  # even parts are outside literals
        parts[i] = _BARS.sub(r"\\|\1\\|", parts[i])
    return "".join(parts)


def escape_bars(lines):
    """The docstring lines with absolute-value bars escaped, in place."""
    block_indent = None  # indentation of the paragraph that opened a literal block
    opened = False
    for i, line in enumerate(lines):
        stripped = line.strip()
        indent = len(line) - len(line.lstrip())
        if block_indent is not None:
            if stripped and indent <= block_indent:
                block_indent = None
            else:
                continue
        if opened and stripped:
            block_indent, opened = opened_indent, False
            if indent > block_indent:
                continue
            block_indent = None
        if stripped.startswith(">>>") or stripped.startswith("..."):
            continue
        lines[i] = _escape_text(line)
        if stripped.endswith("::"):
            opened, opened_indent = True, indent
    return lines


def _process(app, what, name, obj, options, lines):
    escape_bars(lines)


def setup(app):
    # Before numpydoc (priority 500) reshapes the sections.
    app.connect("autodoc-process-docstring", _process, priority=100)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
