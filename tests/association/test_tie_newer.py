"""The tie rule between two one-time hypotheses (``AssociationSettings.newer_wins_ties``).

A detection at t = 10 s that the one-time track of t = 0 s and the one-time
track of t = 2 s could both have made (no noise, speeds 0.4-0.5 m/s): either
pairing is a two-point line that fits exactly, so every ranking criterion
before creation order is equal.  The default gives it to the older track,
``newer_wins_ties`` to the newer one.
"""

from __future__ import annotations

import math

import pytest

from mpsensor.association import AssociationSettings, Associator
from mpsensor.errors import InvalidArgumentError
from mpsensor.tracks import Detection

A = (0.0, (2.0, 5.0))
B = (2.0, (7.0, 5.0))
D = (10.0, (5.229, 8.134))


def _grouping(**kw) -> dict[int, list[float]]:
    kw.setdefault("likelihood_ties", False)  # the tie rules alone (the likelihood decides first)
    s = AssociationSettings(k=3, speed_min=0.4, speed_max=0.5, side=10.0, **kw)
    assoc = Associator(s)
    for k, (t, p) in enumerate((A, B, D)):
        assoc.update(Detection(t, p, k))
    return {tr.id: sorted(d.time for d in tr.detections) for tr in assoc.tracks}


def test_the_case_is_a_tie_within_the_speed_limits():
    # an independent check: both pairings need a speed in [0.4, 0.5] m/s, the
    # two one-time detections cannot be one target
    def speed(u, v):
        return math.dist(u[1], v[1]) / abs(u[0] - v[0])

    assert 0.4 <= speed(A, D) <= 0.5
    assert 0.4 <= speed(B, D) <= 0.5
    assert speed(A, B) > 0.5


def test_default_gives_the_detection_to_the_older_track():
    assert _grouping() == {1: [0.0, 10.0], 2: [2.0]}
    assert _grouping(newer_wins_ties=False) == _grouping()


def test_newer_wins_ties_gives_it_to_the_newer_track():
    assert _grouping(newer_wins_ties=True) == {1: [0.0], 2: [2.0, 10.0]}


def test_newer_wins_ties_must_be_a_bool():
    with pytest.raises(InvalidArgumentError, match="newer_wins_ties: must be True or False"):
        AssociationSettings(k=3, speed_min=0.4, speed_max=0.5, side=10.0, newer_wins_ties=1)


def test_the_benchmark_pairs_two_tie_rule_records():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from benchmarks import negative_evidence as ne

    def rec(newer, departures):
        grouping = dict(seeds=[10, 19], identical=10 - len(departures), departures=departures)
        return dict(provenance={}, newer_wins_ties=newer, grouping={**grouping, "refutable": []})

    row = ne.paired(rec(False, [11, 12, 13]), rec(True, [13, 15]))
    assert row["identical"] == [7, 8]
    assert (row["gained"], row["lost"]) == ([11, 12], [15])
    assert row["mcnemar_exact_p"] == 1.0  # 2 vs 1 discordant: 2 * P(Bin(3, 1/2) <= 1) = 1
    assert ne.pooled_p(5, 0) == 0.0625  # 2 * 0.5 ** 5
    with pytest.raises(ValueError, match="seeds"):
        ne.paired(rec(False, []), {**rec(True, []), "grouping": {"seeds": [0, 9]}})


def test_the_likelihood_decides_before_the_tie_rules():
    # both lines need 0.45 m/s; without disk entries and a silence model the
    # likelihood term (likelihood_ties) is the position density -log v - 2 log s:
    # the 8 s gap beats the 10 s one whatever the tie rule
    assert _grouping(likelihood_ties=True) == {1: [0.0], 2: [2.0, 10.0]}
    assert _grouping(likelihood_ties=True, newer_wins_ties=True) == {1: [0.0], 2: [2.0, 10.0]}
