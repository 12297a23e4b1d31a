"""Scenario 2 as a test: how much of Table 5.1 the calibration explains.

``python problems/scenario2_evidence.py [--quick] [--json OUT]`` prints (``--json``: with
the provenance record of ``benchmarks/_bench.provenance``)

1. **ranges**: for each calibrated value of ``problems/scenario2.toml``, the
   interval around it that keeps all twelve rows of Table 5.1 matching with
   every other value held fixed (a scan outward from the calibrated value in
   ``SCAN`` steps up to the search bound, then bisection of the first
   failing step to the stated resolution: the connected interval seen by
   that scan, not a proof that no failing gap narrower than a step exists);
2. **hold-out**: the calibration of ``problems/calibrate_scenario2.py``
   redone on rows 1-8 only and on the detection rows only (values that
   those rows do not determine are held at the calibrated value and named),
   then the remaining rows predicted, capture positions included;
3. **alternative runs**: the P_S^2-optimal placement and the reward policy
   beside the calibrated run;
4. **a search** for a calibration with P_S^2 >= 0.39 that reproduces the
   table: a static stage (the table's detections of stationary sensors and
   the absence of any other detection are necessary conditions on the
   initial positions; P_S^2 is maximised under them over every assignment
   of the paper's radii) and, when it allows P_S^2 >= 0.39, a seeded
   game-in-the-loop random search from its best layouts.

A row matches at the table's resolution when event, sensor and target agree,
``|t - t_paper| <= 0.05 s`` and detect/deploy positions are within 0.05 m
(``LOSS_TIME_TOL``; ``compare_events`` defaults to 0.1 s).  The *loss* is the
number of rows that do not match (plus extra events).  ``--quick``: fewer
values, coarser resolution, smaller search budget (the test's form).
``--parts ranges,search`` (a subset of :data:`PARTS`), ``--params 'a;b'`` (the
ranges of these values only) and ``--search-seeds 2``: a stated fraction of
the run, each figure as the full run computes it.

It takes minutes (21 min, ``--quick`` 2.8 min, at load 14-22 on the shared
2 cores): it says how long it expects at its start and a line per part as it
goes, on stderr (stdout is the report).  The estimate is one game's time here times the number of
game-times each part took in a reference run (:data:`PART_GAMES`).
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares, minimize

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "problems"))

import calibrate_scenario2 as cal  # noqa: E402

from mpsensor.coverage import track_coverage  # noqa: E402
from mpsensor.io import load_scenario  # noqa: E402
from mpsensor.placement import place_scenario  # noqa: E402
from mpsensor.scenario import GameConfig, Scenario  # noqa: E402
from mpsensor.sim import PAPER_TABLE_5_1, compare_events, simulate  # noqa: E402

#: The table's resolution: a row's time matches within 0.05 s (+1e-9 s so that
#: one step of the 0.05 s clock written in binary floating point counts).
LOSS_TIME_TOL = 0.05 + 1e-9
POSITION_TOL = 0.05  # m, detect and deploy rows
SCAN = 16  # scan steps from the calibrated value to each search bound
T_TABLE = 10.0  # s played for a comparison (the table ends at 9.40 s)
#: Each part's wall time in a reference run, in units of one game's time there
#: (the calibrated game up to the table's end, the first one played), for the
#: estimate printed at the start: {"full": {part: game-times}, "quick": ...}
#: (measured at load 14-22 on the shared 2 cores: full 1,748 game-times of
#: 0.73 s, 21 min; quick 433 of 0.38 s, 2.8 min).
PART_GAMES = {
    "full": {
        "ranges": 826.0,
        "mpc": 8.9,
        "hold-out": 179.0,
        "alternatives": 128.0,
        "search": 607.0,
    },
    "quick": {"ranges": 84.0, "mpc": 7.6, "hold-out": 211.0, "alternatives": 105.0, "search": 25.0},
}


class Progress:
    """Lines on stderr: the estimate at the start, then one per part.

    Parameters
    ----------
    game_seconds : float
        One game's wall time here, s.
    quick : bool
        Which reference (``--quick`` or the full run) the estimate scales.
    parts : sequence of str, optional
        The parts run (default all; the estimate counts these only).
    """

    def __init__(
        self, game_seconds: float, quick: bool, parts: Sequence[str] | None = None
    ) -> None:
        self.t0 = time.perf_counter()
        self.game = game_seconds
        ref = PART_GAMES["quick" if quick else "full"]
        self.parts = {k: v for k, v in ref.items() if parts is None or k in parts}
        self.seconds: dict[str, float] = {}
        self.current: tuple[str, float] | None = None
        total = sum(self.parts.values()) * game_seconds
        self.say(
            f"about {_duration(total)} in all (one game takes {game_seconds:.2f} s here; the "
            f"parts took {sum(self.parts.values()):.0f} game-times in a reference run)"
        )

    def say(self, text: str) -> None:
        print(f"scenario2_evidence: {text}", file=sys.stderr, flush=True)

    def part(self, name: str) -> None:
        """Part ``name`` starts (the previous one, if any, ends)."""
        now = time.perf_counter()
        self.end(now)
        names = list(self.parts)
        left = sum(self.parts[n] for n in names[names.index(name) :]) * self.game
        self.say(
            f"part {names.index(name) + 1}/{len(names)}: {name} (about "
            f"{_duration(self.parts[name] * self.game)}; {_duration(now - self.t0)} so far, "
            f"about {_duration(left)} left)"
        )
        self.current = (name, now)

    def end(self, now: float | None = None) -> None:
        """The current part ends (``now``: the clock, s; default: read it)."""
        if self.current is not None:
            name, t = self.current
            self.seconds[name] = (time.perf_counter() if now is None else now) - t
            self.current = None


def _duration(seconds: float) -> str:
    """``"45 s"`` or ``"6.2 min"``."""
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.1f} min"


# --------------------------------------------------------------------- games
def play(sc: Scenario, **overrides):
    """The game up to the table's end (no final rearrangement)."""
    cfg = GameConfig.from_scenario(sc, t_max=T_TABLE, final_rearrangement=False, **overrides)
    return simulate(sc, cfg)


