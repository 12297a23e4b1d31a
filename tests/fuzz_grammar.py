"""Grammar-aware strategies of scenario-file mutation (issue 25), for tests/test_fuzz.py
and benchmarks/fuzz_campaign.py.

Where :mod:`fuzzing` mutates blindly (any path, any hostile value), each
strategy here knows the schema (``problems/README.md``) and aims at one
family of hostile input: a wrong type for one named field, a duplicated
table, unicode names, long arrays, degenerate obstacles, sensors and targets
inside obstacles, extreme speeds, ``k > N``, thousands of sensors or targets,
tiny steps, every ``[game]`` option with a hostile value, a BOM or CRLF line
ends, deep inline tables.  A strategy takes a parsed seed document and a
``numpy.random.Generator`` and returns the text of a file: a seed gives the
same files every run.
"""

from __future__ import annotations

import copy
import datetime
import math
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

#: The valid scenario files the strategies start from (not the sweep spec).
SEEDS = sorted(
    p
    for p in [*ROOT.glob("problems/*.toml"), *ROOT.glob("tests/data/*.toml")]
    if "sensors" in tomllib.loads(p.read_text(encoding="utf-8"))
)

#: A value of every TOML type but the expected one, and hostile numbers.
CONFUSION: tuple[Any, ...] = (
    "1.5",
    "",
    "nan",
    True,
    False,
    [],
    [1.0],
    {},
    {"a": 1},
    datetime.date(1979, 5, 27),
    datetime.datetime(1979, 5, 27, 7, 32, tzinfo=datetime.UTC),
    datetime.time(7, 32),
    2**63 - 1,
    -(2**63),
)
NUMBERS: tuple[Any, ...] = (
    0,
    0.0,
    -0.0,
    -1,
    1e-300,
    5e-324,
    1e-12,
    1e-6,
    1e6,
    1e12,
    1e99,
    1e101,
    1e300,
    math.nan,
    math.inf,
    -math.inf,
    2**53 + 1,
    10**30,
)
WORDS: tuple[Any, ...] = (
    "",
    " ",
    "FAITHFUL",
    "faithful\u0000",
    "reward ",
    "\u202ereward",
    "x" * 10_000,
    "none",
    "None",
    "null",
    1,
    True,
)
NAMES: tuple[str, ...] = (
    "\u202etarget\u202c",
    "\x1b]0;pwned\x07\x1b[2J",
    "s\u0000nul",
    "\U0001f680\U0001f6f0",
    "e\u0301\u0301\u0301",
    "\ud7ff\ue000\uffff",
    "a" * 5000,
    "../../../etc/passwd",
    "CON",
    "\n",
    "\u200b",
    "名前",
)

# ---------------------------------------------------------------- TOML out


def value(v: Any) -> str:
    """A TOML value (inline tables; dates and times in RFC 3339)."""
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
        return _string(v)
    if isinstance(v, (datetime.date, datetime.time)):
        return v.isoformat()
    if isinstance(v, dict):
        return "{" + ", ".join(f"{key(k)} = {value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(value(x) for x in v) + "]"
    raise TypeError(type(v))


def _string(s: str) -> str:
    out = []
    for ch in s:
        o = ord(ch)
        if ch in '"\\':
            out.append("\\" + ch)
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04x}")
        elif 0xD800 <= o <= 0xDFFF:  # not encodable: a replacement
            out.append("\\ufffd")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else _string(k)


def dumps(doc: dict[str, Any]) -> str:
    """A TOML document: top-level scalars, then one ``[table]`` per table and one
    ``[[array]]`` entry per array of tables (the shape of the files in problems/)."""
    head, tables = [], []
    for k, v in doc.items():
        if isinstance(v, dict) and v:
            tables.append(
                f"\n[{key(k)}]\n" + "".join(f"{key(a)} = {value(b)}\n" for a, b in v.items())
            )
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for x in v:
                tables.append(
                    f"\n[[{key(k)}]]\n" + "".join(f"{key(a)} = {value(b)}\n" for a, b in x.items())
                )
        else:
            head.append(f"{key(k)} = {value(v)}\n")
    return "".join(head) + "".join(tables)


# ---------------------------------------------------------------- helpers


