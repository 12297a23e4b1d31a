r"""Search for targets the network has not seen (``[game] search``): a sweep over unseen lines.

Under the entry model a detection happens only when a target *enters* a
disk (relative motion: a disk that moves onto a target is an entry too,
:mod:`mpsensor.sim.events`).  With ``p_detect < 1`` a target whose entries
are all missed has no track, and no sweep of :mod:`mpsensor.sim.redetect`
follows it: it is seen late (seconds before it leaves S) or never.  The
network does not know whether such a target exists, but it knows what one
would be: a straight line that entered S through its boundary at a time
:math:`\ge t_0` (the association's ``t_start``, else 0) with a speed in the
association's ``[speed_min, speed_max]``, and every disk entry of that line
so far drew a miss.  The search keeps those lines and moves the idle
sensors where the most of them will enter a disk.  It runs with ``[game]
search = true`` on top of the re-detection rule (``redetect = true``,
:func:`mpsensor.sim.redetect.active`: entry model, ``p_detect < 1``), at
every re-plan tick after the sweeps of :mod:`mpsensor.sim.redetect_seen`
and :mod:`mpsensor.sim.redetect` and before the returns to posts.

**The hypotheses** (:class:`~mpsensor.sim.redetect_book.SearchHypotheses`,
on ``GameState.redetect_book``).  Every :data:`ENTRY_TICKS` re-plan ticks
from :math:`t_0` a batch of lines enters S: from the points spaced
``side`` / :data:`BOUNDARY_POINTS` along each side (midpoints of equal
pieces), at :data:`N_HEADINGS` headings evenly spaced within
:data:`MAX_ANGLE` of the inward normal, at :data:`N_SPEEDS` speeds (the
midpoints of equal pieces of the speed bounds).  Weight 1 each (a flat prior
over entry point, heading and speed).  At every re-plan tick, from the sensors'
positions at every step since the last (recorded by
:func:`mpsensor.sim.redetect.redetect`):

- a line that enters a sensor's disk inside S (inside at a step, not at
  the one before) while that sensor reports no detection within one step
  is multiplied by :math:`1 - p` (a silent entry: the silence of
  :mod:`mpsensor.association.silence`, on the game's step grid);
- a line within :data:`MATCH` ``* side / BOUNDARY_POINTS`` of a detection
  the network has (at its time) is dropped: it is a target the network has
  seen, the tracker's business;
- a line that has left S, or whose weight is below :data:`MIN_WEIGHT`, is dropped.

**The sweep** counts only the lines *missed at least once* (weight below 1:
a line that has entered no disk yet is left to the posts, which see it when
it enters one).  For each idle mobile detection-mode sensor :math:`j` (at
rest, deployed for nothing, not held at a sweep's goal, not the sensor of a
deferred round, not a planned observer of a partially observed track), in
index order:

1. *Stay*: the weight of the lines outside its disk now that come within
   :math:`(1 -` :data:`MARGIN`:math:`) r_j` of it at one of the next
   :data:`HORIZON_TICKS` ticks (they will enter it where it is).
2. *Move*: for each of those ticks :math:`\tau`, the weight of the lines
   outside its disk now whose point at :math:`\tau` lies within
   :math:`(1 - ` :data:`MARGIN`:math:`) r_j` of a map-cell centre it can
   reach by :math:`\tau` (straight-line bound at ``v_max``); the best cell
   (then the earliest :math:`\tau`).  A disk that gets there before
   :math:`\tau` is entered by each of them (outside now, inside then).
3. If the best move covers more weight than staying and its obstacle-free
   path gets there in time (``travel_time``; at most :data:`MAX_PLANS`
   paths tried, best first), the sensor goes, logged ``"update"`` with the
   detail ``"search: ..."``, and waits at the goal until one tick after
   :math:`\tau`.  It stays deployed for nothing: a candidate for every
   round, sweep and pursuit, which re-route it at once.  The lines it covers
   do not count for the next sensors of this tick.

Nothing is random and nothing is fitted to games: the grid of lines, the
horizon and the margin are stated constants.  With ``p_detect = 1`` it never
acts (the rule is inactive), so the paper's games are unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from mpsensor.sim.records import EventKind, PathKind, SensorMode
from mpsensor.sim.redetect_book import SearchHypotheses
from mpsensor.sim.state import GameState

__all__ = [
    "SEARCH_DETAIL",
    "boundary_lines",
    "idle_sensors",
    "post",
    "record_step",
    "search",
    "update_hypotheses",
]

#: The detail of a search move's ``"update"`` event starts with this.
SEARCH_DETAIL = "search:"
#: Entry points per side of S.
BOUNDARY_POINTS = 10
#: Headings per entry point, evenly spaced in [-MAX_ANGLE, MAX_ANGLE] about the inward normal.
N_HEADINGS = 7
#: Largest angle between a heading and the inward normal, rad (75 degrees).
MAX_ANGLE = math.radians(75.0)
#: Speeds per heading: the midpoints of equal pieces of the speed bounds.  3 since
#: session 38 (1 before): chosen among five one-change candidates on dev seeds
#: 2000-2299 and 2500-2599 (371 vs 357 of 400 with common random numbers), then run
#: once on fresh seeds 3000-3399: 370 vs 358 of 400 (28 gained, 16 lost, McNemar
#: exact p = 0.096), game time -0.65 s where both terminate, 1.55x the wall time per game
#: (``benchmarks/redetection_s38.py``, ``results/redetection_s38_fresh.json``); the
#: same games 1.71-1.72x faster since (:func:`update_hypotheses`, :func:`_options`),
#: about the wall time of the one-speed search before them (``benchmarks/search_cost.py``).
N_SPEEDS = 3
#: A batch of lines enters every ENTRY_TICKS re-plan ticks.
ENTRY_TICKS = 4
#: Ticks ahead a sweep may be planned for.
HORIZON_TICKS = 10
#: A covered line lies within (1 - MARGIN) r of the goal.
MARGIN = 0.05
#: A line within MATCH entry-point spacings of a detection explains it.
MATCH = 1.0
#: Lines lighter than this are dropped.
MIN_WEIGHT = 1e-3
#: Path plans tried per sensor and tick.
MAX_PLANS = 6
#: Steps of the sensors' record taken at once by :func:`update_hypotheses` (memory
#: ``STEP_BLOCK x H x N`` booleans and floats).
STEP_BLOCK = 32


def post(game: GameState, sensor: int) -> np.ndarray:
    """A sensor's post, shape (2,) (m): the goal of its last coverage update
    (logged ``"update"``, not a search move), else its initial position."""
    for e in reversed(game.events):
        if (
            e.kind is EventKind.UPDATE
            and e.sensor == sensor
            and e.position is not None
            and not e.detail.startswith(SEARCH_DETAIL)
        ):
            return np.asarray(e.position, dtype=float)
    return np.asarray(game.scenario.sensors[sensor].position, dtype=float)


def boundary_lines(side: float, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One batch of lines entering S (the module's grid).

    Returns
    -------
    start : ndarray, shape (B, 2)
        Entry points on the boundary, m.
    velocity : ndarray, shape (B, 2)
        Inward velocities, m/s.
    """
    s = (np.arange(BOUNDARY_POINTS) + 0.5) * side / BOUNDARY_POINTS
    z, f = np.zeros_like(s), np.full_like(s, side)
    sides = (  # points, inward normal angle
        (np.column_stack([z, s]), 0.0),
        (np.column_stack([f, s]), math.pi),
        (np.column_stack([s, z]), math.pi / 2),
        (np.column_stack([s, f]), -math.pi / 2),
    )
    offsets = np.linspace(-MAX_ANGLE, MAX_ANGLE, N_HEADINGS)
    starts, vels = [], []
    for pts, normal in sides:
        ang = normal + offsets
        u = np.column_stack([np.cos(ang), np.sin(ang)])
        v = (speeds[:, None, None] * u[None]).reshape(-1, 2)
        starts.append(np.repeat(pts, len(v), axis=0))
        vels.append(np.tile(v, (len(pts), 1)))
    return np.concatenate(starts), np.concatenate(vels)


