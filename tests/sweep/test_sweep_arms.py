"""Tests of issue 20's arms and honest statistics: the spec keys target_prior,
layout = "spread", detection_model, reuse (and GameConfig.sensor_reuse), the
paired arm comparison, the censoring at c, the effective sample size (distinct
target draws), the verdicts per k and at alpha, the worst-case search started
from the sample, and the smoke arms spec end to end."""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import ROOT

from mpsensor.bounds import concentric_configuration, total_coverage_count
from mpsensor.errors import InvalidArgumentError, ScenarioError
from mpsensor.geometry import INWARD_HEADINGS, SQUARE_SIDES
from mpsensor.io import parse_scenario
from mpsensor.scenario import DetectionModel, GameConfig
from mpsensor.sim.policies import _seen_by
from mpsensor.stats import mcnemar_exact, proportion
from mpsensor.sweep import (
    SweepReport,
    SweepSpec,
    TargetPrior,
    load_sweep_spec,
    play_game,
    report,
    run_sweep,
    worst_case_search,
)
from mpsensor.sweep.claims import ALPHA, censored_ratio, draws, paired_difference
from mpsensor.sweep.games import random_targets, sensor_layout, spread_configuration
from mpsensor.sweep.records import GameRecord
from mpsensor.sweep.worst import score, targets_of, vector_of

ARMS = ROOT / "problems" / "sweeps" / "arms.toml"
ARMS_SMOKE = ROOT / "problems" / "sweeps" / "arms_smoke.toml"


# --------------------------------------------------------------------------
# spec keys


def test_new_keys_defaults_and_values():
    spec = SweepSpec()
    assert spec.target_prior == ("full",) and spec.detection_model == ("entry",)
    assert spec.reuse == (False,)
    g = spec.games()[0]
    assert g.target_prior == "full" and g.heading_spread == pytest.approx(math.pi / 2)
    r = SweepSpec(target_prior="restricted").games()[0]
    assert r.heading_spread == pytest.approx(math.pi / 3)  # the earlier default
    both = SweepSpec(
        reuse=(False, True), detection_model=("entry", "scan"), layout=("theorem", "spread")
    )
    games = both.games()
    assert both.n_games == len(games) == 8 and len({x.game_id for x in games}) == 8
    cfg = next(x for x in games if x.reuse and x.detection_model == "scan").game_config(60.0)
    assert cfg.sensor_reuse is True and cfg.detection_model is DetectionModel.SCAN
    assert GameConfig().sensor_reuse is False  # the default: Alg. 1 l. 18
    assert {x.game_id.split("-")[-2] for x in games if x.reuse and x.layout == "theorem"} == {
        "reuse"
    }


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"target_prior": "paper"}, "target_prior"),
        ({"detection_model": ("entry", "sonar")}, "detection_model"),
        ({"reuse": 1}, "reuse"),
        ({"reuse": ("yes",)}, "reuse"),
        ({"reuse": (True, True)}, "reuse"),
        ({"layout": "stacked"}, "layout"),
        ({"heading_spread": 1.0}, "heading_spread"),  # the full prior has none
        ({"heading_spread": 2.0, "target_prior": "restricted"}, "heading_spread"),
    ],
)
def test_new_keys_are_validated(kwargs, argument):
    with pytest.raises(InvalidArgumentError) as info:
        SweepSpec(**kwargs)
    assert info.value.argument == argument


def test_new_keys_in_toml_and_in_blocks(tmp_path):
    p = tmp_path / "a.toml"
    p.write_text(
        'target_prior = "restricted"\nheading_spread = 1.0\nreuse = [false, true]\n'
        'detection_model = "scan"\n[[blocks]]\nlayout = ["theorem", "spread"]\n'
    )
    spec = load_sweep_spec(p)
    assert {(g.layout, g.reuse) for g in spec.games()} == {
        (a, b) for a in ("theorem", "spread") for b in (False, True)
    }
    assert {g.heading_spread for g in spec.games()} == {1.0}
    p.write_text("[[blocks]]\nreuse = 0\n")
    with pytest.raises(InvalidArgumentError) as info:
        load_sweep_spec(p)
    assert info.value.argument == "blocks[0].reuse"


