"""The CasADi helpers shared by the modules that build NLPs (private).

CasADi objects are expensive to build and cheap to call: every module keeps
them in the one cache of :func:`build_once`.  CasADi's JIT writes its C
source to the working directory, so JIT builds run inside :func:`in_jit_dir`
(a process-wide ``chdir``: not thread-safe).  Its ``"shell"`` compiler runs a
command line built from the options, so user options pass through
:func:`check_solver_options` first.
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from typing import Any, TypeVar

from mpsensor._validation import fail

__all__ = [
    "JIT_COMPILERS",
    "JIT_PLUGINS",
    "JIT_FLAGS",
    "build_once",
    "check_solver_options",
    "clear_cache",
    "in_jit_dir",
    "jit_options",
]

#: CasADi JIT compiler plugins a user may name (option ``compiler``).
JIT_PLUGINS: tuple[str, ...] = ("shell",)
#: C compilers the ``"shell"`` plugin may run (``jit_options["compiler"]``).
JIT_COMPILERS: tuple[str, ...] = ("gcc", "cc", "clang")
#: Compiler flags a user may pass (``jit_options["flags"]``).
JIT_FLAGS: tuple[str, ...] = ("-O0", "-O1", "-O2", "-O3", "-Os", "-march=native", "-ffast-math")
#: Keys of ``jit_options`` a user may set.
_JIT_OPTION_KEYS = ("compiler", "flags", "verbose")
#: A plain option name (what CasADi and its plugins use).
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*$")

_JIT: dict[str, Any] | None = None
_CACHE: dict[str, OrderedDict[Hashable, Any]] = {}

T = TypeVar("T")


def build_once(kind: str, key: Hashable, build: Callable[[], T], *, max_size: int = 16) -> T:
    """The object built for ``(kind, key)``, built by ``build()`` on first use.

    Each ``kind`` keeps at most ``max_size`` objects; the least recently used
    is dropped first.  An exception in ``build`` caches nothing.

    Parameters
    ----------
    kind : str
        What is built (``"placement_nlp"``, ``"mpc_nlp"``, ``"rootfinder"``).
    key : hashable
        Everything the built object depends on.
    build : callable
        ``build() -> object``.
    max_size : int
        Objects kept of this kind.
    """
    cache = _CACHE.setdefault(kind, OrderedDict())
    if key in cache:
        cache.move_to_end(key)
        return cache[key]
    obj = build()
    cache[key] = obj
    while len(cache) > max_size:
        cache.popitem(last=False)
    return obj


def clear_cache(kind: str | None = None) -> None:
    """Forget the built objects of one kind (all kinds if ``None``)."""
    if kind is None:
        _CACHE.clear()
    else:
        _CACHE.pop(kind, None)


@contextlib.contextmanager
def in_jit_dir() -> Iterator[None]:
    """Run a CasADi construction with the temporary folder as working directory."""
    here = os.getcwd()
    os.chdir(tempfile.gettempdir())
    try:
        yield
    finally:
        os.chdir(here)


def jit_options() -> dict[str, Any]:
    """CasADi ``Function``/``nlpsol`` options that JIT-compile with the system C
    compiler when one works here (probed once), else ``{}`` (CasADi's virtual
    machine).  Use them inside :func:`in_jit_dir`."""
    global _JIT
    if _JIT is None:
        import casadi as ca

        opts = {
            "jit": True,
            "compiler": "shell",
            "jit_options": {"flags": ["-O2"], "directory": tempfile.gettempdir() + os.sep},
        }
        try:
            x = ca.SX.sym("x")
            with in_jit_dir():
                ca.Function("mpsensor_jit_probe", [x], [x * x], opts)(1.0)
            _JIT = opts
        except Exception:  # no working compiler: fall back to the VM
            _JIT = {}
    return dict(_JIT)


def check_solver_options(name: str, options: Any) -> dict[str, Any]:
    """User options for a CasADi solver, checked: a copy as a plain dict.

    Option names must be plain names (letters, digits, ``_`` and ``.``).
    The JIT keys are restricted, at every nesting level: ``jit`` and
    ``jit_cleanup`` must be booleans, ``compiler`` one of
    :data:`JIT_PLUGINS`, ``jit_options`` a table with at most ``compiler``
    (one of :data:`JIT_COMPILERS`), ``flags`` (from :data:`JIT_FLAGS`) and
    ``verbose`` (a boolean); ``jit_temp_suffix`` must be a boolean.  Any other
    value of these keys (a path, a command line) is rejected, so no option
    can make CasADi run a program of the caller's choosing.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    options : dict or None

    Returns
    -------
    dict

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming ``name`` (and the offending key).
    """
    if options is None:
        return {}
    if not isinstance(options, dict):
        fail(name, "must be a dict of solver options or None", options)
    _check_options(name, options)
    return dict(options)


def _check_options(path: str, options: dict[Any, Any]) -> None:
    for key, value in options.items():
        where = f"{path}[{key!r}]"
        if not isinstance(key, str) or not _NAME.match(key):
            fail(path, "option names must be plain names (letters, digits, _ and .)", key)
        base = key.rsplit(".", 1)[-1]
        if base in ("jit", "jit_cleanup", "jit_temp_suffix"):
            if not isinstance(value, bool):
                fail(where, "must be True or False", value)
        elif base == "compiler":
            if value not in JIT_PLUGINS:
                fail(where, f"must be one of {', '.join(map(repr, JIT_PLUGINS))}", value)
        elif base == "jit_options":
            _check_jit_options(where, value)
        elif isinstance(value, dict):
            _check_options(where, value)


def _check_jit_options(path: str, value: Any) -> None:
    if not isinstance(value, dict):
        fail(path, "must be a dict", value)
    for key, item in value.items():
        if key not in _JIT_OPTION_KEYS:
            fail(path, f"may only hold {', '.join(_JIT_OPTION_KEYS)}", key)
        if key == "compiler" and item not in JIT_COMPILERS:
            fail(f"{path}['compiler']", f"must be one of {', '.join(JIT_COMPILERS)}", item)
        if key == "flags":
            flags = [item] if isinstance(item, str) else item
            if not isinstance(flags, (list, tuple)) or any(f not in JIT_FLAGS for f in flags):
                fail(f"{path}['flags']", f"must be flags from {', '.join(JIT_FLAGS)}", item)
        if key == "verbose" and not isinstance(item, bool):
            fail(f"{path}['verbose']", "must be True or False", item)
