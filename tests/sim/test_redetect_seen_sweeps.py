"""Concurrent sweeps of a seen-once track (``[game] seen_sweeps``, ``sim.redetect_seen``)."""

from __future__ import annotations

import re
import tomllib

import numpy as np
import pytest

from mpsensor import simulate
from mpsensor.errors import ScenarioError
from mpsensor.io import load_scenario, parse_scenario
from mpsensor.scenario import GAME_KEYS, GameConfig
from mpsensor.sim import redetect_seen
from mpsensor.sim.search import post

SEEN = "re-detection (seen once)"


def _game(seed: int, p: float, t_max: float, **kw):
    sc = load_scenario("problems/scenario2.toml")
    cfg = GameConfig.from_scenario(
        sc, p_detect=p, seed=seed, detection_model="entry", t_max=t_max, **kw
    )
    return simulate(sc, cfg)


def _log(r) -> list[str]:
    return [repr(e) for e in r.events] + [repr((r.terminated, r.end_time))]


def _overlapping(r) -> list[tuple[float, int, int]]:
    """(time, target, sensor) of the seen-once deploys made while another sensor's
    seen-once sweep of the same target was still before its time (from the details)."""
    seen = [
        (e.time, e.target, e.sensor, float(re.search(r"there at ([0-9.e+-]+) s", e.detail)[1]))
        for e in r.events
        if e.detail.startswith(SEEN)
    ]
    return [
        b[:3] for a in seen for b in seen if b[1] == a[1] and b[2] != a[2] and a[0] < b[0] < a[3]
    ]


def test_one_by_default_validated_and_a_game_key():
    assert GameConfig().seen_sweeps == 1
    assert "seen_sweeps" in GAME_KEYS
    for bad in (0, 6, 1.5, True, "2"):
        with pytest.raises(ScenarioError, match=r"seen_sweeps: "):
            GameConfig(seen_sweeps=bad)
    text = (
        "schema_version = 1\nk = 3\n[workspace]\nside = 10.0\n"
        "[[sensors]]\nposition = [5.0, 5.0]\nradius = 2.0\nv_max = 1.0\nomega_max = 2.0\n"
        "[[targets]]\nentry_point = [0.0, 5.0]\nheading = 0.0\nspeed = 0.1\n"
        "[game]\nseen_sweeps = 3\n"
    )
    assert parse_scenario(tomllib.loads(text)).game.seen_sweeps == 3


def test_concurrency_reads_the_switch():
    class G:  # the only attribute concurrency() reads
        def __init__(self, n):
            self.config = GameConfig(seen_sweeps=n)

    assert redetect_seen.concurrency(G(1)) == (redetect_seen.MAX_SWEEPS, False)
    assert redetect_seen.concurrency(G(3)) == (3, True)


@pytest.mark.parametrize(
    "kw", [dict(p=1.0, redetect=True, search=True), dict(p=0.7, redetect=False)]
)
def test_games_the_rule_does_not_reach_are_unchanged(kw):
    p = kw.pop("p")
    with pytest.warns(UserWarning, match=r"game\.seen_sweeps has no effect"):
        on = _game(1301, p, 8.0, seen_sweeps=3, **kw)
    assert _log(on) == _log(_game(1301, p, 8.0, **kw))


def test_a_second_sweep_goes_only_to_a_sensor_away_from_its_post(monkeypatch):
    """Seed 1301: with two sweeps allowed, second sweeps go out (target 2 seen at 0.4 s
    gets one at 1.5 s; at 1.0 s with the search's one speed before session 38), each by
    a sensor off its post; the game is the same until then."""
    seconds = []
    orig = redetect_seen.plan_seen_sweep

    def plan(game, track, busy=()):
        out = orig(game, track, busy)
        if busy and out is not None:
            i = out.sensor
            off = float(np.hypot(*(game.pose(i)[:2] - post(game, i))))
            seconds.append((game.time, i, off, {j for j, _, _ in busy}))
        return out

    off = _game(1301, 0.7, 3.0, redetect=True, search=True)
    monkeypatch.setattr(redetect_seen, "plan_seen_sweep", plan)
    on = _game(1301, 0.7, 3.0, redetect=True, search=True, seen_sweeps=2)
    assert _overlapping(off) == []
    second = _overlapping(on)
    assert second and second[0][:2] == (1.5, 1)
    assert seconds and all(off_post > 0.25 and i not in busy for _, i, off_post, busy in seconds)
    first = next(k for k, e in enumerate(on.events) if e.time >= second[0][0])
    assert _log(on)[:first] == _log(off)[:first]  # the same game until then


@pytest.mark.parametrize("switch", [{"seen_sweeps": 2}, {"late_pursuit": True}], ids=str)
def test_a_redetect_switch_that_cannot_act_is_warned_about_once(switch):
    """seen_sweeps > 1 and late_pursuit act only with redetect, the entry model
    and p_detect < 1: otherwise one warning; an acting game, or one without the
    switch, warns nothing."""
    import warnings

    from mpsensor import GameConfig, load_scenario, simulate

    (name,) = switch
    sc = load_scenario("problems/scenario2.toml")
    quiet = dict(t_max=0.2, seed=0, detection_model="entry")
    for kw in (
        dict(p_detect=0.7, redetect=False),
        dict(p_detect=1.0, redetect=True),
        dict(p_detect=0.7, redetect=True, detection_model="scan"),
    ):
        cfg = GameConfig.from_scenario(sc, **{**quiet, **kw}, **switch)
        with pytest.warns(UserWarning, match=rf"game\.{name} has no effect") as rec:
            simulate(sc, cfg)
        assert sum(name in str(w.message) for w in rec) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(sc, GameConfig.from_scenario(sc, **quiet, p_detect=0.7, redetect=True, **switch))
        simulate(sc, GameConfig.from_scenario(sc, **quiet, p_detect=0.7, redetect=False))


def test_remaining_factor_is_the_share_of_time_left_in_s(monkeypatch):
    # the experiment's switch (off by default): the factor of each fan line at tau is
    # (exit - tau) / (exit - now), from its exit time out of S (closed form here)
    class _Game:
        side, time = 10.0, 2.0

    q = np.array([4.0, 5.0])
    v = np.array([[1.0, 0.0], [0.0, -0.5], [-2.0, 0.0]])  # exits at x = 10, y = 0, x = 0
    fan = (1.0, q, v, np.ones(3))
    exits = redetect_seen._exit_times(_Game(), fan)
    assert np.allclose(exits, [1.0 + 6.0, 1.0 + 10.0, 1.0 + 2.0])
    assert np.array_equal(redetect_seen._left(_Game(), fan, 4.0), np.ones(3))  # off: 1
    monkeypatch.setattr(redetect_seen, "REMAINING", True)
    left = redetect_seen._left(_Game(), fan, 4.0)
    assert np.allclose(left, [(7.0 - 4.0) / 5.0, (11.0 - 4.0) / 9.0, 0.0])  # gone: 0
