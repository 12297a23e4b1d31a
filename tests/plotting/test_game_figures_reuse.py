"""game_figures reuses one figure for its snapshots: each PNG is the image a
new figure of that snapshot alone gives (pixel for pixel)."""

from __future__ import annotations

import numpy as np
from conftest import ROOT
from PIL import Image

import mpsensor.plotting.game as game
from mpsensor.io import load_scenario
from mpsensor.sim import GameConfig, simulate


def _pixels(path):
    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


def test_each_snapshot_of_the_reused_figure_is_that_of_a_new_figure(
    scenario2_game, tmp_path, monkeypatch
):
    _, result = scenario2_game
    written = game.game_figures(result, tmp_path / "all", dpi=60)
    assert len(written) == len(game.GAME_FIGURES) == 6
    for entry, path in zip(game.GAME_FIGURES, written, strict=True):
        monkeypatch.setattr(game, "GAME_FIGURES", (entry,))
        (alone,) = game.game_figures(result, tmp_path / path.stem, dpi=60)
        assert alone.name == path.name
        np.testing.assert_array_equal(_pixels(path), _pixels(alone))


def test_the_final_title_says_how_the_game_ended(scenario2_game):
    """Terminated, cleared by an escape (problems/evade.toml: both evaders leave S)
    and the time limit each get their own words (the cleared game said "at t_max")."""
    sc2, done = scenario2_game
    assert game._ending(done, float(done.end_time)).startswith("all targets captured at 9.40 s")
    ev = load_scenario(ROOT / "problems" / "evade.toml")
    cleared = simulate(ev, GameConfig.from_scenario(ev))
    assert str(cleared.summary.end_reason) == "cleared"
    text = game._ending(cleared, float(cleared.times[-1]))
    escaped = cleared.summary.escapes
    assert escaped >= 1
    assert (
        text
        == f"NOT terminated: {escaped} escaped, no target left in S at {cleared.end_time:.2f} s"
    )
    short = simulate(sc2, GameConfig.from_scenario(sc2, t_max=3.0))
    assert game._ending(short, 3.0) == "game NOT terminated at t_max"
