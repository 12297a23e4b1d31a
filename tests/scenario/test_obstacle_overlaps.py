"""A file of many copies of one obstacle (issue 25's fuzzing: 1,500 copies imply a
million overlapping pairs, and loading it took 16 s to list them all): the first
MAX_OVERLAP_PROBLEMS pairs are listed, then one line counts the rest."""

from __future__ import annotations

import tomllib

import pytest

from mpsensor.errors import ScenarioError
from mpsensor.io import parse_scenario
from mpsensor.scenario.checks import MAX_OVERLAP_PROBLEMS

SQUARE = "[[workspace.obstacles]]\nvertices = [[6.0, 6.0], [7.0, 6.0], [7.0, 7.0], [6.0, 7.0]]\n"


def _doc(n_obstacles: int) -> str:
    return (
        'schema_version = 1\nname = "copies"\nk = 1\n[workspace]\nside = 10.0\n'
        + SQUARE * n_obstacles
        + "[[sensors]]\nposition = [1.0, 1.0]\nradius = 1.0\n"
    )


def test_many_overlapping_copies_list_the_first_pairs_and_count_the_rest():
    n = 300  # 44,850 pairs
    with pytest.raises(ScenarioError) as err:
        parse_scenario(tomllib.loads(_doc(n)))
    overlaps = [p for p in err.value.problems if "overlap" in p.rule]
    assert len(overlaps) == MAX_OVERLAP_PROBLEMS + 1
    assert overlaps[0].path == "workspace.obstacles[1].vertices"
    last = overlaps[-1]
    assert last.path == "workspace.obstacles"
    rest = n * (n - 1) // 2 - MAX_OVERLAP_PROBLEMS
    assert last.value == f"{rest} more pairs that meet (touching ones included)"


def test_a_few_overlaps_are_each_listed():
    with pytest.raises(ScenarioError) as err:
        parse_scenario(tomllib.loads(_doc(3)))
    overlaps = [p for p in err.value.problems if "overlap" in p.rule]
    assert [p.path for p in overlaps] == [
        "workspace.obstacles[1].vertices",
        "workspace.obstacles[2].vertices",
        "workspace.obstacles[2].vertices",
    ]
