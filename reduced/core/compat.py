"""Old module paths that keep working after a module moved.

The package moved from a flat ``reduced/`` to one folder per layer (docs/architecture.md).
A script written against an old path, ``from reduced.hydro import solve_profile``, still
runs: :func:`alias_modules` installs an import hook that answers an old path with the
module that now holds its names (or, where they went to several modules, with a module
whose attributes are looked up in those, in order), and warns once
(``DeprecationWarning``) with the new path. The hook only answers the
paths of its table, so it cannot shadow a real module.
"""

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings


class _Alias(types.ModuleType):
    """An old path: its names are those of ``targets`` (new module paths), first match."""

    def __init__(self, name, targets):
        super().__init__(name, f"moved to {', '.join(targets)}")
        self.__targets = tuple(targets)

    def __getattr__(self, attr):
        if attr.startswith("__"):
            raise AttributeError(attr)
        for target in self.__targets:
            module = importlib.import_module(target)
            if hasattr(module, attr):
                return getattr(module, attr)
        raise AttributeError(f"module {self.__name__!r} (moved to {', '.join(self.__targets)}) has no "
                             f"attribute {attr!r}")

    def __dir__(self):
        names = set()
        for target in self.__targets:
            names.update(dir(importlib.import_module(target)))
        return sorted(names)


class _Finder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def __init__(self, table):
        self.table = dict(table)

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in self.table:
            return None
        return importlib.util.spec_from_loader(fullname, self, is_package=False)

    def create_module(self, spec):
        targets = self.table[spec.name]
        warnings.warn(f"{spec.name} moved to {' and '.join(targets)}; import it from there "
                      "(the old path will be removed)", DeprecationWarning, stacklevel=4)
        if len(targets) == 1:  # the module itself, so that both paths name one object
            return importlib.import_module(targets[0])
        return _Alias(spec.name, targets)

    def exec_module(self, module):
        return None


def alias_modules(table):
    """Answer each old module path of ``table`` ({old: (new, ...)}) with an alias of the
    new modules, which are imported only when a name is looked up."""
    sys.meta_path.append(_Finder(table))


__all__ = ["alias_modules"]