def _in_s(p: np.ndarray, side: float) -> np.ndarray:
    return np.all((p >= -1e-9) & (p <= side + 1e-9), axis=-1)


def record_step(game: GameState) -> None:
    """Remember the sensors' positions now (every step end, with the rule active)."""
    game.redetect_book.steps.append((game.time, game.positions().copy()))


def _spawn(game: GameState, hyp: SearchHypotheses | None) -> SearchHypotheses:
    """Add the batches whose entry time has come (every ENTRY_TICKS ticks from t_0)."""
    st = game.book.settings
    t0 = float(st.t_start) if st.t_start is not None else 0.0
    every = ENTRY_TICKS * game.config.replan_interval
    lo, hi = float(st.speed_min), float(st.speed_max)
    speeds = np.unique(lo + (np.arange(N_SPEEDS) + 0.5) / N_SPEEDS * (hi - lo))
    speeds = speeds[speeds > 0]
    n = game.scenario.n_sensors
    if hyp is None:
        e = np.zeros((0, 2))
        none = np.zeros((0, n), bool)
        hyp = SearchHypotheses(np.zeros(0), e, e, np.zeros(0), none, t0, -math.inf)
    nxt = t0 if not math.isfinite(hyp.spawned) else hyp.spawned + every
    while nxt <= game.time + 1e-9 and len(speeds):
        start, vel = boundary_lines(game.side, speeds)
        hyp.t_enter = np.concatenate([hyp.t_enter, np.full(len(start), nxt)])
        hyp.start = np.concatenate([hyp.start, start])
        hyp.velocity = np.concatenate([hyp.velocity, vel])
        hyp.weight = np.concatenate([hyp.weight, np.ones(len(start))])
        hyp.inside = np.concatenate([hyp.inside, np.zeros((len(start), n), bool)])
        hyp.spawned, nxt = nxt, nxt + every
    return hyp


