"""Old module paths and old names that keep working after a module moved or a name
changed.

The package moved from a flat ``reduced/`` to one folder per layer (docs/architecture.md).
A script written against an old path, ``from reduced.hydro import solve_profile``, still
runs: :func:`alias_modules` installs an import hook that answers an old path with the
module that now holds its names (or, where they went to several modules, with a module
whose attributes are looked up in those, in order), and warns once
(``DeprecationWarning``) with the new path. The hook only answers the
paths of its table, so it cannot shadow a real module.

A function that was renamed keeps its old name as :func:`renamed` (a wrapper that warns
and calls the new one); a parameter that was renamed keeps its old keyword through
:func:`renamed_keywords`. Both warn with the new name, every time they are used.
"""

import functools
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


def renamed(new, old):
    """The function ``new`` under its former name ``old``: calling it warns
    (``DeprecationWarning`` naming ``new``) and returns what ``new`` returns."""
    where = f"{new.__module__}.{new.__qualname__}"

    @functools.wraps(new)
    def alias(*args, **kwargs):
        warnings.warn(f"{old} was renamed {new.__name__} ({where}); the old name will be removed",
                      DeprecationWarning, stacklevel=2)
        return new(*args, **kwargs)

    alias.__name__ = alias.__qualname__ = old
    alias.__doc__ = f"Deprecated: the former name of :func:`{where}`, which see."
    del alias.__wrapped__  # the documentation shows the alias, not the new function's text
    return alias


def renamed_keywords(mapping):
    """A decorator: the keywords ``mapping`` ({old: new}) of a function still work, with a
    ``DeprecationWarning`` naming the new keyword; giving both is a ``TypeError``."""

    def decorate(f):
        @functools.wraps(f)
        def call(*args, **kwargs):
            for old, new in mapping.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{f.__qualname__}() got both {old!r} (its former name) and {new!r}")
                    warnings.warn(f"{f.__qualname__}(): the keyword {old!r} was renamed {new!r}; the old keyword "
                                  "will be removed", DeprecationWarning, stacklevel=2)
                    kwargs[new] = kwargs.pop(old)
            return f(*args, **kwargs)

        return call

    return decorate


__all__ = ["alias_modules", "renamed", "renamed_keywords"]
