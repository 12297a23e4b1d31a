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


def test_each_snapshot_of_the_reused_figure_is_that_of_a_new_figure(tmp_path, monkeypatch):
    scenario = load_scenario(ROOT / "problems" / "scenario2.toml")
    result = simulate(scenario, GameConfig.from_scenario(scenario))
    written = game.game_figures(result, tmp_path / "all", dpi=60)
    assert len(written) == len(game.GAME_FIGURES) == 6
    for entry, path in zip(game.GAME_FIGURES, written, strict=True):
        monkeypatch.setattr(game, "GAME_FIGURES", (entry,))
        (alone,) = game.game_figures(result, tmp_path / path.stem, dpi=60)
        assert alone.name == path.name
        np.testing.assert_array_equal(_pixels(path), _pixels(alone))
