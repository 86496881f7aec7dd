"""The stage graph: what each output needs, computed once and cached by everything it
depends on.

A *stage* is a function of (a) the scene settings it declares it reads, (b) the values of
the stages it depends on and (c) the code that computes it. Its cache key is the hash of

- its name and the resolved values of the settings it reads (``reads``: "section" or
  "section.key"; defaults come from the scene schema, so changing a default changes the
  key),
- the identity of its code: the package version and the source of the module that
  defines the stage and of every first-party module it imports, directly or through
  others (found by reading the imports of each source file, function bodies included),
- its dependencies' keys,

so a rerun recomputes nothing, changing one setting or one line of a kernel the stage
uses recomputes exactly the stages that depend on it, and nothing stale is ever served.
A process runs the code it imported, not the code on disk: a stage or task whose code
was edited after the process started is computed but not stored, with a warning.
An *output* names the stages it needs and a writer that turns their values into files
and a paragraph of the report; writers are cheap and always run.

Stage values are stored as data, never as pickles (``analysis.codec``): one ``.npz``
archive per entry, ``<cache>/stages/<name>-<key>.npz``, its arrays read with
``allow_pickle=False`` and a JSON manifest that declares every array's dtype and shape,
under a SHA-256 digest, written atomically. A value of a type without a codec is
refused when stored, naming the stage. An entry that is truncated, altered, foreign or
fails its checks is deleted and recomputed with a warning, never trusted. Entries of the
old pickle format (``*.pkl``) are never opened: a run reports them once and recomputes
their stages. A cache folder that cannot be written makes the run go uncached, with one
warning; an entry that cannot be written (a full disk) is skipped with one.
"""

import ast
from dataclasses import dataclass, field
from functools import lru_cache
import hashlib
from importlib import metadata
import importlib.util
import os
from pathlib import Path
import tempfile
import time
import warnings

from reduced.core.cache import cache_dir, make_key

from . import codec

FIRST_PARTY = ("reduced", "particles", "analysis")


@dataclass(frozen=True)
class Stage:
    name: str
    func: object
    needs: tuple = ()
    reads: tuple = ()        # "section" or "section.key"


@dataclass(frozen=True)
class Output:
    name: str
    needs: tuple
    writer: object
    doc: str = ""


STAGES = {}
OUTPUTS = {}


def stage(name, *, needs=(), reads=()):
    """Register ``func(settings, deps, ctx) -> value`` as a stage. ``settings`` holds, per
    section, the keys listed in ``reads`` (a bare section name reads all its keys)."""
    def deco(func):
        STAGES[name] = Stage(name, func, tuple(needs), tuple(reads))
        return func
    return deco


def output(name, *, needs, doc=""):
    """Register ``writer(values, out, settings) -> (files, report_text)`` as an output;
    ``out`` is an :class:`analysis.report.OutputFolder`."""
    def deco(func):
        OUTPUTS[name] = Output(name, tuple(needs), func, doc)
        return func
    return deco


def plan(outputs):
    """Stages needed by ``outputs``, dependencies first."""
    order, seen = [], set()

    def visit(name, chain=()):
        if name in chain:
            raise ValueError(f"stage cycle: {' -> '.join(chain + (name,))}")
        if name in seen:
            return
        for dep in STAGES[name].needs:
            visit(dep, chain + (name,))
        seen.add(name)
        order.append(name)

    for out in outputs:
        for name in OUTPUTS[out].needs:
            visit(name)
    return order


def subset(settings, reads):
    """The part of the resolved ``settings`` a stage reads, as {section: {key: value}}."""
    sub = {}
    for path in reads:
        section, _, key = path.partition(".")
        body = settings[section]
        if key:
            sub.setdefault(section, {})[key] = body[key]
        else:
            sub[section] = dict(sorted(body.items()))
    return sub


# -- the identity of the code a stage runs ------------------------------------------------

def _source(module):
    """Source bytes of a first-party module (a hook for tests)."""
    return Path(importlib.util.find_spec(module).origin).read_bytes()


def _is_first_party(name):
    return name.split(".")[0] in FIRST_PARTY


def _find(name):
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return None
    return spec if spec is not None and spec.origin and spec.origin.endswith(".py") else None


@lru_cache(maxsize=None)
def _imports(module):
    """First-party modules ``module`` imports anywhere in its source (parents included,
    since importing ``a.b`` runs ``a/__init__.py``)."""
    spec = _find(module)
    if spec is None:
        return frozenset()
    is_pkg = spec.submodule_search_locations is not None
    package = module if is_pkg else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(_source(module))):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module
            names = [base] + [f"{base}.{a.name}" for a in node.names]
        for name in names:
            if name and _is_first_party(name) and _find(name) is not None:
                parts = name.split(".")
                found.update(".".join(parts[:k]) for k in range(1, len(parts) + 1))
    found.discard(module)
    return frozenset(m for m in found if _find(m) is not None)


