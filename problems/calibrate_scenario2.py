"""Calibrate ``problems/scenario2.toml`` against all twelve rows of Table 5.1.

The paper gives Scenario 2's radii (1.5, 1.25, 1, 1, 1 m), platforms (0.25 m
squares), square (10 m) and event table, but neither coordinates nor speeds.
This script finds **one** set of free values (sensor positions, headings,
speeds, the radius of each sensor, the capture threshold and timeframe)
with which ``mpsensor run problems/scenario2.toml`` (the faithful policy)
reproduces every row of Table 5.1: event, sensor, target, time within
0.1 s, detect and deploy positions within 0.05 m.  Many calibrations fit
the table; this one is not the paper's (unknown) values.

What is solved in closed form, and why (details in problems/scenario2.md):

1. **Targets.**  Each target's three detections are collinear; the
   least-squares fit of position against time (:func:`mpsensor.tracks.fit_track`)
   gives its track.  Both are inside S at the table's t = 0 (entered at
   -0.020 s and -0.048 s), so they start there (``start``, t0 = 0).
2. **Sensor 4** never moves and sees target 1 at (0.49, 6.99) and target 2
   at (2.94, 6.85), 2.45 m apart: r4 >= 1.23 m, so 1.25 m (or 1.5); its
   centre is the intersection of the two 1.25 m circles through the two
   points at which both tracks enter the disk.
3. **Radii.**  Sensor 2 detects target 2 at (2.75, 5.77) at 8.55 s and
   captures it at 9.40 s, with x = 2.75 in both rows and in its goal
   (2.75, 5.25): it drives north along x = 2.75 towards the goal and meets
   the target head-on (the target moves almost due south).  A head-on
   capture 0.85 s after a detection at range r2 by a pursuer at v2 needs
   ``(r2 - eps) / (v2 + 0.49) ~ 0.85 - Delta_c``; with eps ~ 0.22 m (the
   capture rows' 0.22 m between pursuer and target) that is r2 = 1.5 m at
   v2 = 1 m/s (r2 = 1 m would need v2 below the target's speed).  So
   r2 = 1.5, r4 = 1.25 and r1 = r3 = r5 = 1 m.
4. **Sensors 1 and 3** lie on the circles of radius r through their first
   detections (target 2 enters s1's disk at (3.46, 9.78) at 0.40 s, target
   1 enters s3's at (1.56, 8.06) at 5.45 s), at an angle (free) on the side
   where the tracks enter.

Optimised (``scipy.optimize.least_squares``, a game-in-the-loop residual):
the angle, heading and speed of sensor 1, the angle, heading and speed of
sensor 3, the start height and speed of sensor 2 and the capture threshold;
the capture timeframe is one step of the paper's clock, 0.05 s.  The
residual is every row's time error and every detect/deploy row's position
error (a row whose event, sensor or target is wrong costs a large
constant).  Sensor 5 is placed out of the way (it must stay silent and lose
every decision); obstacles stay clear of every path.

Run ``python problems/calibrate_scenario2.py`` to print every row's
residual for the file's values (``--fit``: re-run the optimisation from the
closed-form start, ``--write``: write the fitted values to the file).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mpsensor.interception import intercept  # noqa: E402
from mpsensor.io import load_scenario  # noqa: E402
from mpsensor.scenario import (  # noqa: E402
    GameConfig,
    Obstacle,
    Platform,
    Scenario,
    Sensor,
    Target,
    Workspace,
)
from mpsensor.sim import PAPER_TABLE_5_1, compare_events, simulate  # noqa: E402
from mpsensor.tracks import fit_track  # noqa: E402

FILE = ROOT / "problems" / "scenario2.toml"
SIDE = 10.0
OBSTACLES = (
    Obstacle([[6.5, 1.0], [8.0, 1.0], [8.0, 2.5], [6.5, 2.5]], "block"),
    Obstacle([[5.5, 5.0], [7.0, 5.0], [6.25, 6.5]], "wedge"),
)
RADII = {1: 1.0, 2: 1.5, 3: 1.0, 4: 1.25, 5: 1.0}
OMEGA = {1: 2.0, 2: 2.0, 3: 4.0, 4: 2.0, 5: 2.0}  # rad/s (not fitted)
V_SLOW = 1.0  # m/s of sensors 4 and 5 (not fitted)
S5 = (8.0, 8.0)  # out of the way
X2 = 2.75  # sensor 2 drives north along x = 2.75
#: Delta_c: one step of the paper's clock (every time in Table 5.1 is a multiple of 0.05 s;
#: left free, the fit drives it to ~0, a capture at the first entry into the threshold).
DELTA_C = 0.05
NAMES = ("alpha1", "heading1", "v1", "alpha3", "heading3", "v3", "y2", "v2", "eps")
BOUNDS = (
    [-180.0, -math.pi, 0.6, 0.0, -math.pi, 1.0, 0.3, 0.6, 0.1],
    [180.0, math.pi, 3.0, 180.0, math.pi, 4.0, 4.0, 3.0, 0.5],
)


def table_rows(kind: str, target: int, reference=PAPER_TABLE_5_1) -> list:
    """The rows of Table 5.1 (or of ``reference``) of one kind and (0-based) target."""
    return [e for e in reference if e.kind == kind and e.target == target]


def fit_targets(reference=PAPER_TABLE_5_1) -> list[Target]:
    """Step 1: least-squares tracks through each target's detections (its
    three of Table 5.1, or those among the rows of ``reference``)."""
    out = []
    for j in (0, 1):
        rows = table_rows("detect", j, reference)
        est = fit_track([e.time for e in rows], [e.position for e in rows])
        start = est.position_at(0.0)
        out.append(Target(None, est.heading, est.speed, start=tuple(start), name=f"target{j + 1}"))
    return out


def _velocity(t: Target) -> np.ndarray:
    return t.velocity


def sensor4_centre(targets: list[Target]) -> np.ndarray:
    """Step 2: the centre of the r4 circle through sensor 4's two detections
    at which both tracks enter the disk (closed form)."""
    a = targets[0].position(table_rows("detect", 0)[0].time)
    b = targets[1].position(table_rows("detect", 1)[1].time)
    r = RADII[4]
    mid, d = (a + b) / 2, np.linalg.norm(b - a)
    n = np.array([a[1] - b[1], b[0] - a[0]]) / d
    for c in (mid + math.sqrt(r * r - d * d / 4) * n, mid - math.sqrt(r * r - d * d / 4) * n):
        if (c - a) @ _velocity(targets[0]) > 0 and (c - b) @ _velocity(targets[1]) > 0:
            return c
    raise RuntimeError("no centre through which both tracks enter")


def on_circle(point: np.ndarray, radius: float, angle_deg: float) -> np.ndarray:
    a = math.radians(angle_deg)
    return point + radius * np.array([math.cos(a), math.sin(a)])


def initial_guess(targets: list[Target]) -> np.ndarray:
    """Steps 3-4: the closed-form start of the optimisation."""
    d1 = targets[1].position(0.40)  # target 2 enters s1's disk
    g1 = np.array([1.75, 8.25])  # s1's deployment goal
    # s1 at 1 + v1 * 0.85 from its goal (it detects target 1 near the goal at 6.30 s)
    dist = RADII[1] + 1.0 * 0.85
    base = math.degrees(math.atan2(*(g1 - d1)[::-1]))
    cos_phi = (RADII[1] ** 2 + np.sum((g1 - d1) ** 2) - dist**2) / (
        2 * RADII[1] * np.linalg.norm(g1 - d1)
    )
    alpha1 = base + math.degrees(math.acos(cos_phi))
    p1 = on_circle(d1, RADII[1], alpha1)
    heading1 = math.atan2(*(g1 - p1)[::-1])
    # s3 to the left of target 1's track: it meets the target from the side
    alpha3, v3 = 90.0, 2.0
    c3 = on_circle(targets[0].position(5.45), RADII[3], alpha3)
    heading3 = aim(c3, v3, OMEGA[3], targets[0], 6.30)
    # s2 reaches (2.75, y_target - r2) at 8.55 s, heading north at v2
    v2 = 1.0
    y2 = targets[1].position(8.55)[1] - RADII[2] - v2 * (8.55 - 6.35)
    return np.array([alpha1, heading1, 1.0, alpha3, heading3, v3, y2, v2, 0.22])


def aim(c: np.ndarray, v: float, omega: float, target: Target, t: float) -> float:
    """Heading from ``c`` towards the interception point of ``target`` at ``t``."""
    th = math.atan2(*(target.position(t) - c)[::-1])
    for _ in range(30):
        sol = intercept([c[0], c[1], th], v, omega, target.position(t), target.velocity)
        th = math.atan2(*(np.asarray(sol.point) - c)[::-1])
    return th


def scenario(x: np.ndarray, targets: list[Target]) -> Scenario:
    """The scenario of a parameter vector (see :data:`NAMES`)."""
    alpha1, heading1, v1, alpha3, heading3, v3, y2, v2, eps = (float(v) for v in x)
    dc = DELTA_C
    p1 = on_circle(targets[1].position(0.40), RADII[1], alpha1)
    p3 = on_circle(targets[0].position(5.45), RADII[3], alpha3)
    poses = {
        1: (p1, heading1, v1),
        2: ((X2, y2), math.pi / 2, v2),
        3: (p3, heading3, v3),
        4: (sensor4_centre(targets), 0.0, V_SLOW),
        5: (np.array(S5), 0.0, V_SLOW),
    }
    sensors = tuple(
        Sensor(
            tuple(float(c) for c in poses[i][0]),
            RADII[i],
            heading=float(poses[i][1]),
            platform=Platform.square(0.25),
            v_max=float(poses[i][2]),
            omega_max=OMEGA[i],
            name=f"sensor{i}",
        )
        for i in range(1, 6)
    )
    game = GameConfig(
        dt=0.05,
        t_max=60.0,
        capture_radius=eps,
        capture_timeframe=dc,
        policy="faithful",
        map_cell=0.5,
        coverage_update_interval=10.0,
        coverage_objective="area",
        final_rearrangement=True,
    )
    return Scenario(
        Workspace(SIDE, OBSTACLES),
        sensors,
        tuple(targets),
        k=3,
        k_partial=2,
        name="scenario2",
        description="Paper sec. 5.2: five mobile sensors, two targets (Table 5.1), 10 m square",
        game=game,
    )


def compare(sc: Scenario, reference=PAPER_TABLE_5_1):
    """Play the game up to the table's end and compare it with Table 5.1
    (or with the rows of ``reference``)."""
    cfg = GameConfig.from_scenario(sc, t_max=10.0, final_rearrangement=False)
    return compare_events(simulate(sc, cfg).events, reference)


def residuals(x: np.ndarray, targets: list[Target], reference=PAPER_TABLE_5_1) -> np.ndarray:
    """Time errors (/0.01 s) of every row and position errors (/0.01 m) of the
    detect/deploy rows; 100 for a row with the wrong event, sensor or target
    (the rows of Table 5.1, or those of ``reference``)."""
    n = 2 * len(reference) + 1
    try:
        cmp = compare(scenario(x, targets), reference)
    except Exception:  # an infeasible candidate (e.g. a platform off S)
        return np.full(n, 1e3)
    out = []
    for row in cmp.rows:
        if not row.same_event:
            out += [100.0, 100.0]
            continue
        out.append(row.time_error / 0.01)
        out.append(row.position_error / 0.01 if row.position_checked else 0.0)
    out.append(100.0 * len(cmp.extra))
    return np.nan_to_num(np.array(out), nan=0.0)


def report(sc: Scenario) -> bool:
    """Print every row's residual; True if every row matches."""
    cmp = compare(sc)
    print(cmp.format())
    rows = cmp.rows
    worst_t = max(abs(r.time_error) for r in rows)
    checked = [r.position_error for r in rows if r.position_checked]
    print(
        f"largest time error {worst_t:.4f} s; largest detect/deploy position error "
        f"{max(checked):.4f} m"
    )
    captures = [r for r in rows if r.reference.kind == "capture"]
    for r in captures:
        print(
            f"capture of target {r.reference.target + 1}: pursuer {r.position_error:.3f} m "
            "from the table's position (not required)"
        )
    return cmp.all_match


