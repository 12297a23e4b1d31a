"""Cost of ``motion = "avoid"`` (issue 22): how the game-start path planning grows
with the obstacles and the targets.

1. **Obstacles**: a grid of ``n`` convex ``v``-gons (regular, radius 0.3 of the
   cell) in a square of side ``sqrt(n)`` cells of 1 m; 20 targets entering
   from the west wall, heading east along rows that hit the obstacles.  Time of
   the clearance (buffer + union + tree, once per workspace and margin) and of
   the 20 detours, per ``n`` and ``v``; legs per path.
2. **Targets**: ``M`` avoiding targets on crossing lines in a 10 m square
   with 5 obstacles, speeds free in [0.2, 0.6] m/s: the time of
   :meth:`Avoid.in_game` for all (detours plus the separation search, up to
   ``M (M - 1) / 2`` closest approaches per tried speed).

Best of 3 repeats each (a fresh scenario each time: nothing cached across
repeats but the clearance of part 1, timed separately).

Run: ``PYTHONPATH=$PWD python benchmarks/avoid.py [--out FILE]``; writes
``benchmarks/results/avoid.json`` (with its provenance, ``_bench.provenance``).
"""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from pathlib import Path

import numpy as np
from _bench import finish, provenance

from mpsensor.scenario import Scenario, Sensor, Target, Workspace
from mpsensor.scenario.avoid import AvoidParams
from mpsensor.scenario.detour import _clearance, clearance, detour

OUT = Path(__file__).resolve().parent / "results" / "avoid.json"
_SENSOR = Sensor((0.01, 0.01), 0.005, v_max=5.0, omega_max=2.0)


def _grid(n: int, v: int) -> tuple[float, list[list[tuple[float, float]]]]:
    side = int(math.ceil(math.sqrt(n)))
    ang = 2 * np.pi * np.arange(v) / v + 0.1
    obs = []
    for k in range(n):
        cx, cy = k % side + 0.5, k // side + 0.5
        obs.append([(cx + 0.3 * math.cos(a), cy + 0.3 * math.sin(a)) for a in ang])
    return float(side), obs


def _best(fn, repeats: int = 3) -> float:
    out = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t)
    return out


def obstacles_part() -> list[dict]:
    rows = []
    for n in (1, 10, 100, 1000, 2000):
        for v in (4, 16, 64):
            if n * v > 10_000:  # the workspace's vertex limit
                continue
            side, obs = _grid(n, v)
            ws = Workspace(side, obs)
            polys = tuple(ws.obstacle_polygons)

            def build(polys=polys, side=side):
                _clearance.cache_clear()
                clearance(side, polys, 0.1)

            t_build = _best(build)
            cl = clearance(side, polys, 0.1)
            ys = np.linspace(0.5, side - 0.5, 20) + 0.05
            legs = []

            def run(cl=cl, ys=ys, legs=legs):
                legs.clear()
                for y in ys:
                    pts, _ = detour(cl, (0.0, float(y)), 0.0)
                    legs.append(len(pts) - 1)

            t_det = _best(run)
            rows.append(
                {
                    "obstacles": n,
                    "vertices_each": v,
                    "components": len(cl.components),
                    "clearance_s": t_build,
                    "detours_20_s": t_det,
                    "legs_mean": float(np.mean(legs)),
                }
            )
            print(
                f"n={n:5d} v={v:3d}  clearance {t_build * 1e3:8.2f} ms  20 detours "
                f"{t_det * 1e3:8.2f} ms  legs/path {np.mean(legs):7.1f}"
            )
    return rows


_FIELD = [
    [(2.0, 2.0), (3.5, 2.2), (3.0, 3.5)],
    [(6.0, 1.0), (8.0, 1.0), (8.0, 2.5), (6.0, 2.5)],
    [(5.5, 5.0), (7.0, 5.0), (6.25, 6.5)],
    [(2.0, 6.0), (3.0, 5.5), (4.0, 6.0), (4.0, 7.5), (3.0, 8.0), (2.0, 7.5)],
    [(7.5, 7.5), (8.5, 7.2), (8.8, 8.6), (7.9, 8.9)],
]


def targets_part() -> list[dict]:
    rows = []
    rng = np.random.default_rng(0)
    for m in (2, 5, 10, 20, 40):
        params = AvoidParams(margin=0.2, separation=0.3, speed_min=0.2, speed_max=0.6)
        targets = []
        for _ in range(m):
            u = float(rng.uniform(0.5, 9.5))
            side = int(rng.integers(4))
            origin, inward = [
                ((u, 0.0), 90.0),
                ((10.0, u), 180.0),
                ((u, 10.0), 270.0),
                ((0.0, u), 0.0),
            ][side]
            h = math.radians(inward + float(rng.uniform(-45, 45)))
            targets.append(
                Target(
                    origin,
                    h,
                    float(rng.uniform(0.3, 0.5)),
                    float(rng.uniform(0, 20)),
                    motion="avoid",
                    motion_params=params,
                )
            )

        def run(targets=targets):
            sc = Scenario(Workspace(10.0, _FIELD), [_SENSOR], targets, k=1)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                ms = [t.trajectory.in_game(sc, j) for j, t in enumerate(sc.targets)]
            return ms, len(caught)

        t = _best(lambda: run())
        ms, n_warn = run()
        slowed = sum(1 for mo, tg in zip(ms, targets, strict=True) if mo.speed != tg.speed)
        rows.append(
            {
                "targets": m,
                "in_game_all_s": t,
                "speed_changed": slowed,
                "conflicts_unresolved": n_warn,
            }
        )
        print(
            f"M={m:3d}  in_game for all {t * 1e3:8.2f} ms  speed changed {slowed:3d}  "
            f"unresolved (closest fallback) {n_warn:3d}"
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT, help=f"JSON output (default {OUT})")
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    parts = {"obstacles": obstacles_part(), "targets": targets_part()}
    result = {"provenance": finish(prov), **parts}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
