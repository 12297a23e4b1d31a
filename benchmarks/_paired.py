"""Paired switch-off / switch-on games of Scenario 2 (the redetection_s31 and
redetection_silence benchmarks): play, and summarise with McNemar's exact test.

A game whose rule never acted is played once with the switch on and counted as
identical with it off; ``verify`` such seeds are played both ways to check it.
"""

from __future__ import annotations

import contextlib
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import redetection_causes as causes
from redetection import clopper_pearson, mean_ci
from scipy import stats

from mpsensor import simulate
from mpsensor.scenario import GameConfig

Game = Callable[[int], tuple[dict, list[str]]]


def play_game(sc, seed: int, *, extra=None, context=None, **settings) -> tuple[dict, list[str]]:
    """One game of scenario ``sc`` at p_detect = 0.7, entry model, ``redetect``
    and ``search`` (``settings`` override or add game keys): its record (seed,
    terminated, end time, wall time, ``extra(result, context)``'s fields, the
    lost targets' classes) and its event log (``repr`` of each event).

    ``context`` (a context manager, entered around the game) patches what the
    benchmark switches; ``extra`` reads what it recorded."""
    cfg = GameConfig.from_scenario(
        sc,
        **{
            "p_detect": 0.7,
            "seed": seed,
            "detection_model": "entry",
            "redetect": True,
            "search": True,
            **settings,
        },
    )
    with causes.Recorder() as rec, context or contextlib.nullcontext() as ctx:
        t0 = time.perf_counter()
        r = simulate(sc, cfg)
        wall = time.perf_counter() - t0
    row = {
        "seed": seed,
        "terminated": bool(r.terminated),
        "end_time": float(r.end_time),
        "wall_s": wall,
        **(extra(r, ctx) if extra is not None else {}),
        "lost": causes.classify(r, rec.entries),
    }
    return row, [repr(e) for e in r.events] + [repr((r.terminated, r.end_time))]


def play_both(seeds: Sequence[int], on: Game, off: Game) -> dict:
    """Every seed with the switch on and off (both played); ``changed``: the
    event logs differ.  ``{"on": rows, "off": rows}``; progress on stderr."""
    rows_on, rows_off = [], []
    for s in seeds:
        a, log_a = on(s)
        b, log_b = off(s)
        a["changed"] = b["changed"] = log_a != log_b
        b["played"] = True
        rows_on.append(a)
        rows_off.append(b)
        print(
            f"seed {s}: on {a['terminated']} off {b['terminated']} changed {a['changed']} "
            f"({a['wall_s']:.1f} + {b['wall_s']:.1f} s)",
            file=sys.stderr,
            flush=True,
        )
    return {"on": rows_on, "off": rows_off}


def play_paired(seeds: Sequence[int], verify: int, on: Game, off: Game, acted) -> dict:
    """Every seed with the switch on; with it off where ``acted(row)`` or to verify."""
    rows_on, rows_off, checked = [], [], []
    for s in seeds:
        row, log = on(s)
        rows_on.append(row)
        if acted(row) or len(checked) < verify:
            other, log_off = off(s)
            if not acted(row):
                checked.append({"seed": s, "identical": log == log_off})
            other["played"] = True
        else:
            other = {**row, "played": False, "wall_s": None}
        rows_off.append(other)
        print(
            f"seed {s}: on {row['terminated']} off {other['terminated']} "
            f"acted {bool(acted(row))} ({row['wall_s']:.1f} s)",
            file=sys.stderr,
            flush=True,
        )
    return {"on": rows_on, "off": rows_off, "identity_checks": checked}


def paired_summary(on: list[dict], off: list[dict], acted) -> dict:
    """Terminated counts with Clopper-Pearson intervals, gained / lost seeds,
    McNemar's exact p, the games the rule acted in, t_f on - off, wall times."""
    n = len(on)
    k_on, k_off = sum(r["terminated"] for r in on), sum(r["terminated"] for r in off)
    pairs = list(zip(on, off, strict=True))
    gained = [a["seed"] for a, b in pairs if a["terminated"] and not b["terminated"]]
    lost = [a["seed"] for a, b in pairs if b["terminated"] and not a["terminated"]]
    k = len(gained) + len(lost)
    p = float(stats.binomtest(len(gained), k, 0.5).pvalue) if k else 1.0
    both = [(a, b) for a, b in pairs if a["terminated"] and b["terminated"]]
    walls = [r["wall_s"] for r in on]
    walls_off = [r["wall_s"] for r in off if r.get("played")]
    return {
        "n": n,
        "terminated_on": k_on,
        "ci95_on": clopper_pearson(k_on, n),
        "terminated_off": k_off,
        "ci95_off": clopper_pearson(k_off, n),
        "gained": len(gained),
        "lost": len(lost),
        "gained_seeds": gained,
        "lost_seeds": lost,
        "mcnemar_exact_p": p,
        "fired_games": sum(bool(acted(r)) for r in on),
        "t_f_on_minus_off": mean_ci([a["end_time"] - b["end_time"] for a, b in both]),
        "wall_per_game_on_s": sum(walls) / max(len(walls), 1),
        "wall_per_game_off_played_s": sum(walls_off) / max(len(walls_off), 1),
    }


def print_summary(s: dict) -> None:
    """One line of a :func:`paired_summary`: the counts with their intervals,
    gained and lost, McNemar's p, the games changed, t_f and the wall times."""
    print(
        f"n {s['n']}: terminated on {s['terminated_on']} {s['ci95_on']}, off {s['terminated_off']} "
        f"{s['ci95_off']}; gained {s['gained']} lost {s['lost']}, McNemar exact p "
        f"{s['mcnemar_exact_p']:.3g}; changed {s['fired_games']} games; t_f on - off "
        f"{s['t_f_on_minus_off']}; wall/game on {s['wall_per_game_on_s']:.2f} s, off "
        f"{s['wall_per_game_off_played_s']:.2f} s"
    )


def merged_arms(paths: Sequence[Path]) -> tuple[list[dict], list[dict], list[dict]]:
    """The two arms of the part files ``paths`` (their ``games.on`` / ``games.off``
    rows in order) and the parts themselves, for ``--merge``."""
    parts = [json.loads(p.read_text()) for p in paths]
    on = [r for d in parts for r in d["games"]["on"]]
    off = [r for d in parts for r in d["games"]["off"]]
    return on, off, parts


def write_paired(out: Path, prov: dict, summary: dict, rest: dict) -> None:
    """The benchmark's JSON: its provenance (finished now), the summary and ``rest``."""
    from _bench import finish

    text = json.dumps(
        {"provenance": finish(prov), "summary": summary, **rest}, indent=1, default=str
    )
    out.write_text(text + "\n")
    print(f"wrote {out}")


def run_or_merge(
    a, prov: dict, play: Callable[[list[int]], dict], extra: dict | None = None
) -> None:
    """The ``main`` of a benchmark that plays both arms on every seed: ``--merge``
    the part files ``a.merge``, or play the seeds ``a.seeds`` (``play(seeds)`` ->
    :func:`play_both`'s ``{"on", "off"}``; ``extra``: more fields of the record);
    the summary printed and written to ``a.out`` (``changed``: the event logs differ)."""
    if a.merge:
        on, off, parts = merged_arms(a.merge)
        res = {"merged": [str(p) for p in a.merge], "parts": [d["provenance"] for d in parts]}
    else:
        g = play(causes.seeds_of(a.seeds))
        on, off, res = g["on"], g["off"], {"games": g, **(extra or {})}
    s = paired_summary(on, off, lambda r: r["changed"])
    print_summary(s)
    write_paired(a.out, prov, s, res)
