"""Every numeric field of a scenario file at the extremes of a float (session 39).

The grammar-aware fuzz campaign (``fuzz_campaign.py``) draws hostile values at
random; this sweep is exhaustive over a smaller space. One valid file
(``tests/data/good_minimal.toml`` with one obstacle, three sensors and one
target) is changed in **one** numeric field at a time, to each of
:data:`VALUES` (the smallest subnormal, a subnormal, the largest floats, a
value beyond 2**53, tiny and huge normal numbers, zero, the infinities and
NaN), and run through the commands that read that field:

* every number and integer of ``[game]`` (``GameConfig``'s fields) with
  ``mpsensor run``;
* the workspace's side, an obstacle vertex, a sensor's position, radius,
  heading, ``v_max``, ``omega_max`` and platform, the target's entry point,
  heading, speed and ``t0``, ``k`` and ``k_partial`` with ``run``,
  ``coverage``, ``place`` and ``decompose``;
* each parameter of the target motions ``manoeuvre``, ``avoid`` and
  ``evade`` with ``run``;
* ``[coverage] boundary_step`` with ``coverage`` and ``place``.

A case fails when it prints a traceback, exits with a status other than 0, 2
(a clean refusal) or 3 (no feasible placement), prints a numpy
``RuntimeWarning`` (``overflow encountered``, ``invalid value``: a result
computed on inf or NaN) or runs past ``--timeout`` seconds (a hang).

Run: ``python benchmarks/numeric_extremes.py`` (``--jobs 2``, ``--timeout
90``, ``--out FILE``). Writes ``benchmarks/results/numeric_extremes.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from _bench import finish, provenance

ROOT = Path(__file__).resolve().parents[1]

#: The values tried in every field (TOML spellings).
VALUES = (
    "5e-324", "1e-310", "1e-300", "1e-12", "0", "-5e-324",
    "1e12", "1e308", "1.7e308", "-1e308", "9007199254740993",
    "inf", "-inf", "nan",
)  # fmt: skip

#: The base file's fields: name -> (pattern in the file, replacement with {v}).
FIELDS = {
    "k": (r"^k = 2$", "k = {v}"),
    "k_partial": (r"^k = 2$", "k = 2\nk_partial = {v}"),
    "workspace.side": (r"side = 10.0", "side = {v}"),
    "obstacle vertex": (r"\[6.0, 6.0\], \[6.0, 7.0\]", "[6.0, 6.0], [6.0, {v}]"),
    "sensors[0].position": (r"position = \[2.0, 2.0\]", "position = [{v}, 2.0]"),
    "sensors[0].radius": (r"radius = 1.5", "radius = {v}"),
    "sensors[1].v_max": (r"v_max = 1.0", "v_max = {v}"),
    "sensors[1].omega_max": (r"omega_max = 2.0", "omega_max = {v}"),
    "sensors[1].platform": (r"square = 0.5", "square = {v}"),
    "sensors[2].heading": (r"heading = 1.5707963267948966", "heading = {v}"),
    "targets[0].entry_point": (r"entry_point = \[0.0, 6.5\]", "entry_point = [0.0, {v}]"),
    "targets[0].heading": (r"heading = 0.25", "heading = {v}"),
    "targets[0].speed": (r"speed = 0.4", "speed = {v}"),
    "targets[0].t0": (r"speed = 0.4", "speed = 0.4\nt0 = {v}"),
}

#: The target motions' parameters (``motion = NAME`` and ``NAME = {{ key = v }}``).
MOTIONS = {
    "manoeuvre": ("rate", "turn_sd", "max_turn_rate", "arc_step", "speed_min", "speed_max",
                  "min_changes", "seed"),
    "avoid": ("margin", "separation", "speed_min", "speed_max", "speed_steps"),
    "evade": ("radius", "exit_bias", "flee_speed", "reaction_time", "max_turn_rate", "min_turn"),
}  # fmt: skip

RUN = ("run", "--no-figures", "--quiet", "--t-max", "5")
COMMANDS = (RUN, ("coverage",), ("place",), ("decompose",))


def base_file() -> str:
    """The valid file every case changes: the fuzz grammar's minimal one."""
    return (ROOT / "tests" / "data" / "good_minimal.toml").read_text()


