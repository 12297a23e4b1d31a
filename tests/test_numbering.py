"""One sentence on numbering (issue 24), written everywhere it is explained, and true.

The sentence: sensors and targets are numbered from 1 wherever a person reads them
(printed tables, messages, flags, agent names, the files a game writes) and indexed
from 0 wherever code reads them (the Python API and the sweep records).  The test
checks that the pages say exactly that and that the outputs behave so.
"""

from __future__ import annotations

import csv
import gzip
import json
import re

import pytest
from conftest import ROOT

SENTENCE = (
    "Sensors and targets are numbered from 1 wherever a person reads them (printed "
    "tables, messages, command-line flags, agent names and the files a game writes: "
    "events.csv, summary.json, the figures) and indexed from 0 wherever code reads them "
    "(the Python API and the sweep records, JSON Lines)."
)
PAGES = (
    "README.md",
    "problems/README.md",
    "docs/cli.rst",
    "docs/guide/conventions.rst",
    "docs/guide/game.rst",
    "mpsensor/cli/__init__.py",
)


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text.replace("`", ""))


@pytest.mark.parametrize("page", PAGES)
def test_the_page_says_the_one_sentence(page):
    text = _flat((ROOT / page).read_text())
    assert _flat(SENTENCE).lower() in text.lower()
    # the contradictions the issue found ("the files it writes are 0-based")
    assert "files it writes are 0-based" not in text
    assert "events.csv, JSON records) carry 0-based" not in text


def test_the_files_a_game_writes_are_1_based_and_the_api_0_based(tmp_path):
    from mpsensor.cli import main

    assert main(["run", "--example", "scenario2", "--no-figures", "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader((tmp_path / "events.csv").open()))
    sensors = {int(r["sensor"]) for r in rows if r["sensor"]}
    targets = {int(r["target"]) for r in rows if r["target"]}
    assert min(sensors) == 1 and targets == {1, 2}  # Scenario 2: 5 sensors, 2 targets
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert {e["target"] for e in summary["events"] if e["target"]} == {1, 2}

    from mpsensor import examples
    from mpsensor.io import load_scenario
    from mpsensor.sim import simulate

    result = simulate(load_scenario(examples.path("scenario2")))
    assert {e.target for e in result.events if e.target is not None} == {0, 1}


def test_the_sweep_records_are_0_based():
    path = ROOT / "tests" / "data" / "replay_records.jsonl.gz"
    with gzip.open(path, "rt") as fh:
        record = json.loads(fh.readline())
    n = len(record["targets"])
    assert sorted(t["target"] for t in record["targets"]) == list(range(n))