def _at(hyp: SearchHypotheses, t: float) -> np.ndarray:
    """Every line's point at ``t``, shape (H, 2), m."""
    return hyp.start + (t - hyp.t_enter)[:, None] * hyp.velocity


def update_hypotheses(game: GameState) -> SearchHypotheses:
    """Bring the hypotheses up to now (the module's update); returns them.

    The steps since the last update are taken :data:`STEP_BLOCK` at a time, every
    line's distance to every sensor at all of them in one array operation; the
    weights are then multiplied step by step, in time order (the same products as
    one step at a time)."""
    book = game.redetect_book
    hyp = _spawn(game, book.search)
    book.search = hyp
    radius = np.array([s.radius for s in game.scenario.sensors], dtype=float)
    radii2 = radius**2
    dets = game.book.detections
    tol = game.config.dt + 1e-9
    miss = 1.0 - game.config.p_detect
    steps = []
    for t, centres in book.steps:
        if t > (steps[-1][0] if steps else hyp.updated) + 1e-12:
            steps.append((t, centres))
    speed = np.hypot(hyp.velocity[:, 0], hyp.velocity[:, 1])
    for b in range(0, len(steps), STEP_BLOCK):
        block = steps[b : b + STEP_BLOCK]
        ts = np.array([t for t, _ in block])
        cs = np.stack([c for _, c in block])  # (T, N, 2)
        # only the lines that can come within a radius of a sensor at a step of the
        # block: from their distance at its middle step, less how far the line and
        # the sensor move from there (a bound; the test itself is unchanged)
        mid = len(ts) // 2
        pm = hyp.start + (ts[mid] - hyp.t_enter)[:, None] * hyp.velocity
        dm = np.hypot(pm[:, None, 0] - cs[mid, :, 0], pm[:, None, 1] - cs[mid, :, 1])
        moved = np.max(np.hypot(*(cs - cs[mid]).transpose(2, 0, 1)), axis=0)  # (N,)
        slack = speed * float(np.max(np.abs(ts - ts[mid])))
        cand = np.flatnonzero(np.any(dm - slack[:, None] - moved <= radius + 1e-6, axis=1))
        sub = hyp.start[cand], hyp.t_enter[cand], hyp.velocity[cand]
        p = sub[0][None] + (ts[:, None] - sub[1][None])[:, :, None] * sub[2][None]
        live = (sub[1][None] <= ts[:, None] + 1e-9) & _in_s(p, game.side)
        d2 = ((p[:, :, None, :] - cs[:, None, :, :]) ** 2).sum(axis=3)
        ins = (d2 <= radii2) & live[:, :, None]  # (T, H', N)
        before = np.concatenate([hyp.inside[cand][None], ins[:-1]])
        entered = ins & ~before
        for k in np.flatnonzero(entered.any(axis=(1, 2))):
            t = ts[k]
            near = {int(d.sensor) for d in dets if abs(d.time - t) <= tol}
            reported = np.array([i in near for i in range(len(radii2))])
            weight = hyp.weight.copy()  # (the lines pruned from the block enter nothing)
            weight[cand] *= miss ** (entered[k] & ~reported[None, :]).sum(axis=1)
            hyp.weight = weight
        inside = np.zeros_like(hyp.inside)
        inside[cand] = ins[-1]
        hyp.inside = inside
        hyp.updated = float(ts[-1])
    book.steps.clear()
    match = MATCH * game.side / BOUNDARY_POINTS
    for d in dets[hyp.reports :]:
        p = _at(hyp, float(d.time))
        near = np.hypot(*(p - np.asarray(d.position, dtype=float)).T) <= match
        hyp.weight[near & (hyp.t_enter <= d.time + 1e-9)] = 0.0
    hyp.reports = len(dets)
    ahead = (hyp.t_enter > game.time) | _in_s(_at(hyp, game.time), game.side)
    keep = (hyp.weight >= MIN_WEIGHT) & ahead
    for name in ("t_enter", "start", "velocity", "weight", "inside"):
        setattr(hyp, name, getattr(hyp, name)[keep])
    return hyp


