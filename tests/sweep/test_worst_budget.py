"""The work budget of the worst-case search (issue 25): games x the game's own estimate."""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import pytest

from mpsensor import budget
from mpsensor.errors import InvalidArgumentError
from mpsensor.sweep import SweepSpec, load_sweep_spec, worst_case_search
from mpsensor.sweep import worst as worst_mod
from mpsensor.sweep.run import _bounds

ROOT = Path(__file__).resolve().parents[2]
SPECS = sorted((ROOT / "problems" / "sweeps").glob("*.toml"))
#: the search's defaults (worst_case_search)
MAXITER, POPSIZE, SEEDS = 14, 8, 3


def _one_game(**kw):
    spec = SweepSpec(n_sensors=(9,), dt=(0.5,), layout="theorem", seeds=(0,), t_max_factor=1.25)
    return dataclasses.replace(spec.games()[0], **kw) if kw else spec.games()[0]


def _independent_game_work(p) -> float:
    """The game estimate written out: steps x step_work + events x their weight."""
    t_max = float(p.t_max_factor) * _bounds(p)["t_u_corrected"]
    steps = math.ceil(t_max / float(p.dt) - 1e-9)
    radii = [float(p.radius)] * p.n_sensors
    rims = sum([float(p.v_target_max)] * p.n_targets) * t_max * 4 * sum(radii) / p.side**2
    return steps * budget.step_work(len(radii), p.n_targets) + budget.DISK_CROSSING_WORK * rims


def test_the_estimate_is_games_times_the_game_estimate():
    p = _one_game()
    assert worst_mod._game_work(p) == pytest.approx(_independent_game_work(p), rel=1e-9)


def test_a_search_above_the_budget_is_one_line_naming_maxiter(monkeypatch):
    p = _one_game()
    played = []
    monkeypatch.setattr(worst_mod, "_evolve", lambda *a, **k: played.append(1))
    with pytest.raises(InvalidArgumentError) as info:
        worst_case_search(p, maxiter=10_000, popsize=1_000, seeds=(0,))
    assert not played  # refused before any game
    text = str(info.value)
    assert info.value.argument == "maxiter" and "\n" not in text
    for word in ("units of search work", "popsize", budget.ENV_VAR, "got 10000"):
        assert word in text
    games = 1_000 * 3 * 10_001 + 1  # popsize x D (3: a speed range) x generations, + replay
    assert f"{games:,} games" in text


def test_the_budget_factor_raises_the_search_limit(monkeypatch):
    p = _one_game()
    work = worst_mod._game_work(p)
    games = budget.MAX_SEARCH_WORK / work  # just above the limit at factor 1
    popsize = 100
    maxiter = math.ceil(games / (popsize * 3)) + 1
    with pytest.raises(InvalidArgumentError):
        budget.check_search(popsize * 3 * (maxiter + 1) + 1, work, maxiter)
    monkeypatch.setenv(budget.ENV_VAR, "10")
    budget.check_search(popsize * 3 * (maxiter + 1) + 1, work, maxiter)


def test_a_game_above_the_game_budget_refuses_the_search():
    p = _one_game(dt=1e-3)  # 132,506 steps: 1.5e8 units
    with pytest.raises(InvalidArgumentError) as info:
        worst_case_search(p, maxiter=0, popsize=2, seeds=(0,))
    assert info.value.argument == "game.dt"


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.stem)
def test_default_searches_of_every_sweep_spec_stay_allowed(path):
    """Every cell of problems/sweeps/*.toml, searched with the defaults, is allowed:
    the largest (default.toml, 3 targets with a speed range: 3,241 games) by 1.5x."""
    seen, worst = set(), 0.0
    for g in load_sweep_spec(path).games():
        key = repr({k: v for k, v in g.to_dict().items() if k not in ("seed", "game_id")})
        if key in seen:
            continue
        seen.add(key)
        games = max(5, POPSIZE * worst_mod._width(g) * g.n_targets) * (MAXITER + 1) * SEEDS + 1
        worst = max(worst, games * worst_mod._game_work(g))
    assert worst * 1.5 <= budget.MAX_SEARCH_WORK, worst


def test_the_arms_benchmarks_searches_stay_allowed_by_5x():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    arms = pytest.importorskip("arms")
    games = load_sweep_spec(ROOT / "problems" / "sweeps" / "arms.toml").games()
    for label, keys in arms.WORST_CELLS:
        want = {**arms.BASELINE, **keys}
        p = next(g for g in games if all(getattr(g, k) == v for k, v in want.items()))
        n = max(5, POPSIZE * worst_mod._width(p) * p.n_targets) * (MAXITER + 1) * SEEDS + 1
        assert n * worst_mod._game_work(p) * 5 <= budget.MAX_SEARCH_WORK, label