def test_game_config_sensor_reuse_rule_and_scenario_key():
    with pytest.raises(ScenarioError, match="sensor_reuse"):
        GameConfig(sensor_reuse=1)
    text = (
        "schema_version = 1\nk = 3\n[workspace]\nside = 10.0\n"
        "[[sensors]]\nposition = [5.0, 5.0]\nradius = 2.0\nv_max = 1.0\nomega_max = 2.0\n"
        "[[targets]]\nentry_point = [0.0, 5.0]\nheading = 0.0\nspeed = 0.1\n"
        "[game]\nsensor_reuse = true\n"
    )
    assert parse_scenario(tomllib.loads(text)).game.sensor_reuse is True


def test_reuse_makes_a_sensor_that_detected_the_target_a_candidate():
    def game(**cfg):
        return SimpleNamespace(config=GameConfig(**cfg), has_detected=lambda s, t: True)

    assert _seen_by(game(), 0, 0) is True  # Alg. 1 l. 18: not redeployed
    assert _seen_by(game(sensor_reuse=True), 0, 0) is False  # App. C's repeated deployment
    assert _seen_by(game(detection_model="scan"), 0, 0) is False


def test_restricted_games_keep_their_ids_and_targets():
    old = SweepSpec(n_targets=(3,), seeds=(7,), target_prior="restricted").games()[0]
    assert old.game_id == "L10-r2.5-k3-N9-M3-s7-612a0123"  # the id before the keys existed
    rng = np.random.default_rng([7, 1])
    sides, along = rng.integers(0, 4, size=3), rng.uniform(0.5, 9.5, size=3)
    offsets = rng.uniform(-1.0, 1.0, size=3) * math.pi / 3
    for j, t in enumerate(random_targets(old)):
        name = ("bottom", "right", "top", "left")[int(sides[j])]
        normal = INWARD_HEADINGS[SQUARE_SIDES.index(name)]
        assert t.heading == pytest.approx(normal + offsets[j], abs=1e-15)
        assert float(along[j]) in t.entry_point or 10.0 - float(along[j]) in t.entry_point
    assert SweepSpec(n_targets=(3,), seeds=(7,)).games()[0].game_id != old.game_id


def test_full_prior_covers_the_perimeter_and_the_half_circle():
    games = SweepSpec(n_targets=(4,), seeds=tuple(range(300))).games()
    offsets, alongs = [], []
    for g in games:
        for t in random_targets(g):
            x, y = t.entry_point
            on = [y == 0.0, x == 10.0, y == 10.0, x == 0.0]
            assert any(on)
            q = on.index(True)
            normal = INWARD_HEADINGS[SQUARE_SIDES.index(("bottom", "right", "top", "left")[q])]
            offsets.append(math.remainder(t.heading - normal, 2 * math.pi))
            alongs.append([x, y, 10.0 - x, 10.0 - y][q])
    offsets, alongs = np.array(offsets), np.array(alongs)
    assert np.all(np.abs(offsets) < math.pi / 2)
    assert np.mean(np.abs(offsets) > math.pi / 3) == pytest.approx(1 / 3, abs=0.05)
    assert np.mean((alongs < 0.5) | (alongs > 9.5)) == pytest.approx(0.1, abs=0.03)  # corners


def test_arms_meet_the_same_targets():
    base = SweepSpec(n_sensors=(6,), seeds=(3,)).games()[0]
    for key, value in (
        ("target_motion", "reflect"),
        ("detection_model", "scan"),
        ("reuse", True),
        ("layout", "spread"),
        ("n_sensors", 10),
    ):
        other = dataclasses.replace(base, **{key: value}, game_id="")
        assert random_targets(other) == random_targets(base) and other.game_id != base.game_id


