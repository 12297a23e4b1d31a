"""Why a Scenario 2 game at p_detect < 1 does not terminate (issue 21): a classification.

For each seed, Scenario 2 (``problems/scenario2.toml``, entry model,
``redetect = true``, ``search = true`` unless ``--no-search``) is played
with every disk entry recorded, detected or missed (the engine's draw is
wrapped, not replaced: the games are those of ``benchmarks/redetection.py``).
Every target that is not captured is put in one class, from the truth:

- ``never_seen``: none of its entries was detected (``entries``: how many were missed);
- ``seen_once``: detected at one time only;
- ``partial``: detected at two or more times but never pursued;
- ``pursued``: a pursuit of a track made of its detections started, and it
  left S (or the game ended) uncaptured.

Printed per seed with the missed entries (time, sensor) and the target's
exit time; ``--json PATH`` writes the records (``{"provenance", "seeds", "set",
"games"}``; before session 31 the bare list of games).  Experiments that change one
thing alone (``--force N``: the first N missed entries of every target are
detected instead; ``--p-after T``: ``p_detect = 1`` from time T on) are
options, so that a cause can be tested on the same seeds, and so is
``--set module.NAME=value`` (a constant of ``mpsensor.sim.<module>``) and ``--game
key=value`` (a ``[game]`` setting, e.g. ``late_pursuit=true``).

Run: ``PYTHONPATH=$PWD python benchmarks/redetection_causes.py 500-529 600-629``.

Findings at 16bc1d1's policy (``results/redetection_causes.json``, ``..._holdout.json``):
on 500-529 and 600-629, 49/60 terminate; 9 of the 11 lost targets are target 1, which is in S
for 12.26 s; every lost game ends at the escape (t_max 120 changes none).  One more
detection per target (``--force 1``) gives 59/60; the sweep-planner variants tried alone
(seen-once horizon 4, 6, 8 ticks; the fan without silence) give 50/60 with 10 of the 11
same seeds lost, and two concurrent seen-once sweeps (43/60) or one batch of unseen lines
(40/60) lose more.  On the fresh seeds 700-759: 44/60, of which 2 lost games are a pursuit
of target 2's track that captured target 1 on its way (the track is deleted as captured).

Session 30 (``results/redetection_causes.json``, key ``session30``): the base at its head
(the three new switches off: ``--set redetect.EARLY_TICKS=0 --set redetect_seen.BOUNCE=
--set redetect_seen.BEST_FIRST=0``) 49/60; early sweeps of partial tracks alone 50/60;
with best-first seen-once order 50/60; with step-backs in id order 50/60 (other seeds);
all three 52/60 (505, 616, 623 gained, none lost), on 700-759 46/60 and on 800-859
56/60 (as before: one seed gained, one lost in each).  Hold-out 900-999, run once:
91/100 [0.836, 0.958] (``results/redetection_holdout_900.json``).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from collections import Counter
from pathlib import Path

from mpsensor import simulate
from mpsensor.io import load_scenario
from mpsensor.scenario import GameConfig
from mpsensor.sim import events as _events
from mpsensor.sim.records import EventKind

SCENARIO = "problems/scenario2.toml"


def seeds_of(specs: list[str]) -> list[int]:
    """``"500-529"`` and ``"7"`` to seed lists."""
    out: list[int] = []
    for s in specs:
        a, _, b = s.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


class Recorder:
    """Wraps ``EventSources._detect``: records every entry and its outcome;
    optionally forces the first ``force`` missed entries of each target."""

    def __init__(self, force: int = 0, p_after: float | None = None):
        self.force, self.p_after = force, p_after
        self.entries: list[dict] = []
        self.forced: Counter = Counter()
        self._orig = _events.EventSources._detect

    def __enter__(self):
        rec = self

        def _detect(src, i, j, true_pos, *, entry=True):
            g = src.g
            p = src.cfg.p_detect
            draw = src.detection_draw(i, j) if p < 1 else 0.0  # the same draw as the engine's
            hit = draw < p
            late = rec.p_after is not None and g.time >= rec.p_after
            if not hit and (late or rec.forced[j] < rec.force):
                rec.forced[j] += 0 if late else 1
                hit = True
            rec.entries.append({"t": float(g.time), "sensor": i, "target": j, "hit": bool(hit)})
            if not hit:
                return
            z = g.measure(true_pos)
            disk = src._disk_entry(i) if entry else None
            src.observe([_events.Detection(g.time, (float(z[0]), float(z[1])), i, j, disk)])

        _events.EventSources._detect = _detect
        return self

    def __exit__(self, *exc):
        _events.EventSources._detect = self._orig


def classify(result, entries: list[dict]) -> list[dict]:
    """One record per target that was not captured."""
    out = []
    ev = result.events
    for j in range(result.scenario.n_targets):
        if any(e.kind is EventKind.CAPTURE and e.target == j for e in ev):
            continue
        mine = [e for e in entries if e["target"] == j]
        hits = sorted({round(e["t"], 9) for e in mine if e["hit"]})
        pursued = any(e.kind is EventKind.PURSUE and e.target == j for e in ev)
        esc = [e.time for e in ev if e.kind is EventKind.ESCAPE and e.target == j]
        cls = (
            "pursued"
            if pursued
            else "never_seen"
            if not hits
            else "seen_once"
            if len(hits) == 1
            else "partial"
        )
        out.append(
            {
                "target": j,
                "class": cls,
                "entries": len(mine),
                "missed": [(round(e["t"], 2), e["sensor"]) for e in mine if not e["hit"]],
                "detect_times": [round(t, 2) for t in hits],
                "exit": esc[0] if esc else None,
            }
        )
    return out


def per_target(result, entries: list[dict]) -> list[dict]:
    """Every target's entries, hits (detected entries) and whether it was captured."""
    cap = {e.target for e in result.events if e.kind is EventKind.CAPTURE}
    return [
        {
            "target": j,
            "entries": sum(e["target"] == j for e in entries),
            "hits": sum(e["target"] == j and e["hit"] for e in entries),
            "captured": j in cap,
        }
        for j in range(result.scenario.n_targets)
    ]