def code_modules(module):
    """``module`` and every first-party module it imports, transitively (sorted)."""
    seen, todo = set(), [module]
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            todo.extend(_imports(m))
    return sorted(seen)


def _version():
    try:
        return metadata.version("sanddemon")
    except metadata.PackageNotFoundError:  # pragma: no cover - run from a bare checkout
        return "unknown"


def code_identity(module):
    """Hash of the package version and the source of ``module`` and all it imports."""
    h = hashlib.sha256(_version().encode())
    for m in code_modules(module):
        h.update(m.encode() + b"\0" + hashlib.sha256(_source(m)).digest())
    return h.hexdigest()


# -- code edited while this process runs ----------------------------------------------
# A key hashes the source on disk, but a process runs the source it imported. Whatever
# was changed after the process started may differ from what it runs, so a result that
# depends on it is not stored (nor served: a key from edited source names code that ran
# nowhere yet).

def _process_start():
    """When this process began to run the project's code: the import of ``reduced``
    (which every first-party package imports first, or nearly) or of this module, the
    earlier. Not the process's own start: a process that execs long after it was
    forked (``bash -c 'pip install . && sanddemon run'`` execs the last command in the
    shell's process) would see every file written in between as edited. Forked workers
    inherit it with the modules their parent loaded."""
    import reduced

    return min(reduced.IMPORTED_AT, time.time()) - 0.02  # clock resolution: err towards "edited"


_STARTED = _process_start()
_WARNED = set()


def _modified(module):
    """Modification time of a first-party module's source, None if it is gone (a hook
    for tests)."""
    spec = _find(module)
    try:
        return os.stat(spec.origin).st_mtime if spec is not None else None
    except OSError:
        return None


def edited_since_start(module):
    """The first-party modules of ``module``'s identity whose source was changed (or
    removed) after this process started: code this process may not be running."""
    edited = []
    for m in code_modules(module):
        t = _modified(m)
        if t is None or t > _STARTED:
            edited.append(m)
    return edited


def _cacheable(module, what):
    """False, with one warning per process and module set, if ``module``'s code was
    edited after this process started."""
    edited = edited_since_start(module)
    if edited and tuple(edited) not in _WARNED:
        _WARNED.add(tuple(edited))
        names = ", ".join(edited[:3]) + (f" and {len(edited) - 3} more modules" if len(edited) > 3 else "")
        warnings.warn(f"{names} changed after this process started: {what} is not cached, since "
                      "this process may run the code as it was; start a new process (or restart the workers) "
                      "to cache again", RuntimeWarning, stacklevel=3)
    return not edited


def stage_key(st, settings, dep_keys):
    """The cache key of stage ``st`` under the resolved ``settings``."""
    return make_key({"stage": st.name, "settings": subset(settings, st.reads),
                     "code": code_identity(st.func.__module__), "deps": list(dep_keys)})


# -- the store: data only, checked, atomic ------------------------------------------------

def _entry(path):
    """(what, key) of the entry at ``path``, from its name ``<name>-<key>.npz``: an entry
    holds both, so that one read under another name is refused."""
    name, _, key = Path(path).stem.rpartition("-")
    return ("task " if Path(path).parent.name == "tasks" else "stage ") + name, key


def _load(path):
    """(found, value): an entry that fails its checks is deleted, with a warning."""
    what, key = _entry(path)
    try:
        return True, codec.read(path, what, key)
    except FileNotFoundError:
        return False, None
    except Exception as err:  # truncated, altered, foreign or planted: recompute rather than trust it
        warnings.warn(f"{what}: the cache entry {Path(path).name} failed its checks ({type(err).__name__}: "
                      f"{str(err)[:200]}); it is recomputed", RuntimeWarning, stacklevel=3)
        try:
            Path(path).unlink(missing_ok=True)
        except OSError:
            pass
        return False, None


def _store(path, value):
    """Store ``value`` at ``path``; a value without a codec raises ``TypeError``, a write
    that fails (a full disk) warns and keeps the run going."""
    what, key = _entry(path)
    try:
        codec.write(path, value, what, key)
    except OSError as err:
        warnings.warn(f"{what} could not be stored in the cache ({err.strerror or err}); it will be recomputed "
                      "next time", RuntimeWarning, stacklevel=3)


