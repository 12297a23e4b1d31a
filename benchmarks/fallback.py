"""Pursuit that copes (issue 22): the pure-pursuit fallback against manoeuvring targets.

Scenario 2's field and sensors with two manoeuvring targets
(``problems/manoeuvre.toml``); game ``s`` gives target ``j`` the manoeuvre
seed ``1000 s + j + 1`` (its own random turns) and the Poisson turn rate of
the cell.  Every game is played twice on the same seeds (paired): with
``[game] fallback = "none"`` (the paper's rule) and ``"pure_pursuit"``
(:mod:`mpsensor.sim.guidance`).  Per cell: the capture rate of each (Wilson
95 %), the paired difference of captures per game (mean, normal 95 %
interval, 1.96 standard errors), the games that differ, the games in which
the fallback acted (a pursuit event or re-plan on a
:class:`~mpsensor.sim.guidance.GuidancePlan`), and the paired difference of
the mean capture time over the targets captured in both games.

Run: ``PYTHONPATH=$PWD python benchmarks/fallback.py [n] [rate ...]``
(default 200 games, rates 0.1 0.3 per s); writes
``benchmarks/results/fallback.json``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import mpsensor.sim.guidance as guidance
from mpsensor.io.loader import load_scenario
from mpsensor.sim import simulate
from mpsensor.stats import proportion

SCENARIO = Path(__file__).parent.parent / "problems" / "manoeuvre.toml"
OUT = Path(__file__).parent / "results" / "fallback.json"


def wilson(k: int, n: int) -> list[float]:
    """Wilson 95 % interval of k / n, 4 decimals."""
    p = proportion(k, n)
    return [round(float(p.low), 4), round(float(p.high), 4)]


def mean_ci(x: list[float]) -> list[float]:
    """Mean and its normal 95 % interval (1.96 standard errors)."""
    a = np.asarray(x, dtype=float)
    if len(a) == 0:
        return [math.nan, math.nan, math.nan]
    m = float(a.mean())
    h = 1.96 * float(a.std(ddof=1)) / math.sqrt(len(a)) if len(a) > 1 else math.nan
    return [round(m, 4), round(m - h, 4), round(m + h, 4)]


def game(base, s: int, rate: float):
    """The scenario of game ``s`` at turn rate ``rate``."""
    targets = [
        dataclasses.replace(
            t, motion_params=dataclasses.replace(t.motion_params, rate=rate, seed=1000 * s + j + 1)
        )
        for j, t in enumerate(base.targets)
    ]
    return dataclasses.replace(base, targets=targets)


def play(sc, fallback: str) -> dict:
    """Captures (target -> time), end time, and whether the fallback acted."""
    acted = []
    follow = guidance.follow_plan

    def spy(g, i, plan, kind):
        acted.append(isinstance(plan, guidance.GuidancePlan))
        return follow(g, i, plan, kind)

    guidance.follow_plan = spy
    import mpsensor.sim.decisions as dec
    import mpsensor.sim.state as st

    dec.follow_plan = st.follow_plan = spy
    try:
        res = simulate(sc, dataclasses.replace(sc.game, fallback=fallback))
    finally:
        guidance.follow_plan = dec.follow_plan = st.follow_plan = follow
    caps = {int(e.target): float(e.time) for e in res.events if str(e.kind) == "capture"}
    pursued = any("fallback" in e.detail for e in res.events)
    return {"captures": caps, "end": float(res.end_time), "acted": pursued or any(acted)}


def cell(base, n: int, rate: float) -> dict:
    rows = []
    for s in range(n):
        sc = game(base, s, rate)
        rows.append((play(sc, "none"), play(sc, "pure_pursuit")))
    m = base.n_targets
    k0 = sum(len(a["captures"]) for a, _ in rows)
    k1 = sum(len(b["captures"]) for _, b in rows)
    diff = [len(b["captures"]) - len(a["captures"]) for a, b in rows]
    both = [
        b["captures"][j] - a["captures"][j]
        for a, b in rows
        for j in a["captures"]
        if j in b["captures"]
    ]
    return {
        "rate": rate,
        "games": n,
        "targets": n * m,
        "capture_rate_none": [round(k0 / (n * m), 4), *wilson(k0, n * m)],
        "capture_rate_pure_pursuit": [round(k1 / (n * m), 4), *wilson(k1, n * m)],
        "captures_per_game_diff": mean_ci(diff),
        "games_more": sum(d > 0 for d in diff),
        "games_fewer": sum(d < 0 for d in diff),
        "games_fallback_acted": sum(b["acted"] for _, b in rows),
        "capture_time_diff_both": mean_ci(both),
        "captured_both": len(both),
    }


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    rates = [float(r) for r in sys.argv[2:]] or [0.1, 0.3]
    base = load_scenario(SCENARIO)
    t0 = time.perf_counter()
    cells = []
    for rate in rates:
        c = cell(base, n, rate)
        cells.append(c)
        print(json.dumps(c), flush=True)
    out = {
        "command": f"PYTHONPATH=$PWD python benchmarks/fallback.py {n} "
        + " ".join(f"{r:g}" for r in rates),
        "setting": "problems/manoeuvre.toml, target j of game s: manoeuvre seed 1000 s + j + 1",
        "wall_time_s": round(time.perf_counter() - t0, 1),
        "cells": cells,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {OUT} in {out['wall_time_s']} s")


if __name__ == "__main__":
    main()