def run(seeds, *, search=True, force=0, p_after=None, p=0.7, game=None) -> list[dict]:
    sc = load_scenario(SCENARIO)
    rows = []
    for s in seeds:
        cfg = GameConfig.from_scenario(
            sc,
            p_detect=p,
            seed=s,
            detection_model="entry",
            redetect=True,
            search=search,
            **(game or {}),
        )
        with Recorder(force, p_after) as rec:
            t0 = time.perf_counter()
            r = simulate(sc, cfg)
            wall = time.perf_counter() - t0
        done = f"seed {s}: terminated {bool(r.terminated)} ({wall:.1f} s)"
        print(done, file=sys.stderr, flush=True)
        rows.append(
            {
                "seed": s,
                "terminated": bool(r.terminated),
                "end_time": float(r.end_time),
                "wall_s": wall,
                "lost": classify(r, rec.entries),
                "n_entries": len(rec.entries),
                "targets": per_target(r, rec.entries),
            }
        )
    return rows


def constants(items: list[str]) -> list[tuple[object, str, object]]:
    """``module.NAME=value`` items (``redetect_seen.MAX_SWEEPS=2``; a tuple constant
    takes comma-separated floats, empty for none) as ``(module, NAME, value)`` of
    ``mpsensor.sim.module``, the value of the constant's own type."""
    out = []
    for item in items:
        name, _, value = item.partition("=")
        mod, _, const = name.rpartition(".")
        module = importlib.import_module(f"mpsensor.sim.{mod}")
        cur = getattr(module, const)
        if isinstance(cur, tuple):
            out.append((module, const, tuple(float(x) for x in value.split(",") if x)))
        else:
            out.append((module, const, type(cur)(float(value))))
    return out


def game_settings(items: list[str]) -> dict:
    """``key=value`` items of ``[game]`` (``late_pursuit=true``, ``seen_sweeps=2``,
    ``detection_draws=pair``): booleans, whole numbers as int, numbers, else text."""
    game: dict = {}
    for item in items:
        key, _, value = item.partition("=")
        low = value.strip().lower()
        if low in ("true", "false"):
            game[key] = low == "true"
            continue
        try:
            num = float(value)
        except ValueError:
            game[key] = value.strip()
            continue
        game[key] = int(num) if num.is_integer() else num
    return game


def main() -> None:
    from _bench import finish, provenance  # here: the tests import this module bare

    prov = provenance()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", nargs="+")
    ap.add_argument("--no-search", action="store_true")
    ap.add_argument("--force", type=int, default=0)
    ap.add_argument(
        "--game",
        action="append",
        default=[],
        help="a [game] key=value (late_pursuit=true, seen_sweeps=2): a game setting changed alone",
    )
    ap.add_argument("--p-after", type=float, default=None)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        help="module.NAME=value (redetect_seen.MAX_SWEEPS=2; tuples: 0.5,1 or empty)",
    )
    a = ap.parse_args()
    for module, const, value in constants(a.set):  # one constant changed alone
        setattr(module, const, value)
    game = game_settings(a.game)
    rows = run(
        seeds_of(a.seeds), search=not a.no_search, force=a.force, p_after=a.p_after, game=game
    )
    cls: Counter = Counter()
    for r in rows:
        for lost in r["lost"]:
            cls[lost["class"]] += 1
            print(
                f"seed {r['seed']} target {lost['target'] + 1}: {lost['class']:10s} "
                f"entries {lost['entries']} detected at {lost['detect_times']} "
                f"missed {lost['missed']} exit {lost['exit']}"
            )
    n = len(rows)
    term = sum(r["terminated"] for r in rows)
    wall = sum(r["wall_s"] for r in rows) / max(n, 1)
    print(f"terminated {term}/{n}; lost targets by class: {dict(cls)}; wall/game {wall:.2f} s")
    if a.json:  # the games, after the one provenance record
        record = {
            "provenance": finish(prov),
            "seeds": a.seeds,
            "set": a.set,
            "game": a.game,
            "games": rows,
        }
        a.json.write_text(json.dumps(record, indent=1) + "\n")


if __name__ == "__main__":
    main()
