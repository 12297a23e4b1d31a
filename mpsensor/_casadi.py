"""The CasADi helpers shared by the modules that build NLPs (private).

- :func:`build_once`: the one build-once cache.  CasADi functions and
  solvers are expensive to build (and to JIT-compile) and cheap to call, so
  every module keeps its built objects here, keyed by what determines them
  (shape, data, solver settings), with a bounded number per kind.
- :func:`jit_options` / :func:`in_jit_dir`: CasADi's JIT writes its
  generated C source to the *working directory*, so every JIT build runs
  inside :func:`in_jit_dir` (the system temporary folder; CasADi removes its
  files when the functions are destroyed).  The ``chdir`` is process-wide:
  JIT builds are not thread-safe.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from typing import Any, TypeVar

__all__ = ["build_once", "clear_cache", "in_jit_dir", "jit_options"]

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
