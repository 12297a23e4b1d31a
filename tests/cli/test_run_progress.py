"""Progress while ``mpsensor run --animate`` writes the GIF (issue 24): a bar on a
terminal, plain lines in a batch log; :func:`mpsensor.plotting.animate_game`'s
``progress`` callback."""

from __future__ import annotations

import dataclasses
import sys

import pytest
from conftest import ROOT

import mpsensor.cli._progress as progress_module
from mpsensor.cli import main
from mpsensor.io import load_scenario
from mpsensor.plotting import animate_game
from mpsensor.sim import GameConfig, simulate

SCENARIO2 = ROOT / "problems" / "scenario2.toml"
#: A short game: 0.2 s at dt = 0.05 s, 5 stored states, so 5 frames (about 0.5 s each).
SHORT = ["--t-max", "0.2", "--no-figures", "--animate", "--dpi", "20"]


@pytest.fixture(scope="module")
def short_game():
    sc = load_scenario(SCENARIO2)
    return simulate(sc, dataclasses.replace(GameConfig.from_scenario(sc), t_max=0.5))


def test_animate_game_reports_every_frame(short_game, tmp_path):
    calls = []
    animate_game(
        short_game, tmp_path / "a.gif", dpi=20, max_frames=4, progress=lambda *c: calls.append(c)
    )
    n = len(calls)
    assert n >= 4
    assert calls == [(k, n) for k in range(1, n + 1)]
    # the callback changes nothing in the file
    animate_game(short_game, tmp_path / "b.gif", dpi=20, max_frames=4)
    assert (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()


def test_plain_lines_off_a_terminal(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(progress_module, "PLAIN_INTERVAL", 0.0)  # a line per frame
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    assert main(["run", str(SCENARIO2), "--out", str(tmp_path), *SHORT]) == 0
    err = capsys.readouterr().err.splitlines()
    lines = [x for x in err if x.startswith("mpsensor run: writing game.gif: ")]
    assert [x.split(": ")[2].split(" after")[0] for x in lines] == [
        *(f"{20 * k}% ({k}/5 frames)" for k in range(1, 6)),
        "100% (5/5 frames)",  # the last line, at the end
    ]
    assert (tmp_path / "game.gif").stat().st_size > 0


def test_a_bar_on_a_terminal(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert main(["run", str(SCENARIO2), "--out", str(tmp_path), *SHORT]) == 0
    err = capsys.readouterr().err
    assert "writing game.gif" in err
    assert "5/5" in err


def test_quiet_shows_no_progress(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert main(["run", str(SCENARIO2), "--out", str(tmp_path), *SHORT, "-q"]) == 0
    assert "writing game.gif" not in capsys.readouterr().err