def idle_sensors(game: GameState, planned: set[int]) -> list[int]:
    """The mobile detection-mode sensors the search may move now (the module's list),
    increasing.  ``planned``: the planned observers of partially observed tracks."""
    book = game.redetect_book
    deferred = {sensor for leave, sensor in book.defer.values() if game.time < leave - 1e-9}
    out = []
    for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True):
        if game.deployed_for[i] is not None or game.is_moving(i) or not game.may_move(i):
            continue
        if i in planned or i in deferred or game.time < book.hold.get(i, -math.inf) - 1e-9:
            continue
        out.append(i)
    return out


def _disk_offsets(radius: float, h: float) -> list[tuple[int, int]]:
    """Cell offsets (dx, dy) whose centres lie within ``radius`` of a cell's centre."""
    k = int(math.floor(radius / h))
    ks = range(-k, k + 1)
    return [(a, b) for a in ks for b in ks if math.hypot(a, b) * h <= radius]


def _options(game: GameState, hyp: SearchHypotheses, weight: np.ndarray, sensor: int):
    """(stay weight, sorted move options ``(-weight, tau, goal)``) of one sensor."""
    now, ri, side = game.time, game.config.replan_interval, game.side
    h = game.config.resolved_map_cell(side)
    n = max(1, math.ceil(side / h - 1e-9))
    r = (1.0 - MARGIN) * float(game.scenario.sensors[sensor].radius)
    here = game.pose(sensor)[:2]
    vmax = game.scenario.sensors[sensor].v_max
    far = np.hypot(*(_at(hyp, now) - here).T) > game.scenario.sensors[sensor].radius
    out_now = far & (weight > 0)
    offsets = _disk_offsets(r, h)
    centres = (np.arange(n) + 0.5) * h
    cx, cy = np.meshgrid(centres, centres, indexing="ij")
    # every tick of the horizon at once: (K, H) points, (K, n, n) grids
    # (the lines outside the disk now with a weight, in line order)
    sel = np.flatnonzero(out_now)
    start, t_enter, vel, wsel = hyp.start[sel], hyp.t_enter[sel], hyp.velocity[sel], weight[sel]
    taus = now + np.arange(1, HORIZON_TICKS + 1) * ri
    p = start[None] + (taus[:, None] - t_enter[None])[:, :, None] * vel[None]
    ok = _in_s(p, side) & (t_enter[None] <= taus[:, None])
    near = np.hypot(p[..., 0] - here[0], p[..., 1] - here[1]) <= r
    stay = (ok & near).any(axis=0)
    ks, hs = np.nonzero(ok)  # by tick, then line: each grid cell sums in line order
    ij = np.clip((p[ks, hs] / h).astype(int), 0, n - 1)
    cells = (ks * n + ij[:, 0]) * n + ij[:, 1]
    grid = np.bincount(cells, weights=wsel[hs], minlength=len(taus) * n * n)
    grid = grid.reshape(len(taus), n, n)
    w = max((max(abs(a), abs(b)) for a, b in offsets), default=0)
    pad = np.pad(grid, ((0, 0), (w, w), (w, w)))
    cover = np.zeros_like(grid)
    for a, b in offsets:
        cover = cover + pad[:, w + a : w + a + n, w + b : w + b + n]
    reach = np.hypot(cx - here[0], cy - here[1])[None] <= vmax * (taus - now)[:, None, None]
    cover = np.where(reach, cover, 0.0)
    opts = []
    for k in np.flatnonzero(ok.any(axis=1)):
        a, b = np.unravel_index(int(np.argmax(cover[k])), cover[k].shape)
        if cover[k, a, b] > 0:
            opts.append(
                (-float(cover[k, a, b]), float(taus[k]), np.array([centres[a], centres[b]]))
            )
    opts.sort(key=lambda o: (o[0], o[1]))
    return float(wsel[stay].sum()), opts


