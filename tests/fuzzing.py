"""A seeded mutator of scenario files and a runner of CLI cases, for tests/test_fuzz.py.

Mutations work on the parsed document (``tomllib``) and write it back as
TOML with :func:`dumps` (inline tables; mpsensor's dependencies have no TOML
writer and a few lines suffice for generated files), or on the raw text
(truncation, a deleted or repeated line, a flipped byte, deep nesting).
Everything is drawn from a ``numpy.random.Generator``: a seed gives the same
files every run.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import signal
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
from conftest import ROOT

#: The seed files: the valid problems and test data, and the invalid test data.
GOOD_SEEDS = sorted([*ROOT.glob("problems/*.toml"), *ROOT.glob("tests/data/*.toml")])
BAD_SEEDS = sorted(ROOT.glob("tests/data/bad/*.toml"))

HOSTILE: tuple[Any, ...] = (
    1e300,
    -1e300,
    1e-300,
    -1e-300,
    0,
    0.0,
    -1,
    -0.0,
    math.nan,
    math.inf,
    -math.inf,
    10**18,
    -(2**63),
    2**63 - 1,
    1e16,
    1e-9,
    True,
    "",
    "x" * 300,
    "../../x",
    [],
    {},
    [[]],
    [1e300, 1e300],
    [[0.0, 0.0], [1e-12, 0.0], [0.0, 1e-12]],
    [0.0, 0.0, 0.0],
)


# ---------------------------------------------------------------- TOML out


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(type(v))


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else json.dumps(k)


def dumps(doc: dict[str, Any]) -> str:
    """A TOML document of top-level ``key = value`` lines (tables inline)."""
    return "".join(f"{_key(k)} = {_value(v)}\n" for k, v in doc.items())


# ---------------------------------------------------------------- mutations


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path to a value in a document (dict keys and list indices)."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((*prefix, k))
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((*prefix, i))
            out += _paths(v, (*prefix, i))
    return out


def _get(doc, path):
    for p in path[:-1]:
        doc = doc[p]
    return doc


def _hostile(rng) -> Any:
    return copy.deepcopy(HOSTILE[int(rng.integers(len(HOSTILE)))])


def mutate_document(doc: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
    """One to three structural mutations of a parsed document."""
    doc = copy.deepcopy(doc)
    for _ in range(int(rng.integers(1, 4))):
        paths = _paths(doc)
        if not paths:
            doc["k"] = _hostile(rng)
            continue
        path = paths[int(rng.integers(len(paths)))]
        parent, last = _get(doc, path), path[-1]
        op = int(rng.integers(8))
        value = parent[last]
        if op == 7:  # a mild change: scaled by 0.5..2 (often still valid)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                parent[last] = type(value)(value * rng.uniform(0.5, 2.0))
        elif op == 0:  # a hostile value
            parent[last] = _hostile(rng)
        elif op == 1:  # scaled or negated number
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                parent[last] = value * float(10.0 ** rng.integers(-12, 13)) * rng.choice([-1, 1])
            else:
                parent[last] = _hostile(rng)
        elif op == 2:  # removed
            del parent[last]
        elif op == 3 and isinstance(value, list) and value:  # an item repeated many times
            parent[last] = value + [copy.deepcopy(value[-1])] * int(rng.choice([1, 10, 1500]))
        elif op == 4 and isinstance(parent, dict):  # an unknown key beside it
            parent[f"{last}_x"] = value
        elif op == 5:  # the value nested in arrays
            parent[last] = value
            for _ in range(int(rng.choice([2, 40]))):
                parent[last] = [parent[last]]
        else:  # a type swap
            parent[last] = str(value) if not isinstance(value, str) else 1.5
    return doc


def mutate_text(text: str, rng: np.random.Generator) -> str:
    """One raw-text mutation."""
    lines = text.splitlines(keepends=True)
    op = int(rng.integers(5))
    if op == 0 and text:
        return text[: int(rng.integers(len(text)))]
    if op == 1 and lines:
        del lines[int(rng.integers(len(lines)))]
        return "".join(lines)
    if op == 2 and lines:
        i = int(rng.integers(len(lines)))
        return "".join(lines[: i + 1] + [lines[i]] * int(rng.choice([2, 50])) + lines[i + 1 :])
    if op == 3 and text:
        raw = bytearray(text.encode())
        raw[int(rng.integers(len(raw)))] = int(rng.integers(256))
        return raw.decode("utf-8", errors="surrogateescape")
    depth = int(rng.choice([40, 1000]))
    return text + f"\nextra = {'[' * depth}1{']' * depth}\n"


def mutants(n: int, seed: int) -> list[tuple[str, str]]:
    """``n`` mutated scenario files: (name, text), from a valid seed file 4 times
    in 5 (:data:`GOOD_SEEDS`), else an invalid one (:data:`BAD_SEEDS`)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        seeds = GOOD_SEEDS if rng.random() < 0.8 else BAD_SEEDS
        src = seeds[int(rng.integers(len(seeds)))]
        text = src.read_text(encoding="utf-8")
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError:
            doc = None
        if doc is not None and rng.random() < 0.75:
            try:
                text = dumps(mutate_document(doc, rng))
            except (TypeError, RecursionError):
                text = mutate_text(text, rng)
        else:
            text = mutate_text(text, rng)
        out.append((f"{src.stem}-{seed}-{i}", text))
    return out


