"""Where detection decisions draw their random numbers (``[game] detection_draws``)."""

from __future__ import annotations

import tomllib
from collections import defaultdict
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import stats

from mpsensor import simulate
from mpsensor.errors import ScenarioError
from mpsensor.io import load_scenario, parse_scenario
from mpsensor.scenario import GAME_KEYS, DetectionDraws, GameConfig
from mpsensor.sim import events


def _draws(fake, pairs):
    return [events.EventSources.detection_draw(fake, i, j) for i, j in pairs]


def _fake(seed: int, pair: bool = True):
    return SimpleNamespace(
        pair_draws=pair,
        _pair_rngs={},
        cfg=SimpleNamespace(seed=seed),
        g=SimpleNamespace(rng=np.random.default_rng(seed)),
    )


def test_default_game_and_a_game_key():
    assert GameConfig().detection_draws is DetectionDraws.GAME
    assert GameConfig(detection_draws="pair").detection_draws is DetectionDraws.PAIR
    assert "detection_draws" in GAME_KEYS
    with pytest.raises(ScenarioError, match=r"detection_draws: must be one of .*got 'x'"):
        GameConfig(detection_draws="x")
    text = (
        "schema_version = 1\nk = 3\n[workspace]\nside = 10.0\n"
        "[[sensors]]\nposition = [5.0, 5.0]\nradius = 2.0\nv_max = 1.0\nomega_max = 2.0\n"
        "[[targets]]\nentry_point = [0.0, 5.0]\nheading = 0.0\nspeed = 0.1\n"
        '[game]\ndetection_draws = "pair"\n'
    )
    assert parse_scenario(tomllib.loads(text)).game.detection_draws is DetectionDraws.PAIR


def test_a_pairs_draws_do_not_depend_on_the_other_pairs():
    # the n-th draw of (1, 0) is the same whether other pairs drew before it or not
    alone = _draws(_fake(7), [(1, 0)] * 5)
    mixed = _draws(_fake(7), [(0, 0), (1, 0), (2, 1), (1, 0), (1, 0), (0, 1), (1, 0), (1, 0)])
    assert [mixed[k] for k in (1, 3, 4, 6, 7)] == alone
    # the game's one stream: the same calls give another sequence for (1, 0)
    shared = _draws(_fake(7, pair=False), [(0, 0), (1, 0), (2, 1), (1, 0), (1, 0)])
    assert [shared[k] for k in (1, 3, 4)] != alone[:3]
    # another seed, other draws
    assert _draws(_fake(8), [(1, 0)] * 5) != alone


def test_pair_draws_are_uniform_and_independent_across_pairs():
    # Kolmogorov-Smirnov against U(0, 1) per pair, and no correlation between pairs
    n = 4000
    fake = _fake(3)
    cols = np.array([_draws(fake, [(i, j) for i in range(3) for j in range(2)]) for _ in range(n)])
    for c in cols.T:
        assert stats.kstest(c, "uniform").pvalue > 1e-3
    corr = np.corrcoef(cols.T)[np.triu_indices(6, 1)]
    assert np.max(np.abs(corr)) < 4.5 / np.sqrt(n)  # |r| of independent columns ~ 1/sqrt(n)


def _scenario2_draws(monkeypatch, seed: int, draws: str, **kw):
    """Scenario 2 at p_detect 0.7 (to 8 s): the result and each pair's draws in order."""
    seen: dict[tuple[int, int], list[float]] = defaultdict(list)
    orig = events.EventSources.detection_draw

    def record(self, i, j):
        u = orig(self, i, j)
        seen[(i, j)].append(u)
        return u

    monkeypatch.setattr(events.EventSources, "detection_draw", record)
    sc = load_scenario("problems/scenario2.toml")
    cfg = GameConfig.from_scenario(
        sc, p_detect=0.7, seed=seed, detection_model="entry", t_max=8.0, detection_draws=draws, **kw
    )
    res = simulate(sc, cfg)
    monkeypatch.setattr(events.EventSources, "detection_draw", orig)
    return res, dict(seen)


def test_two_policies_see_the_same_draws_pair_by_pair(monkeypatch):
    # seed 2877: with the re-detection rule a sweep makes entries the static game has not
    _, off = _scenario2_draws(monkeypatch, 2877, "pair")
    _, on = _scenario2_draws(monkeypatch, 2877, "pair", redetect=True, search=True)
    assert set(on) != set(off) or any(len(on[p]) != len(off[p]) for p in off)
    for p in set(on) & set(off):
        n = min(len(on[p]), len(off[p]))
        assert on[p][:n] == off[p][:n]
    # the game's one stream re-deals: some pair's common prefix differs
    _, g_off = _scenario2_draws(monkeypatch, 2877, "game")
    _, g_on = _scenario2_draws(monkeypatch, 2877, "game", redetect=True, search=True)
    common = set(g_on) & set(g_off)
    assert any(
        g_on[p][: min(len(g_on[p]), len(g_off[p]))] != g_off[p][: min(len(g_on[p]), len(g_off[p]))]
        for p in common
    )


def test_no_effect_at_p_detect_1():
    sc = load_scenario("problems/scenario2.toml")
    base = GameConfig.from_scenario(sc, t_max=8.0)
    with pytest.warns(UserWarning, match="detection_draws has no effect"):
        paired = simulate(sc, GameConfig.from_scenario(sc, t_max=8.0, detection_draws="pair"))
    assert paired.events == simulate(sc, base).events
