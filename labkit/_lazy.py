"""Packages that import each public name from its submodule on first use.

``labkit.rig`` and ``labkit.display`` export names from many submodules, and some of those
import heavy libraries (numba for the rig's kernel, python-control for a transfer function's
LaTeX). A package made lazy by :func:`lazy_package` imports a submodule only when one of its
names is first asked for, so that ``labkit.rig.is_virtual`` or ``labkit.display.number``
costs only its own submodule. ``from labkit.rig import replay`` and ``labkit.rig.replay``
behave as before: each gives the function.
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Mapping

__all__ = ["lazy_package"]


class _LazyPackage(types.ModuleType):
    """A package whose names (``_LAZY_NAMES``: name → submodule) are imported on first use.

    A submodule named as one of the package's names (``labkit.rig.replay``, the module of
    the function ``replay``) does not hide the name when it is imported.
    """

    def __getattr__(self, name: str):
        where = self.__dict__.get("_LAZY_NAMES", {})
        if name not in where:
            raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{self.__name__}.{where[name]}"), name)
        self.__dict__[name] = value
        return value

    def __setattr__(self, name: str, value) -> None:
        if isinstance(value, types.ModuleType) and name in self.__dict__.get("_LAZY_NAMES", {}):
            return  # the import system binding the submodule: the package's name is the function
        super().__setattr__(name, value)

    def __dir__(self) -> list[str]:
        return sorted({*self.__dict__, *self.__dict__.get("_LAZY_NAMES", {})})


def lazy_package(name: str, where: Mapping[str, str]) -> None:
    """Make the package ``name`` import each of ``where``'s names from its submodule on first use.

    Parameters
    ----------
    name : str
        The package (its ``__init__`` calls this with ``__name__``).
    where : mapping
        Public name → the submodule that defines it (relative: ``"replay"`` for
        ``labkit.rig.replay``).
    """
    module = sys.modules[name]
    module.__dict__["_LAZY_NAMES"] = dict(where)
    module.__class__ = _LazyPackage
