"""Why every seed of the old NLP ended at the same value on obstacle fields (issue 11).

The issue: on a 15 m field with three obstacles, 12 sensors of r = 1.5 m,
k = 2, ``greedy`` reached P_S^2 = 0.76-0.79 and ``ipopt`` with 16 starts
0.67-0.71, the same from every seed.  This script measures each hypothesis
on the suite's ``field12`` problem (``benchmarks/placement.py``): the NLP
alone (no constructive start, no refinement) from the same 8 random
starts, continuation ``s = 1, 0.35, 0.12``, under one change at a time:

* the surrogate's resolution (the fixed sample of tracks): 24 headings and
  2000 tracks (the default), 64 headings and every entry point;
* the log-sum-exp obstacle constraints: the same field without obstacles;
* the schedule: only the sharp stage, a coarser first stage;
* the objective scale (unscaled, as before issue 11);
* whether the starts differ (smallest distance between two starts) and
  whether the NLP fails (status counts: a fallback returned);
* the old NLP's first start, the App. B/C boundary layout, which is the
  same for every seed, through the same schedule;

and compares with the greedy placement, whose near-coincident pairs it
counts.  Exact P_S^2 throughout.

Run from the repository root::

    python benchmarks/placement_diagnosis.py      # ~5 min; JSON in benchmarks/results/
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

import mpsensor.placement.nlp as nlp_module
from mpsensor.io import write_json
from mpsensor.placement import PlacementProblem, solve_placement, stacked_pairs
from mpsensor.placement.multistart import _random_start
from mpsensor.scenario import PlacementMethod, Workspace

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _bench import finish, provenance  # noqa: E402
from placement import PROBLEMS  # noqa: E402

OUT = Path("benchmarks") / "results" / "placement_diagnosis.json"
SCHEDULE = (1.0, 0.35, 0.12)


def run(problem, starts, schedule, n_headings=24, max_tracks=2000, scale=None):
    """Exact P_S^2 after the schedule from each start, and the stage statuses."""
    saved = nlp_module.objective_scale
    if scale is not None:
        nlp_module.objective_scale = lambda p: scale
    try:
        nlp = nlp_module._NLP(problem, PlacementMethod.IPOPT, {}, n_headings, max_tracks)
    finally:
        nlp_module.objective_scale = saved
    values, statuses = [], Counter()
    t0 = time.perf_counter()
    for x0 in starts:
        x = x0.ravel()
        for s in schedule:
            stage = nlp.solve(x, s)
            statuses[str(stage.status)] += 1
            x = stage.x
        values.append(problem.objective(x.reshape(-1, 2)))
    return {
        "median": float(np.median(values)),
        "max": float(np.max(values)),
        "values": values,
        "statuses": dict(statuses),
        "n_tracks": nlp.surrogate.n_tracks,
        "seconds": time.perf_counter() - t0,
    }


def main() -> int:
    prov = provenance()
    problem = PROBLEMS["field12"][1]()
    free = PlacementProblem(Workspace(problem.side), problem.radii, problem.k, 0.15)
    rng = np.random.default_rng(2024)
    starts = [_random_start(problem, rng) for _ in range(8)]
    d = min(float(np.abs(a - b).max()) for i, a in enumerate(starts) for b in starts[i + 1 :])
    greedy = solve_placement(problem, method="greedy")
    boundary = solve_placement(problem, method="boundary")
    rows = {
        "default (24 headings, 2000 tracks, scaled)": run(problem, starts, SCHEDULE),
        "fine surrogate (64 headings, every entry point)": run(
            problem, starts, SCHEDULE, 64, 10**6
        ),
        "no obstacles (same starts)": run(free, starts, SCHEDULE),
        "sharp stage only (s = 0.12)": run(problem, starts, (0.12,)),
        "coarser start (s = 3, 1, 0.35, 0.12)": run(problem, starts, (3.0, *SCHEDULE)),
        "unscaled objective (before issue 11)": run(problem, starts, SCHEDULE, scale=1.0),
        # the old NLP's first start, the same for every seed
        "App. B/C boundary start (deterministic), unscaled": run(
            problem, [boundary.positions], SCHEDULE, scale=1.0
        ),
    }
    print(f"field12: {PROBLEMS['field12'][0]}")
    print(f"8 random starts, smallest distance between two: {d:.2f} m (max-norm)")
    print(f"{'variant':<50} {'median':>8} {'max':>8}  statuses")
    for name, r in rows.items():
        print(f"{name:<50} {r['median']:>8.4f} {r['max']:>8.4f}  {r['statuses']}")
    pairs = stacked_pairs(problem, greedy.positions)
    print(f"boundary layout itself: {boundary.objective:.4f}")
    print(
        f"greedy: {greedy.objective:.4f}, {len(pairs)} stacked pairs "
        f"(sensors {', '.join(f'{i + 1}&{j + 1}' for i, j in pairs)})"
    )
    write_json(
        OUT,
        {
            "provenance": finish(prov),
            "problem": PROBLEMS["field12"][0],
            "starts_min_distance_m": d,
            "variants": rows,
            "greedy": {"objective": greedy.objective, "stacked_pairs": pairs},
            "boundary_layout_objective": boundary.objective,
            "greedy_positions_m": greedy.positions.tolist(),
        },
    )
    print(f"JSON written to {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