def write(sc: Scenario, path: Path) -> None:
    """Write the calibrated scenario as TOML (with its provenance header)."""
    lines = [HEADER.rstrip("\n"), ""]
    lines += [
        "schema_version = 1",
        f'name = "{sc.name}"',
        f'description = "{sc.description}"',
        "k = 3           # detections for a fully observed track: pursue",
        "k_partial = 2   # detections for a partially observed track: deploy to observe",
        "",
        "[coverage]",
        "boundary_step = 0.05",
        'model = "paper"',
        'geometry = "ray"',
        "",
        "[game]",
        "dt = 0.05                       # s: the paper's event times are multiples of 0.05 s",
        f"capture_radius = {sc.game.capture_radius:.4f}         # m: epsilon (calibrated)",
        f"capture_timeframe = {sc.game.capture_timeframe:g}"
        "         # s: Delta_c, one step of the paper's clock",
        'policy = "faithful"             # the rules Table 5.1 shows (problems/scenario2.md)',
        "map_cell = 0.5                  # m: the obstacle/coverage map grid of sec. 5.2",
        "coverage_update_interval = 10.0 # s: Alg. 1 l. 29-34",
        'coverage_objective = "area"     # Fig. 5.7: "rearranged to maximize area coverage"',
        "final_rearrangement = true      # after the captures, at the next interval",
        "",
        "[workspace]",
        "side = 10.0",
    ]
    for o in sc.workspace.obstacles:
        verts = ", ".join(f"[{x:g}, {y:g}]" for x, y in o.vertices)
        lines += ["", "[[workspace.obstacles]]", f'name = "{o.name}"', f"vertices = [{verts}]"]
    for s in sc.sensors:
        lines += [
            "",
            "[[sensors]]",
            f'name = "{s.name}"',
            f"position = [{s.position[0]:.4f}, {s.position[1]:.4f}]",
            f"heading = {s.heading:.4f}",
            f"radius = {s.radius:g}",
            "platform = { square = 0.25 }",
            f"v_max = {s.v_max:.4f}",
            f"omega_max = {s.omega_max:g}",
        ]
    for t in sc.targets:
        lines += [
            "",
            "[[targets]]",
            f'name = "{t.name}"',
            f"start = [{t.start[0]:.5f}, {t.start[1]:.5f}]   # inside S at t = 0",
            f"heading = {t.heading:.6f}",
            f"speed = {t.speed:.5f}",
            "t0 = 0.0",
        ]
    path.write_text("\n".join(lines) + "\n")


