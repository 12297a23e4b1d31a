r"""The detection-pursuit game: hybrid simulator of sec. 5 and Algorithm 1 (layer 5).

Modes (Fig. 2.1)
    Sensors are in :class:`SensorMode` ``DETECTION`` or ``PURSUIT``.  Targets
    are :class:`TargetMode` ``UNOBSERVED`` (no detection, Def. 2.2),
    ``SEEN`` (detections at fewer than ``k_partial`` distinct times, at
    least one), ``PARTIALLY_OBSERVED`` (``k_partial <= l < k`` detections at
    distinct times, Def. 2.3; ``k_partial`` at least 2), ``FULLY_OBSERVED``
    (``l >= k``, Def. 2.4), ``CAPTURED`` and ``ESCAPED`` (left S); the four
    observation states are those of :class:`mpsensor.tracks.TrackState`.  A
    target is in the game from its ``t0`` (entering S, or already inside it,
    ``Target(start=...)``) until it is captured (or leaves S).  Detections
    within :data:`SAME_TIME_TOL` of each other are one moment (Def. 2.3).

Dynamics
    Fixed time step ``dt``.  Targets move on their straight tracks (2.2), or
    reflect at the walls (``motion = "reflect"``: the step is split at every
    bounce, which is logged ``"bounce"`` and restarts the target's track).
    A sensor follows the reference that
    :func:`mpsensor.control.collision_safe_reference` builds through its
    latest plan's waypoints: with ``controller = "exact"`` it applies the
    reference's piecewise constant controls, integrated exactly with
    :func:`mpsensor.control.unicycle_step` (2.1); with ``"mpc"`` the
    tracking MPC drives it (:mod:`mpsensor.sim.tracking`), its control held
    between solves and integrated exactly; a sensor without a reference (or
    past its end) stands still.

Collision safety
    The cell decompositions are built for the *rotation-safe* footprint of
    each platform (:meth:`mpsensor.scenario.Platform.rotation_safe`: the
    regular octagon circumscribing the disk of the platform's
    circumradius), so that a reference point in :math:`\mathcal C_{free}` is
    collision-free at every heading (the planner works at a fixed heading,
    the unicycle turns).  Every reference is checked sample by sample
    against the obstacles with the true platform
    (:func:`mpsensor.control.collides`); if a fillet clips an obstacle the
    reference is rebuilt segment by segment (turn in place, then straight),
    which stays on the polyline.

Events (exact times inside a step; :mod:`mpsensor.sim.events`)
    Within a step both a target and a sensor move on straight lines (the
    sensor on the chord of its step), so the relative motion is linear and
    the time at which the distance crosses ``r_i`` from above is the
    smaller root of a quadratic.  Sensor ``i`` detects target ``j`` when the
    target *enters* the disk (or appears inside it at its ``t0``); the
    detection records the true position then, plus Gaussian noise
    (``measurement_noise``); with ``p_detect < 1`` each entry is detected
    with that probability; a new detection of the same pair needs the target
    to leave and re-enter the disk (relative motion: the sensor moving onto
    the target counts).  False alarms are Poisson (``false_alarm_rate`` per
    sensor per second), at a uniform time in the step and a uniform point
    of the sensor's disk; each is associated with a target drawn uniformly
    among the targets in the game at that time (the data association the
    paper assumes would have to choose one; truth ``target=None``), so it
    enters that target's track fit, which is then robust
    (``fit_track(..., robust=True)``).  A false alarm when no target is in
    the game is logged and discarded.  Capture: the true distance between
    the assigned pursuer and its target below ``capture_radius`` without
    interruption for ``capture_timeframe`` (the entry time into the
    ``capture_radius`` disk is computed the same way); the capture is logged
    at the end of that timeframe and the target is removed.  A target that
    leaves S is logged ``"escape"`` at its exit time
    (:meth:`mpsensor.scenario.Target.exit_time`).

Decisions (:mod:`mpsensor.sim.policies`)
    Taken by a :class:`Policy` (``config.policy``: ``"reward"``, the
    default, sec. 3; ``"faithful"``, what Table 5.1 shows; ``"static"``)
    at the time of the detection that triggers them: a new detection time
    that makes a track partially observed (``k_partial <= l < k``) refits
    it and calls :meth:`Policy.on_partially_observed`; the ``k``-th calls
    :meth:`Policy.on_fully_observed` (retried every ``replan_interval``
    while no pursuer can be assigned).  When a sensor's motion changes
    inside a step, its entries and captures for the rest of the step are
    recomputed from its new motion.  Pursuers re-plan their interception
    every ``replan_interval`` (at step ends) with the latest track estimate;
    while the target is inside the pursuer's own disk the pursuer measures
    its position (true + noise) and uses that with the estimated velocity.
    A detection deployment interrupted because its sensor became a pursuer,
    and every partially observed track nobody is deployed for after a
    capture, get their observation round again at the next re-plan tick.
    A sensor whose position lies outside :math:`\mathcal C_{free}` (its
    platform sticks out of S or touches an obstacle, e.g. sensors placed on
    the boundary) plans from the nearest point of a cell, within one
    rotation-safe circumradius
    (:meth:`mpsensor.decomposition.CellDecomposition.free_start`), and first
    drives straight there.  Coverage updates run at step ends every
    ``coverage_update_interval`` (``coverage_objective``: track or area
    coverage).

Game end
    When every target is captured (``terminated=True``, end time = the last
    capture) or at ``t_max`` (``terminated=False``).  With
    ``final_rearrangement`` the recording goes on after the last capture:
    at the next coverage tick the network rearranges for area coverage
    (Fig. 5.7) and the game ends when the sensors have arrived.  Every
    target gets a :class:`TargetOutcome` in the summary.

Layout
    One collaborator per module (each module's docstring says what it
    holds); :class:`GameRun` (:mod:`~mpsensor.sim.stepping`) is the one
    driver and :func:`simulate` plays it to its end.  Every public name is
    re-exported here, imported on first use.
"""

