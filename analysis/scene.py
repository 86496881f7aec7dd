"""Scenes: a TOML file naming the system, the models' settings and the outputs wanted.

A scene has top-level ``name``, ``description`` and ``outputs`` (a list of output names,
see ``sanddemon scenes``), and sections of settings: ``[system]`` (the fields of
``reduced.System``) and one section per component (``[profile]``, ``[bifurcation]``,
``[hopping]``, ...). A ``[quick]`` table holds overrides, section by section, for the
scene's quick variant.

The schema (:data:`SCHEMA`, one :class:`Field` per key, declared by the module that uses
the section with :func:`register_section`) owns every default: :func:`settings` returns
the fully resolved settings, every key of every section present, so that what a stage
computes from, and what its cache key hashes, is the same dictionary. Every key and value
of a scene is checked against the schema (types, ranges, list entries, cross-key rules)
before any work starts; a bad one raises ``ValueError`` naming it.
"""

from dataclasses import dataclass
import copy
from importlib import resources
import math
from pathlib import Path
import re
import tomllib

from reduced import System

_KINDS = {"int": (int,), "float": (int, float), "str": (str,), "bool": (bool,), "list": (list,)}
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*\Z")  # a scene name is also a folder name


@dataclass(frozen=True)
class Field:
    """One setting.

    Attributes
    ----------
    kind : {"int", "float", "str", "bool", "list"}
    default : object
        The value when the scene does not set the key. ``None`` means "derived": the doc
        says from what (e.g. the system's width).
    doc : str
        What the setting means (the scene-file reference is generated from it).
    lo, hi, lo_open, hi_open : bounds for numbers (and for list entries through ``item``)
    choices : tuple, optional
        Allowed values of a string (or of each entry of a list).
    item : Field, optional
        The field every entry of a list must satisfy.
    min_items : int
        Shortest allowed list.
    """

    kind: str
    default: object = None
    doc: str = ""
    lo: float = None
    hi: float = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = None
    item: "Field" = None
    min_items: int = 1

    def check(self, path, value):
        """The value, cleaned (ints as float where a float is wanted), or ValueError."""
        if isinstance(value, bool) and self.kind != "bool" or not isinstance(value, _KINDS[self.kind]):
            raise ValueError(f"{path} must be of type {self.kind}, got {value!r}")
        if self.kind in ("int", "float"):
            if self.kind == "float" and not math.isfinite(value):
                raise ValueError(f"{path} must be finite, got {value!r}")
            if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
                raise ValueError(f"{path} must be {'>' if self.lo_open else '>='} {self.lo}, got {value!r}")
            if self.hi is not None and (value >= self.hi if self.hi_open else value > self.hi):
                raise ValueError(f"{path} must be {'<' if self.hi_open else '<='} {self.hi}, got {value!r}")
        if self.kind == "list":
            if len(value) < self.min_items:
                raise ValueError(f"{path} must hold at least {self.min_items} entr{'y' if self.min_items == 1 else 'ies'}, "
                                 f"got {value!r}")
            if self.item is not None:
                value = [self.item.check(f"{path}[{i}]", v) for i, v in enumerate(value)]
        if self.choices is not None and self.kind != "list" and value not in self.choices:
            raise ValueError(f"{path}: {value!r} is not one of {sorted(self.choices)}")
        return float(value) if self.kind == "float" else value

    def describe(self):
        """Type and range in words, for the reference."""
        text = self.kind if self.item is None else f"list of {self.item.describe()}"
        if self.lo is not None or self.hi is not None:
            left = "(" if self.lo_open or self.lo is None else "["
            right = ")" if self.hi_open or self.hi is None else "]"
            text += f" in {left}{'-inf' if self.lo is None else f'{self.lo:g}'}, {'inf' if self.hi is None else f'{self.hi:g}'}{right}"
        if self.choices is not None:
            text += " (one of " + ", ".join(map(repr, self.choices)) + ")"
        return text


@dataclass(frozen=True)
class Section:
    """A scene section: its fields, what it is for, and rules across its keys
    (callables ``rule(body) -> message or None`` on the resolved section)."""

    fields: dict
    doc: str = ""
    rules: tuple = ()


def positive_float(default, doc="", **kw):
    return Field("float", default, doc, lo=0.0, lo_open=True, **kw)


def seed_field(default, doc="seed of the SeedSequence the section's random streams are spawned from"):
    return Field("int", default, doc, lo=0)


_SYSTEM = System()
SCHEMA = {
    "system": Section({
        "r": positive_float(_SYSTEM.r, "disc radius"),
        "e": Field("float", _SYSTEM.e, "normal coefficient of restitution", lo=0.0, lo_open=True, hi=1.0),
        "v_b": positive_float(_SYSTEM.v_b, "speed of the sawtooth floor"),
        "g": positive_float(_SYSTEM.g, "acceleration of gravity"),
        "W": positive_float(_SYSTEM.W, "width of one compartment (the paper's half-width)"),
        "S": positive_float(_SYSTEM.S, "effective opening of the slit"),
    }, "the parameters of reduced.System (m = 1)"),
    "executor": Section({
        "scheduler": Field("str", "", "Dask scheduler address; empty: local processes"),
        "max_workers": Field("int", 0, "local worker processes; 0: min(4, cores)", lo=0),
    }, "where replicas run (not part of any result: a seed gives the same tables on every executor)"),
}
TOP = {"name": Field("str"), "description": Field("str"), "outputs": Field("list", item=Field("str"))}


