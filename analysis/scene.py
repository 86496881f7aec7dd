"""Scenes: a TOML file naming the system, the models' settings and the outputs wanted.

A scene has top-level ``name``, ``description`` and ``outputs`` (a list of output names,
see ``sanddemon scenes``), and sections of settings: ``[system]`` (the fields of
``reduced.System``) and one section per component (``[profile]``, ``[bifurcation]``,
``[hopping]``, ...). A ``[quick]`` table holds overrides, section by section, for the
scene's quick variant. Every key and value is checked against :data:`SCHEMA` before any
work starts; an unknown key or a value out of range raises ``ValueError`` naming it.
"""

from dataclasses import dataclass
import copy
from importlib import resources
from pathlib import Path
import tomllib

from reduced import System


@dataclass(frozen=True)
class Field:
    """One setting: its kind ("int", "float", "str", "bool", "list"), bounds and choices."""

    kind: str
    lo: float = None
    hi: float = None
    lo_open: bool = False
    choices: tuple = None

    def check(self, path, value):
        kinds = {"int": (int,), "float": (int, float), "str": (str,), "bool": (bool,), "list": (list,)}
        if isinstance(value, bool) and self.kind != "bool" or not isinstance(value, kinds[self.kind]):
            raise ValueError(f"{path} must be of type {self.kind}, got {value!r}")
        if self.kind in ("int", "float"):
            if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
                raise ValueError(f"{path} must be {'>' if self.lo_open else '>='} {self.lo}, got {value!r}")
            if self.hi is not None and value > self.hi:
                raise ValueError(f"{path} must be <= {self.hi}, got {value!r}")
        if self.choices is not None:
            items = value if self.kind == "list" else [value]
            for item in items:
                if item not in self.choices:
                    raise ValueError(f"{path}: {item!r} is not one of {sorted(self.choices)}")
        return float(value) if self.kind == "float" else value


POS = dict(lo=0.0, lo_open=True)
SEED = Field("int", lo=0)

SCHEMA = {
    "system": {k: Field("float", **POS) for k in ("r", "v_b", "g", "W", "S")} | {"e": Field("float", lo=0.0, lo_open=True, hi=1.0)},
    "profile": {"N": Field("int", lo=1), "z_max": Field("float", **POS), "n_z": Field("int", lo=2)},
    "bifurcation": {"N": Field("int", lo=1), "h_min": Field("float", lo=0.0), "h_max": Field("float", **POS),
                    "n_h": Field("int", lo=2), "n_grid": Field("int", lo=16)},
    "executor": {"scheduler": Field("str"), "max_workers": Field("int", lo=1)},
}
TOP = {"name": Field("str"), "description": Field("str"), "outputs": Field("list")}


def register_section(name, fields):
    """Declare a scene section and its fields (each study module declares its own)."""
    if name in SCHEMA:
        raise ValueError(f"scene section [{name}] is declared twice")
    SCHEMA[name] = dict(fields)


def _validate_sections(data, where=""):
    out = {}
    for section, body in data.items():
        path = f"{where}{section}"
        if section not in SCHEMA:
            raise ValueError(f"unknown section [{path}]; known: {sorted(SCHEMA)}")
        if not isinstance(body, dict):
            raise ValueError(f"[{path}] must be a table")
        fields = SCHEMA[section]
        clean = {}
        for key, value in body.items():
            if key not in fields:
                raise ValueError(f"unknown key {path}.{key}; known: {sorted(fields)}")
            clean[key] = fields[key].check(f"{path}.{key}", value)
        out[section] = clean
    return out


def validate(data, *, outputs_known):
    """Check a parsed scene; return it with a ``quick`` table (possibly empty)."""
    data = copy.deepcopy(data)
    scene = {}
    for key in ("name", "description", "outputs"):
        if key in data:
            scene[key] = TOP[key].check(key, data.pop(key))
    if "name" not in scene or "outputs" not in scene:
        raise ValueError("a scene needs a name and a list of outputs")
    for item in scene["outputs"]:
        if item not in outputs_known:
            raise ValueError(f"outputs: unknown output {item!r}; known: {sorted(outputs_known)}")
    quick = data.pop("quick", {})
    if not isinstance(quick, dict):
        raise ValueError("[quick] must be a table of sections")
    scene["settings"] = _validate_sections(data)
    scene["quick"] = _validate_sections(quick, "quick.")
    for settings in (scene["settings"], _merge(scene["settings"], scene["quick"])):
        try:
            System(**settings.get("system", {}))
        except ValueError as err:
            raise ValueError(f"system: {err}") from None
    return scene


def _merge(base, over):
    out = copy.deepcopy(base)
    for section, body in over.items():
        out.setdefault(section, {}).update(body)
    return out


def settings(scene, *, quick=False):
    """The scene's settings, with the quick overrides applied if asked."""
    return _merge(scene["settings"], scene["quick"]) if quick else copy.deepcopy(scene["settings"])


def builtin_names():
    folder = resources.files("analysis") / "scenes"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_path(name):
    return resources.files("analysis") / "scenes" / f"{name}.toml"


def load(name_or_path, *, outputs_known):
    """A built-in scene by name, or a TOML file by path, validated."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        text = p.read_text()
    elif name_or_path in builtin_names():
        text = builtin_path(name_or_path).read_text()
    else:
        raise ValueError(f"unknown scene {name_or_path!r}; built-in scenes: {', '.join(builtin_names())}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"scene {name_or_path!r} is not valid TOML: {err}") from None
    return validate(data, outputs_known=outputs_known)