@pytest.mark.parametrize(("radius", "ns"), [(2.5, range(8, 13)), (5.0, range(4, 11))])
def test_spread_layout_puts_no_two_sensors_on_one_spot(radius, ns):
    for n in ns:
        pos = spread_configuration(10.0, radius, n)
        theorem = concentric_configuration(10.0, radius, n)
        gaps = np.linalg.norm(pos[:, None] - pos[None], axis=2) + np.eye(n) * 1e9
        assert gaps.min() > 1e-6, n
        assert np.all((pos >= 0) & (pos <= 10.0))
        stacked = np.all(np.isclose(theorem, 5.0), axis=1)
        np.testing.assert_array_equal(pos[~stacked], theorem[~stacked])  # rings unchanged
        if stacked.sum() > 1:
            rho = np.linalg.norm(pos[stacked] - 5.0, axis=1)
            np.testing.assert_allclose(rho, min(radius, 2.5))
    g = SweepSpec(radius=(5.0,), k=(8,), n_sensors=(8,), layout="spread").games()[0]
    np.testing.assert_array_equal(sensor_layout(g)[0], spread_configuration(10.0, 5.0, 8))
    small = dataclasses.replace(g, n_sensors=total_coverage_count(10.0, 5.0) - 1, game_id="")
    assert sensor_layout(small)[0].shape == (3, 2)  # below the packing: the boundary ring


# --------------------------------------------------------------------------
# statistics


def test_paired_difference_and_its_interval():
    a = [True] * 10 + [False] * 20 + [True] * 2
    b = [True] * 10 + [True] * 12 + [False] * 8 + [False] * 2
    test, d, low, high = paired_difference(a, b)
    assert test == mcnemar_exact(a, b) and (test.b_only, test.a_only) == (12, 2)
    assert d == pytest.approx(10 / 32) and low < d < high
    theta = proportion(12, 14, method="clopper_pearson")
    assert low == pytest.approx((2 * theta.low - 1) * 14 / 32)
    assert high == pytest.approx((2 * theta.high - 1) * 14 / 32)
    test, d, low, high = paired_difference([True] * 5, [True] * 5)  # no discordant pair
    assert test.p_value == 1.0 and d == 0.0 and low == -high and 0 < high < 1
    assert paired_difference([], [])[1:] == (None, None, None)


def _rec(seed, n, terminated, *, motion="reflect", k=3, t_f=40.0, reuse=None, layout="theorem"):
    return {
        "game_id": f"g-k{k}-N{n}-s{seed}-{motion}-{reuse}-{layout}",
        "side": 10.0,
        "radius": 2.5,
        "k": k,
        "n_sensors": n,
        "n_targets": 1,
        "v_target_min": 0.1,
        "v_target_max": 0.2,
        "v_pursuer_max": 1.0,
        "target_motion": motion,
        "layout": layout,
        "target_prior": "full",
        "reuse": reuse,
        "seed": seed,
        "t_max_factor": 1.25,
        "target_interval": 5.0,
        "heading_spread": math.pi / 2,
        "n_min": 9,
        "n_min_exception": 8,
        "t_u_corrected": 100.0,
        "t_u_printed": 90.0,
        "t_u_realised": 100.0,
        "premise": motion == "reflect",
        "total_coverage": True,
        "t_max_used": 125.0,
        "terminated": terminated,
        "t_f": t_f if terminated else None,
        "end_time": t_f if terminated else 125.0,
        "escapes": 0,
        "targets": [],
    }


