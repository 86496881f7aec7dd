"""Output of the stiff scene: the table of cells, each accurate (error measured) or
refused (its message), against the status it is expected to have."""

from ..stages import output


@output("stiff", needs=("stiff",), doc="every component on extreme inputs: accurate (error measured) or refused")
def _write_stiff(values, out, settings):
    t = values["stiff"]
    out.table(t, "stiff.csv")
    surprise = int((t.status != t.expected).sum())
    lines = [f"{len(t)} cells: {int((t.status == 'accurate').sum())} accurate, {int((t.status == 'refused').sum())} "
             f"refused, {int((t.status == 'WRONG').sum())} silent wrong answers; {surprise} cell(s) not in their "
             "expected status (`stiff.csv`).", "",
             "| component | case | status | error / tolerance | run time | reference or message |",
             "|---|---|---|---|---|---|"]
    for r in t.itertuples():
        et = "" if r.status == "refused" else f"{r.error:.2g} / {r.tolerance:.2g}"
        note = (r.message if r.status == "refused" else r.reference).replace("|", "\\|")
        lines.append(f"| {r.component} | {r.case} | {r.status} | {et} | {r.run_time:.2f} s | {note} |")
    return "\n".join(lines)
