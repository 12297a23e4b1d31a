"""Determinism under 1e-12 relative input perturbations (issue 25).

The games of the CI replay archive (tests/data/replay_records.jsonl.gz) are
rebuilt, their scenario inputs multiplied by ``1 + 1e-12 s`` (a seeded sign
``s`` per number) and played again: the outcome (terminated, captures) must
not change.  Perturbing the targets (entry points, starts, headings,
speeds) changes none of 121 x 2 games.  Perturbing the sensors (positions,
headings) changed 5 of 242 (four games) on two ties: sensors placed on the
boundary of S (``layout = "theorem"``) moved 1e-11 m off it put entry points
just outside their circles (the "inside the closed disk" test of
:mod:`mpsensor.coverage.cones`, relative tolerance 1e-12), and with S fully
covered every observation cell scores 2 up to rounding (the goal of
:func:`mpsensor.channel.plan_detection`, exact comparison).  Both are
tolerance decisions now (``INSIDE_RTOL = 1e-9``, ``SCORE_TOL = 1e-9``;
tests/test_ties.py): 0 of 242 change.
"""

from __future__ import annotations

import dataclasses
import gzip
import json

import numpy as np
import pytest
from conftest import ROOT

from mpsensor.sim import simulate
from mpsensor.sweep import load_sweep_spec, make_game
from mpsensor.sweep.run import _outcome

DATA = ROOT / "tests" / "data"
EPS = 1e-12


def _games():
    lines = gzip.open(DATA / "replay_records.jsonl.gz", "rt", encoding="utf-8")
    archive = {r["game_id"]: r for r in map(json.loads, lines)}
    games = load_sweep_spec(DATA / "replay_spec.toml").games()
    return [(g, archive[g.game_id]) for g in games if g.game_id in archive]


def _nudge(x, rng):
    if x is None:
        return None
    a = np.asarray(x, dtype=float)
    out = a * (1.0 + EPS * rng.choice([-1.0, 1.0], size=a.shape))
    return tuple(out.tolist()) if a.ndim else float(out)


def _perturbed(scenario, rng, *, sensors: bool, targets: bool):
    s = scenario.sensors
    if sensors:
        s = tuple(
            dataclasses.replace(x, position=_nudge(x.position, rng), heading=_nudge(x.heading, rng))
            for x in s
        )
    t = scenario.targets
    if targets:
        t = tuple(
            dataclasses.replace(
                x,
                entry_point=_nudge(x.entry_point, rng),
                start=_nudge(x.start, rng),
                heading=_nudge(x.heading, rng),
                speed=_nudge(x.speed, rng),
            )
            for x in t
        )
    return dataclasses.replace(scenario, sensors=s, targets=t)


def _changed(games, repeats, **which):
    out = []
    for i, (g, rec) in enumerate(games):
        scenario, config = make_game(g), g.game_config(rec["t_max_used"])
        want = (rec["terminated"], rec["captures"])
        for r in range(repeats):
            rng = np.random.default_rng(1000 * i + r)
            got = _outcome(simulate(_perturbed(scenario, rng, **which), config), g)
            if (got["terminated"], got["captures"]) != want:
                out.append((g.game_id, r, want, (got["terminated"], got["captures"])))
    return out


def test_perturbed_targets_keep_the_outcome_sample():
    games = _games()
    assert len(games) == 121
    assert _changed(games[::12], 1, sensors=False, targets=True) == []


@pytest.mark.slow
def test_perturbed_targets_keep_the_outcome_all():
    assert _changed(_games(), 2, sensors=False, targets=True) == []


@pytest.mark.slow
def test_perturbed_sensors_keep_the_outcome_all():
    assert _changed(_games(), 2, sensors=True, targets=False) == []