def write(tmp: Path, name: str, text: str) -> Path:
    path = tmp / f"{name}.toml"
    path.write_bytes(text.encode("utf-8", errors="surrogateescape"))
    return path


# ---------------------------------------------------------------- time bound and CLI


class Hang(Exception):
    """A call ran past its time bound."""


#: The wall-clock backstop of :func:`time_bound`, in multiples of its CPU bound.
WALL_FACTOR = 10.0
#: The share of a core below which a call counts as blocked at the backstop.
BLOCKED_SHARE = 0.01


@contextlib.contextmanager
def time_bound(seconds: float):
    """Raise :class:`Hang` in the main thread after ``seconds`` of this
    process's CPU time (SIGPROF), or when a period of ``WALL_FACTOR * seconds``
    of wall time gave it less than ``BLOCKED_SHARE`` of a core (SIGALRM, every
    period: a call that blocks).

    CPU time, not wall time: a runaway loop is caught the same at any load,
    while on a shared machine (2 cores, load 13-20) inputs that take 1.0 s of
    CPU took 3-6 s of wall time and failed a 5 s wall bound.  The backstop
    passes a call that computes, however slowly: at load 19 a test's process
    got 2.6 % of a core, and a plain 10x wall bound stopped a busy loop before
    its CPU bound (test_time_bound_interrupts_a_hang, 1 of 10 stressed runs)."""
    period = WALL_FACTOR * seconds
    last = [time.process_time()]

    def handler(signum, frame):
        if signum == signal.SIGPROF:
            raise Hang(f"still running after {seconds:g} s of CPU time")
        now = time.process_time()
        used, last[0] = now - last[0], now
        if used < BLOCKED_SHARE * period:
            raise Hang(f"blocked: {period:g} s of wall time with {used:.2g} s of CPU")

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGPROF, signal.SIGALRM)}
    signal.setitimer(signal.ITIMER_PROF, seconds)
    signal.setitimer(signal.ITIMER_REAL, period, period)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.setitimer(signal.ITIMER_REAL, 0)
        for sig, handler_before in old.items():
            signal.signal(sig, handler_before)


def run_cli(argv: list[str], seconds: float) -> tuple[int | str, str, float]:
    """``mpsensor.cli.main(argv)`` in this process: (exit status or "hang" or the
    name of an exception that escaped, stderr, seconds)."""
    from mpsensor.cli import main

    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            with time_bound(seconds):
                code: int | str = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code if isinstance(exc.code, int) else 2
    except Hang:
        code = "hang"
    except BaseException as exc:  # a raw traceback of the command line
        code = type(exc).__name__
    return code, err.getvalue(), time.perf_counter() - t0
