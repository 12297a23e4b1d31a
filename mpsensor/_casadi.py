"""The CasADi helpers shared by the modules that build NLPs (private).

CasADi objects are expensive to build and cheap to call: every module keeps
them in the one cache of :func:`build_once`.  CasADi's JIT writes its C
source to the working directory, so JIT builds run inside :func:`in_jit_dir`
(a process-wide ``chdir``: not thread-safe).

Its ``"shell"`` compiler runs a command line through ``/bin/sh``, built from
the JIT folder's absolute path and the compiler's name.  Neither takes text
from the environment: the folder is ``mpsensor-jit-<uid>`` (mode 0700, owned
by the user, not a link) under a fixed base (:data:`JIT_BASES`; never
``TMPDIR``), its path must consist of
``[A-Za-z0-9_./-]`` only, and the compiler is an absolute path from
:data:`JIT_COMPILER_PATHS` (never a ``PATH`` look-up); when no such folder
or compiler exists, CasADi's virtual machine is used instead.

User options pass through :func:`check_solver_options`, an allow-list:
numbers, booleans and a few enumerated strings, no file, library or
compiler options unless the trusted-code switch
``MPSENSOR_TRUSTED_SOLVER_OPTIONS=1`` is set in the environment of the
process (see ``docs/guide/security.rst``).
"""

from __future__ import annotations

import contextlib
import math
import numbers
import os
import re
import stat
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from typing import Any, TypeVar

from mpsensor._validation import fail