def test_censoring_effective_n_and_no_pooling_across_k(tmp_path):
    recs = [_rec(s, n, s % 3 != 0) for s in range(12) for n in (9, 10)]
    recs += [_rec(s, 6, False, k=8) for s in range(5)]
    rep = report(recs, tmp_path / "rep")
    assert rep.summary.ks == (3, 8) and rep.summary.censor_factors == (1.25,)
    assert rep.summary.alpha == ALPHA and rep.summary.draws == 12  # k = 8 reuses seeds 0-4
    with pytest.raises(InvalidArgumentError, match="per k"):
        rep.verdict("termination")
    v3, v8 = rep.verdict("termination", k=3), rep.verdict("termination", k=8)
    assert v3.holds.trials == 24 and v3.effective_n == 12  # 2 N per draw: 12, not 24
    assert v8.holds.trials == 0  # N = 6 < N_min: not pooled with k = 3
    assert "not ended by 1.25 T_u" in rep.verdict("t_f <= T_u", k=3).verdict
    cell = next(c for c in rep.cells if c.k == 3 and c.n_sensors == 9)
    assert cell.draws == 12 and cell.not_ended == 4 and cell.censor_factor == 1.25
    assert cell.ratio_max == pytest.approx(1.25) and cell.ratio_max_censored  # not 0.4
    assert censored_ratio(GameRecord.from_dict(recs[0])) == (1.25, True)
    assert draws(GameRecord.from_dict(r) for r in recs) == 12
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "c = 1.25" in md and ">= 1.25" in md and "effective n (draws)" in md
    assert "alpha = 0.05" in md and "did not" not in md


def test_step_verdict_at_alpha(tmp_path):
    """5 draws end at N = 9 that did not at N = 8: p = 2 * 0.5**5 = 0.0625 >= alpha."""
    recs = [_rec(s, 8, s >= 5) for s in range(10)] + [_rec(s, 9, True) for s in range(10)]
    step = report(recs, tmp_path / "a").steps[0]
    assert step.at_step.p_value == pytest.approx(0.0625)
    assert step.supported.startswith("not significant at alpha = 0.05")
    recs = [_rec(s, 8, s >= 8) for s in range(10)] + [_rec(s, 9, True) for s in range(10)]
    step = report(recs, tmp_path / "b").steps[0]  # 8 discordant: p = 0.0078
    assert step.supported == "eq. 4.1" and step.at_step.p_value < ALPHA


def test_arms_are_compared_paired(tmp_path):
    """reflect ends in draws 0-19, cross in 0-9 and 20-21 (10 discordant one way, 2 the other)."""
    recs = [_rec(s, 9, s < 20) for s in range(30)]
    recs += [_rec(s, 9, s < 10 or s in (20, 21), motion="cross") for s in range(30)]
    recs += [_rec(s, 9, s < 20, reuse=True) for s in range(30)]
    rep = report(recs, tmp_path / "rep")
    rows = {(r.arm, r.outcome): r for r in rep.arms}
    assert set(rows) == {
        (arm, out) for arm in ("target_motion", "reuse") for out in ("terminated", "t_f <= T_u")
    }
    m = rows[("target_motion", "terminated")]
    assert (m.a, m.b, m.pairs) == ("reflect", "cross", 30)  # the baseline is A
    a = [s < 20 for s in range(30)]
    b = [s < 10 or s in (20, 21) for s in range(30)]
    assert m.test == mcnemar_exact(a, b) and (m.test.a_only, m.test.b_only) == (10, 2)
    assert m.difference == pytest.approx(-8 / 30) and m.low < m.difference < m.high
    assert m.verdict.startswith("cross lower (p = ") and m.test.p_value < ALPHA
    r = rows[("reuse", "terminated")]
    assert (r.a, r.b) == ("False", "True") and r.verdict.startswith("no difference shown")
    back = SweepReport.from_dict(json.loads((tmp_path / "rep" / "report.json").read_text()))
    assert back.arms == rep.arms
    assert (
        "## Arms, paired on the same target draws" in (tmp_path / "rep" / "report.md").read_text()
    )


# --------------------------------------------------------------------------
# the worst-case search


