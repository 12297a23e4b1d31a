"""Reactive evaders against straight targets (issue 22): captures and t_f, paired seeds.

The random games of issue 21 (``SweepSpec(n_sensors=9, n_targets=3,
t_max=120)``: L = 10 m, r = 2.5 m; the sweep's sensors, policy and targets),
each seed played twice on the same sensors and the same targets (entry
point, heading, speed, t0): once straight (``motion = "cross"``, the
control) and once as reactive evaders (``motion = "evade"``) with the
parameters below (the same for every target).  The evaders' flee speed is
their own speed (``flee_speed = None``): what changes is only their course.

Per arm: the median time an escaped target spent in the game and a
captured one took to be captured (from its entry), the
fraction of targets captured (Wilson 95 %), the fraction of games ended
with every target captured (Wilson 95 %), and t_f (the end of a game where
every target was captured: the mean over the games both arms captured;
the paired difference with a normal 95 % interval, 1.96 standard
errors); McNemar's exact test on the paired game outcomes.

Run: ``PYTHONPATH=$PWD python benchmarks/evaders.py [n_seeds] [first_seed]
[radius] [exit_bias] [--out FILE]`` (default 50 0 1.0 0.25); writes
``benchmarks/results/evaders_<radius>_<exit_bias>_<first_seed>.json`` (with
its provenance, ``_bench.provenance``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
from _bench import finish, provenance

from mpsensor.scenario import EvadeParams
from mpsensor.sim.stepping import GameRun
from mpsensor.stats import mcnemar_exact, proportion
from mpsensor.sweep import SweepSpec
from mpsensor.sweep.games import make_game

OUT = Path(__file__).parent / "results"


def wilson(k: int, n: int) -> list[float]:
    """Wilson 95 % interval of k / n (:func:`mpsensor.stats.proportion`), 4 decimals."""
    p = proportion(k, n)
    return [round(float(p.low), 4), round(float(p.high), 4)]


def _median(xs: list[float]) -> float | None:
    return round(float(np.median(xs)), 3) if xs else None


def evaders(sc, params: EvadeParams):
    """``sc`` with every target a reactive evader (same start, heading, speed, t0)."""
    targets = tuple(
        dataclasses.replace(t, motion="evade", motion_params=params) for t in sc.targets
    )
    return dataclasses.replace(sc, targets=targets)


def play(sc, cfg) -> dict:
    run = GameRun(sc, cfg)
    res = run.run()
    fates = [o.fate.value for o in res.summary.outcomes]
    changes = run.evasion.changes if run.evasion is not None else 0
    all_captured = all(f == "captured" for f in fates)
    escaped_after = [  # how long an escaped target was in the game, s
        round(float(o.end_time - o.entry_time), 3)
        for o in res.summary.outcomes
        if o.fate.value == "escaped"
    ]
    captured_after = [  # from entry to capture, s
        round(float(o.capture_time - o.entry_time), 3)
        for o in res.summary.outcomes
        if o.fate.value == "captured"
    ]
    return {
        "escaped_after": escaped_after,
        "captured_after": captured_after,
        "captured": sum(f == "captured" for f in fates),
        "targets": len(fates),
        "all_captured": all_captured,
        "t_f": float(res.end_time) if all_captured else None,
        "course_changes": changes,
    }


def main(n: int, first: int, radius: float, bias: float) -> dict:
    params = EvadeParams(radius=radius, exit_bias=bias)
    spec = SweepSpec(
        n_sensors=(9,), n_targets=(3,), seeds=tuple(range(first, first + n)), t_max=(120.0,)
    )
    rows = []
    for p in spec.games():
        sc, cfg = make_game(p), p.game_config()
        rows.append(
            {"seed": p.seed, "cross": play(sc, cfg), "evade": play(evaders(sc, params), cfg)}
        )
    out: dict = {"n_seeds": n, "first_seed": first, "params": dataclasses.asdict(params)}
    for arm in ("cross", "evade"):
        k = sum(r[arm]["captured"] for r in rows)
        m = sum(r[arm]["targets"] for r in rows)
        g = sum(r[arm]["all_captured"] for r in rows)
        out[arm] = {
            "targets_captured": [k, m, round(k / m, 4), wilson(k, m)],
            "games_all_captured": [g, n, round(g / n, 4), wilson(g, n)],
            "course_changes": sum(r[arm]["course_changes"] for r in rows),
            "escaped_after_median_s": _median([x for r in rows for x in r[arm]["escaped_after"]]),
            "captured_after_median_s": _median([x for r in rows for x in r[arm]["captured_after"]]),
        }
    both = [r for r in rows if r["cross"]["all_captured"] and r["evade"]["all_captured"]]
    if both:
        d = np.array([r["evade"]["t_f"] - r["cross"]["t_f"] for r in both])
        se = float(d.std(ddof=1) / math.sqrt(len(d))) if len(d) > 1 else math.nan
        out["t_f_both_captured"] = {
            "games": len(both),
            "cross_mean": round(float(np.mean([r["cross"]["t_f"] for r in both])), 3),
            "evade_mean": round(float(np.mean([r["evade"]["t_f"] for r in both])), 3),
            "diff_mean": round(float(d.mean()), 3),
            "diff_ci95": [
                round(float(d.mean() - 1.96 * se), 3),
                round(float(d.mean() + 1.96 * se), 3),
            ],
        }
    mc = mcnemar_exact(
        [r["cross"]["all_captured"] for r in rows], [r["evade"]["all_captured"] for r in rows]
    )
    out["mcnemar_all_captured"] = {
        "cross_only": mc.a_only,
        "evade_only": mc.b_only,
        "p_value": round(float(mc.p_value), 6),
    }
    out["games"] = rows
    return out


def cli(argv: list[str] | None = None) -> None:
    """The command line (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n_seeds", nargs="?", type=int, default=50)
    ap.add_argument("first_seed", nargs="?", type=int, default=0)
    ap.add_argument("radius", nargs="?", type=float, default=1.0)
    ap.add_argument("exit_bias", nargs="?", type=float, default=0.25)
    ap.add_argument("--out", type=Path, default=None, help="JSON output (default: see above)")
    a = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    res = main(a.n_seeds, a.first_seed, a.radius, a.exit_bias)
    res = {"provenance": finish(prov), **res}
    path = a.out or OUT / f"evaders_{a.radius:g}_{a.exit_bias:g}_{a.first_seed}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(res, indent=1) + "\n")
    summary = {k: v for k, v in res.items() if k != "games"}
    print(json.dumps(summary, indent=1))
    print(f"wrote {path}")


if __name__ == "__main__":
    cli()
