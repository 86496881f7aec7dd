"""Writing results: tidy tables, figures in PNG and PDF, and a short Markdown report with
parameters, seeds, package versions and run times.

Every file is written atomically (a temporary file in the same folder, then
``os.replace``), so a file under its final name is always complete. While a scene writes
its folder, the folder holds a file ``INCOMPLETE``; it is removed after ``report.md``,
which is written last. A folder with ``INCOMPLETE`` in it was interrupted while being
written: rerun the scene (its stages come from the cache).
"""

from importlib import metadata
import os
from pathlib import Path
import platform
import tempfile

_UMASK = os.umask(0o022)
os.umask(_UMASK)
PACKAGES = ("sanddemon", "numpy", "scipy", "numba", "sdeint", "pandas", "matplotlib")
MARKER = "INCOMPLETE"


def versions():
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def atomic_write(path, write):
    """Call ``write(tmp_path)`` on a temporary file beside ``path`` (hidden, with the same
    extension, so writers that go by the extension work), then rename it to ``path``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; outputs are ordinary files
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


class OutputFolder:
    """The folder a scene writes, with atomic writers; ``files`` lists what was written."""

    def __init__(self, path):
        self.path = Path(path)
        self.files = []

    def __truediv__(self, name):
        return self.path / name

    def table(self, df, name):
        """Write a DataFrame as CSV (no index)."""
        atomic_write(self.path / name, lambda tmp: df.to_csv(tmp, index=False))
        self.files.append(name)
        return name

    def figure(self, fig, stem):
        """Write a matplotlib Figure as ``stem.png`` (150 dpi) and ``stem.pdf``."""
        names = [f"{stem}.png", f"{stem}.pdf"]
        atomic_write(self.path / names[0], lambda tmp: fig.savefig(tmp, format="png", dpi=150))
        atomic_write(self.path / names[1], lambda tmp: fig.savefig(tmp, format="pdf"))
        self.files += names
        return names

    def file(self, name, write):
        """Write any file: ``write(path)`` writes it (atomically renamed into place)."""
        atomic_write(self.path / name, write)
        self.files.append(name)
        return name

    def text(self, name, content):
        """Write a text file (UTF-8)."""
        atomic_write(self.path / name, lambda tmp: Path(tmp).write_text(content, encoding="utf-8"))
        self.files.append(name)
        return name

    def begin(self, what):
        """Mark the folder as being written (and sweep temporary files an interrupted
        run left behind)."""
        self.path.mkdir(parents=True, exist_ok=True)
        for stale in self.path.glob(".*.tmp*"):
            stale.unlink(missing_ok=True)
        atomic_write(self.path / MARKER, lambda tmp: Path(tmp).write_text(
            f"{what} is writing this folder or was interrupted while writing it; its files may mix two runs. "
            "Rerun it: stages that finished come from the cache.\n", encoding="utf-8"))

    def finish(self):
        (self.path / MARKER).unlink(missing_ok=True)


def save_figure(fig, out, stem):
    """Write ``fig`` as PNG and PDF into ``out`` (a folder path or OutputFolder), atomically."""
    folder = out if isinstance(out, OutputFolder) else OutputFolder(out)
    return [folder.path / n for n in folder.figure(fig, stem)]


def report_text(title, sections, params, timings, seeds=None):
    """The Markdown report; ``sections``: list of (heading, markdown text)."""
    lines = [f"# {title}", ""]
    for head, text in sections:
        lines += [f"## {head}", "", text.rstrip(), ""]
    lines += ["## Parameters", ""] + [f"- `{k}` = {v!r}" for k, v in params.items()] + [""]
    if seeds:
        lines += ["## Seeds", ""] + [f"- {k}: {v}" for k, v in seeds.items()] + [""]
    lines += ["## Run times", ""] + [f"- {k}: {v:.2f} s" for k, v in timings.items()] + [""]
    lines += ["## Versions", ""] + [f"- {k} {v}" for k, v in versions().items()] + [""]
    return "\n".join(lines)
