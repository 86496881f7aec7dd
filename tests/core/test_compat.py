"""The names of the flat layout keep working: every old module path imports, with a
DeprecationWarning naming the new one, and gives the very objects of the new modules;
every name ``reduced`` exports is the object of the module that defines it."""

import importlib
import sys

import pytest

import reduced


def _fresh_import(old):
    """Import ``old`` as a first import would (so that it warns), restoring sys.modules."""
    saved = sys.modules.pop(old, None)
    try:
        with pytest.warns(DeprecationWarning, match=old.replace(".", r"\.") + " moved to"):
            return importlib.import_module(old)
    finally:
        if saved is not None:
            sys.modules[old] = saved


@pytest.mark.parametrize("old", sorted(reduced.MOVED))
def test_every_old_module_path_gives_the_new_objects(old):
    alias = _fresh_import(old)
    targets = [importlib.import_module(t) for t in reduced.MOVED[old]]
    if len(targets) == 1:
        assert alias is targets[0]
    names = {n for t in targets for n in dir(t) if not n.startswith("_")}
    assert names <= set(dir(alias))
    for name in names:
        owner = next(t for t in targets if hasattr(t, name))
        assert getattr(alias, name) is getattr(owner, name)


def test_an_old_path_refuses_a_name_it_never_had():
    alias = _fresh_import("reduced.switching")  # split between two modules
    with pytest.raises(AttributeError, match="reduced.core.switching"):
        alias.no_such_name


def test_the_exported_names_are_the_defining_modules_objects():
    from reduced import _EXPORTS, _MODULES

    for name, module in _EXPORTS.items():
        assert getattr(reduced, name) is getattr(importlib.import_module(module), name)
    for name, module in _MODULES.items():
        assert getattr(reduced, name) is importlib.import_module(module)
    with pytest.raises(AttributeError, match="no_such_name"):
        reduced.no_such_name


def test_a_renamed_function_and_keyword_warn_with_the_new_name():
    from reduced.core.compat import renamed, renamed_keywords

    @renamed_keywords({"old": "new"})
    def twice(new=1):
        """Twice new."""
        return 2 * new

    former = renamed(twice, "thrice")
    with pytest.warns(DeprecationWarning, match="thrice was renamed twice"):
        assert former(new=4) == 8
    with pytest.warns(DeprecationWarning, match="'old' was renamed 'new'"):
        assert twice(old=3) == 6
    with pytest.raises(TypeError, match="both 'old'"):
        twice(old=3, new=3)
    assert former.__name__ == "thrice" and "Deprecated" in former.__doc__ and twice.__doc__ == "Twice new."
