"""Generate problems/scenario1.toml: Scenario 1 of the paper (sec. 5.1, Fig. 5.1).

"Multiple static sensors and one pursuer ... Static sensors are placed to
optimally cover a given area [17].  If a target (evader) is detected, then
a mobile sensor can be sent to investigate or capture the target ... This
scenario includes obstacles and the use of the reward function (3.1)."

The paper gives no coordinates.  Construction (deterministic: run
``python problems/make_scenario1.py`` to rewrite the file):

- the environment of Scenario 2 (sec. 5.2 says it "considers the same
  environment"): the 10 m square and its two obstacles;
- six static detectors (v_max = 0, r = 1.25 m, 0.25 m platforms) placed by
  our placement, ``mpsensor.placement.solve_placement(method="ipopt")``,
  maximising the **track coverage** P_S^2 (eq. 3.2; k = k_partial = 2 so
  that a target crossing two disks becomes partially observed), with
  disjoint disks (``min_separation="disjoint"``: spatially distributed
  detections; without it eq. 3.2 stacks disks in pairs) and platforms kept
  off the obstacles.  We chose track coverage over the area coverage of
  [17] because sec. 3.1 argues that area coverage "may not lead to
  effective cooperative detections" of moving targets;
- one mobile pursuer (1 m/s, 2 rad/s) in the middle of the free part;
- one target: the first track, in the order of :func:`candidate_tracks`
  (entry points along the four sides, headings across the
  inward half-plane, 0.4 m/s), that stays 0.3 m clear of the obstacles and
  with which the game goes the way Scenario 1 is described: two static
  detections make the track partially observed, the reward policy (sec. 3,
  eq. 3.1) sends the pursuer along the A* channel to observe it, a third
  detection makes it fully observed (k = 3) and the pursuer captures it.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mpsensor.io import atomic_write_text  # noqa: E402
from mpsensor.placement import PlacementProblem, solve_placement  # noqa: E402
from mpsensor.scenario import Obstacle, Platform, Workspace  # noqa: E402

OBSTACLES = {
    "block": [[6.5, 1.0], [8.0, 1.0], [8.0, 2.5], [6.5, 2.5]],
    "wedge": [[5.5, 5.0], [7.0, 5.0], [6.25, 6.5]],
}
N_STATIC, RADIUS, PLATFORM = 6, 1.25, 0.25
PURSUER = (7.5, 8.0)
TARGET_SPEED = 0.4


def place() -> tuple[list[tuple[float, float]], float]:
    """The static detectors: P_S^2-optimal, disjoint (IPOPT, 8 seeded starts)."""
    ws = Workspace(10.0, tuple(Obstacle(v, n) for n, v in OBSTACLES.items()))
    problem = PlacementProblem(
        ws,
        (RADIUS,) * N_STATIC,
        2,
        0.05,
        platforms=Platform.square(PLATFORM),
        min_separation="disjoint",
    )
    res = solve_placement(problem, method="ipopt", rng=0, n_starts=8)
    if not res.feasible:
        raise SystemExit(f"placement infeasible: {res.message}")
    return [(round(float(x), 4), round(float(y), 4)) for x, y in res.positions], res.objective


def candidate_tracks():
    """(entry point, heading) on a grid: the left, bottom, right and top sides,
    every 0.5 m, headings from the inward normal out to +-75 degrees in 15
    degree steps."""
    offsets = [math.radians(d) for d in (0, 15, -15, 30, -30, 45, -45, 60, -60, 75, -75)]
    along = [0.5 * k for k in range(1, 20)]
    sides = (
        (lambda a: (0.0, a), 0.0),
        (lambda a: (a, 0.0), math.pi / 2),
        (lambda a: (10.0, a), math.pi),
        (lambda a: (a, 10.0), -math.pi / 2),
    )
    for point, normal in sides:
        for a in along:
            for off in offsets:
                yield point(a), normal + off


def _story(result) -> bool:
    """The game goes as sec. 5.1 describes (see the module docstring)."""
    kinds = [(e.kind.value, e.sensor) for e in result.events]
    pursuer = result.scenario.n_sensors - 1
    detections = [s for k, s in kinds if k == "detect"]
    return (
        result.terminated
        and len(detections) >= 3
        and all(s != pursuer for s in detections[:2])
        and ("deploy", pursuer) in kinds
        and ("pursue", pursuer) in kinds
        and kinds.index(("deploy", pursuer)) < kinds.index(("pursue", pursuer))
    )


def choose_target(workspace: Workspace, sensors: tuple) -> tuple[tuple[float, float], float]:
    """The first candidate track of :func:`candidate_tracks` that tells the story."""
    import shapely

    from mpsensor.scenario import Scenario, Target
    from mpsensor.sim import GameConfig, simulate

    blocked = shapely.union_all(workspace.obstacle_polygons).buffer(0.3)
    for entry, heading in candidate_tracks():
        target = Target(entry, heading, TARGET_SPEED)
        chord = target.chord(workspace.side)
        if chord is None or shapely.LineString(chord).intersects(blocked):
            continue
        sc = Scenario(workspace, sensors, (target,), k=3, k_partial=2)
        res = simulate(sc, GameConfig(policy="reward", t_max=60.0))
        if _story(res):
            return entry, heading
    raise SystemExit("no candidate track tells the story of Scenario 1")


def main(out: Path | None = None) -> Path:
    from mpsensor.scenario import Sensor

    positions, p2 = place()
    ws = Workspace(10.0, tuple(Obstacle(v, n) for n, v in OBSTACLES.items()))
    plat = Platform.square(PLATFORM)
    sensors = tuple(Sensor(p, RADIUS, platform=plat) for p in positions) + (
        Sensor(PURSUER, 1.0, platform=plat, v_max=1.0, omega_max=2.0),
    )
    entry, heading = choose_target(ws, sensors)
    lines = [
        "# Scenario 1 of the paper (sec. 5.1, Fig. 5.1): static detectors and one",
        "# pursuer, with obstacles and the reward (3.1). Generated by",
        "# problems/make_scenario1.py (deterministic); see that script.",
        "# The six static detectors maximise the track coverage P_S^2 (eq. 3.2,",
        f"# disjoint disks; P_S^2 = {p2:.4f}); the pursuer is deployed by the reward",
        "# policy of sec. 3 and pursues the target once its track is fully observed.",
        "schema_version = 1",
        'name = "scenario1"',
        'description = "Paper sec. 5.1: P_S^2-optimal static detectors, one pursuer, obstacles"',
        "k = 3",
        "k_partial = 2",
        "",
        "[coverage]",
        "boundary_step = 0.05",
        "",
        "[game]",
        'policy = "reward"   # sec. 3: goal cell argmax P_R + P_S^k, channel by the reward (3.1)',
        "t_max = 60.0",
        "",
        "[workspace]",
        "side = 10.0",
    ]
    for name, verts in OBSTACLES.items():
        v = ", ".join(f"[{x:g}, {y:g}]" for x, y in verts)
        lines += ["", "[[workspace.obstacles]]", f'name = "{name}"', f"vertices = [{v}]"]
    for i, (x, y) in enumerate(positions, start=1):
        lines += [
            "",
            "[[sensors]]",
            f'name = "static{i}"',
            f"position = [{x:g}, {y:g}]",
            f"radius = {RADIUS:g}",
            f"platform = {{ square = {PLATFORM:g} }}",
        ]
    lines += [
        "",
        "[[sensors]]",
        'name = "pursuer"',
        f"position = [{PURSUER[0]:g}, {PURSUER[1]:g}]",
        "radius = 1.0",
        f"platform = {{ square = {PLATFORM:g} }}",
        "v_max = 1.0",
        "omega_max = 2.0",
        "",
        "[[targets]]",
        'name = "target1"',
        f"entry_point = [{entry[0]:g}, {entry[1]:g}]",
        f"heading = {heading:.6f}",
        f"speed = {TARGET_SPEED:g}",
        "t0 = 0.0",
    ]
    path = out or ROOT / "problems" / "scenario1.toml"
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


if __name__ == "__main__":
    print(f"wrote {main()}")