def cases() -> list[tuple[str, str, tuple[str, ...], str]]:
    """``(field, value, command, file text)`` of every case."""
    sys.path.insert(0, str(ROOT))
    from mpsensor.sim import GameConfig

    base = base_file()
    out = []
    for v in VALUES:
        for name, (pat, tpl) in FIELDS.items():
            text, n = re.subn(pat, tpl.format(v=v), base, count=1, flags=re.M)
            if n != 1:
                raise RuntimeError(f"{name}: {pat!r} is not in the base file")
            out += [(name, v, c, text) for c in COMMANDS]
        for f in dataclasses.fields(GameConfig):
            if "float" in str(f.type) or "int" in str(f.type):
                out.append((f"game.{f.name}", v, RUN, f"{base}\n[game]\n{f.name} = {v}\n"))
        for motion, keys in MOTIONS.items():
            for key in keys:
                table = f'speed = 0.4\nmotion = "{motion}"\n{motion} = {{ {key} = {v} }}'
                out.append((f"{motion}.{key}", v, RUN, base.replace("speed = 0.4", table, 1)))
        text = re.sub(r"^k = 2$", f"k = 2\n\n[coverage]\nboundary_step = {v}", base, flags=re.M)
        out += [("coverage.boundary_step", v, (c,), text) for c in ("coverage", "place")]
    return out


def run_case(case: tuple[str, str, tuple[str, ...], str], timeout: float) -> dict | None:
    """One case in a fresh interpreter; its failure, or None."""
    field, value, command, text = case
    with tempfile.TemporaryDirectory(prefix="numeric_extremes_") as tmp:
        path = Path(tmp) / "s.toml"
        path.write_text(text)
        argv = [sys.executable, "-m", "mpsensor.cli", command[0], str(path), *command[1:]]
        if command[0] in ("run", "decompose"):
            argv += ["--out", str(Path(tmp) / "out")]
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        try:
            done = subprocess.run(
                argv, capture_output=True, text=True, timeout=timeout, env=env, cwd=tmp
            )
        except subprocess.TimeoutExpired:
            return {"field": field, "value": value, "command": command[0], "failure": "hang"}
    err = done.stderr
    if "Traceback" in err:
        failure = "traceback"
    elif done.returncode not in (0, 2, 3):
        failure = f"exit {done.returncode}"
    elif "overflow encountered" in err or "invalid value encountered" in err:
        failure = "RuntimeWarning"
    else:
        return None
    last = (err.strip().splitlines() or [""])[-1][:300]
    return {"field": field, "value": value, "command": command[0], "failure": failure, "last": last}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=90.0)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/numeric_extremes.json")
    opts = ap.parse_args()
    prov = provenance()
    todo = cases()
    with ThreadPoolExecutor(opts.jobs) as pool:
        results = list(pool.map(lambda c: run_case(c, opts.timeout), todo))
    failures = [r for r in results if r is not None]
    for f in failures:
        where = f"{f['field']} = {f['value']} ({f['command']})"
        print(f"FAIL {f['failure']}: {where}: {f.get('last', '')}")
    print(f"{len(todo)} cases, {len(failures)} failures")
    record = {
        "benchmark": "numeric_extremes",
        "values": list(VALUES),
        "cases": len(todo),
        "fields": sorted({c[0] for c in todo}),
        "failures": failures,
        "provenance": finish(prov),
    }
    opts.out.parent.mkdir(parents=True, exist_ok=True)
    opts.out.write_text(json.dumps(record, indent=1) + "\n")
    print(f"wrote {opts.out}")


if __name__ == "__main__":
    main()