def table(sc: Scenario, time_tol: float = LOSS_TIME_TOL, reference=PAPER_TABLE_5_1, **overrides):
    """``compare_events`` of the game with the table at ``time_tol``."""
    try:
        events = play(sc, **overrides).events
    except Exception as exc:  # an infeasible scenario (e.g. a platform off S)
        return exc
    return compare_events(events, reference, time_tol=time_tol, position_tol=POSITION_TOL)


def loss(sc: Scenario, time_tol: float = LOSS_TIME_TOL) -> int:
    """Rows that do not match (+ extra events); 13 for an infeasible scenario."""
    cmp = table(sc, time_tol)
    if isinstance(cmp, Exception):
        return len(PAPER_TABLE_5_1) + 1
    return len(cmp.rows) - cmp.n_matching + len(cmp.extra)


def first_problem(cmp) -> str:
    """The first failing row and why (``"-"`` when all match)."""
    if isinstance(cmp, Exception):
        return f"infeasible: {cmp}"
    for a, r in enumerate(cmp.rows, 1):
        if r.problems:
            return f"row {a} ({r.reference.kind.value} {r.reference.time:.2f} s): " + "; ".join(
                r.problems
            )
    return "extra event" if cmp.extra else "-"


def ps2(sc: Scenario) -> float:
    """P_S^2 of the scenario's initial positions (its coverage settings)."""
    pos = np.array([s.position for s in sc.sensors], dtype=float)
    rad = np.array([s.radius for s in sc.sensors], dtype=float)
    return float(track_coverage(pos, rad, sc.side, 2, coverage=sc.coverage))


# -------------------------------------------------------------------- ranges
@dataclass(frozen=True)
class Param:
    """One calibrated value of the file: how to read and set it, its search
    bound (absolute) and resolution, and how it was calibrated."""

    name: str
    how: str
    get: Callable[[Scenario], float]
    set: Callable[[Scenario, float], Scenario]
    lo: float
    hi: float
    resolution: float
    unit: str


def _field(group: str, i: int, attr: str, comp: int | None = None):
    """Getter and setter of ``scenario.<group>[i].<attr>`` (component ``comp``)."""

    def get(sc):
        v = getattr(getattr(sc, group)[i], attr)
        return float(v if comp is None else v[comp])

    def set_(sc, x):
        items = list(getattr(sc, group))
        if comp is None:
            items[i] = dataclasses.replace(items[i], **{attr: float(x)})
        else:
            p = list(getattr(items[i], attr))
            p[comp] = float(x)
            items[i] = dataclasses.replace(items[i], **{attr: tuple(p)})
        return sc.replace(**{group: tuple(items)})

    return get, set_


def _sensor(i: int, attr: str, comp: int | None = None):
    return _field("sensors", i, attr, comp)


def _target(j: int, attr: str, comp: int | None = None):
    return _field("targets", j, attr, comp)


def _game(attr: str):
    def get(sc):
        return float(getattr(sc.game, attr))

    def set_(sc, x):
        return sc.replace(game=dataclasses.replace(sc.game, **{attr: float(x)}))

    return get, set_


def _pos_bound(i: int, v: float) -> tuple[float, float]:
    """+-1 m; sensor 5 (placed out of the way by hand): the whole square."""
    return (0.125, 9.875) if i == 4 else (v - 1.0, v + 1.0)


