"""Late pursuit (``[game] late_pursuit``, :mod:`mpsensor.sim.redetect_pursue`)."""

from __future__ import annotations

import math
import tomllib

import pytest

from mpsensor import simulate
from mpsensor.errors import ScenarioError
from mpsensor.io import load_scenario, parse_scenario
from mpsensor.scenario import GAME_KEYS, GameConfig
from mpsensor.sim.redetect_pursue import LATE_DETAIL


def _scenario2(seed: int, p: float, **kw):
    sc = load_scenario("problems/scenario2.toml")
    cfg = GameConfig.from_scenario(
        sc, p_detect=p, seed=seed, detection_model="entry", redetect=True, search=True, **kw
    )
    return sc, simulate(sc, cfg)


def test_unset_by_default_and_a_game_key():
    # None: on wherever the re-detection rule acts (session 37); True or False set it
    assert GameConfig().late_pursuit is None
    assert GameConfig(late_pursuit=False).late_pursuit is False
    assert "late_pursuit" in GAME_KEYS
    for bad in (1, 0, "true"):
        with pytest.raises(ScenarioError, match=rf"late_pursuit: .*got {bad!r}"):
            GameConfig(late_pursuit=bad)
    text = (
        "schema_version = 1\nk = 3\n[workspace]\nside = 10.0\n"
        "[[sensors]]\nposition = [5.0, 5.0]\nradius = 2.0\nv_max = 1.0\nomega_max = 2.0\n"
        "[[targets]]\nentry_point = [0.0, 5.0]\nheading = 0.0\nspeed = 0.1\n"
        "[game]\nlate_pursuit = true\n"
    )
    assert parse_scenario(tomllib.loads(text)).game.late_pursuit is True
    off = text.replace("late_pursuit = true", "late_pursuit = false")
    assert parse_scenario(tomllib.loads(off)).game.late_pursuit is False


# the warning when late_pursuit cannot act: tests/sim/test_redetect_seen_sweeps.py


@pytest.mark.slow
def test_never_acts_at_p_detect_1():
    _, off = _scenario2(0, 1.0)
    with pytest.warns(UserWarning, match="late_pursuit has no effect"):
        _, on = _scenario2(0, 1.0, late_pursuit=True)
    assert on.events == off.events
    assert not any(LATE_DETAIL in e.detail for e in on.events)


@pytest.mark.slow
def test_a_late_second_detection_is_pursued_and_captured(monkeypatch):
    # dev seed 1326 (not a hold-out): target 1's first two entries (1.7 s, 4.07 s)
    # draw misses, it is detected at 9.15 s and 10.13 s; a round would come after
    # its exit from S.  With the rule off it escapes; on (the default), it is
    # pursued at the next tick and captured.  Played with the search of the finding
    # (one speed per line; with session 38's three speeds this game terminates with
    # the rule off too).
    from mpsensor.sim import search

    monkeypatch.setattr(search, "N_SPEEDS", 1)
    sc, off = _scenario2(1326, 0.7, late_pursuit=False)
    _, on = _scenario2(1326, 0.7, late_pursuit=True)
    _, default = _scenario2(1326, 0.7)
    assert default.events == on.events
    assert not off.terminated
    assert not any(LATE_DETAIL in e.detail for e in off.events)
    late = [e for e in on.events if LATE_DETAIL in e.detail]
    assert len(late) == 1 and late[0].kind == "pursue" and late[0].target == 0
    # everything before the late pursuit is the game without the switch
    assert [e for e in on.events if e.time < late[0].time] == [
        e for e in off.events if e.time < late[0].time
    ]
    # the exit time it states is the truth's (independent: target 1's line to y = side)
    tg = sc.targets[0]
    t_exit = (sc.side - tg.start[1]) / (tg.speed * math.sin(tg.heading))
    stated = float(late[0].detail.split("exit at ")[1].split(" s")[0])
    assert stated == pytest.approx(t_exit, abs=5e-3)
    cap = [e for e in on.events if e.kind == "capture" and e.target == 0]
    assert cap and late[0].time < cap[0].time < t_exit
    assert on.terminated
