"""A Sphinx directive that writes the scene-file reference from the scene schema itself
(``analysis.scene.SCHEMA``): every section, key, type, range, default and meaning, and
every output with the stages it needs. One source of truth: a key added to the schema
appears here, and a key documented here exists.

Usage in a page::

    .. scene-reference::
"""

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective


def _default(field):
    if field.default is None:
        return "derived (see meaning)"
    return f"``{field.default!r}``"


def reference_blocks():
    """The reference as (title, reStructuredText lines) blocks, one per section."""
    from analysis import run  # noqa: F401  (registers every section, stage and output)
    from analysis.scene import SCHEMA, TOP
    from analysis.stages import OUTPUTS, STAGES

    top = [f"- ``{key}`` ({f.describe()})" for key, f in TOP.items()]
    top += ["- ``[quick]``: a table of sections with overrides for the scene's quick variant", ""]
    blocks = [("Top-level keys", top)]
    for name in sorted(SCHEMA, key=lambda n: (n != "system", n != "executor", n)):
        sec = SCHEMA[name]
        lines = []
        if sec.doc:
            lines += [sec.doc[0].upper() + sec.doc[1:] + ".", ""]
        lines += [".. list-table::", "   :header-rows: 1", "   :widths: 14 26 18 42", "",
                  "   * - key", "     - type and range", "     - default", "     - meaning"]
        for key, f in sec.fields.items():
            lines += [f"   * - ``{key}``", f"     - {f.describe()}", f"     - {_default(f)}", f"     - {f.doc}"]
        lines.append("")
        readers = sorted(st.name for st in STAGES.values()
                         if any(p == name or p.startswith(name + ".") for p in st.reads))
        if readers:
            lines += ["Read by the stages " + ", ".join(f"``{r}``" for r in readers) + ".", ""]
        blocks.append((f"[{name}]", lines))
    lines = [".. list-table::", "   :header-rows: 1", "   :widths: 20 30 50", "",
             "   * - output", "     - stages", "     - what it writes"]
    for name in sorted(OUTPUTS):
        o = OUTPUTS[name]
        lines += [f"   * - ``{name}``", "     - " + ", ".join(f"``{n}``" for n in o.needs), f"     - {o.doc}"]
    blocks.append(("Outputs", lines + [""]))
    return blocks


class SceneReference(SphinxDirective):
    has_content = False

    def run(self):
        # One section node per block, built here rather than parsed from titles: section
        # titles inside a directive's nested parse are not reliably kept.
        out = []
        for title, lines in self.blocks():
            section = nodes.section(ids=[nodes.make_id("scene-" + title)], names=[nodes.fully_normalize_name(title)])
            section += nodes.title(title, title)
            self.state.nested_parse(StringList(lines, source="scene schema"), self.content_offset, section)
            self.state.document.note_implicit_target(section, section)
            out.append(section)
        return out

    @staticmethod
    def blocks():
        return reference_blocks()


def setup(app):
    app.add_directive("scene-reference", SceneReference)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