def params(sc: Scenario) -> list[Param]:
    """Every calibrated value, with a search bound around it (module docstring)."""
    out = []
    ls, cf, hand = "least squares", "closed form", "by hand"
    how_pos = {0: ls, 1: "by hand (x), least squares (y)", 2: ls, 3: cf, 4: hand}
    for i, s in enumerate(sc.sensors):
        n = f"sensor{i + 1}"
        for c, axis in ((0, "x"), (1, "y")):
            how = how_pos[i] if i != 1 else (hand if c == 0 else ls)
            v = s.position[c]
            out.append(
                Param(f"{n}.{axis}", how, *_sensor(i, "position", c), *_pos_bound(i, v), 0.005, "m")
            )
        if i < 3:
            h = s.heading
            how = hand if i == 1 else ls
            out.append(
                Param(
                    f"{n}.heading",
                    how,
                    *_sensor(i, "heading"),
                    h - math.pi,
                    h + math.pi,
                    0.005,
                    "rad",
                )
            )
        out.append(
            Param(f"{n}.v_max", ls if i < 3 else hand, *_sensor(i, "v_max"), 0.3, 4.0, 0.005, "m/s")
        )
        if i < 3:
            out.append(
                Param(f"{n}.omega_max", hand, *_sensor(i, "omega_max"), 0.25, 12.0, 0.05, "rad/s")
            )
    out.append(Param("eps (capture_radius)", ls, *_game("capture_radius"), 0.02, 1.0, 0.005, "m"))
    out.append(
        Param(
            "Delta_c (capture_timeframe)", hand, *_game("capture_timeframe"), 0.0, 1.0, 0.005, "s"
        )
    )
    out.append(Param("map_cell", "by hand (goal rule)", *_game("map_cell"), 0.1, 2.0, 0.01, "m"))
    for j, t in enumerate(sc.targets):
        n = f"target{j + 1}"
        for c, axis in ((0, "x"), (1, "y")):
            v = t.start[c]
            lo = max(0.0, v - 0.5) if c == 0 else v - 0.5
            hi = min(10.0, v + 0.5)
            out.append(Param(f"{n}.start.{axis}", cf, *_target(j, "start", c), lo, hi, 0.001, "m"))
        out.append(
            Param(
                f"{n}.heading",
                cf,
                *_target(j, "heading"),
                t.heading - 0.3,
                t.heading + 0.3,
                0.0005,
                "rad",
            )
        )
        out.append(
            Param(
                f"{n}.speed", cf, *_target(j, "speed"), t.speed - 0.2, t.speed + 0.2, 0.0005, "m/s"
            )
        )
    return out


QUICK_PARAMS = ("sensor3.v_max", "eps (capture_radius)", "sensor2.y", "target1.speed")


@dataclass(frozen=True)
class Range:
    """The interval of one value that keeps 12/12 (others fixed)."""

    name: str
    how: str
    unit: str
    value: float
    lo: float
    hi: float
    lo_bound: bool  # lo is the search bound (no flip found below)
    hi_bound: bool
    resolution: float
    lo_flip: str  # what fails just below lo ("" at the bound)
    hi_flip: str
    games: int
    time_tol: float = LOSS_TIME_TOL  # s: a row's time tolerance


def _edge(p: Param, sc: Scenario, direction: int, ok: Callable[[float], bool]):
    """Last passing value from the calibrated one towards ``direction`` and the
    first failing one (None at the bound)."""
    v0 = p.get(sc)
    end = p.hi if direction > 0 else p.lo
    step = (end - v0) / SCAN
    good, bad = v0, None
    for n in range(1, SCAN + 1):
        x = v0 + n * step
        if ok(x):
            good = x
        else:
            bad = x
            break
    if bad is None or step == 0:
        return good, None
    while abs(bad - good) > p.resolution:
        mid = (good + bad) / 2
        if ok(mid):
            good = mid
        else:
            bad = mid
    return good, bad


def value_range(p: Param, sc: Scenario, time_tol: float = LOSS_TIME_TOL) -> Range:
    """:class:`Range` of ``p`` (module docstring: scan, then bisection)."""
    games = 0

    def ok(x: float) -> bool:
        nonlocal games
        games += 1
        try:
            return loss(p.set(sc, x), time_tol) == 0
        except Exception:  # the value is not admissible (validation)
            return False

    lo, lo_bad = _edge(p, sc, -1, ok)
    hi, hi_bad = _edge(p, sc, +1, ok)

    def why(x):
        if x is None:
            return ""
        try:
            return first_problem(table(p.set(sc, x), time_tol))
        except Exception as exc:
            return f"not admissible: {exc}"

    return Range(
        p.name,
        p.how,
        p.unit,
        p.get(sc),
        lo,
        hi,
        lo_bad is None,
        hi_bad is None,
        p.resolution,
        why(lo_bad),
        why(hi_bad),
        games,
        time_tol,
    )


