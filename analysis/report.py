"""Writing results: tidy tables, figures in PNG and PDF, and a short Markdown report
with parameters, seeds, package versions and run times."""

from importlib import metadata
import platform
from pathlib import Path

PACKAGES = ("sanddemon", "numpy", "scipy", "numba", "sdeint", "pandas", "matplotlib")


def versions():
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def save_figure(fig, out, stem):
    out = Path(out)
    paths = [out / f"{stem}.png", out / f"{stem}.pdf"]
    fig.savefig(paths[0], dpi=150)
    fig.savefig(paths[1])
    return paths


def write_report(out, title, sections, params, timings, seeds=None):
    """``sections``: list of (heading, markdown text)."""
    lines = [f"# {title}", ""]
    for head, text in sections:
        lines += [f"## {head}", "", text.rstrip(), ""]
    lines += ["## Parameters", ""] + [f"- `{k}` = {v!r}" for k, v in params.items()] + [""]
    if seeds:
        lines += ["## Seeds", ""] + [f"- {k}: {v}" for k, v in seeds.items()] + [""]
    lines += ["## Run times", ""] + [f"- {k}: {v:.2f} s" for k, v in timings.items()] + [""]
    lines += ["## Versions", ""] + [f"- {k} {v}" for k, v in versions().items()] + [""]
    path = Path(out) / "report.md"
    path.write_text("\n".join(lines))
    return path
