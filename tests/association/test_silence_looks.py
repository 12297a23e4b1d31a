"""The silence test that counts the looks (issue 21, session 31): a
hypothesis' detections after the two that fix its line are looks that
detected it (``AssociationSettings.silence_hits``)."""

from __future__ import annotations

import dataclasses

import pytest
from scipy import stats

from mpsensor.association import AssociationSettings, Associator
from mpsensor.association.silence import silence_likelihood, silence_tail
from mpsensor.errors import InvalidArgumentError
from mpsensor.tracks import Detection

SETTINGS = AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0, p_detect=0.7)


@pytest.mark.parametrize("n", [0, 1, 2, 6, 7, 12])
@pytest.mark.parametrize("h", [1, 2, 5])
@pytest.mark.parametrize("p", [0.3, 0.7, 0.95])
def test_the_tail_is_the_binomial_survival_function(n, h, p):
    # independent: scipy's binomial, P(N >= n) = sf(n - 1)
    assert silence_tail(n, h, p) == pytest.approx(stats.binom.sf(n - 1, n + h, 1 - p), rel=1e-12)


def test_without_hits_or_with_p_one_it_is_the_likelihood_exactly():
    for n in range(8):
        for p in (0.3, 0.7, 1.0):
            assert silence_tail(n, 0, p) == silence_likelihood(n, p)
            assert silence_tail(n, -1, p) == silence_likelihood(n, p)
        assert silence_tail(n, 4, 1.0) == (0.0 if n else 1.0)
    # the two dev games of session 31 (seeds 1304, 1356): 6 and 7 silent entries, one hit
    assert silence_likelihood(6, 0.7) < 1e-3 < silence_tail(6, 1, 0.7)
    assert silence_likelihood(7, 0.7) < 1e-3 < silence_tail(7, 1, 0.7)
    assert silence_tail(6, 2, 0.7) > silence_tail(6, 1, 0.7)  # more hits, more likely


def test_the_setting_is_a_bool():
    assert SETTINGS.silence_hits is True
    with pytest.raises(InvalidArgumentError, match="silence_hits"):
        dataclasses.replace(SETTINGS, silence_hits=1)


def _tracks(settings, n_silent):
    def silent(line, t0, t1):
        return n_silent if t1 >= 6.0 else 0  # the sweeps' entries, all before t = 6 s

    assoc = Associator(settings, silence=silent)
    for t, x in ((2.0, 1.0), (4.0, 2.0), (6.0, 3.0)):
        assoc.update(Detection(t, (x, 5.0), 0))
    return sorted(len(tr.detections) for tr in assoc.tracks)


def test_a_true_three_detection_line_survives_six_silent_looks():
    off = dataclasses.replace(SETTINGS, silence_hits=False)
    assert _tracks(SETTINGS, 6)[-1] == 3  # 6 misses of 7 looks: P = 0.0038 >= 1e-3
    assert _tracks(off, 6)[-1] < 3  # (0.3)^6 = 7.3e-4 < 1e-3: dropped
    assert _tracks(SETTINGS, 9)[-1] < 3  # 9 of 10: P = 1.4e-4, dropped both ways
    assert _tracks(dataclasses.replace(SETTINGS, p_detect=1.0), 1)[-1] < 3  # p = 1: refuted