# ------------------------------------------------------------------ hold-out
HOLDOUTS = {
    "rows 1-8": PAPER_TABLE_5_1[:8],
    "detection rows": tuple(e for e in PAPER_TABLE_5_1 if e.kind == "detect"),
}


def calibrated_vector(sc: Scenario, targets) -> np.ndarray:
    """The calibration's parameter vector (:data:`cal.NAMES`) of the file."""
    s1, s2, s3 = sc.sensors[:3]
    d1 = targets[1].position(0.40)
    d3 = targets[0].position(5.45)
    a1 = math.degrees(math.atan2(s1.position[1] - d1[1], s1.position[0] - d1[0]))
    a3 = math.degrees(math.atan2(s3.position[1] - d3[1], s3.position[0] - d3[0]))
    return np.array(
        [
            a1,
            s1.heading,
            s1.v_max,
            a3,
            s3.heading,
            s3.v_max,
            s2.position[1],
            s2.v_max,
            sc.game.capture_radius,
        ]
    )


def holdout(sc: Scenario, label: str, max_nfev: int) -> dict:
    """Refit on the rows of ``HOLDOUTS[label]``, predict all twelve (module docstring)."""
    reference = HOLDOUTS[label]
    targets = cal.fit_targets(reference)
    x_cal = calibrated_vector(sc, cal.fit_targets())
    base = cal.residuals(x_cal, targets, reference)
    steps = np.array([5.0, 0.1, 0.05, 5.0, 0.1, 0.1, 0.1, 0.05, 0.02])
    free = []
    for i in range(len(x_cal)):  # does any of +-1, +-2 steps move the held-in residual?
        moved = False
        for m in (-2, -1, 1, 2):
            x = x_cal.copy()
            x[i] += m * steps[i]
            if np.max(np.abs(cal.residuals(x, targets, reference) - base)) > 1e-9:
                moved = True
                break
        if moved:
            free.append(i)
    held = [cal.NAMES[i] for i in range(len(x_cal)) if i not in free]
    x0 = cal.initial_guess(targets)
    x0[[i for i in range(len(x_cal)) if i not in free]] = x_cal[
        [i for i in range(len(x_cal)) if i not in free]
    ]

    def res(z):
        x = x0.copy()
        x[free] = z
        return cal.residuals(x, targets, reference)

    lo, hi = (np.array(b)[free] for b in cal.BOUNDS)
    start = np.clip(x0[free], lo + 1e-9, hi - 1e-9)
    fit = least_squares(
        res, start, bounds=(lo, hi), diff_step=1e-3, x_scale="jac", max_nfev=max_nfev
    )
    x = x0.copy()
    x[free] = fit.x
    fitted_sc = cal.scenario(x, targets)
    cmp1 = table(fitted_sc, 0.1)
    cmp05 = table(fitted_sc)
    held_in = {id(e) for e in reference}
    rows = []
    for a, (r1, r05) in enumerate(zip(cmp1.rows, cmp05.rows, strict=True), 1):
        rows.append(
            {
                "row": a,
                "kind": r1.reference.kind.value,
                "t_paper": r1.reference.time,
                "held_in": id(r1.reference) in held_in,
                "time_error": r1.time_error,
                "position_error": r1.position_error,
                "match_0.1": r1.matches,
                "match_0.05": r05.matches,
                "problems": list(r05.problems),
            }
        )
    return {
        "label": label,
        "n_rows_used": len(reference),
        "fitted": [cal.NAMES[i] for i in free],
        "held_at_calibrated": held,
        "games": int(fit.nfev),
        "x": dict(zip(cal.NAMES, x.round(4).tolist(), strict=True)),
        "matches_0.1": cmp1.n_matching,
        "matches_0.05": cmp05.n_matching,
        "extra": len(cmp05.extra),
        "rows": rows,
    }


# -------------------------------------------------------------- alternatives
def alternatives(sc: Scenario) -> list[dict]:
    """The calibrated run, the P_S^2-optimal placement and the reward policy."""
    t0 = time.perf_counter()
    placed = place_scenario(sc, "ipopt", rng=0)
    place_s = time.perf_counter() - t0
    runs = [
        ("calibrated (faithful)", sc, {}),
        ("P_S^2-optimal placement (ipopt, rng 0), faithful", placed.scenario, {}),
        ("calibrated layout, reward policy", sc, {"policy": "reward"}),
        ("P_S^2-optimal placement, reward policy", placed.scenario, {"policy": "reward"}),
    ]
    out = []
    for label, s, over in runs:
        c1, c05 = table(s, 0.1, **over), table(s, **over)
        full = simulate(s, GameConfig.from_scenario(s, **over)).summary
        out.append(
            {
                "run": label,
                "ps2": ps2(s),
                "matches_0.1": c1.n_matching,
                "matches_0.05": c05.n_matching,
                "first_difference": first_problem(c1),
                "captures": full.captures,
                "escapes": full.escapes,
                "end_time": full.end_time,
                "terminated": full.terminated,
                "positions": [list(np.round(x.position, 3)) for x in s.sensors],
            }
        )
    out[1]["placement_seconds"] = round(place_s, 2)
    out[1]["placement_note"] = placed.result.message.split(";")[-1].strip()[:160]
    return out


