"""The README's tour runs as written."""

from pathlib import Path
import re

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_python_blocks_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert len(blocks) >= 2
    namespace = {}
    exec(compile("\n".join(blocks), str(README), "exec"), namespace)
    assert len(namespace["exact"].fixed_points(namespace["hydro"])) == 3  # Fig. 4 is bistable
