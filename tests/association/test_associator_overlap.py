"""The associator's hypothesis/track overlaps counted by detection (issue 25: _select's cost)."""

from __future__ import annotations

import numpy as np

from mpsensor.association.overlap import holders, overlaps


def test_overlaps_equal_the_pairwise_intersections():
    rng = np.random.default_rng(400)
    for _ in range(50):
        keys = [
            frozenset(rng.choice(60, size=rng.integers(0, 8), replace=False).tolist())
            for _ in range(rng.integers(0, 12))
        ]
        members = [
            tuple(rng.integers(0, 60, size=rng.integers(0, 9)).tolist())
            for _ in range(rng.integers(0, 12))
        ]  # tuples may repeat a detection
        dense = np.array([[len(k & frozenset(m)) for m in members] for k in keys], dtype=float)
        got = overlaps(keys, members)
        assert got.shape == (len(keys), len(members))
        np.testing.assert_array_equal(got, dense.reshape(got.shape))


def test_holders_lists_each_group_once_per_detection():
    assert holders([(3, 3, 1), (1,), ()]) == {3: [0], 1: [0, 1]}
