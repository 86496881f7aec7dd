"""A Sphinx directive that writes the scene-file reference from the scene schema itself
(``analysis.scene.SCHEMA``): every section, key, type, range, default and meaning, and
every output with the stages it needs. One source of truth: a key added to the schema
appears here, and a key documented here exists.

Usage in a page::

    .. scene-reference::
"""

from docutils import nodes
from docutils.parsers.rst import Directive
from docutils.statemachine import StringList


def _default(field):
    if field.default is None:
        return "derived (see meaning)"
    return f"``{field.default!r}``"


def reference_lines():
    """The reference as reStructuredText lines."""
    from analysis import run  # noqa: F401  (registers every section, stage and output)
    from analysis.scene import SCHEMA, TOP
    from analysis.stages import OUTPUTS, STAGES

    lines = ["Top-level keys", "--------------", ""]
    for key, f in TOP.items():
        lines.append(f"- ``{key}`` ({f.describe()})")
    lines += ["", "- ``[quick]``: a table of sections with overrides for the scene's quick variant", ""]
    for name in sorted(SCHEMA, key=lambda n: (n != "system", n != "executor", n)):
        sec = SCHEMA[name]
        title = f"[{name}]"
        lines += [title, "-" * len(title), ""]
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
    lines += ["Outputs", "-------", "", ".. list-table::", "   :header-rows: 1", "   :widths: 20 30 50", "",
              "   * - output", "     - stages", "     - what it writes"]
    for name in sorted(OUTPUTS):
        o = OUTPUTS[name]
        lines += [f"   * - ``{name}``", "     - " + ", ".join(f"``{n}``" for n in o.needs), f"     - {o.doc}"]
    return lines + [""]


class SceneReference(Directive):
    has_content = False

    def run(self):
        container = nodes.section()
        container.document = self.state.document
        self.state.nested_parse(StringList(reference_lines(), source="scene schema"), self.content_offset, container)
        return container.children


def setup(app):
    app.add_directive("scene-reference", SceneReference)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
