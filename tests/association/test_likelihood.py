"""The likelihood of two-time hypotheses that compete for a detection
(:mod:`mpsensor.association.likelihood`, ``AssociationSettings.likelihood_ties``).

The line's term is checked against a Monte Carlo simulation of the paper's
target model written here (straight lines from a seen point, the speed and
heading uniform, first entry into a static disk), not against the module's
own formula; the survival grid against a silence model whose answer is
known in closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpsensor.association import AssociationSettings, Associator
from mpsensor.association.likelihood import HEADINGS, SPEEDS, Survival, line_term
from mpsensor.errors import InvalidArgumentError
from mpsensor.tracks import Detection, DiskEntry

C, R = np.array([5.0, 5.0]), 1.0  # a static disk
V_LO, V_HI = 0.3, 0.8  # the prior's speeds, m/s


def _entry(z, velocity=(0.0, 0.0)):
    return Detection(8.0, tuple(z), 0, entry=DiskEntry(tuple(C), velocity, R))


def test_a_head_on_entry_has_unit_flux():
    # from (0, 5) at t = 0 to the rim's leftmost point (4, 5) at t = 8: v = (0.5, 0),
    # normal (-1, 0): |v . n| / |v| = 1, so the term is -2 log 8
    z1 = C + (-R, 0.0)
    assert line_term(np.array([0.0, 5.0]), 0.0, z1, 8.0, [_entry(z1)]) == pytest.approx(
        -2.0 * math.log(8.0), abs=1e-12
    )


def test_the_flux_is_relative_to_a_moving_sensor():
    # the disk moves left at 0.25 m/s: relative speed 0.75 head on, over |v| = 0.5
    z1 = C + (-R, 0.0)
    got = line_term(np.array([0.0, 5.0]), 0.0, z1, 8.0, [_entry(z1, (-0.25, 0.0))])
    assert got == pytest.approx(math.log(0.75 / 0.5) - 2.0 * math.log(8.0), abs=1e-12)


def test_without_a_disk_entry_the_position_density():
    got = line_term(
        np.array([0.0, 5.0]), 0.0, np.array([4.0, 5.0]), 8.0, [Detection(8.0, (4.0, 5.0), 0)]
    )
    assert got == pytest.approx(-math.log(0.5) - 2.0 * math.log(8.0), abs=1e-12)


def _first_entries(z0, t0, n, rng):
    """Monte Carlo: lines from ``z0`` at ``t0``, speed U[V_LO, V_HI], heading
    U(-pi/2, pi/2) about +x; their first entry into the disk (time, rim angle)."""
    v = rng.uniform(V_LO, V_HI, n)
    th = rng.uniform(-math.pi / 2, math.pi / 2, n)
    u = np.stack([np.cos(th), np.sin(th)], axis=1)
    d = z0 - C  # |d + s u|^2 = R^2 along the path length s
    b = u @ d
    disc = b * b - (d @ d - R * R)
    hit = disc > 0
    s = -b - np.sqrt(np.where(hit, disc, 0.0))
    hit &= s > 0
    p = z0 + s[:, None] * u
    return t0 + s[hit] / v[hit], np.arctan2(p[hit, 1] - C[1], p[hit, 0] - C[0])


def test_the_line_term_is_the_ratio_of_entry_densities():
    """Two one-time tracks, A at (0, 5) at t = 0 and B at (0, 7) at t = 2, and a
    disk entry at the rim's leftmost point at t = 8: the Monte Carlo density of
    first entries near (8 s, angle pi) from each, in a window 0.3 s by 0.1 rad,
    has the ratio exp(term A - term B) = 0.63 (both lines within the speed
    prior; the shorter gap of B outweighs its oblique entry)."""
    rng = np.random.default_rng(5)
    z1, t1 = C + (-R, 0.0), 8.0
    counts = {}
    for name, z0, t0 in (("A", np.array([0.0, 5.0]), 0.0), ("B", np.array([0.0, 7.0]), 2.0)):
        n = 0
        for _ in range(8):
            t, phi = _first_entries(z0, t0, 1_000_000, rng)
            dphi = np.angle(np.exp(1j * (phi - math.pi)))
            n += int(np.sum((np.abs(t - t1) < 0.15) & (np.abs(dphi) < 0.05)))
        counts[name] = n
    assert min(counts.values()) > 500  # ~2,400 and ~3,800: the ratio's relative standard error ~3 %
    mc = counts["A"] / counts["B"]
    a = line_term(np.array([0.0, 5.0]), 0.0, z1, t1, [_entry(z1)])
    b = line_term(np.array([0.0, 7.0]), 2.0, z1, t1, [_entry(z1)])
    assert math.exp(a - b) == pytest.approx(mc, rel=0.15)
    assert math.exp(a - b) != pytest.approx(1.0, rel=0.3)  # a real difference


class _UpIsSilent:
    """A silence model: a line heading up (v_y > 0) has one silent entry once
    ``t1 - t0 > 1``; counts its calls."""

    def __init__(self):
        self.calls = 0

    def __call__(self, line, t0, t1):
        self.calls += 1
        return int(line.v[1] > 0 and t1 - t0 > 1.0)


@pytest.mark.parametrize(("p", "want"), [(1.0, 0.5), (0.5, 0.75)])
def test_survival_is_the_prior_share_of_unseen_lines(p, want):
    # on the side x = 0 the headings fill (-pi/2, pi/2) about +x: half head up
    model = _UpIsSilent()
    s = Survival(model, V_LO, V_HI, 10.0, p, 1e-9)
    assert s((0,), np.array([0.0, 5.0]), 0.0, 0.5) == 1.0
    assert s((0,), np.array([0.0, 5.0]), 0.0, 5.0) == pytest.approx(want, abs=1e-12)
    assert model.calls == 2 * SPEEDS * HEADINGS


def test_survival_counts_only_the_live_lines_again():
    model = _UpIsSilent()
    s = Survival(model, V_LO, V_HI, 10.0, 1.0, 1e-9)
    s((0,), np.array([0.0, 5.0]), 0.0, 5.0)
    assert model.calls == SPEEDS * HEADINGS
    s((0,), np.array([0.0, 5.0]), 0.0, 5.0)  # the same time: cached
    assert model.calls == SPEEDS * HEADINGS
    assert s((0,), np.array([0.0, 5.0]), 0.0, 9.0) == 0.5
    assert model.calls == SPEEDS * HEADINGS * 3 // 2  # the half still unseen
    assert s.calls == model.calls


def test_inside_s_every_heading():
    s = Survival(_UpIsSilent(), V_LO, V_HI, 10.0, 1.0, 1e-9)
    # half of the whole circle heads up, too (midpoint headings: none exactly level)
    assert s((0,), np.array([5.0, 5.0]), 0.0, 5.0) == 0.5


def test_likelihood_ties_is_on_by_default():
    s = AssociationSettings(k=3, speed_min=0.4, speed_max=0.5, side=10.0)
    assert s.likelihood_ties is True


def test_likelihood_ties_must_be_a_bool():
    with pytest.raises(InvalidArgumentError, match="likelihood_ties: must be True or False"):
        AssociationSettings(k=3, speed_min=0.4, speed_max=0.5, side=10.0, likelihood_ties="yes")


def _partition(b, **kw):
    """One-time tracks A at (0, 5) at t = 0 and ``b`` at t = 2 (no target can be
    both), then an entry at the disk's leftmost point at t = 8 that either
    could have made."""
    kw.setdefault("likelihood_ties", True)
    s = AssociationSettings(k=3, speed_min=V_LO, speed_max=V_HI, side=10.0, **kw)
    a = Associator(s)
    z1 = tuple(C + (-R, 0.0))
    for k, (t, p, e) in enumerate(
        ((0.0, (0.0, 5.0), None), (2.0, b, None), (8.0, z1, DiskEntry(tuple(C), (0, 0), R)))
    ):
        a.update(Detection(t, p, k, entry=e))
    return sorted(sorted(d.time for d in tr.detections) for tr in a.tracks)


def test_the_likelihood_overrules_the_older_wins_tie():
    # B at (0, 7): term -3.70 against A's -4.16 (the Monte Carlo case above)
    assert _partition((0.0, 7.0)) == [[0.0], [2.0, 8.0]]
    assert _partition((0.0, 7.0), likelihood_ties=False) == [[0.0, 8.0], [2.0]]


def test_the_likelihood_overrules_the_newer_wins_tie():
    # B at (3, 9) reaches the rim almost tangentially: flux 1 / sqrt(17), term
    # log(0.243) - 2 log 6 = -5.00 against A's head-on -4.16
    b = (3.0, 9.0)
    assert _partition(b) == [[0.0, 8.0], [2.0]]
    assert _partition(b, newer_wins_ties=True) == [[0.0, 8.0], [2.0]]
    assert _partition(b, newer_wins_ties=True, likelihood_ties=False) == [[0.0], [2.0, 8.0]]


def test_not_with_manoeuvres():
    # the likelihood is the straight-track model's: with legs the tie rules decide
    b = (0.0, 7.0)
    assert _partition(b, manoeuvres=True) == _partition(b, likelihood_ties=False)
    assert _partition(b, manoeuvres=True) != _partition(b)