# -------------------------------------------------------------------- search
#: Detections of sensors that are stationary then (sensor, target) -> s:
#: rows 1, 2, 3 and 7 of Table 5.1 (0-based indices).
REQUIRED = {(0, 1): 0.40, (3, 0): 1.70, (2, 0): 5.45, (3, 1): 6.35}
#: Until when each sensor is stationary in the table (deployed / pursuing /
#: never moves) and until when each target moves (captured), s.
STILL_UNTIL = (5.45, 6.35, 6.30, 9.40, 9.40)
TARGET_UNTIL = (6.60, 9.40)
SLACK_T, SLACK_P = 0.1, 0.05  # s, m: the comparison's tolerances (permissive)
MARGIN = 0.125  # m: half the 0.25 m platform, inside S
PS2_GOAL = 0.39


def _tracks() -> list[tuple[np.ndarray, np.ndarray]]:
    return [(np.asarray(t.start, float), np.asarray(t.velocity, float)) for t in cal.fit_targets()]


def _entry(c, r, p0, v) -> float:
    """First time t >= -inf at which p0 + v t is at distance r from c (NaN: never)."""
    d = p0 - c
    a, b, cc = v @ v, 2 * d @ v, d @ d - r * r
    disc = b * b - 4 * a * cc
    return math.nan if disc < 0 else (-b - math.sqrt(disc)) / (2 * a)


def violation(pos: np.ndarray, radii: Sequence[float], tracks=None) -> float:
    """How far (m, s) a layout is from the necessary conditions of the table:
    0 when sensors 1, 3 and 4 see rows 1, 2, 3 and 7 within the tolerances
    while stationary, no stationary sensor sees any other entry (``SLACK_P``
    of intrusion allowed) and every platform is inside S."""
    tracks = tracks or _tracks()
    out = float(np.sum(np.maximum(0, MARGIN - pos)) + np.sum(np.maximum(0, pos - 10 + MARGIN)))
    for i, j in itertools.product(range(5), range(2)):
        c, r = pos[i], radii[i]
        p0, v = tracks[j]
        if (i, j) in REQUIRED:
            t_in = _entry(c, r, p0, v)
            if math.isnan(t_in):
                w = c - p0
                d_min = abs(w[0] * v[1] - w[1] * v[0]) / float(np.linalg.norm(v))
                out += 1.0 + d_min - r
            else:
                tol = SLACK_T + SLACK_P / float(np.linalg.norm(v))
                out += max(0.0, abs(t_in - REQUIRED[(i, j)]) - tol)
            continue
        t_end = min(STILL_UNTIL[i], TARGET_UNTIL[j]) - SLACK_T
        s = np.clip((c - p0) @ v / (v @ v), 0.0, t_end)
        d_min = float(np.linalg.norm(p0 + s * v - c))
        out += max(0.0, r - SLACK_P - d_min)
    return out


def _assignments() -> list[tuple[float, ...]]:
    return sorted(set(itertools.permutations((1.5, 1.25, 1.0, 1.0, 1.0))))


def _sample(rng, radii, tracks):
    """A layout on the manifold of the required detections (None: no s4)."""
    (p1, v1), (p2, v2) = tracks
    pos = np.empty((5, 2))
    for i, (p, v, t) in ((0, (p2, v2, 0.40)), (2, (p1, v1, 5.45))):
        tau = t + rng.uniform(-SLACK_T, SLACK_T)
        th = rng.uniform(0, 2 * math.pi)
        pos[i] = p + tau * v + radii[i] * np.array([math.cos(th), math.sin(th)])
    a = p1 + (1.70 + rng.uniform(-SLACK_T, SLACK_T)) * v1
    b = p2 + (6.35 + rng.uniform(-SLACK_T, SLACK_T)) * v2
    r, d = radii[3], float(np.linalg.norm(b - a))
    if d >= 2 * r:
        return None
    n = np.array([a[1] - b[1], b[0] - a[0]]) / d
    pos[3] = (a + b) / 2 + rng.choice((-1, 1)) * math.sqrt(r * r - d * d / 4) * n
    pos[1] = rng.uniform(MARGIN, 10 - MARGIN, 2)
    pos[4] = rng.uniform(MARGIN, 10 - MARGIN, 2)
    return pos