def test_decision_vectors_round_trip_on_the_full_prior():
    g = SweepSpec(n_targets=(3,), seeds=(11,)).games()[0]
    targets = random_targets(g)
    again = targets_of(vector_of(targets, g), g)
    for a, b in zip(targets, again, strict=True):
        np.testing.assert_allclose(a.entry_point, b.entry_point, atol=1e-12)
        assert math.isclose(math.cos(a.heading - b.heading), 1.0)
        assert (a.speed, a.t0) == (b.speed, b.t0)
    assert score({"t_u_corrected": 10.0, "terminated": False, "t_max_used": 12.5}) == (1.25, True)


def test_worst_case_search_finds_at_least_the_samples_worst():
    spec = SweepSpec(
        n_sensors=(9,), dt=(0.5,), layout="theorem", seeds=tuple(range(6)), t_max_factor=1.25
    )
    sample = [play_game(g) for g in spec.games()]
    worst = max(score(r)[0] for r in sample)
    res = worst_case_search(spec.games()[0], sample=sample, maxiter=1, popsize=2, seeds=(0, 1, 2))
    assert res.seeds == (0, 1, 2) and len(res.per_seed) == 3
    assert res.sample_worst == pytest.approx(worst)
    assert res.ratio >= worst - 1e-12 and min(res.per_seed) >= worst - 1e-12
    assert res.best["ratio"] == pytest.approx(res.ratio)  # the replayed best
    assert res.evaluations == res.budget == max(5, 2 * 3) * 2 * 3
    d = res.to_dict()
    assert d["sample_worst"] == res.sample_worst and d["seeds"] == [0, 1, 2]
    other = dataclasses.replace(spec.games()[0], n_sensors=8, game_id="")
    with pytest.raises(InvalidArgumentError) as info:
        worst_case_search(other, sample=sample, maxiter=0)
    assert info.value.argument == "sample[0]"
    with pytest.raises(InvalidArgumentError) as info:
        worst_case_search(other, seeds=())
    assert info.value.argument == "seeds"


# --------------------------------------------------------------------------
# the specs


def test_arms_spec_has_every_arm_paired_on_300_seeds():
    spec = load_sweep_spec(ARMS)
    games = spec.games()
    cells: dict[tuple, set] = {}
    for g in games:
        key = (g.k, g.n_sensors, g.target_motion, g.detection_model, g.reuse, g.layout)
        cells.setdefault(key, set()).add(g.seed)
    assert min(len(s) for s in cells.values()) >= 300
    assert {g.target_prior for g in games} == {"full"}
    assert len({frozenset(s) for s in cells.values()}) == 1  # the same draws: paired
    base = ("reflect", "entry", False, "theorem")
    for k in (3, 8):
        for i, other in enumerate(("cross", "scan", True, "spread")):
            arm = [key for key in cells if key[0] == k and key[2 + i] == other]
            assert arm and all(
                key[2 : 2 + i] + key[3 + i :] == base[:i] + base[i + 1 :] for key in arm
            )
    assert TargetPrior.FULL == "full"


def test_arms_smoke_runs_and_reports(tmp_path):
    spec = load_sweep_spec(ARMS_SMOKE)
    assert spec.n_games == 20
    recs = run_sweep(spec, executor="serial", out=tmp_path / "r.jsonl", progress=False)
    assert all(r["error"] is None for r in recs)
    rep = report(tmp_path / "r.jsonl", tmp_path / "rep")
    arms = {(r.group.split(" M=")[0], r.arm) for r in rep.arms if r.outcome == "terminated"}
    assert arms == {
        (block, arm)
        for block in ("L=10 r=2.5 k=3", "L=10 r=5 k=8")
        for arm in ("target_motion", "detection_model", "reuse", "layout")
    }
    assert all(r.pairs == 2 for r in rep.arms)
    assert {v.k for v in rep.verdicts if v.claim == "termination"} == {3, 8}
