"""Settings records and the vocabularies of a scenario (layer 1).

Every vocabulary of the scenario schema is one string enum, declared once here.
:class:`GameConfig` is the one record of a game's settings (the ``[game]``
table, :attr:`mpsensor.scenario.Scenario.game`, the ``config`` of
:func:`mpsensor.sim.simulate`); each field declares its rule beside it
(:mod:`mpsensor.scenario.rules`), so a new setting is one field (and its
line in the docstring).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from mpsensor._validation import Checker
from mpsensor.errors import Problem, ScenarioError
from mpsensor.scenario.rules import Flag, Integer, Number, OneOf, Placement, Rule, Separation

__all__ = [
    "GAME_KEYS",
    "MAX_GAME_STEPS",
    "LIMIT",
    "AssociationMode",
    "BoundaryLimit",
    "Controller",
    "CoverageModel",
    "CoverageObjective",
    "CoverageSettings",
    "DetectionModel",
    "GameConfig",
    "PlacementMethod",
    "PolicyName",
    "PursuitFallback",
    "TrackGeometry",
    "game_problems",
    "resolve_boundary_step",
]


class CoverageModel(StrEnum):
    """Track model of the coverage computation (docs/DESIGN.md sec. 2)."""

    PAPER = "paper"
    """Entry point uniform on the perimeter, heading uniform on the inward half-circle."""
    ISOTROPIC = "isotropic"
    """The motion-invariant line measure (uniform direction, uniform offset)."""


class TrackGeometry(StrEnum):
    """Track geometry of the coverage computation (docs/DESIGN.md sec. 2)."""

    RAY = "ray"
    """The half-line from the entry point (the paper's cones)."""
    CHORD = "chord"
    """The segment inside S: a disk counts only if the chord meets D_i ∩ S."""


class PlacementMethod(StrEnum):
    """Methods of :func:`mpsensor.placement.solve_placement`."""

    IPOPT = "ipopt"
    SQP = "sqp"
    BOUNDARY = "boundary"
    LATTICE = "lattice"
    LLOYD = "lloyd"
    GREEDY = "greedy"
    DIFFERENTIAL_EVOLUTION = "differential_evolution"


class PolicyName(StrEnum):
    """Decision rules of the game (:mod:`mpsensor.sim.policies`), by name."""

    FAITHFUL = "faithful"
    """What the paper's Table 5.1 shows its simulation did."""
    REWARD = "reward"
    """The text of sec. 3 (the default): the goal cell maximises P_R + P_S^k, the channel
    the reward (3.1)."""
    STATIC = "static"
    """No detection deployments: only pursuits (Scenario 1 without the reward)."""


class Controller(StrEnum):
    """How a sensor follows its planned path in the game."""

    EXACT = "exact"
    """The reference's own piecewise constant controls, integrated exactly."""
    MPC = "mpc"
    """The tracking MPC (:class:`mpsensor.control.UnicycleMPC`) in closed loop."""


class PursuitFallback(StrEnum):
    """What a pursuer does when its track has no reachable interception point
    (``[game] fallback``; :mod:`mpsensor.sim.guidance`)."""

    NONE = "none"
    """Today's rule: no pursuit starts; a pursuer keeps its last path."""
    PURE_PURSUIT = "pure_pursuit"
    """Steer at the track's current estimate along the A* path, re-planned every step."""


class DetectionModel(StrEnum):
    """How a sensor of the game detects targets (``[game] detection_model``)."""

    ENTRY = "entry"
    """A target is detected when it enters the disk (with probability ``p_detect`` per
    entry); false alarms are Poisson in time, ``false_alarm_rate`` per sensor-second."""
    SCAN = "scan"
    """Every ``scan_interval`` seconds each sensor looks and detects every target inside
    its disk with probability ``p_detect`` per scan; each scan has a Poisson number of
    false alarms of mean ``false_alarm_rate * scan_interval``."""


class DetectionDraws(StrEnum):
    """Where the game's detection decisions draw their random numbers (``[game]
    detection_draws``)."""

    GAME = "game"
    """One stream for the whole game (:attr:`GameConfig.seed`), shared with the noise and
    the false alarms: a decision's draw depends on every draw made before it."""
    PAIR = "pair"
    """One stream per sensor and target: the ``n``-th detection decision of sensor ``i``
    on target ``j`` (its ``n``-th entry into the disk, or its ``n``-th scan inside it)
    always gets the same draw, whatever the policy did before.  Common random numbers
    for paired comparisons of policies: two policies that send the same sensors into
    the same targets see the same hits and misses, so a paired experiment counts what
    the policies change, not a re-deal of every later draw."""


class AssociationMode(StrEnum):
    """Who groups the game's detections into tracks (``[game] association``)."""

    TRACKER = "tracker"
    """:class:`mpsensor.association.Associator`: from the detections alone (the
    default; a detection reaches it without its target)."""
    TRUTH = "truth"
    """:class:`mpsensor.association.GroundTruthAssociator`: by the true target (an
    oracle, for comparisons; false alarms go to no track)."""


class CoverageObjective(StrEnum):
    """What a coverage update of the game maximises (Alg. 1 l. 29-34)."""

    TRACK = "track"
    """The track coverage P_S^k (sec. 3.1)."""
    AREA = "area"
    """The area of S covered by the union of the disks (sec. 5.2, Fig. 5.7)."""


_DEFAULT_STEPS = 100  # boundary_step defaults to side / 100


class BoundaryLimit(StrEnum):
    """A boundary step that is not a length (``"limit"`` in a file)."""

    LIMIT = "limit"
    """The :math:`\\delta b \\to 0` limit of the discretised (3.10)."""


#: The :math:`\delta b \to 0` limit as a ``boundary_step``.
LIMIT = BoundaryLimit.LIMIT


def resolve_boundary_step(
    side: float, boundary_step: float | BoundaryLimit | None
) -> float | BoundaryLimit:
    """The boundary step in use: ``boundary_step``, or ``side / 100`` when None.

    Parameters
    ----------
    side : float
        Workspace side, metres.
    boundary_step : float, LIMIT or None
        Requested step, metres; :data:`LIMIT` is returned unchanged.

    Returns
    -------
    float or BoundaryLimit

    Examples
    --------
    >>> resolve_boundary_step(10.0, None)
    0.1
    """
    if boundary_step is None:
        return side / _DEFAULT_STEPS
    return LIMIT if boundary_step is LIMIT else float(boundary_step)


@dataclass(frozen=True)
class CoverageSettings:
    """Settings of the track-coverage computation.

    Parameters
    ----------
    boundary_step : float, LIMIT or None, optional
        Step ``db`` > 0 of the discretised boundary integral (3.10), metres,
        or :data:`LIMIT` (also the string ``"limit"``) for the
        :math:`\\delta b \\to 0` limit.  ``None`` (default) means only
        ``side / 100`` (:func:`resolve_boundary_step`); :class:`Scenario`
        stores the resolved value, which must divide the side into an
        integer number of steps.
    model : CoverageModel or {"paper", "isotropic"}, optional
        Track model (docs/DESIGN.md sec. 2); stored as the enum member.
    geometry : TrackGeometry or {"ray", "chord"}, optional
        Track geometry (docs/DESIGN.md sec. 2); stored as the enum member.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with paths ``"boundary_step"``, ``"model"``,
        ``"geometry"``.
    """

    boundary_step: float | BoundaryLimit | None = None
    model: CoverageModel = CoverageModel.PAPER
    geometry: TrackGeometry = TrackGeometry.RAY

    def __post_init__(self) -> None:
        chk = Checker()
        step = self.boundary_step
        if isinstance(step, str) and step == LIMIT:
            step = LIMIT
        elif step is not None:
            step = chk.number("boundary_step", step, gt=0)
        model = chk.choice("model", self.model, CoverageModel)
        geometry = chk.choice("geometry", self.geometry, TrackGeometry)
        chk.raise_if_any()
        object.__setattr__(self, "boundary_step", step)
        object.__setattr__(self, "model", model)
        object.__setattr__(self, "geometry", geometry)


#: Most time steps of one game (``t_max / dt``) and, with the scan model, most
#: scans (``t_max / scan_interval``): a limit of mpsensor that bounds the work
#: and the memory of a game before it starts.
MAX_GAME_STEPS = 1_000_000

#: The largest speed bound a game accepts, m/s: the speed of light (a bound
#: near 1e308 overflows the tracker's grid of speeds).
SPEED_OF_LIGHT = 299_792_458.0


def _number(
    default: Any, *, gt: float | None = None, ge: float | None = None, le: float | None = None
) -> Any:
    """A field that is a number (``None`` allowed when it is the default)."""
    return _field(default, Number(gt=gt, ge=ge, le=le, optional=default is None))


def _choice(default: StrEnum) -> Any:
    """A field that is a value of ``type(default)``."""
    return _field(default, OneOf(enum=type(default)))


def _field(default: Any, rule: Rule) -> Any:
    """A dataclass field with its default and its rule."""
    return field(default=default, metadata={"rule": rule})


def _step_limit(chk: Checker, key: str, step: float, t_max: float, what: str) -> None:
    """``t_max / step`` at most :data:`MAX_GAME_STEPS`."""
    if t_max / step > MAX_GAME_STEPS:
        rule = (
            f"must be >= t_max / {MAX_GAME_STEPS:,} = {t_max / MAX_GAME_STEPS:g} s "
            f"(at most {MAX_GAME_STEPS:,} {what} per game, limit of mpsensor)"
        )
        chk.add(key, step, rule)


def _relations(chk: Checker, values: dict[str, Any], out: dict[str, Any]) -> None:
    """The rules between fields (those of one field are beside it in GameConfig)."""
    if out.get("placement_min_separation") is not None and out.get("placement") is None:
        chk.add("placement.min_separation", out["placement_min_separation"], "needs a method")
    dt, t_max = out.get("dt"), out.get("t_max")
    if dt is not None and t_max is not None and dt > t_max:
        chk.add("dt", dt, f"must be <= t_max ({t_max!r})")
    elif dt is not None and t_max is not None:
        _step_limit(chk, "dt", dt, t_max, "steps")
    scan = out.get("scan_interval")
    if out.get("detection_model") is DetectionModel.SCAN and scan is not None and t_max is not None:
        _step_limit(chk, "scan_interval", scan, t_max, "scans")
    lo, hi = out.get("target_speed_min"), out.get("target_speed_max")
    if lo is not None and hi is not None and lo > hi:
        chk.add("target_speed_max", hi, f"must be >= target_speed_min ({lo!r})")
    if out.get("final_rearrangement") and values.get("coverage_update_interval") is None:
        rule = "needs a coverage_update_interval (the rearrangement waits for its next tick)"
        chk.add("final_rearrangement", True, rule)


def game_problems(values: dict[str, Any]) -> tuple[list[Problem], dict[str, Any]]:
    """Check (some of) the settings of a game with the rules of :class:`GameConfig`.

    Each field's rule (its ``metadata["rule"]``; in words: :class:`GameConfig`'s
    docstring), then the rules between fields.

    Parameters
    ----------
    values : dict
        Field name -> value, for some fields of :class:`GameConfig`.

    Returns
    -------
    problems : list of Problem
        Paths are the keys (``"dt"``).
    normalised : dict
        The values that passed, as floats / int / bool / enum members.
    """
    chk = Checker()
    out: dict[str, Any] = {}
    for key, value in values.items():
        rule = _RULES.get(key)
        if rule is None:
            chk.add(key, value, f"unknown key (allowed: {', '.join(GAME_KEYS)})")
        else:
            rule.check(chk, key, value, out)
    _relations(chk, values, out)
    return chk.problems, out


@dataclass(frozen=True)
class GameConfig:
    r"""Settings of one detection-pursuit game.  Validated at construction.

    The ``[game]`` table of a scenario file holds these keys (all optional;
    a missing key takes the default below).  Units: seconds, metres,
    detections per sensor per second.

    Parameters
    ----------
    dt : float
        Time step, s (> 0, <= ``t_max``; at most :data:`MAX_GAME_STEPS` steps).
    t_max : float
        Time limit, s (> 0).  A game ends earlier when nothing is left to
        do (every target captured or gone); one still running at ``t_max``
        ends with ``terminated=False``.
    capture_radius : float or None
        Capture threshold :math:`\varepsilon`, m (> 0); ``None``: ``0.02 L``.
    capture_timeframe : float
        :math:`\Delta_c`, s (>= 0): how long :math:`e < \varepsilon` must hold.
    coverage_update_interval : float or None
        Period of the coverage updates, s (> 0); ``None``: off.
    coverage_objective : CoverageObjective or {"track", "area"}
        What a coverage update maximises (:class:`CoverageObjective`).
    final_rearrangement : bool
        After the last capture, send every mobile sensor at the next
        coverage update tick to the arrangement that maximises the area
        coverage (sec. 5.2, Fig. 5.7); requires ``coverage_update_interval``.
        ``end_time`` stays the last capture; the recording goes on until the
        sensors have arrived.
    p_detect : float
        Probability ``0 < p <= 1`` that an entry into a disk is detected
        (``detection_model = "entry"``), or that a scan detects a target
        inside the disk (``"scan"``).
    false_alarm_rate : float
        False detections per sensor per second (>= 0), uniform in the
        sensor's disk (with the scan model: a Poisson number of mean
        ``false_alarm_rate * scan_interval`` per scan).
    measurement_noise : float
        Standard deviation of the Gaussian noise on each coordinate of a
        detection, m (>= 0).
    placement : PlacementMethod or str or dict or None
        ``None``: the scenario's positions; otherwise a method of
        :func:`mpsensor.placement.solve_placement`, run with ``k = k_partial``
        before the game.  The ``[game]`` table may also give a table
        ``placement = { method = "ipopt", min_separation = 0.5 }``; it is
        split into :attr:`placement` and :attr:`placement_min_separation`.
    replan_interval : float
        Period of the pursuers' re-planning, s (> 0).
    seed : int
        Seed of every random draw of the game (>= 0).
    policy : PolicyName or {"reward", "faithful", "static"}
        The decision rules (:class:`PolicyName`; why the choice matters:
        problems/scenario2.md).
    map_cell : float or None
        Side of the square cells of the obstacle and coverage map (sec. 5.2)
        that the faithful policy deploys to, m (> 0); ``None``: ``L / 20``.
    controller : Controller or {"exact", "mpc"}
        How sensors follow their planned paths (:class:`Controller`).
    mpc_horizon : int
        Steps of the MPC's horizon (1..200; default 10).
    mpc_period : float
        The MPC's step, s (> 0): it is solved every ``mpc_period`` rounded
        up to a whole number of game steps ``dt`` (default 0.1 s).
    detection_model : DetectionModel or {"entry", "scan"}
        How sensors detect (:class:`DetectionModel`).
    detection_draws : DetectionDraws or {"game", "pair"}
        Where the detection decisions (``p_detect < 1``) draw their random
        numbers (:class:`DetectionDraws`; default ``"game"``).  Either way
        each decision is a hit with probability ``p_detect``, independently
        of the others; ``"pair"`` makes paired comparisons of policies on
        the same seed sharper.
    scan_interval : float
        Time between two scans of a sensor, s (> 0; default 1): scans at
        ``0, scan_interval, 2 scan_interval, ...`` (scan model only).
    association : AssociationMode or {"tracker", "truth"}
        Who groups detections into tracks (:class:`AssociationMode`).
    target_speed_min, target_speed_max : float or None
        The bounds of the targets' speeds that the associator gates with,
        m/s (:math:`V_{\tau,\min}`, :math:`V_{\tau,\max}` of sec. 2), at
        most the speed of light, 299,792,458 m/s (1e308 overflowed the
        tracker's speed grid); ``None``: the least / greatest speed of the
        scenario's targets.
    pursuit_timeout : float
        s (> 0; default 2): a pursuer that expects its target inside its
        disk (the track's prediction lies there by more than the gate) and
        sees nothing near it for this long gives the pursuit up; the track
        is dropped and the pursuer returns to detection mode.
    sensor_reuse : bool
        Whether a sensor that has already detected a track may be deployed
        again to observe it (App. C's repeated deployment: a target's
        :math:`k` detections from :math:`\lfloor (k-2)M/N_{\min}\rfloor + 1`
        rounds of the same sensors, the :math:`k - 2` branch of (4.1)).
        ``False`` (default): Alg. 1 l. 18, "for all Sensors that have not
        detected this target" (entry model; with the scan model a sensor that
        detected a target sees it again at its next scan and stays a
        candidate either way).
    redetect : bool
        Whether the network re-detects what it missed (default ``False``):
        a track seen once gets a sweep over the fan of lines its entry
        admits (:mod:`mpsensor.sim.redetect_seen`); a partially observed
        track whose predicted path ahead enters no sensor's disk (its
        planned entry came without a detection, or its round's goal lies
        behind the target) gets a sweep, the free mobile sensor that can
        reach a point of the predicted path first, early enough for the
        target to enter its disk there; observation rounds leave at the
        last tick and idle sensors return to their posts
        (:mod:`mpsensor.sim.redetect`).  Only with ``p_detect < 1`` and the
        entry model; with ``p_detect = 1`` it never acts.
    search : bool
        With :attr:`redetect` active, whether idle sensors also search for
        targets not yet seen (default ``False``): straight lines entering S
        through its boundary whose disk entries all drew a miss, swept where
        the most of them will enter a disk (:mod:`mpsensor.sim.search`).
    seen_sweeps : int
        With :attr:`redetect` active, how many sweeps of one track seen
        once may be under way at once (default 1, 1 to 5): the second and
        later cover what the others do not and go only to a sensor away from
        its post (on a sweep or a search move), so no post is emptied for
        them (:mod:`mpsensor.sim.redetect_seen`).
    late_pursuit : bool or None
        With :attr:`redetect` active, whether a partially observed track is
        pursued before its ``k``-th detection when waiting for it leaves no
        time to capture: the earliest entry a round or a sweep could give
        plus the pursuit's duration now comes after the target's predicted
        exit from S (:mod:`mpsensor.sim.redetect_pursue`).  ``None``
        (default): on wherever the re-detection rule acts; ``True``: the
        same, with a warning where it cannot act (redetect off, the scan
        model or ``p_detect = 1``); ``False``: off.  On by default since
        session 37: paired on Scenario 2 at p_detect 0.7 (fresh seeds
        1400-1599 and 2600-2799), it gained 8 games and lost none
        (``benchmarks/redetection_s37.py``).
    fallback : PursuitFallback or {"none", "pure_pursuit"}
        What a pursuer does when its track has no reachable interception
        point (:class:`PursuitFallback`, :mod:`mpsensor.sim.guidance`;
        default ``"none"``, the paper's rule).
    placement_min_separation : float or "disjoint" or None
        Minimum distance between the placed sensors, metres (>= 0), or
        ``"disjoint"`` (:math:`r_i + r_j`); ``None``: none (eq. 3.2 as
        printed, which may stack sensors).  Needs :attr:`placement`.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every bad field (``"dt: must be > 0, got -1"``).
    """

    dt: float = _number(0.05, gt=0)
    t_max: float = _number(60.0, gt=0)
    capture_radius: float | None = _number(None, gt=0)
    capture_timeframe: float = _number(0.1, ge=0)
    coverage_update_interval: float | None = _number(None, gt=0)
    coverage_objective: CoverageObjective = _choice(CoverageObjective.TRACK)
    final_rearrangement: bool = _field(False, Flag())
    p_detect: float = _number(1.0, gt=0, le=1)
    false_alarm_rate: float = _number(0.0, ge=0)
    measurement_noise: float = _number(0.0, ge=0)
    placement: PlacementMethod | None = _field(
        None, Placement(methods=PlacementMethod, optional=True)
    )
    replan_interval: float = _number(0.5, gt=0)
    seed: int = _field(0, Integer(ge=0))
    policy: PolicyName = _choice(PolicyName.REWARD)
    map_cell: float | None = _number(None, gt=0)
    controller: Controller = _choice(Controller.EXACT)
    mpc_horizon: int = _field(10, Integer(ge=1, le=200))  # the NLP grows linearly
    mpc_period: float = _number(0.1, gt=0)
    detection_model: DetectionModel = _choice(DetectionModel.ENTRY)
    detection_draws: DetectionDraws = _choice(DetectionDraws.GAME)
    scan_interval: float = _number(1.0, gt=0)
    association: AssociationMode = _choice(AssociationMode.TRACKER)
    target_speed_min: float | None = _number(None, ge=0, le=SPEED_OF_LIGHT)
    target_speed_max: float | None = _number(None, gt=0, le=SPEED_OF_LIGHT)
    pursuit_timeout: float = _number(2.0, gt=0)
    sensor_reuse: bool = _field(False, Flag())
    redetect: bool = _field(False, Flag())
    search: bool = _field(False, Flag())
    seen_sweeps: int = _field(1, Integer(ge=1, le=5))
    late_pursuit: bool | None = _field(None, Flag(optional=True))
    fallback: PursuitFallback = _choice(PursuitFallback.NONE)
    placement_min_separation: float | str | None = _field(
        None, Separation(optional=True, in_table=False)
    )

    def __post_init__(self) -> None:
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        if isinstance(self.placement, dict) and self.placement_min_separation is not None:
            raise ScenarioError(
                [Problem("placement_min_separation", self.placement_min_separation, "given twice")]
            )
        if self.placement_min_separation is None:
            del values["placement_min_separation"]  # or it would undo the table's
        problems, out = game_problems(values)
        if problems:
            raise ScenarioError(problems)
        for key, value in out.items():
            object.__setattr__(self, key, value)

    @classmethod
    def from_scenario(cls, scenario: Any, **overrides: Any) -> GameConfig:
        """The configuration of a scenario (its ``[game]`` table), with overrides.

        Parameters
        ----------
        scenario : Scenario
        **overrides
            Field values that win over the scenario's.

        Returns
        -------
        GameConfig
        """
        return dataclasses.replace(scenario.game, **overrides)

    def given(self) -> dict[str, Any]:
        """The fields that differ from the defaults, in schema order (what a
        ``[game]`` table needs to hold)."""
        default = GameConfig()
        keys = (f.name for f in dataclasses.fields(self))
        return {k: getattr(self, k) for k in keys if getattr(self, k) != getattr(default, k)}

    def resolved_capture_radius(self, side: float) -> float:
        """:attr:`capture_radius`, or ``0.02 * side`` when it is None."""
        return 0.02 * side if self.capture_radius is None else float(self.capture_radius)

    def resolved_map_cell(self, side: float) -> float:
        """:attr:`map_cell`, or ``side / 20`` when it is None."""
        return side / 20 if self.map_cell is None else float(self.map_cell)

    def control_steps(self) -> int:
        """Game steps per MPC step: ``ceil(mpc_period / dt)`` (at least 1).

        A period so long that ``mpc_period / dt`` overflows (``1e308``) gives
        ``sys.maxsize``: like any period longer than the game, the MPC is
        solved at the first step only."""
        ratio = self.mpc_period / self.dt
        return max(1, math.ceil(ratio - 1e-9)) if math.isfinite(ratio) else sys.maxsize


#: Keys of the optional ``[game]`` table, in schema order: the fields of
#: :class:`GameConfig` whose rule is ``in_table``.
GAME_KEYS: tuple[str, ...] = tuple(
    f.name for f in dataclasses.fields(GameConfig) if f.metadata["rule"].in_table
)
#: Field name -> its :class:`Rule`.
_RULES: dict[str, Rule] = {f.name: f.metadata["rule"] for f in dataclasses.fields(GameConfig)}
