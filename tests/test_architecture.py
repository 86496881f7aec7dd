"""The architecture rules of docs/architecture.md that import-linter does not check (its
contracts in pyproject.toml check the layers and the cycles; .ci/run runs them): read
from the source with ``ast``, so a rule broken anywhere in the packages fails here with
the place that breaks it."""

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("reduced", "particles", "analysis")
MAX_FUNCTION_LINES = 100
MAX_KERNEL_ARGS = 12
MAX_ENGINE_RUN_ARGS = 8


def _modules():
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            yield ".".join(parts), path, path.name == "__init__.py", ast.parse(path.read_text(), str(path))


MODULES = list(_modules())
NAMES = {name for name, *_ in MODULES}


def _base(module, is_package, node):
    """The absolute module an ``ImportFrom`` reads from."""
    if node.level == 0:
        return node.module
    parts = module.split(".")[: len(module.split(".")) - (node.level - (1 if is_package else 0))]
    return ".".join(parts + ([node.module] if node.module else []))


def _where(path, node):
    return f"{path.relative_to(ROOT)}:{node.lineno}"


def _is_kernel(fn):
    return any("jit" in ast.unparse(d) for d in fn.decorator_list)


def test_the_rules_see_every_module():
    assert len(MODULES) > 100 and {"reduced.core.system", "particles._engine", "analysis.cli"} <= NAMES


def test_no_private_name_is_imported_from_another_module():
    """What a sibling needs is public in its module (a private module, ``_kernels.py``,
    may hold public names; importing the module itself is fine)."""
    bad = []
    for module, path, is_pkg, tree in MODULES:
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                base = _base(module, is_pkg, node)
                for alias in node.names:
                    private = alias.name.startswith("_") and not alias.name.startswith("__")
                    if private and f"{base}.{alias.name}" not in NAMES:
                        bad.append(f"{_where(path, node)} imports {alias.name} from {base}")
    assert not bad, "\n".join(bad)


def test_analysis_reaches_no_private_module():
    """The orchestration layer calls the public entry points, never a kernel module."""
    bad = []
    for module, path, is_pkg, tree in MODULES:
        if not module.startswith("analysis"):
            continue
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.ImportFrom):
                base = _base(module, is_pkg, node)
                targets = [base] + [f"{base}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for t in targets:
                if t.split(".")[0] in ("reduced", "particles") and any(p.startswith("_") for p in t.split(".")):
                    bad.append(f"{_where(path, node)} imports {t}")
    assert not bad, "\n".join(bad)


def test_no_function_is_longer_than_a_screenful_or_two():
    bad = [f"{_where(path, node)} {node.name}: {node.end_lineno - node.lineno + 1} lines"
           for _, path, _, tree in MODULES for node in ast.walk(tree)
           if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
           and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES]
    assert not bad, "\n".join(bad)


def test_numba_kernels_take_bundles_not_long_argument_lists():
    bad = []
    for module, path, _, tree in MODULES:
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and _is_kernel(node):
                n = len(node.args.posonlyargs) + len(node.args.args)
                limit = MAX_ENGINE_RUN_ARGS if (module, node.name) == ("particles._engine", "run") else MAX_KERNEL_ARGS
                if n > limit:
                    bad.append(f"{_where(path, node)} {node.name}: {n} positional arguments (at most {limit})")
    assert not bad, "\n".join(bad)


# modules that turn bytes into objects by running what the bytes name
UNPICKLERS = {"pickle", "_pickle", "cPickle", "dill", "cloudpickle", "joblib", "shelve", "marshal", "jsonpickle"}


def test_no_file_io_can_run_code_it_reads():
    """The cache and every file the packages read hold data, never pickles: no module
    imports an unpickler, and every ``np.load`` passes ``allow_pickle=False`` (a planted
    pickle is then refused by numpy). Dask's own transport is not file I/O and is not
    imported here."""
    bad = []
    for module, path, is_pkg, tree in MODULES:
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                bad += [f"{_where(path, node)} imports {a.name}" for a in node.names
                        if a.name.split(".")[0] in UNPICKLERS]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module.split(".")[0] in UNPICKLERS:
                bad.append(f"{_where(path, node)} imports from {node.module}")
            elif isinstance(node, ast.Attribute) and node.attr in ("read_pickle", "to_pickle"):
                bad.append(f"{_where(path, node)} calls {node.attr}")
            elif isinstance(node, ast.Call):
                name = ast.unparse(node.func)
                pickle_kw = [k for k in node.keywords if k.arg == "allow_pickle"]
                if any(not (isinstance(k.value, ast.Constant) and k.value.value is False) for k in pickle_kw):
                    bad.append(f"{_where(path, node)} {name}(allow_pickle=...) not False")
                if name in ("np.load", "numpy.load") and not pickle_kw:
                    bad.append(f"{_where(path, node)} {name} without allow_pickle=False")
    assert not bad, "\n".join(bad)


def test_the_import_contracts_hold():
    """The layers and the absence of cycles (import-linter's contracts in pyproject.toml)."""
    out = subprocess.run([str(Path(sys.executable).with_name("lint-imports")), "--no-cache", "--no-logo"],
                         cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