def search(game: GameState, planned: set[int]) -> list[int]:
    """Update the hypotheses and send the idle sensors (the module's rule).

    Parameters
    ----------
    game : GameState
    planned : set of int
        The planned observers of partially observed tracks (not moved).

    Returns
    -------
    list of int
        The sensors sent.
    """
    hyp = update_hypotheses(game)
    weight = np.where(hyp.weight < 1.0, hyp.weight, 0.0)  # missed at least once
    h = game.config.resolved_map_cell(game.side)
    sent = []
    for i in idle_sensors(game, planned):
        if not weight.sum() > 0:
            break
        stay, opts = _options(game, hyp, weight, i)
        dec = game.planner.decomposition(i, ())
        for neg, tau, goal in opts[:MAX_PLANS]:
            if not -neg > stay:
                break
            g = dec.free_start(goal, reach=h / math.sqrt(2.0))
            path = None if g is None else game.planner.plan_path(i, g)
            if path is None or len(path.waypoints) < 2:
                continue
            travel = game.planner.travel_time(i, path.waypoints)
            if not (math.isfinite(travel) and travel <= tau - game.time):
                continue
            end = path.waypoints[-1]
            detail = (
                f"{SEARCH_DETAIL} goal ({end[0]:.4g}, {end[1]:.4g}) in {travel:.4g} s, "
                f"unseen lines of weight {-neg:.3g} there at {tau:.4g} s (staying: {stay:.3g})"
            )
            if game.deploy(i, None, path, kind=PathKind.UPDATE, detail=detail):
                game.deployed_for[i] = None  # a search move is no deployment (module, rule 3)
                game.redetect_book.hold[i] = tau + game.config.replan_interval
                r = float(game.scenario.sensors[i].radius)
                weight[np.hypot(*(_at(hyp, tau) - end).T) <= r] = 0.0
                sent.append(i)
                break
    return sent
