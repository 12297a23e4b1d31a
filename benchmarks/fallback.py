"""Pursuit that copes (issue 22): the pure-pursuit fallback against manoeuvring targets.

Cells:

* ``manoeuvre.toml``: Scenario 2's field and sensors with two manoeuvring
  targets (``problems/manoeuvre.toml``); game ``s`` gives target ``j`` the
  manoeuvre seed ``1000 s + j + 1`` (its own random turns) and the Poisson
  turn rate of the cell (0.1 and 0.3 per s).
* ``sweep``: the random games of issue 21 (``SweepSpec(n_sensors=9,
  n_targets=3, t_max=120)``, seed ``s``) with manoeuvring (``"manoeuvre"``)
  or straight (``"cross"``) targets and slow pursuers (``v_pursuer_max =
  0.25`` m/s for targets of 0.1-0.2 m/s), so that interception points
  outside S are common.

Every game is played twice on the same seeds (paired): with
``[game] fallback = "none"`` (the paper's rule) and ``"pure_pursuit"``
(:mod:`mpsensor.sim.guidance`).  Per cell: the capture rate of each (Wilson
95 %), the paired difference of captures per game (mean, normal 95 %
interval, 1.96 standard errors), the games that differ, the games in which
the fallback acted (a pursuit event or re-plan on a
:class:`~mpsensor.sim.guidance.GuidancePlan`), and the paired difference of
the mean capture time over the targets captured in both games.

Run: ``PYTHONPATH=$PWD python benchmarks/fallback.py [n] [--out FILE]``
(default 150 games per cell); writes ``benchmarks/results/fallback.json``
(with its provenance, ``_bench.provenance``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
from _bench import finish, provenance

import mpsensor.sim.guidance as guidance
from mpsensor.io.loader import load_scenario
from mpsensor.sim import simulate
from mpsensor.stats import proportion
from mpsensor.sweep import SweepSpec
from mpsensor.sweep.games import make_game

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


def sweep_game(motion: str, s: int):
    """Game ``s`` of the issue-21 sweep with ``motion`` targets and slow pursuers."""
    spec = SweepSpec(
        n_sensors=(9,),
        n_targets=(3,),
        seeds=(s,),
        t_max=(120.0,),
        target_motion=(motion,),
        v_pursuer_max=(0.25,),
    )
    (p,) = spec.games()
    sc = make_game(p)
    return dataclasses.replace(sc, game=p.game_config())


def play(sc, fallback: str) -> dict:
    """Captures (target -> time), end time, and whether the fallback acted."""
    acted = []
    follow = guidance.follow_plan

    def spy(g, i, plan, kind, **kw):
        done = follow(g, i, plan, kind, **kw)
        acted.append(done and isinstance(plan, guidance.GuidancePlan))
        return done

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


def cell(name: str, games, n: int) -> dict:
    """The paired games ``games(s)``, ``s < n``, with and without the law."""
    rows = []
    for s in range(n):
        sc = games(s)
        rows.append((play(sc, "none"), play(sc, "pure_pursuit"), sc.n_targets))
    m = sum(k for _, _, k in rows)
    k0 = sum(len(a["captures"]) for a, _, _ in rows)
    k1 = sum(len(b["captures"]) for _, b, _ in rows)
    diff = [len(b["captures"]) - len(a["captures"]) for a, b, _ in rows]
    both = [
        b["captures"][j] - a["captures"][j]
        for a, b, _ in rows
        for j in a["captures"]
        if j in b["captures"]
    ]
    return {
        "cell": name,
        "games": n,
        "targets": m,
        "capture_rate_none": [round(k0 / m, 4), *wilson(k0, m)],
        "capture_rate_pure_pursuit": [round(k1 / m, 4), *wilson(k1, m)],
        "captures_per_game_diff": mean_ci(diff),
        "games_more": sum(d > 0 for d in diff),
        "games_fewer": sum(d < 0 for d in diff),
        "games_identical_captures": sum(a["captures"] == b["captures"] for a, b, _ in rows),
        "games_fallback_acted": sum(b["acted"] for _, b, _ in rows),
        "capture_time_diff_both_s": mean_ci(both),
        "captured_both": len(both),
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", nargs="?", type=int, default=150, help="games per cell")
    ap.add_argument("--out", type=Path, default=OUT, help=f"JSON output (default {OUT})")
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    n = args.n
    base = load_scenario(SCENARIO)
    cells = []
    plan = [
        *((f"manoeuvre.toml, rate {r:g}/s", lambda s, r=r: game(base, s, r)) for r in (0.1, 0.3)),
        *(
            (f"sweep, {m}, v_pursuer_max 0.25", lambda s, m=m: sweep_game(m, s))
            for m in ("manoeuvre", "cross")
        ),
    ]
    for name, games in plan:
        c = cell(name, games, n)
        cells.append(c)
        print(json.dumps(c), flush=True)
    out = {"provenance": finish(prov), "cells": cells}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out} in {out['provenance']['wall_s']:.1f} s")


if __name__ == "__main__":
    main()