def register_section(name, fields, doc="", rules=()):
    """Declare a scene section: its fields (with their defaults) and cross-key rules.
    Each study module declares its own."""
    if name in SCHEMA:
        raise ValueError(f"scene section [{name}] is declared twice")
    SCHEMA[name] = Section(dict(fields), doc, tuple(rules))


def _validate_sections(data, where=""):
    out = {}
    for section, body in data.items():
        path = f"{where}{section}"
        if section not in SCHEMA:
            raise ValueError(f"unknown section [{path}]; known: {sorted(SCHEMA)}")
        if not isinstance(body, dict):
            raise ValueError(f"[{path}] must be a table")
        fields = SCHEMA[section].fields
        clean = {}
        for key, value in body.items():
            if key not in fields:
                raise ValueError(f"unknown key {path}.{key}; known: {sorted(fields)}")
            clean[key] = fields[key].check(f"{path}.{key}", value)
        out[section] = clean
    return out


def resolve(given):
    """Every section of the schema with its defaults, overridden by ``given`` (already
    validated key by key); the sections' cross-key rules are checked on the result."""
    out = {}
    for name, sec in SCHEMA.items():
        body = {k: copy.deepcopy(f.default) for k, f in sec.fields.items()}
        body.update(copy.deepcopy(given.get(name, {})))
        for rule in sec.rules:
            msg = rule(body)
            if msg:
                raise ValueError(f"[{name}] {msg}")
        out[name] = body
    return out


def validate(data, *, outputs_known):
    """Check a parsed scene; return it with its ``settings`` and ``quick`` overrides."""
    data = copy.deepcopy(data)
    scene = {}
    for key in ("name", "description", "outputs"):
        if key in data:
            scene[key] = TOP[key].check(key, data.pop(key))
    if "name" not in scene or "outputs" not in scene:
        raise ValueError("a scene needs a name and a list of outputs")
    if not NAME.match(scene["name"]):
        raise ValueError(f"name must be letters, digits, '.', '_' or '-' (it names the output folder), "
                         f"got {scene['name']!r}")
    for item in scene["outputs"]:
        if item not in outputs_known:
            raise ValueError(f"outputs: unknown output {item!r}; known: {sorted(outputs_known)}")
    quick = data.pop("quick", {})
    if not isinstance(quick, dict):
        raise ValueError("[quick] must be a table of sections")
    scene["settings"] = _validate_sections(data)
    scene["quick"] = _validate_sections(quick, "quick.")
    for variant, given in (("", scene["settings"]), ("quick variant: ", _merge(scene["settings"], scene["quick"]))):
        try:
            resolved = resolve(given)
        except ValueError as err:
            raise ValueError(f"{variant}{err}") from None
        try:  # a System refuses a combination of keys (D overflows, ...): name the section
            System(**resolved["system"])
        except ValueError as err:
            raise ValueError(f"{variant}[system]: {err}") from None
    return scene


def _merge(base, over):
    out = copy.deepcopy(base)
    for section, body in over.items():
        out.setdefault(section, {}).update(body)
    return out


def settings(scene, *, quick=False):
    """The scene's fully resolved settings (every key of every section), with the quick
    overrides applied if asked."""
    return resolve(_merge(scene["settings"], scene["quick"]) if quick else scene["settings"])


def builtin_names():
    folder = resources.files("analysis") / "scenes"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_path(name):
    return resources.files("analysis") / "scenes" / f"{name}.toml"


def load(name_or_path, *, outputs_known):
    """A built-in scene by name, or a TOML file by path, validated."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists() or "/" in str(name_or_path):
        if not p.is_file():
            raise ValueError(f"scene file {str(p)!r} does not exist (or is not a file); built-in scenes: "
                             f"{', '.join(builtin_names())}")
        try:
            text = p.read_bytes().decode("utf-8")
        except UnicodeDecodeError as err:
            raise ValueError(f"scene file {str(p)!r} is not UTF-8 text ({err.reason} at byte {err.start})") from None
        except OSError as err:
            raise ValueError(f"scene file {str(p)!r} cannot be read: {err.strerror}") from None
    elif name_or_path in builtin_names():
        text = builtin_path(name_or_path).read_text(encoding="utf-8")
    else:
        raise ValueError(f"unknown scene {name_or_path!r}; built-in scenes: {', '.join(builtin_names())}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"scene {name_or_path!r} is not valid TOML: {err}") from None
    return validate(data, outputs_known=outputs_known)
