"""Wall time of Scenario 2 games with the search on, this tree against a baseline, side by side.

Scenario 2 (``problems/scenario2.toml``, entry model, p_detect 0.7,
``redetect = true, search = true``) is played on each seed by two processes
at once, one importing this tree and one a baseline revision exported with
``git archive`` (each on its own core of the 2-core machine); each records
the SHA-256 of every game's event log and its wall time.  Printed and
written: the total wall time of each side, their ratio, and whether every
game's log is the same on both sides (``logs_identical``: a change meant to
be bit-identical, or the list of seeds that differ).

``--random R`` adds R random games (``SweepSpec(n_sensors=9, n_targets=3)``,
p_detect 0.6, ``t_max`` 40 s), recorded as seeds -1, -2, ... (their wall time
apart from Scenario 2's).

Run: ``python benchmarks/search_cost.py --baseline REV 3040-3079 [--random 16]
--out benchmarks/results/search_cost.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from _bench import export_tree, finish, provenance

ROOT = Path(__file__).resolve().parents[1]

_GAMES = """
import hashlib, json, sys, time
sys.path.insert(0, sys.argv[3])  # before the working directory, which "-c" puts first
import mpsensor
from mpsensor import simulate
from mpsensor.io import load_scenario
from mpsensor.sim import GameConfig
sc = load_scenario(sys.argv[1])
from mpsensor.sweep import SweepSpec
from mpsensor.sweep.games import make_game
seeds, n_random = json.loads(sys.argv[2])
games = [(s, sc, GameConfig.from_scenario(sc, p_detect=0.7, seed=s, detection_model="entry",
                                          redetect=True, search=True)) for s in seeds]
spec = n_random and SweepSpec(n_sensors=9, n_targets=3, t_max=60, seeds=list(range(n_random)))
for params in spec.games() if spec else []:
    rg = make_game(params)
    games.append((-1 - params.seed, rg, GameConfig.from_scenario(
        rg, p_detect=0.6, seed=params.seed, detection_model="entry", redetect=True,
        search=True, t_max=40.0)))
rows = []
for s, sc, cfg in games:
    t = time.perf_counter()
    r = simulate(sc, cfg)
    wall = time.perf_counter() - t
    log = repr((r.events, r.terminated, r.end_time)).encode()
    rows.append({"seed": s, "wall_s": wall, "terminated": bool(r.terminated),
                 "log_sha256": hashlib.sha256(log).hexdigest()})
print(json.dumps({"imported": mpsensor.__file__, "rows": rows}))
"""


def seeds_of(specs: list[str]) -> list[int]:
    out: list[int] = []
    for spec in specs:
        lo, _, hi = spec.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", nargs="+")
    ap.add_argument("--baseline", required=True)
    ap.add_argument(
        "--random",
        type=int,
        default=0,
        help="also this many random games (SweepSpec(n_sensors=9, n_targets=3), seeds 0..R-1, "
        "p_detect 0.6, t_max 40 s), recorded as seeds -1, -2, ...",
    )
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/search_cost.json")
    a = ap.parse_args()
    prov = provenance()
    seeds = seeds_of(a.seeds)
    scenario = str(ROOT / "problems/scenario2.toml")
    with tempfile.TemporaryDirectory() as tmp:
        base = export_tree(a.baseline, Path(tmp), package_only=True)
        procs = {
            side: subprocess.Popen(
                [sys.executable, "-c", _GAMES, scenario, json.dumps([seeds, a.random]), path],
                env={**os.environ, "PYTHONPATH": path},
                cwd=path,
                stdout=subprocess.PIPE,
                text=True,
            )
            for side, path in (("before", tmp), ("after", str(ROOT)))
        }
        outs = {side: json.loads(p.communicate()[0]) for side, p in procs.items()}
        for side, path in (("before", tmp), ("after", str(ROOT))):
            got = Path(outs[side]["imported"]).resolve()
            if not got.is_relative_to(Path(path).resolve()):  # the side ran other code
                raise SystemExit(f"{side}: imported {got}, not from {path}")
        rows = {side: o["rows"] for side, o in outs.items()}
    wall = {side: sum(r["wall_s"] for r in rs if r["seed"] >= 0) for side, rs in rows.items()}
    wall_random = {side: sum(r["wall_s"] for r in rs if r["seed"] < 0) for side, rs in rows.items()}
    differ = [
        b["seed"]
        for b, c in zip(rows["before"], rows["after"], strict=True)
        if b["log_sha256"] != c["log_sha256"]
    ]
    summary = {
        "games": len(seeds),  # Scenario 2's (the random ones apart)
        "baseline": base,
        "wall_before_s": wall["before"],
        "wall_after_s": wall["after"],
        "before_over_after": wall["before"] / wall["after"],
        "random_games": a.random,
        "random_wall_before_s": wall_random["before"],
        "random_wall_after_s": wall_random["after"],
        "logs_identical": not differ,
        "seeds_differing": differ,
        "terminated_before": sum(r["terminated"] for r in rows["before"]),
        "terminated_after": sum(r["terminated"] for r in rows["after"]),
    }
    print(
        f"{len(seeds)} Scenario 2 games (+ {a.random} random): before {wall['before']:.1f} s, "
        f"after {wall['after']:.1f} s, "
        f"ratio {summary['before_over_after']:.2f}; logs identical: {not differ}"
    )
    a.out.write_text(
        json.dumps({"provenance": finish(prov), "summary": summary, "rows": rows}, indent=1) + "\n"
    )
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
