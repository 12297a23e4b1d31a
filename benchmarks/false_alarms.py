"""False alarms at the paper's scale (issue 21): wall time with and without them.

``problems/large.toml`` (N = 50, M = 10, L = 100 km) is played with the
same seed at ``false_alarm_rate = 0`` and ``0.02`` per sensor-second, the
two settings alternating, ``repeats`` times each, in one process; the
machine's load average is recorded before and after.  The target: the
game with false alarms terminates in at most 3x the wall time of the game
without.  Also recorded: the expected false alarms against the game's
limit (:func:`mpsensor.sim.limits.false_alarm_limit`), the false alarms
made, the association time and the tracker's purity.

Run: ``PYTHONPATH=$PWD python benchmarks/false_alarms.py [repeats]``;
writes ``benchmarks/results/false_alarms.json``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import sys
import time
from pathlib import Path

from _bench import stats

from mpsensor.io import load_scenario
from mpsensor.sim import simulate
from mpsensor.sim.limits import false_alarm_limit
from mpsensor.sweep.provenance import provenance

ROOT = Path(__file__).resolve().parent.parent
RATES = (0.0, 0.02)


def play(rate: float) -> dict:
    """One game of ``problems/large.toml`` at ``rate`` (seed of the file)."""
    sc = load_scenario(ROOT / "problems" / "large.toml")
    cfg = dataclasses.replace(sc.game, false_alarm_rate=rate)
    t0 = time.perf_counter()
    r = simulate(sc, cfg)
    wall = time.perf_counter() - t0
    m = r.summary.association.metrics
    n_steps = max(1, math.ceil(cfg.t_max / cfg.dt - 1e-9))
    return dict(
        wall_s=wall,
        terminated=bool(r.terminated),
        end_time_s=float(r.end_time),
        false_alarms=int(r.summary.false_alarms),
        expected_false_alarms=rate * sc.n_sensors * cfg.t_max,
        limit=false_alarm_limit(sc.n_sensors + sc.n_targets, n_steps),
        association_s=float(r.summary.module_time.get("association", 0.0)),
        confirmed_purity=float(m.confirmed_purity),
        false_tracks=int(m.false_tracks),
        captures=int(r.summary.captures),
    )


def main(repeats: int = 3) -> dict:
    load0 = os.getloadavg()
    runs: dict[float, list[dict]] = {r: [] for r in RATES}
    for k in range(repeats):
        for rate in RATES:
            out = play(rate)
            runs[rate].append(out)
            print(f"repeat {k}: rate {rate}: {out}", flush=True)
    load1 = os.getloadavg()
    walls = {r: [x["wall_s"] for x in runs[r]] for r in RATES}
    ratio = stats(walls[0.02])["median_s"] / stats(walls[0.0])["median_s"]
    result = dict(
        scenario="problems/large.toml",
        rates=list(RATES),
        repeats=repeats,
        runs={str(r): runs[r] for r in RATES},
        wall={str(r): stats(walls[r]) for r in RATES},
        ratio_median=ratio,
        target_ratio=3.0,
        met=bool(ratio <= 3.0 and all(x["terminated"] for x in runs[0.02])),
        load_average_before=list(load0),
        load_average_after=list(load1),
        cpus=os.cpu_count(),
        **provenance(),
    )
    out = ROOT / "benchmarks" / "results" / "false_alarms.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"median wall ratio (0.02 / 0): {ratio:.2f}; written {out}")
    return result


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