def old_entries(folder):
    """Entries of the old pickle format (``*.pkl``) in the cache ``folder``: never opened
    (a pickle runs whatever code it names), reported once by :func:`run_stages`."""
    return sorted(p for sub in ("stages", "tasks") for p in (Path(folder) / sub).glob("*.pkl"))


def _report_old_entries(folder):
    old = old_entries(folder)
    if old:
        warnings.warn(f"the cache folder {str(folder)!r} holds {len(old)} entries of the old pickle format (*.pkl): "
                      "they are never opened (a pickle can run code) and their stages are recomputed; delete "
                      "them", RuntimeWarning, stacklevel=3)


def writable(folder):
    """True if files can be created in ``folder`` (made if missing)."""
    try:
        Path(folder).mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
        return True
    except OSError:
        return False


@dataclass
class Context:
    """What a stage may use besides its settings: the executor, run-wide options and
    the cache folder (None when caching is off), which long tasks use to keep their
    finished work and checkpoints (:func:`task_cache`)."""

    executor: object = None
    quick: bool = False
    progress: bool = True
    cache: object = None

    def map(self, func, *iterables, desc=None):
        """``[func(*args) ...]`` in order, on the executor, with a progress bar."""
        items = [list(it) for it in iterables]
        n = len(items[0]) if items else 0
        it = map(func, *items) if self.executor is None else self.executor.map(func, *items)
        if self.progress and n > 1:
            from tqdm.auto import tqdm
            it = tqdm(it, total=n, desc=desc or getattr(func, "__name__", "tasks").strip("_"), unit="task")
        return list(it)


@dataclass
class RunRecord:
    ran: list = field(default_factory=list)
    cached: list = field(default_factory=list)
    keys: dict = field(default_factory=dict)
    values: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    cache: object = None


def task_cache(cache, kind, description, module):
    """(path of the finished result, path for checkpoints) of one long task inside a
    stage, keyed by its description and the code of ``module`` (the module that runs
    it, with all it imports), or (None, None) without a cache or when that code was
    edited after this process started: a stage killed half-way keeps the tasks it
    finished and resumes the one it was running."""
    if cache is None or not _cacheable(module, f"the {kind} task"):
        return None, None
    key = make_key({"kind": kind, "code": code_identity(module), **description})[:40]
    folder = Path(cache) / "tasks"
    folder.mkdir(parents=True, exist_ok=True)
    return folder / f"{kind}-{key}.npz", folder / f"{kind}-{key}.ckpt"


def load_result(path):
    """A task's stored result, or None (absent; or failing its checks: deleted, with a warning)."""
    if path is None:
        return None
    found, value = _load(path)
    return value if found else None


def store_result(path, value):
    if path is not None:
        _store(path, value)


def usable_cache(cache):
    """The cache folder to use (None: caching off): ``cache`` False turns it off; a
    folder that cannot be written turns it off with one warning."""
    if cache is False:
        return None
    folder = cache_dir(cache)
    if not writable(folder / "stages"):
        warnings.warn(f"the cache folder {str(folder)!r} cannot be written: this run computes every stage "
                      "and caches nothing", RuntimeWarning, stacklevel=3)
        return None
    return folder


def run_stages(names, settings, ctx, *, cache=None):
    """Compute (or load) the stages ``names`` in order under the resolved ``settings``."""
    rec = RunRecord()
    folder = usable_cache(cache)
    rec.cache = folder
    if ctx.cache is None and folder is not None:
        ctx.cache = str(folder)
    if folder is not None:
        _report_old_entries(folder)
    # every key before any work: the identities are those of the code the run started
    # with, even if the source changes (or a module goes) while it runs
    for name in names:
        st = STAGES[name]
        rec.keys[name] = stage_key(st, settings, [rec.keys[d] for d in st.needs])
    for name in names:
        st = STAGES[name]
        key = rec.keys[name]
        path = None if folder is None else folder / "stages" / f"{name}-{key[:32]}.npz"
        found, value = _load(path) if path is not None else (False, None)
        if found:
            rec.cached.append(name)
        else:
            t = time.perf_counter()
            value = st.func(subset(settings, st.reads), {d: rec.values[d] for d in st.needs}, ctx)
            rec.timings[name] = time.perf_counter() - t
            if path is not None and _cacheable(st.func.__module__, f"stage {name}"):
                _store(path, value)
            rec.ran.append(name)
        rec.values[name] = value
    return rec


__all__ = ["stage", "output", "plan", "subset", "code_modules", "code_identity", "stage_key", "run_stages",
           "Context", "RunRecord", "task_cache", "load_result", "store_result", "usable_cache", "old_entries", "STAGES",
           "OUTPUTS"]