def static_search(
    sc: Scenario, samples: int, refine: int, seed: int = 0, maxfev: int = 400
) -> dict:
    """Max P_S^2 under :func:`violation` == 0, over every radius assignment."""
    rng = np.random.default_rng(seed)
    tracks = _tracks()
    cov = sc.coverage

    def p(pos, radii):
        return float(track_coverage(pos, np.array(radii), sc.side, 2, coverage=cov))

    per, evals = [], 0
    for radii in _assignments():
        feas = []
        for _ in range(samples):
            pos = _sample(rng, radii, tracks)
            if pos is not None and violation(pos, radii, tracks) == 0:
                evals += 1
                feas.append((p(pos, radii), pos))
        feas.sort(key=lambda e: -e[0])
        best_v, best_pos = (feas[0][0], feas[0][1]) if feas else (0.0, None)
        for _, pos in feas[:refine]:

            def f(z, radii=radii):
                q = z.reshape(5, 2)
                viol = violation(q, radii, tracks)
                return 1.0 + viol if viol > 0 else -p(q, radii)

            res = minimize(
                f,
                pos.ravel(),
                method="Nelder-Mead",
                options={"maxfev": maxfev, "xatol": 1e-3, "fatol": 1e-5},
            )
            evals += res.nfev
            if -res.fun > best_v:
                best_v, best_pos = -res.fun, res.x.reshape(5, 2)
        per.append(
            {
                "radii": radii,
                "feasible_samples": len(feas),
                "max_ps2": best_v,
                "layout": None if best_pos is None else best_pos.round(4).tolist(),
            }
        )
    per.sort(key=lambda e: -e["max_ps2"])
    cal_pos = np.array([s.position for s in sc.sensors])
    cal_radii = [s.radius for s in sc.sensors]
    return {
        "samples_per_assignment": samples,
        "refined_per_assignment": refine,
        "seed": seed,
        "coverage_evaluations": evals,
        "assignments": len(per),
        "best": per[0],
        "by_assignment": per,
        "calibrated_violation": violation(cal_pos, cal_radii, tracks),
        "calibrated_ps2": ps2(sc),
    }


# -------------------------------------------------------------------- report
def polish(sc: Scenario, best: dict, maxfev: int) -> dict:
    """Nelder-Mead again from the best layout found (a larger budget)."""
    tracks, radii = _tracks(), best["radii"]
    z0 = np.asarray(best["layout"], float).ravel()

    def f(z):
        q = z.reshape(5, 2)
        viol = violation(q, radii, tracks)
        if viol > 0:
            return 1.0 + viol
        return -float(track_coverage(q, np.array(radii), sc.side, 2, coverage=sc.coverage))

    res = minimize(f, z0, method="Nelder-Mead", options={"maxfev": maxfev, "xatol": 1e-4})
    return {
        "max_ps2": max(-res.fun, best["max_ps2"]),
        "evaluations": int(res.nfev),
        "layout": res.x.reshape(5, 2).round(4).tolist()
        if -res.fun > best["max_ps2"]
        else best["layout"],
    }


def _fmt(x: float) -> str:
    return f"{x:.4g}" if abs(x) < 100 else f"{x:.1f}"


def print_ranges(ranges: list[Range]) -> None:
    print(f"\n1. RANGES keeping 12/12 at 0.05 s (scan {SCAN} steps to the bound, then bisection)")
    print(f"{'value':<28} {'how':<14} {'calibrated':>10}  {'range':<24} {'resolution':>10}  games")
    for r in ranges:
        lo = ("<=" if r.lo_bound else "") + _fmt(r.lo)
        hi = _fmt(r.hi) + ("+" if r.hi_bound else "")
        how = r.how.split(" (")[0][:14]
        print(
            f"{r.name:<28} {how:<14} {_fmt(r.value):>10}  [{lo}, {hi}] {r.unit:<6} "
            f"{r.resolution:>8g}  {r.games}"
        )
    print("(<= / +: the search bound, no flip found; the first failing value's row: --json)")


def print_holdout(h: dict) -> None:
    print(f"\n2. HOLD-OUT: fitted on {h['label']} ({h['n_rows_used']} rows), {h['games']} games")
    print(f"   fitted: {', '.join(h['fitted']) or '-'}")
    print(
        f"   held at the calibrated value (the rows do not determine them): "
        f"{', '.join(h['held_at_calibrated']) or '-'}"
    )
    print(f"   all 12 rows: {h['matches_0.1']}/12 match at 0.1 s, {h['matches_0.05']}/12 at 0.05 s")
    for r in h["rows"]:
        if r["held_in"]:
            continue
        dp = "" if math.isnan(r["position_error"]) else f"{r['position_error']:.3f} m"
        dt = "" if math.isnan(r["time_error"]) else f"{r['time_error']:+.3f} s"
        verdict = "match" if r["match_0.05"] else "NO: " + "; ".join(r["problems"])
        print(
            f"   predicted row {r['row']:>2} {r['kind']:<8} {r['t_paper']:5.2f} s: "
            f"dt {dt:<9} dp {dp:<8} {verdict}"
        )