from __future__ import annotations

from mpsensor._lazy import lazy_namespace

#: Public name -> its module; each module is imported on first use, so that
#: importing one leaf (``mpsensor.sim.records``) does not import the engine.
_NAMES = {
    "GameConfig": "mpsensor.scenario",
    "MAX_FALSE_ALARMS": "mpsensor.sim.limits",
    "MAX_FALSE_ALARMS_HARD": "mpsensor.sim.limits",
    "STATES_PER_FALSE_ALARM": "mpsensor.sim.limits",
    "false_alarm_limit": "mpsensor.sim.limits",
    "MAX_MANOEUVRE_TIME": "mpsensor.sim.limits",
    "MAX_RECORDED": "mpsensor.sim.limits",
    "QueueKind": "mpsensor.sim.events",
    "EventSources": "mpsensor.sim.events",
    "Decisions": "mpsensor.sim.decisions",
    "Planner": "mpsensor.sim.planner",
    "Recorder": "mpsensor.sim.recorder",
    "simulate": "mpsensor.sim.engine",
    "TrackBook": "mpsensor.sim.network",
    "association_settings": "mpsensor.sim.network",
    "POLICIES": "mpsensor.sim.policies",
    "FaithfulPolicy": "mpsensor.sim.policies",
    "Policy": "mpsensor.sim.policies",
    "RewardPolicy": "mpsensor.sim.policies",
    "StaticPolicy": "mpsensor.sim.policies",
    "area_gains": "mpsensor.sim.policies",
    "deployment_goal": "mpsensor.sim.policies",
    "policy_from_name": "mpsensor.sim.policies",
    "rearrange_for_area": "mpsensor.sim.policies",
    "SAME_TIME_TOL": "mpsensor.sim.outcomes",
    "AssociationSummary": "mpsensor.sim.outcomes",
    "ControlSummary": "mpsensor.sim.outcomes",
    "GameEnd": "mpsensor.sim.outcomes",
    "TargetFate": "mpsensor.sim.outcomes",
    "TargetOutcome": "mpsensor.sim.outcomes",
    "TargetStage": "mpsensor.sim.outcomes",
    "distinct_detection_times": "mpsensor.sim.outcomes",
    "RowComparison": "mpsensor.sim.table",
    "TableComparison": "mpsensor.sim.table",
    "compare_events": "mpsensor.sim.table",
    "MPCDriver": "mpsensor.sim.tracking",
    "GameRun": "mpsensor.sim.stepping",
    "GameEnding": "mpsensor.sim.recorder",
    "Journal": "mpsensor.sim.journal",
    "GameView": "mpsensor.sim.planner",
    "PreparedGame": "mpsensor.sim.limits",
    "check_limits": "mpsensor.sim.limits",
    "prepare_game": "mpsensor.sim.limits",
    "CSV_COLUMNS": "mpsensor.sim.records",
    "MODULES": "mpsensor.sim.records",
    "PAPER_TABLE_5_1": "mpsensor.sim.records",
    "Event": "mpsensor.sim.records",
    "EventKind": "mpsensor.sim.records",
    "GameSummary": "mpsensor.sim.records",
    "PathKind": "mpsensor.sim.records",
    "PlacementSummary": "mpsensor.sim.records",
    "PlannedPath": "mpsensor.sim.records",
    "SensorMode": "mpsensor.sim.records",
    "SimulationResult": "mpsensor.sim.records",
    "TargetMode": "mpsensor.sim.records",
    "event_table": "mpsensor.sim.records",
    "observation_mode": "mpsensor.sim.records",
    "CloseWindow": "mpsensor.sim.agents",
    "GameState": "mpsensor.sim.state",
    "SensorDriver": "mpsensor.sim.state",
    "SensorState": "mpsensor.sim.agents",
    "TargetState": "mpsensor.sim.agents",
    "TrackRecord": "mpsensor.sim.agents",
}

__all__ = sorted(_NAMES)  # noqa: PLE0605

__getattr__, __dir__ = lazy_namespace(__name__, _NAMES, globals())