__all__ = [
    "JIT_BASES",
    "JIT_COMPILER_PATHS",
    "JIT_COMPILERS",
    "REFUSED_OPTIONS",
    "STRING_OPTIONS",
    "TRUSTED_ENV",
    "JIT_PLUGINS",
    "JIT_FLAGS",
    "build_once",
    "check_solver_options",
    "clear_cache",
    "in_jit_dir",
    "jit_options",
    "trusted_options",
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
#: Fixed folders that may hold the JIT folder (never ``TMPDIR``).
JIT_BASES: tuple[str, ...] = ("/tmp", "/var/tmp")
#: Compilers the JIT runs, by absolute path (never a ``PATH`` look-up).
JIT_COMPILER_PATHS: tuple[str, ...] = ("/usr/bin/gcc", "/usr/bin/cc", "/usr/bin/clang")
#: Text a shell never splits or expands (the JIT folder's and compiler's paths).
_SHELL_SAFE = re.compile(r"^[A-Za-z0-9_./-]+$")
#: The environment variable of the trusted-code switch (``"1"``: on).
TRUSTED_ENV = "MPSENSOR_TRUSTED_SOLVER_OPTIONS"
#: Options refused unless trusted: they name files, libraries or compilers
#: (IPOPT, CasADi ``nlpsol``/``Function``), or they start the JIT compiler.
REFUSED_OPTIONS: frozenset[str] = frozenset(
    {
        "output_file", "option_file_name", "hsllib", "pardisolib",
        "linear_system_scaling", "print_options_documentation", "compiler", "jit",
        "jit_options", "jit_name", "jit_temp_suffix", "jit_serialize", "jit_base",
        "dump", "dump_dir", "dump_in", "dump_out", "dump_format", "external",
        "solver_path", "iteration_callback", "monitor", "plugin_libs",
    }
)  # fmt: skip
#: The string values a user may give (everything else must be a number or a bool).
STRING_OPTIONS: dict[str, tuple[str, ...]] = {
    "sb": ("yes", "no"),
    "linear_solver": ("mumps",),  # the one bundled; the others load libraries (hsllib, ...)
    "mu_strategy": ("monotone", "adaptive"),
    "mu_oracle": ("probing", "loqo", "quality-function"),
    "hessian_approximation": ("exact", "limited-memory"),
    "limited_memory_update_type": ("bfgs", "sr1"),
    "warm_start_init_point": ("yes", "no"),
    "mehrotra_algorithm": ("yes", "no"),
    "expect_infeasible_problem": ("yes", "no"),
    "accept_every_trial_step": ("yes", "no"),
    "honor_original_bounds": ("yes", "no"),
    "print_timing_statistics": ("yes", "no"),
    "print_user_options": ("yes", "no"),
    "fixed_variable_treatment": ("make_parameter", "make_constraint", "relax_bounds"),
    "bound_mult_init_method": ("constant", "mu-based"),
    "nlp_scaling_method": ("none", "gradient-based"),
    "derivative_test": ("none", "first-order", "second-order", "only-second-order"),
    "qpsol": ("qrqp", "osqp", "qpoases"),
    "convexify_strategy": ("none", "regularize", "eigen-reflect", "eigen-clip"),
    "direct_solve_method": ("qdldl",),
}
#: Options whose value is a table of options of an inner solver (checked alike).
_TABLE_SUFFIX = "_options"

_JIT: dict[str, Any] | None = None
_JIT_DIR: str | None = None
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
    """Run a CasADi construction with the JIT folder as working directory
    (the working directory is unchanged when there is no JIT folder)."""
    folder = _jit_dir()
    if folder is None:
        yield
        return
    here = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(here)


def _jit_dir() -> str | None:
    """The private folder of the JIT's C files, ``<base>/mpsensor-jit-<uid>``
    (mode 0700, owned by this user, not a link), under the first of
    :data:`JIT_BASES` where it can be made; ``None`` if none can.  Its path
    is made of no environment text and is shell-safe."""
    global _JIT_DIR
    if _JIT_DIR is not None:
        return _JIT_DIR
    uid = os.getuid() if hasattr(os, "getuid") else None
    if uid is None:
        return None
    for base in JIT_BASES:
        folder = os.path.join(base, f"mpsensor-jit-{uid}")
        try:
            os.mkdir(folder, 0o700)
        except FileExistsError:  # made by an earlier process: checked below
            pass
        except OSError:
            continue
        try:
            st = os.lstat(folder)
        except OSError:
            continue
        private = stat.S_ISDIR(st.st_mode) and st.st_uid == uid and not st.st_mode & 0o077
        if private and _SHELL_SAFE.match(folder):
            _JIT_DIR = folder
            return folder
    return None


def jit_options() -> dict[str, Any]:
    """CasADi ``Function``/``nlpsol`` options that JIT-compile with a system C
    compiler when one works here (probed once), else ``{}`` (CasADi's virtual
    machine).  Use them inside :func:`in_jit_dir`.

    The compiler is the first of :data:`JIT_COMPILER_PATHS` that exists, by
    absolute path; the folder is the one of :func:`in_jit_dir`.  So the
    command CasADi hands to ``/bin/sh`` holds no text from the environment
    (``TMPDIR``, ``PATH``).
    """
    global _JIT
    if _JIT is None:
        _JIT = _probe_jit()
    return dict(_JIT)


def _probe_jit() -> dict[str, Any]:
    import casadi as ca

    folder = _jit_dir()
    compiler = next((c for c in JIT_COMPILER_PATHS if os.access(c, os.X_OK)), None)
    if folder is None or compiler is None or not _SHELL_SAFE.match(compiler):
        return {}
    opts = {
        "jit": True,
        "compiler": "shell",
        "jit_options": {"flags": ["-O2"], "compiler": compiler, "directory": folder + os.sep},
    }
    try:
        x = ca.SX.sym("x")
        with in_jit_dir():
            ca.Function("mpsensor_jit_probe", [x], [x * x], opts)(1.0)
    except Exception:  # no working compiler: fall back to the VM
        return {}
    return opts


def trusted_options() -> bool:
    """Whether the trusted-code switch is on (``MPSENSOR_TRUSTED_SOLVER_OPTIONS=1``)."""
    return os.environ.get(TRUSTED_ENV, "") == "1"


def check_solver_options(name: str, options: Any, *, trusted: bool | None = None) -> dict[str, Any]:
    """User options for a CasADi (or Clarabel) solver, checked against an
    allow-list: a copy as a plain dict.

    Option names must be plain names (letters, digits, ``_`` and ``.``).  A
    value must be a finite number or a boolean, one of the strings of
    :data:`STRING_OPTIONS` for its name, or, for a name ending in
    ``_options``, a table checked alike.  The options of
    :data:`REFUSED_OPTIONS` (files such as ``output_file`` and
    ``option_file_name``, libraries such as ``hsllib`` and
    ``linear_solver`` other than ``"mumps"``, the JIT compiler: ``compiler``, ``jit_options``,
    ``jit=True``) are refused; ``jit=False`` is allowed.

    With the trusted-code switch (``trusted=True``, or the environment
    variable ``MPSENSOR_TRUSTED_SOLVER_OPTIONS=1`` when ``trusted`` is
    ``None``) every name and value passes, except the JIT keys, which stay
    restricted at every nesting level: ``compiler`` one of
    :data:`JIT_PLUGINS`, ``jit_options`` a table with at most ``compiler``
    (one of :data:`JIT_COMPILERS`), ``flags`` (from :data:`JIT_FLAGS`) and
    ``verbose``; so no option can make CasADi run a program of the caller's
    choosing.  The switch is for code that writes its own options; options
    read from files or from other people stay untrusted.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    options : dict or None
    trusted : bool or None
        The trusted-code switch; ``None``: the environment variable.

    Returns
    -------
    dict

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        One line naming ``name`` and the offending key:
        ``options['output_file']: rule, got value``.
    """
    if options is None:
        return {}
    if not isinstance(options, dict):
        fail(name, "must be a dict of solver options or None", options)
    if trusted is None:
        trusted = trusted_options()
    _check_options(name, options, bool(trusted))
    return dict(options)


def _check_options(path: str, options: dict[Any, Any], trusted: bool) -> None:
    for key, value in options.items():
        where = f"{path}[{key!r}]"
        if not isinstance(key, str) or not _NAME.match(key):
            fail(path, "option names must be plain names (letters, digits, _ and .)", key)
        base = key.rsplit(".", 1)[-1]
        if not trusted:
            _check_allowed(where, base, value)
        elif base in ("jit", "jit_cleanup", "jit_temp_suffix"):
            if not isinstance(value, bool):
                fail(where, "must be True or False", value)
        elif base == "compiler":
            if value not in JIT_PLUGINS:
                fail(where, f"must be one of {', '.join(map(repr, JIT_PLUGINS))}", value)
        elif base == "jit_options":
            _check_jit_options(where, value)
        if isinstance(value, dict) and base != "jit_options":
            _check_options(where, value, trusted)


def _check_allowed(where: str, base: str, value: Any) -> None:
    """The allow-list (untrusted options): numbers, booleans, listed strings, tables."""
    if base == "jit" and value is False:
        return
    if base in REFUSED_OPTIONS:
        fail(
            where, f"is a file, library or compiler option (refused unless {TRUSTED_ENV}=1)", value
        )
    if isinstance(value, bool):
        return
    if isinstance(value, numbers.Real):
        if not math.isfinite(value):
            fail(where, "must be a finite number", value)
        return
    if isinstance(value, str):
        allowed = STRING_OPTIONS.get(base)
        if allowed is None:
            fail(where, f"takes no text (numbers and booleans only; unless {TRUSTED_ENV}=1)", value)
        if value not in allowed:
            fail(where, f"must be one of {', '.join(allowed)} (unless {TRUSTED_ENV}=1)", value)
        return
    if isinstance(value, dict) and base.endswith(_TABLE_SUFFIX):
        return
    fail(where, "must be a finite number, a boolean or an allowed string", value)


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