def print_alternatives(alts: list[dict]) -> None:
    print("\n3. ALTERNATIVE RUNS (rows of Table 5.1 matched; the full game as the file plays it)")
    for a in alts:
        print(
            f"   {a['run']}: P_S^2 = {a['ps2']:.3f}; {a['matches_0.1']}/12 at 0.1 s, "
            f"{a['matches_0.05']}/12 at 0.05 s; captures {a['captures']}/2, escapes "
            f"{a['escapes']}, ended {a['end_time']:.2f} s"
        )
        print(f"      first difference: {a['first_difference']}")


def print_search(s: dict) -> None:
    b = s["best"]
    print(f"\n4. SEARCH for a layout with P_S^2 >= {PS2_GOAL} that can reproduce the table")
    print(
        f"   budget: {s['assignments']} radius assignments x {s['samples_per_assignment']} "
        f"seeded samples (seed {s['seed']}) + Nelder-Mead from the best "
        f"{s['refined_per_assignment']} ({s['nelder_mead_maxfev']} evaluations each); "
        f"{s['coverage_evaluations']} P_S^2 evaluations in the best seed's run"
    )
    print(
        f"   necessary conditions hold for the calibrated layout: violation "
        f"{s['calibrated_violation']:.3g} (P_S^2 = {s['calibrated_ps2']:.3f})"
    )
    print(
        f"   largest P_S^2 under them: {b['max_ps2']:.4f} (radii {b['radii']}; "
        f"layout {b['layout']})"
    )
    print(f"   largest P_S^2 per seed: {[round(v, 4) for v in s['max_ps2_by_seed']]}")
    pol = s["polished"]
    print(f"   polished (Nelder-Mead, {pol['evaluations']} evaluations): {pol['max_ps2']:.4f}")
    verdict = "found" if max(b["max_ps2"], pol["max_ps2"]) >= PS2_GOAL else "NONE found"
    print(f"   {verdict}: the paper's P_S^2-optimal value is 0.397")


#: The report's parts, in order (``--parts`` picks some).
PARTS = ("ranges", "mpc", "hold-out", "alternatives", "search")


def _calibrated(sc: Scenario, out: dict) -> None:
    """The calibrated game's table (printed) and its summary into ``out``."""
    cmp1 = table(sc, 0.1)
    cmp05 = table(sc)
    out["calibrated"] = {
        "matches_0.1": cmp1.n_matching,
        "matches_0.05": cmp05.n_matching,
        "loss": loss(sc),
        "max_time_error": max(abs(r.time_error) for r in cmp1.rows),
        "capture_position_errors": [
            r.position_error for r in cmp1.rows if r.reference.kind == "capture"
        ],
        "sensor3_to_target1_at_pursuit": sensor3_distance(sc),
    }
    print(cmp05.format())
    c = out["calibrated"]
    print(
        f"loss at the table's resolution (rows not matching at 0.05 s): {c['loss']}; "
        f"12/12 also at compare_events' default 0.1 s: {c['matches_0.1'] == 12}; largest "
        f"time error {c['max_time_error']:.4f} s"
    )
    print(f"sensor 3 is {c['sensor3_to_target1_at_pursuit']:.3f} m from target 1 at 6.30 s")


def _ranges(sc: Scenario, out: dict, quick: bool, names: Sequence[str] | None) -> None:
    ps = [p for p in params(sc) if not quick or p.name in QUICK_PARAMS]
    if names is not None:  # a subset, each at its own resolution (the ranges are independent)
        ps = [p for p in ps if p.name in names]
    if quick:
        ps = [dataclasses.replace(p, resolution=p.resolution * 4) for p in ps]
    ranges = [value_range(p, sc) for p in ps]
    out["ranges"] = [dataclasses.asdict(r) for r in ranges]
    print_ranges(ranges)
    wide = [value_range(p, sc, 0.1) for p in ps if p.name in QUICK_PARAMS[:2]]
    out["ranges_0.1"] = [dataclasses.asdict(r) for r in wide]
    for r in wide:
        print(
            f"at compare_events' default 0.1 s: {r.name} in [{_fmt(r.lo)}, {_fmt(r.hi)}] {r.unit}"
        )