def _pick(rng: np.random.Generator, seq):
    return copy.deepcopy(seq[int(rng.integers(len(seq)))])


def _leaves(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Paths to every scalar of a document."""
    if isinstance(node, dict):
        return [p for k, v in node.items() for p in _leaves(v, (*prefix, k))]
    if isinstance(node, list):
        return [p for i, v in enumerate(node) for p in _leaves(v, (*prefix, i))] or [prefix]
    return [prefix]


def _set(doc: dict, path: tuple, v: Any) -> None:
    node = doc
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = v


def _side(doc: dict) -> float:
    side = doc.get("workspace", {}).get("side", 10.0)
    return float(side) if isinstance(side, (int, float)) else 10.0


def _obstacles(doc: dict) -> list[dict]:
    return doc.setdefault("workspace", {}).setdefault("obstacles", [])


def _centroid(vertices) -> list[float]:
    a = np.asarray(vertices, dtype=float)
    return [float(x) for x in a.mean(axis=0)]


# ---------------------------------------------------------------- strategies


def type_confusion(doc, rng):
    """One field (any scalar of the document) given a value of another type."""
    leaves = [p for p in _leaves(doc) if p]
    _set(doc, _pick(rng, leaves), _pick(rng, CONFUSION + NUMBERS))
    return dumps(doc)


def duplicated_table(doc, rng):
    """A table header repeated (an error of TOML) or an array of tables entry repeated."""
    text = dumps(doc)
    lines = text.splitlines(keepends=True)
    heads = [i for i, line in enumerate(lines) if line.startswith("[")] or [0]
    i = _pick(rng, heads)
    j = next((n for n in range(i + 1, len(lines)) if lines[n].startswith("[")), len(lines))
    block = lines[i:j] * int(rng.choice([2, 3, 200]))
    return "".join(lines[:i] + block + lines[j:])


def unicode_names(doc, rng):
    """Names (and the description) with bidi controls, escapes, NULs, emoji."""
    doc["name"] = _pick(rng, NAMES)
    doc["description"] = _pick(rng, NAMES)
    for group in ("sensors", "targets"):
        for x in doc.get(group, []):
            if rng.random() < 0.5:
                x["name"] = _pick(rng, NAMES)
    for x in _obstacles(doc):
        x["name"] = _pick(rng, NAMES)
    if rng.random() < 0.3:  # a unicode key
        doc[_pick(rng, NAMES)[:20] or "k"] = 1
    return dumps(doc)


def long_arrays(doc, rng):
    """A position, vertex list, or parameter array of thousands of items."""
    n = int(rng.choice([3, 1000, 20_000, 200_000]))
    what = int(rng.integers(3))
    if what == 0 and doc.get("sensors"):
        doc["sensors"][0]["position"] = [1.0] * n
    elif what == 1:  # a convex polygon of n vertices (a valid obstacle when small)
        m = min(n, 20_000)
        t = np.linspace(0, 2 * np.pi, m, endpoint=False)
        c = _side(doc) / 2
        vertices = np.c_[c + 0.3 * np.cos(t), c + 0.3 * np.sin(t)].round(9).tolist()
        _obstacles(doc)[:] = [{"vertices": vertices}]
    else:
        doc["k"] = [3] * n
    return dumps(doc)


def degenerate_obstacles(doc, rng):
    """Zero-area, near-collinear, tiny, huge, touching, the whole square."""
    s = _side(doc)
    shapes = [
        [[1, 1], [2, 2], [3, 3]],
        [[1, 1], [2, 1], [1.5, 1 + 1e-15]],
        [[1, 1], [1 + 1e-300, 1], [1, 1 + 1e-300]],
        [[0, 0], [s, 0], [s, s], [0, s]],
        [[-1e99, -1e99], [1e99, -1e99], [0, 1e99]],
        [[0, 0], [1, 0], [0, 1]],
        [[1, 1], [1, 1], [1, 1]],
        [[2, 2], [3, 2], [3, 3], [2, 3], [2.5, 2.5]],
        [[s / 2, 0], [s / 2 + 1, 0], [s / 2 + 0.5, 1]],
        [[1, 1], [2, 1], [2, 2], [1, 2]] * 2,
    ]
    obstacles = _obstacles(doc)
    for _ in range(int(rng.integers(1, 3))):
        obstacles.append({"vertices": _pick(rng, shapes)})
    if rng.random() < 0.3 and obstacles:  # two touching copies
        v = np.asarray(obstacles[-1]["vertices"], dtype=float)
        obstacles.append({"vertices": (v + [np.ptp(v[:, 0]), 0]).tolist()})
    return dumps(doc)


def inside_obstacles(doc, rng):
    """A sensor, a target's start or a target's entry point inside or on an obstacle."""
    obstacles = _obstacles(doc)
    if not obstacles:
        obstacles.append({"vertices": [[4, 4], [6, 4], [6, 6], [4, 6]]})
    v = _pick(rng, obstacles)["vertices"]
    inside = _centroid(v)
    on_edge = [(v[0][0] + v[1][0]) / 2, (v[0][1] + v[1][1]) / 2]
    point = inside if rng.random() < 0.6 else on_edge
    if rng.random() < 0.5 and doc.get("sensors"):
        doc["sensors"][int(rng.integers(len(doc["sensors"])))]["position"] = point
    else:
        targets = doc.setdefault("targets", [{"heading": 0.0, "speed": 0.4}])
        t = targets[int(rng.integers(len(targets)))]
        t.pop("entry_point", None)
        t["start"] = point
    return dumps(doc)


def extreme_speeds(doc, rng):
    """Target and sensor speeds and turn rates from 1e-300 to 1e8 m/s."""
    speeds = (1e-300, 1e-9, 1e4, 1e6, 1e8, 1e12, 1e99)
    for t in doc.get("targets", []):
        if rng.random() < 0.7:
            t["speed"] = _pick(rng, speeds)
            if rng.random() < 0.5:
                t["motion"] = "reflect"
    for s in doc.get("sensors", []):
        if rng.random() < 0.5:
            s["v_max"] = _pick(rng, speeds)
        if rng.random() < 0.3:
            s["omega_max"] = _pick(rng, speeds)
    if rng.random() < 0.3:
        doc.setdefault("game", {})["target_speed_max"] = _pick(rng, speeds)
    return dumps(doc)


def k_above_n(doc, rng):
    """k (or k_partial, or a command-line --k) above the number of sensors."""
    n = len(doc.get("sensors", []))
    doc["k"] = int(rng.choice([n + 1, 2 * n + 1, 10**6, 2**62]))
    if rng.random() < 0.5:
        doc["k_partial"] = int(rng.choice([n, n + 1, doc["k"]]))
    return dumps(doc)


def crowds(doc, rng):
    """Hundreds to thousands of sensors (static or mobile) or targets."""
    s, n = _side(doc), int(rng.choice([200, 999, 1000, 1001, 3000]))
    xy = rng.uniform(0.05 * s, 0.95 * s, (n, 2)).round(6)
    if rng.random() < 0.6:
        mobile = rng.random() < 0.5
        extra = {"v_max": 1.0, "omega_max": 2.0} if mobile else {}
        doc["sensors"] = [{"position": p.tolist(), "radius": 0.5, **extra} for p in xy]
        doc["k"] = 3
        doc.pop("k_partial", None)
    else:
        y = xy[:, 1].tolist()
        doc["targets"] = [{"entry_point": [0.0, v], "heading": 0.0, "speed": 0.4} for v in y]
    return dumps(doc)


def tiny_steps(doc, rng):
    """dt, boundary_step, map_cell, scan, MPC, replan and update intervals near 0."""
    game = doc.setdefault("game", {})
    tiny = (1e-300, 1e-12, 1e-6, 1e-4, 2e-4, 1e-3)
    keys = ["dt", "map_cell", "scan_interval", "mpc_period", "replan_interval"]
    keys += ["coverage_update_interval", "capture_timeframe", "pursuit_timeout"]
    for k in keys:
        if rng.random() < 0.3:
            game[k] = _pick(rng, tiny)
    if rng.random() < 0.3:
        game["detection_model"] = "scan"
    if rng.random() < 0.3:
        doc.setdefault("coverage", {})["boundary_step"] = _pick(rng, tiny)
    if rng.random() < 0.3:
        game["t_max"] = _pick(rng, (1e-9, 100.0, 1e6, 1e300))
    return dumps(doc)


#: The ``[game]`` keys and their kind: number, integer, word or flag.
GAME_OPTIONS = {
    "dt": "n",
    "t_max": "n",
    "capture_radius": "n",
    "capture_timeframe": "n",
    "coverage_update_interval": "n",
    "coverage_objective": "w",
    "final_rearrangement": "b",
    "p_detect": "n",
    "false_alarm_rate": "n",
    "measurement_noise": "n",
    "placement": "w",
    "replan_interval": "n",
    "seed": "i",
    "policy": "w",
    "map_cell": "n",
    "controller": "w",
    "mpc_horizon": "i",
    "mpc_period": "n",
    "detection_model": "w",
    "scan_interval": "n",
    "association": "w",
    "target_speed_min": "n",
    "target_speed_max": "n",
    "pursuit_timeout": "n",
    "sensor_reuse": "b",
    "redetect": "b",
    "search": "b",
    "fallback": "w",
    "placement_min_separation": "n",
}
_INTS = (0, -1, 1, 2**31, 2**63 - 1, -(2**63), 10**6, 1.5, "3")
_FLAGS = (1, 0, "true", "yes", [], {"x": True})


def game_options(doc, rng):
    """One to three ``[game]`` options, each with a hostile value of its kind."""
    game = doc.setdefault("game", {})
    names = list(GAME_OPTIONS)
    for _ in range(int(rng.integers(1, 4))):
        name = _pick(rng, names)
        pool = {"n": NUMBERS, "i": _INTS, "w": WORDS, "b": _FLAGS}[GAME_OPTIONS[name]]
        game[name] = _pick(rng, pool + CONFUSION[:4])
    return dumps(doc)


def line_ends(doc, rng):
    """A UTF-8 BOM, CRLF or lone-CR line ends, a UTF-16 file, trailing NULs."""
    text = dumps(doc)
    op = int(rng.integers(6))
    if op == 0:
        return "\ufeff" + text
    if op == 1:
        return text.replace("\n", "\r\n")
    if op == 2:
        return text.replace("\n", "\r")
    if op == 3:
        return "\ufeff" + text.replace("\n", "\r\n")
    if op == 4:
        return text.encode("utf-16").decode("latin-1")
    return text + "\x00" * 100


def deep_tables(doc, rng):
    """Inline tables (or arrays) nested 10 to 10,000 deep in a known or unknown key."""
    depth = int(rng.choice([10, 31, 32, 33, 100, 10_000]))
    inner = "1" if rng.random() < 0.5 else "{square = 0.25}"
    nest = "{a = " * depth + inner + "}" * depth
    if rng.random() < 0.5 and doc.get("sensors"):
        doc["sensors"][0]["platform"] = "@@nest@@"
        return dumps(doc).replace('"@@nest@@"', nest, 1)
    where = _pick(rng, ["x", "game_deep", "workspace_x"])
    return f"{where} = {nest}\n" + dumps(doc)


STRATEGIES: dict[str, Callable[[dict, np.random.Generator], str]] = {
    f.__name__: f
    for f in (
        type_confusion,
        duplicated_table,
        unicode_names,
        long_arrays,
        degenerate_obstacles,
        inside_obstacles,
        extreme_speeds,
        k_above_n,
        crowds,
        tiny_steps,
        game_options,
        line_ends,
        deep_tables,
    )
}


def grammar_mutants(n: int, seed: int) -> list[tuple[str, str, str]]:
    """``n`` files (name, strategy, text): strategies in turn, seed files drawn."""
    rng = np.random.default_rng(seed)
    names = list(STRATEGIES)
    docs = {p: tomllib.loads(p.read_text(encoding="utf-8")) for p in SEEDS}
    out = []
    for i in range(n):
        src = SEEDS[int(rng.integers(len(SEEDS)))]
        strategy = names[i % len(names)]
        text = STRATEGIES[strategy](copy.deepcopy(docs[src]), rng)
        out.append((f"{strategy}-{src.stem}-{seed}-{i}", strategy, text))
    return out
