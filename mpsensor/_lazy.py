"""Lazy package namespaces (PEP 562), written once (layer 0, private).

``mpsensor``, ``mpsensor.sim`` and ``mpsensor.sweep`` re-export the public
names of their modules but import a module only when one of its names is
first used, so that ``import mpsensor`` is cheap and importing one leaf (say
``mpsensor.sim.records``) does not import its siblings.
"""

from __future__ import annotations

import importlib
import importlib.util
import types
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_namespace"]


def lazy_namespace(
    package: str, names: Mapping[str, str], namespace: dict[str, Any]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of a package that re-exports lazily.

    Parameters
    ----------
    package : str
        The package's name (for the error message).
    names : Mapping
        Exported name -> the module that defines it.
    namespace : dict
        The package's ``globals()``; a name, once loaded, is stored there.
        A name that is not exported but is a submodule imports it.

    Returns
    -------
    (__getattr__, __dir__)
    """

    def __getattr__(name: str) -> Any:
        module = names.get(name)
        if module is None:
            # a submodule not imported yet (``import pkg`` then ``pkg.sub``), as
            # with an eager ``__init__`` that imported it
            if not name.startswith("_") and importlib.util.find_spec(f"{package}.{name}"):
                return importlib.import_module(f"{package}.{name}")
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        # the exports, the submodules and the private names; not what the package's
        # own module imported for itself (``annotations``, ``lazy_namespace``)
        public = set(names) | set(namespace.get("__all__", ()))
        own = {
            n
            for n, v in namespace.items()
            if n in public or n.startswith("_") or isinstance(v, types.ModuleType)
        }
        return sorted(own | set(names))

    return __getattr__, __dir__