def _search(sc: Scenario, out: dict, quick: bool, seeds: Sequence[int] | None) -> None:
    seeds = ((0,) if quick else (0, 1, 2)) if seeds is None else tuple(seeds)
    budget = (150, 1, 400) if quick else (2500, 6, 1000)
    runs = [static_search(sc, *budget[:2], seed, budget[2]) for seed in seeds]
    out["search"] = max(runs, key=lambda r: r["best"]["max_ps2"])
    out["search"]["seeds"] = list(seeds)
    out["search"]["max_ps2_by_seed"] = [float(r["best"]["max_ps2"]) for r in runs]
    out["search"]["nelder_mead_maxfev"] = budget[2]
    out["search"]["polished"] = polish(sc, out["search"]["best"], 4 * budget[2])
    print_search(out["search"])


def run(
    quick: bool,
    parts: Sequence[str] = PARTS,
    names: Sequence[str] | None = None,
    search_seeds: Sequence[int] | None = None,
) -> dict:
    """Everything the report prints, as a dict (``--json``); ``parts``, ``names``
    (the values whose ranges are scanned) and ``search_seeds``: a stated
    fraction of the run (the same values and seeds, fewer of them)."""
    sc = load_scenario(cal.FILE)
    t0 = time.perf_counter()
    out: dict = {"quick": quick, "time_tol_loss": LOSS_TIME_TOL, "position_tol": POSITION_TOL}
    out["parts"] = list(parts)
    table(sc, 0.1)  # one game's time, for the estimate
    progress = Progress(time.perf_counter() - t0, quick, parts)
    _calibrated(sc, out)
    for name in parts:
        progress.part(name)
        if name == "ranges":
            _ranges(sc, out, quick, names)
        elif name == "mpc":
            out["mpc"] = mpc_scope(sc)
            for m in out["mpc"]:
                print(
                    f"MPC, final rearrangement {m['final_rearrangement']}: {m['matches_0.05']}/12 "
                    f"rows at 0.05 s; {m['steps']} MPC steps to {m['simulated_time']:.2f} s, "
                    f"tracking error rms {m['tracking_rms']:.3f} m, max {m['tracking_max']:.3f} m"
                )
        elif name == "hold-out":
            out["holdout"] = [holdout(sc, label, 30 if quick else 120) for label in HOLDOUTS]
            for h in out["holdout"]:
                print_holdout(h)
        elif name == "alternatives":
            out["alternatives"] = alternatives(sc)
            print_alternatives(out["alternatives"])
        else:
            _search(sc, out, quick, search_seeds)
    progress.end()
    out["wall_time"] = time.perf_counter() - t0
    out["game_seconds"] = progress.game
    out["part_games"] = {k: v / progress.game for k, v in progress.seconds.items()}
    progress.say(f"done in {_duration(out['wall_time'])}")
    print(f"\n{time.perf_counter() - t0:.0f} s")
    return out


def mpc_scope(sc: Scenario) -> list[dict]:
    """The game with the tracking MPC, with and without the final rearrangement."""
    out = []
    for fr in (True, False):
        res = simulate(sc, GameConfig.from_scenario(sc, controller="mpc", final_rearrangement=fr))
        cmp = compare_events(res.events, time_tol=LOSS_TIME_TOL, position_tol=POSITION_TOL)
        ctl = res.summary.control
        out.append(
            {
                "final_rearrangement": fr,
                "matches_0.05": cmp.n_matching,
                "steps": ctl.steps,
                "simulated_time": res.summary.simulated_time,
                "tracking_rms": ctl.tracking_rms,
                "tracking_max": ctl.tracking_max,
                "max_time_error": max(abs(r.time_error) for r in cmp.rows),
            }
        )
    return out


def sensor3_distance(sc: Scenario) -> float:
    """Distance (m) between sensor 3 and target 1 when its pursuit starts (6.30 s)."""
    res = play(sc)
    pursue = next(e for e in res.events if e.kind == "pursue" and e.target == 0)
    p3 = np.asarray(sc.sensors[2].position)  # stationary until its pursuit
    return float(np.linalg.norm(p3 - sc.targets[0].position(pursue.time)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer values, smaller budgets")
    ap.add_argument("--json", type=Path, help="write the results as JSON")
    ap.add_argument("--parts", default=",".join(PARTS), help="a subset of " + ",".join(PARTS))
    ap.add_argument("--params", default=None, help="ranges of these values only (names, ';')")
    ap.add_argument("--search-seeds", default=None, help="e.g. 2 or 0,1,2 (default 0,1,2)")
    args = ap.parse_args(argv)
    parts = [p for p in PARTS if p in args.parts.split(",")]
    names = None if args.params is None else args.params.split(";")
    seeds = None if args.search_seeds is None else [int(x) for x in args.search_seeds.split(",")]
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from _bench import finish, provenance  # the one provenance record of a stored result

    prov = provenance(None if argv is None else [__file__, *argv])
    out = run(args.quick, parts, names, seeds)
    if args.json:
        out = {"provenance": finish(prov), **out}
        args.json.write_text(json.dumps(out, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
