"""False alarms (issue 21): the scaled limit, the rim gate, the trail's cache."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mpsensor.association import AssociationSettings, associate_stream, association_metrics
from mpsensor.errors import InvalidArgumentError
from mpsensor.io import load_scenario
from mpsensor.sim import simulate
from mpsensor.sim.limits import (
    MAX_FALSE_ALARMS,
    MAX_FALSE_ALARMS_HARD,
    check_limits,
    false_alarm_limit,
)
from mpsensor.sim.network import SensorTrail
from mpsensor.tracks import Detection, DiskEntry

# -- the scaled limit ------------------------------------------------------------


def test_false_alarm_limit_is_a_tenth_of_the_recorded_states_within_floor_and_ceiling():
    assert false_alarm_limit(7, 100) == MAX_FALSE_ALARMS  # 707 states: the floor
    assert false_alarm_limit(10, 19_999) == 20_000
    assert false_alarm_limit(10, 20_000) == 20_001  # rounded up
    assert false_alarm_limit(60, 10**6) == MAX_FALSE_ALARMS_HARD


def test_large_scenario_at_the_limit_accepted_beyond_refused():
    sc = load_scenario("problems/large.toml")  # 6001 x 60 states: 36,006 false alarms
    check_limits(sc, dataclasses.replace(sc.game, false_alarm_rate=0.02))  # 30,000: issue 21
    check_limits(sc, dataclasses.replace(sc.game, false_alarm_rate=0.024))  # 36,000
    with pytest.raises(InvalidArgumentError) as err:
        check_limits(sc, dataclasses.replace(sc.game, false_alarm_rate=0.0241))
    text = str(err.value)
    assert text.startswith("config.false_alarm_rate: ")
    assert "36,150 expected false alarms" in text and "<= 36,006" in text
    assert text.endswith("got 0.0241")


def test_hard_ceiling_whatever_the_scenario(monkeypatch):
    monkeypatch.setenv("MPSENSOR_WORK_BUDGET", "10")  # 128,000 s of large.toml: 2.7x the budget
    sc = load_scenario("problems/large.toml")
    # 1/64 x 50 sensors x 128,000 s = 100,000 exactly (25,601 x 60 states allow more)
    at = dataclasses.replace(sc.game, t_max=128_000.0, false_alarm_rate=1 / 64)
    check_limits(sc, at)
    with pytest.raises(InvalidArgumentError, match=r"100,800 expected .* <= 100,000"):
        check_limits(sc, dataclasses.replace(at, false_alarm_rate=0.01575))


def test_small_scenario_has_the_floor():
    sc = load_scenario("problems/scenario2.toml")
    base = dataclasses.replace(sc.game, t_max=100.0)  # 2001 x 7 states: the floor
    check_limits(sc, dataclasses.replace(base, false_alarm_rate=20.0))  # 10,000
    with pytest.raises(InvalidArgumentError, match=r"10,050 expected .* <= 10,000"):
        check_limits(sc, dataclasses.replace(base, false_alarm_rate=20.1))


# -- the rim gate: false-alarm-heavy entry streams ----------------------------------


def _entry_stream(seed: int, *, radius_known: bool, noise: float = 0.02, rate: float = 0.3):
    """9 static disks (r = 2.5 m) on a 3 x 3 grid of a 10 m square, 3 straight
    targets entering through the boundary, false alarms uniform in the disks."""
    rng = np.random.default_rng(seed)
    side, r, t_max = 10.0, 2.5, 60.0
    centres = [np.array([x, y]) for x in (2.0, 5.0, 8.0) for y in (2.0, 5.0, 8.0)]

    def entry(c):
        return DiskEntry((float(c[0]), float(c[1])), (0.0, 0.0), r if radius_known else None)

    def noisy(q):
        return tuple(float(x) for x in np.clip(q + rng.normal(0.0, noise, 2), 0.0, side))

    out = []
    for j in range(3):
        q0 = np.array([0.0, rng.uniform(1.0, 9.0)])
        ang = rng.uniform(-0.5, 0.5)
        v = rng.uniform(0.2, 0.4) * np.array([math.cos(ang), math.sin(ang)])
        t0 = rng.uniform(0.0, 10.0)
        t_exit = t0 + side / abs(v[0])
        for i, c in enumerate(centres):
            d0 = q0 - c
            a, b, cc = v @ v, d0 @ v, d0 @ d0 - r * r
            disc = b * b - a * cc
            if cc <= 0:  # enters S inside the disk: seen at once, no entry
                out.append(Detection(float(t0), noisy(q0), i, j))
                continue
            if disc <= 0 or b >= 0:
                continue
            te = t0 + (-b - math.sqrt(disc)) / a
            if te < min(t_exit, t_max):
                out.append(Detection(float(te), noisy(q0 + v * (te - t0)), i, j, entry(c)))
    for i, c in enumerate(centres):
        for _ in range(int(rng.poisson(rate * t_max))):
            rho, phi = r * math.sqrt(rng.random()), 2 * math.pi * rng.random()
            z = np.clip(c + rho * np.array([math.cos(phi), math.sin(phi)]), 0.0, side)
            out.append(
                Detection(float(rng.uniform(0, t_max)), tuple(z.tolist()), i, None, entry(c))
            )
    return sorted(out, key=lambda d: (d.time, d.sensor))


SETTINGS = AssociationSettings(
    k=3, speed_min=0.2, speed_max=0.4, side=10.0, noise=0.02, t_start=0.0
)


def test_confirmed_tracks_pure_under_heavy_false_alarms():
    """0.3 false alarms per sensor-second (3x issue 21's): with the disks' radii
    every confirmed track holds detections of one target only."""
    impure_without = 0
    for seed in range(3):
        with_r = _entry_stream(seed, radius_known=True)
        assert sum(d.target is None for d in with_r) > 120
        res = associate_stream(with_r, SETTINGS)
        m = association_metrics(res.tracks, with_r, k=3)
        assert m.false_tracks == 0 and m.false_alarms_in_confirmed == 0, seed
        assert m.n_confirmed >= 1
        without = _entry_stream(seed, radius_known=False)
        mw = association_metrics(associate_stream(without, SETTINGS).tracks, without, k=3)
        impure_without += mw.false_alarms_in_confirmed + mw.false_tracks
    assert impure_without > 0  # the same streams without the rim gate are not pure


def test_rim_gate_rejects_a_lone_false_alarm_but_not_a_true_entry():
    from mpsensor.association import consistent

    c = (5.0, 5.0)
    on = Detection(1.0, (7.5, 5.01), 0, entry=DiskEntry(c, (0.0, 0.0), 2.5))
    inside = Detection(1.0, (6.0, 5.0), 0, entry=DiskEntry(c, (0.0, 0.0), 2.5))
    unknown = Detection(1.0, (6.0, 5.0), 0, entry=DiskEntry(c))
    assert consistent([on], SETTINGS)  # 0.00002 m off the rim: within 3.9 sigma
    assert not consistent([inside], SETTINGS)  # 1 m inside: no entry
    assert consistent([unknown], SETTINGS)  # radius unknown: no rim gate


# -- the trail's box filter, path cut and cache -----------------------------------------


def _log(result):
    return [(str(e.kind), e.time, e.position, e.sensor, e.target) for e in result.events]


@pytest.mark.parametrize("seed", [1, 2])
def test_trail_cache_and_box_give_the_same_game(monkeypatch, seed):
    sc = load_scenario("problems/scenario2.toml")
    cfg = dataclasses.replace(sc.game, seed=seed, false_alarm_rate=0.5, measurement_noise=0.01)
    fast = simulate(sc, cfg)
    init = SensorTrail.__init__

    def plain(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self.cache = None

    monkeypatch.setattr(SensorTrail, "__init__", plain)

    def everywhere(self, p0, v, tc, t0, t1):  # every sensor, its whole path (no cut)
        shape = (len(tc), len(self.radii))
        return np.full(shape, -np.inf), np.full(shape, np.inf)

    monkeypatch.setattr(
        SensorTrail,
        "_near",
        lambda self, p0, v, tc, t0, t1: np.ones((len(tc), len(self.radii)), bool),
    )
    monkeypatch.setattr(SensorTrail, "_in_box", everywhere)
    slow = simulate(sc, cfg)
    assert fast.summary.false_alarms > 10
    assert _log(fast) == _log(slow)
    assert fast.summary.association.metrics == slow.summary.association.metrics
