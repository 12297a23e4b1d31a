"""The search for targets not yet seen (``[game] search``, :mod:`mpsensor.sim.search`)."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from mpsensor import simulate
from mpsensor.errors import ScenarioError
from mpsensor.io import load_scenario, parse_scenario
from mpsensor.io.writer import dumps_scenario
from mpsensor.scenario import GAME_KEYS, GameConfig, Scenario, Sensor, Target, Workspace
from mpsensor.sim import search as S
from mpsensor.sim.records import EventKind
from mpsensor.sim.state import GameState
from mpsensor.tracks import Detection


def _line_game() -> Scenario:
    sensors = tuple(Sensor((x, 5.0), 1.0, v_max=1.0, omega_max=2.0) for x in (2.0, 4.0, 6.0))
    return Scenario(Workspace(10.0), sensors, (Target((0.0, 5.5), 0.0, 0.5),), k=3, k_partial=2)


def _cfg(**kw) -> GameConfig:
    base = dict(dt=0.1, t_max=30.0, policy="faithful", p_detect=0.6, seed=0, redetect=True)
    return GameConfig(**{**base, **kw})


def test_boundary_lines_enter_s_inward_within_the_angle():
    speeds = np.array([0.4, 0.5])
    start, vel = S.boundary_lines(10.0, speeds)
    assert start.shape == vel.shape == (4 * S.BOUNDARY_POINTS * S.N_HEADINGS * 2, 2)
    on = np.minimum(start, 10.0 - start).min(axis=1)
    assert np.allclose(on, 0.0)
    # inward normal from the side each start lies on (the points are side midpoints)
    normal = np.where(
        (start[:, 0] == 0)[:, None],
        [1.0, 0.0],
        np.where(
            (start[:, 0] == 10)[:, None],
            [-1.0, 0.0],
            np.where((start[:, 1] == 0)[:, None], [0.0, 1.0], [0.0, -1.0]),
        ),
    )
    speed = np.hypot(*vel.T)
    assert set(np.round(speed, 12)) == {0.4, 0.5}
    cos = (vel * normal).sum(axis=1) / speed
    assert np.all(cos >= math.cos(S.MAX_ANGLE) - 1e-12)


def _state(p: float = 0.7) -> GameState:
    sensors = (Sensor((1.0, 5.0), 1.0, v_max=1.0, omega_max=2.0),)
    sc = Scenario(Workspace(10.0), sensors, (Target((0.0, 2.0), 0.0, 0.5),), k=3, k_partial=2)
    cfg = GameConfig(dt=0.05, p_detect=p, redetect=True, search=True, policy="faithful")
    return GameState(sc, cfg)


def _index(hyp, start) -> int:
    """The line entering at ``start`` along the inward normal (+x for the left side)."""
    ok = np.all(np.isclose(hyp.start, start), axis=1) & (np.abs(hyp.velocity[:, 1]) < 1e-12)
    (k,) = np.flatnonzero(ok)
    return int(k)


def test_a_silent_entry_weighs_1_minus_p_and_a_detection_drops_its_lines():
    g = _state(0.7)
    hyp = S.update_hypotheses(g)  # the batch entering at t = 0
    assert len(hyp.weight) == 4 * S.BOUNDARY_POINTS * S.N_HEADINGS and np.all(hyp.weight == 1)
    speed = float(np.hypot(*hyp.velocity[0]))
    # (0, 4.5) along +x enters the disk of centre (1, 5), r = 1, at x = 1 - sqrt(0.75)
    assert (1 - math.sqrt(0.75)) / speed < 1.0
    seen = _index(hyp, [0.0, 9.5])
    q_seen = hyp.start[seen] + hyp.velocity[seen]  # where that line is at t = 1 s
    for k in range(1, 21):  # the sensor at rest for 1 s, reporting nothing
        g.time = 0.05 * k
        S.record_step(g)
    g.book.detections.append(Detection(1.0, (float(q_seen[0]), float(q_seen[1])), 0, 0))
    hyp = S.update_hypotheses(g)
    assert hyp.weight[_index(hyp, [0.0, 4.5])] == pytest.approx(0.3)
    assert hyp.weight[_index(hyp, [0.0, 0.5])] == 1.0
    assert not np.any(np.all(np.isclose(hyp.start, [0.0, 9.5]), axis=1) & (hyp.velocity[:, 1] == 0))


def test_search_moves_sensors_and_its_moves_are_no_posts():
    res = simulate(_line_game(), _cfg(search=True))
    moves = [e for e in res.events if e.detail.startswith(S.SEARCH_DETAIL)]
    assert moves and all(e.kind == "update" for e in moves)
    assert res.terminated
    again = simulate(_line_game(), _cfg(search=True))
    assert [(e.time, e.kind, e.sensor, e.detail) for e in again.events] == [
        (e.time, e.kind, e.sensor, e.detail) for e in res.events
    ]


def test_post_skips_search_moves():
    g = _state()
    g.log(EventKind.UPDATE, (3.0, 3.0), 0, None, "area gain 1 m^2")
    g.log(EventKind.UPDATE, (4.0, 4.0), 0, None, f"{S.SEARCH_DETAIL} goal (4, 4)")
    assert S.post(g, 0).tolist() == [3.0, 3.0]


def test_off_by_default_validated_and_a_game_key():
    assert "search" in GAME_KEYS and GameConfig().search is False
    with pytest.raises(ScenarioError, match="search"):
        GameConfig(search="yes")
    data = tomllib.loads(dumps_scenario(load_scenario("problems/scenario2.toml")))
    data["game"]["search"] = True
    game = parse_scenario(data).game
    assert game.search is True and game.redetect is False


def test_search_without_redetect_does_nothing():
    def log(res):
        return [(e.time, e.kind, e.sensor, e.detail) for e in res.events]

    a = simulate(_line_game(), _cfg(seed=3, redetect=False))
    b = simulate(_line_game(), _cfg(seed=3, redetect=False, search=True))
    assert log(a) == log(b)
    assert not any(e.detail.startswith(S.SEARCH_DETAIL) for e in b.events)


def test_never_acts_at_p_detect_1_scenario2_log_identical():
    sc = load_scenario("problems/scenario2.toml")
    cfg = GameConfig.from_scenario(sc, seed=500, detection_model="entry")
    a = simulate(sc, cfg)
    b = simulate(sc, dataclasses.replace(cfg, redetect=True, search=True))
    assert [(e.time, e.kind, e.sensor, e.detail) for e in a.events] == [
        (e.time, e.kind, e.sensor, e.detail) for e in b.events
    ]


def test_with_search_the_seen_once_fan_comes_from_the_boundary():
    from mpsensor.sim.redetect_seen import hypotheses
    from mpsensor.tracks import DiskEntry

    sc = load_scenario("problems/scenario2.toml")
    fans = {}
    for on in (False, True):
        cfg = GameConfig.from_scenario(sc, p_detect=0.7, redetect=True, search=on)
        game = GameState(sc, cfg)
        assert game.book.settings.t_start is None
        game.time = 1.7  # sensor 4 (post (1.70, 6.68), r 1.25) saw a target at its rim
        game.observe([Detection(1.7, (0.48, 6.99), 3, 0, DiskEntry((1.7022, 6.6844), (0.0, 0.0)))])
        (tid,) = game.live_tracks
        fans[on] = hypotheses(game, tid)[2]
    wide, narrow = fans[False], fans[True]
    assert 0 < len(narrow) < len(wide)
    at0 = np.array([0.48, 6.99]) - 1.7 * narrow  # where each kept line was at t = 0
    depth = np.minimum(at0, 10.0 - at0).min(axis=1)
    tol = float(np.hypot(*wide.T).max()) * 0.5  # speed_max * replan_interval
    assert np.all(depth <= tol + 1e-12)
    kept = {tuple(v) for v in np.round(narrow, 12)}
    out = [v for v in wide if tuple(np.round(v, 12)) not in kept]
    d_out = np.minimum(
        np.array([0.48, 6.99]) - 1.7 * np.array(out),
        10.0 - (np.array([0.48, 6.99]) - 1.7 * np.array(out)),
    ).min(axis=1)
    assert np.all(d_out > tol)  # every dropped line was deeper than that in S at t = 0


def _reference_update(hyp, steps, radii, dets, tol, miss, side):
    """The update one step at a time over every line (the rule as first written)."""
    w, inside, updated = hyp.weight.copy(), hyp.inside.copy(), hyp.updated
    for t, centres in steps:
        if t <= updated + 1e-12:
            continue
        p = hyp.start + (t - hyp.t_enter)[:, None] * hyp.velocity
        live = (hyp.t_enter <= t + 1e-9) & np.all((p >= -1e-9) & (p <= side + 1e-9), axis=1)
        d2 = ((p[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
        ins = (d2 <= radii[None, :] ** 2) & live[:, None]
        entered = ins & ~inside
        if entered.any():
            near = {int(d.sensor) for d in dets if abs(d.time - t) <= tol}
            reported = np.array([i in near for i in range(len(radii))])
            w = w * miss ** (entered & ~reported[None, :]).sum(axis=1)
        inside, updated = ins, t
    return w, inside


def test_the_block_update_equals_one_step_at_a_time_over_every_line(monkeypatch):
    # many lines, four sensors moving fast across S over 80 steps, one of them
    # reporting at some steps: the pruned block update gives the same weights and
    # inside flags, bit for bit, as the plain loop over every line and step
    monkeypatch.setattr(S, "STEP_BLOCK", 7)  # several blocks, one of them short
    rng = np.random.default_rng(5)
    sensors = tuple(
        Sensor(tuple(rng.uniform(1, 9, 2)), float(rng.uniform(0.5, 1.5)), v_max=2.0, omega_max=2.0)
        for _ in range(4)
    )
    targets = (Target((0.0, 2.0), 0.0, 0.2), Target((0.0, 3.0), 0.0, 0.9))
    sc = Scenario(Workspace(10.0), sensors, targets, k=3, k_partial=2)
    cfg = GameConfig(dt=0.05, p_detect=0.6, redetect=True, search=True, policy="faithful")
    g = GameState(sc, cfg)
    g.time = 6.0
    hyp = S._spawn(g, None)  # batches entering at 0, 2, 4, 6 s
    radii = np.array([s.radius for s in sensors])
    path = rng.uniform(0, 10, (4, 2)) + np.cumsum(rng.normal(0, 0.3, (80, 4, 2)), axis=0)
    steps = [(2.0 + 0.05 * k, path[k]) for k in range(80)]
    dets = [Detection(2.0 + 0.05 * k, (5.0, 5.0), 1, None) for k in range(0, 80, 9)]
    want_w, want_in = _reference_update(hyp, steps, radii, dets, cfg.dt + 1e-9, 0.4, 10.0)
    g.redetect_book.search = hyp
    g.redetect_book.steps.extend(steps)
    g.book.detections.extend(dets)
    g.time = steps[-1][0]
    n_before = len(hyp.weight)
    start, t_enter, vel = hyp.start.copy(), hyp.t_enter.copy(), hyp.velocity.copy()
    got = S.update_hypotheses(g)  # (its lines are then filtered in place)
    assert np.any(want_w < 1) and np.any(want_in)  # the test exercises entries
    # update_hypotheses then drops lines (detections' matches, left S, too light):
    # compare before that step by recomputing its mask
    match = S.MATCH * 10.0 / S.BOUNDARY_POINTS
    w = want_w.copy()
    for d in dets:
        p = start + (d.time - t_enter)[:, None] * vel
        w[(np.hypot(*(p - np.asarray(d.position)).T) <= match) & (t_enter <= d.time + 1e-9)] = 0
    p_now = start + (g.time - t_enter)[:, None] * vel
    ahead = (t_enter > g.time) | np.all((p_now >= -1e-9) & (p_now <= 10 + 1e-9), axis=1)
    keep = (w >= S.MIN_WEIGHT) & ahead
    assert len(got.weight) == keep.sum() < n_before
    np.testing.assert_array_equal(got.weight, w[keep])
    np.testing.assert_array_equal(got.inside, want_in[keep])
