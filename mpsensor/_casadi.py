"""The CasADi helpers shared by the modules that build NLPs (private).

CasADi's JIT writes its generated C source to the *working directory*, so
every JIT build runs inside :func:`in_jit_dir` (the system temporary folder;
CasADi removes its files when the functions are destroyed).  The ``chdir``
is process-wide: JIT builds are not thread-safe.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from typing import Any

__all__ = ["in_jit_dir", "jit_options"]

_JIT: dict[str, Any] | None = None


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
