"""The README's code: every Python block runs on its own, as a reader pastes it into a
fresh interpreter; the shell blocks install things and are not run here."""

from pathlib import Path
import re
import subprocess
import sys

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
BLOCKS = re.findall(r"^```(\w*)\n(.*?)^```", README.read_text(), re.DOTALL | re.MULTILINE)
PYTHON = [code for lang, code in BLOCKS if lang == "python"]
# what each block's results must satisfy (checked after the block, in its namespace)
CHECKS = {"HydroFlux(": "assert len(exact.fixed_points(hydro)) == 3  # Fig. 4 is bistable\n"}


def test_the_blocks_are_python_shell_or_a_diagram():
    assert len(PYTHON) >= 3
    for lang, code in BLOCKS:
        assert lang in ("python", "bash", ""), lang
        if lang == "bash":  # every shell block installs the package first: not run by the suite
            assert "pip install" in code, code
        if lang == "":  # the layout diagram
            assert "->" in code and "import" not in code, code


@pytest.mark.parametrize("index", range(len(PYTHON)))
def test_each_python_block_runs_on_its_own(index, tmp_path):
    code = PYTHON[index]
    check = "".join(c for key, c in CHECKS.items() if key in code)
    done = subprocess.run([sys.executable, "-c", code + "\n" + check], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "Traceback" not in done.stderr and done.stdout.strip(), done.stderr[-3000:]
