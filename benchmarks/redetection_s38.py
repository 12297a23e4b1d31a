"""Policy candidates on common random numbers (``detection_draws = "pair"``, issue 21).

Scenario 2 (``problems/scenario2.toml``, entry model, p_detect 0.7,
``redetect = true, search = true``, the defaults otherwise) is played on each
seed twice: with the candidate ("on": ``--set module.NAME=value`` constants of
``mpsensor.sim`` and ``--game key=value`` settings) and without it ("off": the
default).  Both arms draw their detection decisions per sensor and target
(``detection_draws = "pair"``): the ``n``-th decision of sensor ``i`` on target
``j`` gets the same draw in both arms, so a seed's outcome changes only where
the candidate changes which sensors meet which targets.  (With the game's one
stream, every decision after the first one the candidate changes is re-dealt,
and session 37's paired runs counted 13 gained against 11 lost for a candidate
that was worth +2.)  Either way each decision is a hit with probability 0.7,
independently: a pair-draw game is a game of the same distribution.

Printed and written (``_paired``): the terminated counts with their
Clopper-Pearson 95 % intervals, gained and lost seeds with the exact McNemar
p, the games whose event logs differ, the paired game time, the wall times.

**The rule, stated before any run of this benchmark (session 38):**

1. Dev: each candidate on seeds 2000-2299 and 2500-2599 (400 seeds, all used
   before).  A candidate goes on if it gains at least 4 more games than it
   loses there.
2. Fresh: the best candidate that goes on (largest gained - lost) is run once
   on fresh seeds 3000-3399, never played.  It becomes the default if it
   loses no more games than it gains there; the figure for issue 21 is then
   its "on" count on those seeds.

Results (session 38): dev (``results/redetection_s38_dev.json``, the off arm
357/400): ``redetect_seen.REMAINING=1`` 362 (17 gained, 12 lost), ``RATE=1`` 358
(20, 19), ``seen_sweeps=2`` 357 (27, 27), ``search.N_SPEEDS=3`` **371** (34, 20),
``sensor_reuse=true`` 357 (3, 3); the best, three search speeds, run once on
fresh seeds 3000-3399 (``results/redetection_s38_fresh.json``, at ff2c651): 370
vs 358 of 400, 28 gained, 16 lost, McNemar exact p = 0.096, game time -0.65 s
[-0.87, -0.44], wall per game 2.37 vs 1.53 s: adopted (``search.N_SPEEDS = 3``).

Then, stated before it was run: the new default once more on fresh seeds
3400-3799 with the game's own draws (``python benchmarks/redetection_causes.py
3400-3599`` and ``3600-3799``, ``results/redetection_s38_default_3400.json``),
reported alone and pooled with the 370/400, whatever it gives.

Each arm is played on its own (``--arm off``: the default; ``--arm on`` with
the candidate), so one "off" run serves every candidate on the same seeds:
``PYTHONPATH=$PWD python benchmarks/redetection_s38.py 2000-2199 --arm off --out
/tmp/off_a.json``, ``... 2000-2199 --set redetect_seen.REMAINING=1 --out
/tmp/rem_a.json`` (the other seeds in a second process), then ``--merge
/tmp/off_*.json /tmp/rem_*.json --out ...`` pairs the rows by seed.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import sys
from pathlib import Path

from _bench import finish, provenance

from mpsensor.io import load_scenario

sys.path.insert(0, str(Path(__file__).parent))
import _paired as paired  # noqa: E402
import redetection_causes as causes  # noqa: E402

SCENARIO = "problems/scenario2.toml"


@contextlib.contextmanager
def _constants(items: list[tuple[object, str, object]]):
    """The constants ``items`` (``(module, NAME, value)``) set inside the block."""
    old = [(m, c, getattr(m, c)) for m, c, _ in items]
    try:
        for m, c, v in items:
            setattr(m, c, v)
        yield
    finally:
        for m, c, v in old:
            setattr(m, c, v)


def play(seeds: list[int], arm: str, sets: list[str], game: dict) -> list[dict]:
    """Every seed in one arm (``"on"``: the candidate; ``"off"``: the default), on
    pair draws; each row carries the SHA-256 of its game's event log."""
    sc = load_scenario(SCENARIO)
    items = causes.constants(sets) if arm == "on" else []
    rows = []
    for s in seeds:
        settings = {**game} if arm == "on" else {}
        row, log = paired.play_game(
            sc, s, context=_constants(items), detection_draws="pair", **settings
        )
        row["log_sha256"] = hashlib.sha256("\n".join(log).encode()).hexdigest()
        rows.append(row)
        print(f"seed {s} {arm}: {row['terminated']} ({row['wall_s']:.1f} s)", file=sys.stderr)
    return rows


def merge(paths: list[Path]) -> tuple[list[dict], list[dict], list[dict]]:
    """The on and off rows of the part files, paired by seed (the seeds both arms
    played, in order); ``changed``: the two event logs differ.  Each arm's rows
    must come from one candidate: parts of different candidates are refused."""
    parts = [json.loads(p.read_text()) for p in paths]
    arms: dict[str, dict[int, dict]] = {"on": {}, "off": {}}
    cands = {json.dumps([d["set"], d["game"]]) for d in parts if d["arm"] == "on"}
    if len(cands) > 1:
        raise SystemExit(f"--merge: on-arm parts of different candidates: {sorted(cands)}")
    for d in parts:
        for r in d["rows"]:
            arms[d["arm"]][r["seed"]] = r
    seeds = sorted(set(arms["on"]) & set(arms["off"]))
    on = [dict(arms["on"][s]) for s in seeds]
    off = [dict(arms["off"][s], played=True) for s in seeds]
    for a, b in zip(on, off, strict=True):
        a["changed"] = b["changed"] = a["log_sha256"] != b["log_sha256"]
    return on, off, parts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", nargs="*")
    ap.add_argument("--arm", choices=("on", "off"), default="on")
    ap.add_argument("--set", action="append", default=[], help="module.NAME=value (on arm)")
    ap.add_argument("--game", action="append", default=[], help="[game] key=value (on arm)")
    ap.add_argument("--merge", nargs="+", type=Path, default=None)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    prov = provenance()
    if a.merge:
        on, off, parts = merge(a.merge)
        s = paired.paired_summary(on, off, lambda r: r["changed"])
        s["candidate"] = next(
            ({"set": d["set"], "game": d["game"]} for d in parts if d["arm"] == "on"), None
        )
        paired.print_summary(s)
        rest = {"merged": [str(p) for p in a.merge], "parts": [d["provenance"] for d in parts]}
        paired.write_paired(a.out, prov, s, {**rest, "on": on, "off": off})
        return
    game = causes.game_settings(a.game) if a.arm == "on" else {}
    sets = a.set if a.arm == "on" else []
    rows = play(causes.seeds_of(a.seeds), a.arm, sets, game)
    n, k = len(rows), sum(r["terminated"] for r in rows)
    print(f"{a.arm}: terminated {k}/{n}")
    record = {"arm": a.arm, "set": sets, "game": game, "seeds": a.seeds, "rows": rows}
    a.out.write_text(
        json.dumps({"provenance": finish(prov), **record}, indent=1, default=str) + "\n"
    )
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