HEADER = """\
# Scenario 2 of the paper (sec. 5.2, Figs. 5.2-5.7, Table 5.1): five mobile
# sensors and two targets in a 10 m x 10 m square.
#
# CALIBRATED by problems/calibrate_scenario2.py against all twelve rows of
# Table 5.1 (run it to print every row's residual): with the faithful policy,
# `mpsensor run problems/scenario2.toml` matches every row's event, sensor
# and target, times within 0.1 s, detect and deploy positions within 0.05 m.
# The paper gives the radii (1.5, 1.25, 1, 1, 1 m), platforms and square;
# positions, headings, speeds, which sensor has which radius, the capture
# threshold and the timeframe are ONE calibration consistent with the table,
# not the paper's values (many fit).  Closed form: the targets (least-squares
# tracks through their detections; both are inside S at t = 0), sensor 4
# (two circles through its two detections), the radii; optimised: the rest.
# Sensor 3 is faster than the others: it captures target 1 0.30 s after its
# pursuit starts, from 0.783 m away (inside its 1 m disk).  Sensor 5 stays out of the way.
# The obstacles (unknown in the paper) are clear of every path.
# Derivations and what differs from the paper: problems/scenario2.md.
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fit", action="store_true", help="re-run the optimisation")
    ap.add_argument("--write", action="store_true", help="write the fitted file (with --fit)")
    args = ap.parse_args(argv)
    targets = fit_targets()
    for t in targets:
        print(
            f"{t.name}: start ({t.start[0]:.5f}, {t.start[1]:.5f}), heading {t.heading:.6f} "
            f"rad, speed {t.speed:.5f} m/s"
        )
    print("sensor 4 centre (closed form):", np.round(sensor4_centre(targets), 5).tolist())
    if not args.fit:
        return 0 if report(load_scenario(FILE)) else 1
    x0 = initial_guess(targets)
    print("closed-form start:", dict(zip(NAMES, np.round(x0, 4).tolist(), strict=True)))
    fit = least_squares(
        residuals, x0, args=(targets,), bounds=BOUNDS, diff_step=1e-3, x_scale="jac", max_nfev=200
    )
    print(f"least squares: {fit.message} ({fit.nfev} games), cost {fit.cost:.4g}")
    print("fitted:", dict(zip(NAMES, np.round(fit.x, 4).tolist(), strict=True)))
    sc = scenario(fit.x, targets)
    ok = report(sc)
    if args.write:
        write(sc, FILE)
        print(f"wrote {FILE.relative_to(ROOT)}")
        ok = report(load_scenario(FILE)) and ok
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
