"""Tests of mpsensor.stats against hand-computed closed forms.

References: Wilson's score interval written out (Wilson 1927; Agresti & Coull
1998, eq. 2), the Clopper-Pearson ends at x = 0 and x = n in closed form and
elsewhere as the roots of their defining binomial tail equations (solved here
with brentq on scipy.stats.binom.cdf, not with Beta quantiles), the exact
McNemar p-value as a binomial sum written out, and the order-statistic
interval of a median for n = 10 (Conover 1999, sec. 3.2: x_(2), x_(9),
coverage 1002/1024).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize
from scipy.stats import beta, binom, norm, t

from mpsensor.errors import InvalidArgumentError
from mpsensor.stats import (
    IntervalMethod,
    clustered_proportion,
    mcnemar_exact,
    proportion,
    quantile_interval,
)

Z = norm.ppf(0.975)


def _wilson(x: int, n: int, z: float = Z) -> tuple[float, float]:
    p = x / n
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)


@pytest.mark.parametrize(
    ("x", "n"), [(0, 300), (300, 300), (7, 10), (150, 300), (1, 3), (299, 300)]
)
def test_wilson_matches_the_closed_form(x, n):
    p = proportion(x, n)
    lo, hi = _wilson(x, n)
    assert p.method is IntervalMethod.WILSON and p.confidence == 0.95
    assert p.rate == pytest.approx(x / n)
    assert p.low == pytest.approx(max(lo, 0.0), abs=1e-12)
    assert p.high == pytest.approx(min(hi, 1.0), abs=1e-12)
    assert p.low <= p.rate <= p.high


def test_wilson_ends_at_zero_and_all():
    n = 300
    assert proportion(0, n).high == pytest.approx(Z * Z / (n + Z * Z), rel=1e-12)
    assert proportion(n, n).low == pytest.approx(n / (n + Z * Z), rel=1e-12)
    # issue 14's "[0.83, 0.99]" with 30 games per cell is Wilson's 29/30;
    # 300 games per cell make the same rate's interval less than a third as wide
    p30, p300 = proportion(29, 30), proportion(290, 300)
    assert (round(p30.low, 2), round(p30.high, 2)) == (0.83, 0.99)
    assert p300.high - p300.low < (p30.high - p30.low) / 3


def test_clopper_pearson_closed_forms_and_tail_equations():
    n, a = 300, 0.05
    assert proportion(0, n, method="clopper_pearson").high == pytest.approx(
        1 - (a / 2) ** (1 / n), rel=1e-10
    )
    assert proportion(n, n, method="clopper_pearson").low == pytest.approx(
        (a / 2) ** (1 / n), rel=1e-10
    )
    for x, n in ((7, 10), (42, 300), (1, 5)):
        p = proportion(x, n, method="clopper_pearson")
        # the ends solve P(X >= x | low) = a/2 and P(X <= x | high) = a/2
        low = optimize.brentq(lambda q, x=x, n=n: 1 - binom.cdf(x - 1, n, q) - a / 2, 1e-12, x / n)
        high = optimize.brentq(lambda q, x=x, n=n: binom.cdf(x, n, q) - a / 2, x / n, 1 - 1e-12)
        assert p.low == pytest.approx(low, abs=1e-9) and p.high == pytest.approx(high, abs=1e-9)
        # Clopper-Pearson is the wider (conservative) of the two
        w = proportion(x, n)
        assert p.low <= w.low and p.high >= w.high


def test_proportion_other_levels_and_empty():
    p90 = proportion(7, 10, confidence=0.9)
    lo, hi = _wilson(7, 10, norm.ppf(0.95))
    assert p90.low == pytest.approx(lo) and p90.high == pytest.approx(hi)
    empty = proportion(0, 0)
    assert empty.rate is None and empty.low is None and empty.text() == "- (0/0)"
    assert proportion(3, 4).text() == "0.75 [0.301, 0.954] (3/4)"
    assert proportion(3, 4).to_dict()["method"] == "wilson"


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"successes": 5, "trials": 4}, "successes"),
        ({"successes": -1, "trials": 4}, "successes"),
        ({"successes": 1, "trials": -4}, "trials"),
        ({"successes": 1.5, "trials": 4}, "successes"),
        ({"successes": 1, "trials": 4, "confidence": 1.0}, "confidence"),
        ({"successes": 1, "trials": 4, "confidence": math.nan}, "confidence"),
        ({"successes": 1, "trials": 4, "method": "wald"}, "method"),
    ],
)
def test_proportion_rejects_bad_arguments(kwargs, argument):
    with pytest.raises(InvalidArgumentError) as info:
        proportion(**kwargs)
    assert info.value.argument == argument


def test_mcnemar_exact_hand_values():
    # all 5 discordant pairs one way: 2 * 0.5**5
    r = mcnemar_exact([False] * 5 + [True] * 3, [True] * 5 + [True] * 3)
    assert (r.pairs, r.b_only, r.a_only, r.both, r.neither) == (8, 5, 0, 3, 0)
    assert r.p_value == pytest.approx(2 * 0.5**5)
    # 2 one way, 8 the other: 2 * (1 + 10 + 45) / 1024
    a = [True] * 2 + [False] * 8
    b = [False] * 2 + [True] * 8
    assert mcnemar_exact(a, b).p_value == pytest.approx(2 * 56 / 1024)
    assert mcnemar_exact(b, a).p_value == mcnemar_exact(a, b).p_value  # symmetric
    assert mcnemar_exact([True, False], [True, False]).p_value == 1.0  # no discordant pair
    assert mcnemar_exact([True, False], [False, True]).p_value == 1.0  # b = c
    assert mcnemar_exact(np.array([True]), np.array([False])).a_only == 1
    assert mcnemar_exact([], []).pairs == 0
    with pytest.raises(InvalidArgumentError, match="length"):
        mcnemar_exact([True], [True, False])
    with pytest.raises(InvalidArgumentError) as info:
        mcnemar_exact([1], [True])
    assert info.value.argument == "a"


def test_quantile_interval_order_statistics():
    ci = quantile_interval(np.arange(10, 0, -1))  # unsorted input
    assert (ci.low, ci.high) == (2.0, 9.0)
    assert ci.coverage == pytest.approx(1002 / 1024)
    assert ci.estimate == 5.0  # the 5th order statistic (no interpolation)
    # a game that never ended counts as +inf: the median of 3 inf in 5 is inf
    ci = quantile_interval([1.0, 2.0, math.inf, math.inf, math.inf])
    assert ci.estimate == math.inf and ci.high == math.inf
    # too few values for a 95 % interval: unbounded ends, full coverage
    assert quantile_interval([3.0]).low == -math.inf
    # coverage >= the confidence for every n
    for n in (6, 17, 40, 300):
        assert quantile_interval(np.arange(n), 0.5).coverage >= 0.95
    assert quantile_interval([]).estimate is None
    with pytest.raises(InvalidArgumentError):
        quantile_interval([1.0, math.nan])
    with pytest.raises(InvalidArgumentError):
        quantile_interval([1.0], q=1.0)


# --- clustered_proportion: Korn & Graubard's design effect, worked by hand ---

#: (z / t_{0.025, 9})^2 of 10 clusters: the degrees-of-freedom factor.
DF10 = (Z / t.ppf(0.975, 9)) ** 2


def _wilson_at(p, n):
    """Wilson's ends at a real n (the closed form of the module docstring)."""
    c = (p + Z * Z / (2 * n)) / (1 + Z * Z / n)
    h = Z * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n)) / (1 + Z * Z / n)
    return c - h, c + h


def test_clustered_19_of_20_in_10_clusters_by_hand():
    # 9 clusters 2/2 and one 1/2: p = 0.95; sum (y - p m)^2 = 9 * 0.1^2 + 0.9^2 = 0.9;
    # v = 10/9 * 0.9 / 400 = 0.0025; n_eff = p(1-p)/v = 0.0475 / 0.0025 = 19 (< n = 20)
    r = clustered_proportion([1] + [2] * 9, [2] * 10)
    assert (r.successes, r.trials, r.clusters, r.rate) == (19, 20, 10, 0.95)
    assert r.effective_trials == pytest.approx(19 * DF10, rel=1e-12)
    lo, hi = _wilson_at(0.95, 19 * DF10)
    assert (r.low, r.high) == (pytest.approx(lo, rel=1e-12), pytest.approx(hi, rel=1e-12))
    plain = proportion(19, 20)
    assert r.low < plain.low and r.high > plain.high  # wider than on the 20 games


def test_clustered_without_failures_counts_each_cluster_once():
    # p = 1: no estimate of the correlation: n_eff = C; Wilson's low end n / (n + z^2)
    r = clustered_proportion([11] * 10, [11] * 10)
    assert r.effective_trials == pytest.approx(10 * DF10)
    assert r.low == pytest.approx(10 * DF10 / (10 * DF10 + Z * Z)) and r.high == 1.0
    r = clustered_proportion([0] * 10, [3] * 10, method="clopper_pearson")
    assert r.low == 0.0 and r.high == pytest.approx(1 - 0.025 ** (1 / (10 * DF10)))


def test_clustered_capped_at_the_trials():
    # every cluster at the same rate: v = 0, so n_eff = n (capped), not infinite
    r = clustered_proportion([1] * 10, [2] * 10)
    assert r.effective_trials == pytest.approx(20 * DF10)
    # one cluster: n_eff = 1, Wilson at n = 1
    r = clustered_proportion([3], [4])
    assert r.effective_trials == 1.0 and r.clusters == 1
    assert (r.low, r.high) == pytest.approx(_wilson_at(0.75, 1.0))


def test_clustered_perfectly_correlated_is_wilson_on_the_clusters():
    # 10 clusters of 5, 3 all-fail and 7 all-succeed: deff = C/(C-1) * m, so
    # n_eff = 50 / (5 * 10/9) = 9 clusters' worth (times the df factor)
    r = clustered_proportion([5] * 7 + [0] * 3, [5] * 10)
    assert r.effective_trials == pytest.approx(9 * DF10)


def test_clustered_clopper_pearson_between_ends():
    r = clustered_proportion([1] + [2] * 9, [2] * 10, method=IntervalMethod.CLOPPER_PEARSON)
    n = 19 * DF10  # the Beta quantiles at x = p n_eff, n_eff real

    assert r.low == pytest.approx(beta.ppf(0.025, 0.95 * n, 0.05 * n + 1))
    assert r.high == pytest.approx(beta.ppf(0.975, 0.95 * n + 1, 0.05 * n))


@pytest.mark.parametrize("x, n", [(0, 1), (0, 7), (3, 7), (7, 7), (291, 300)])
@pytest.mark.parametrize("method", list(IntervalMethod))
def test_clustered_of_single_trials_is_proportion_bit_for_bit(x, n, method):
    r = clustered_proportion([1] * x + [0] * (n - x), [1] * n, method=method)
    assert r == proportion(x, n, method=method) and r.clusters is None
    assert r.to_dict() == proportion(x, n, method=method).to_dict()


def test_clustered_text_and_dict():
    r = clustered_proportion([1] + [2] * 9, [2] * 10)
    assert r.text() == f"{r.interval_text()} (19/20 in 10 clusters)"
    assert r.to_dict()["clusters"] == 10 and r.to_dict()["effective_trials"] == r.effective_trials
    assert "clusters" not in proportion(1, 2).to_dict()
    assert clustered_proportion([], []) == proportion(0, 0)


@pytest.mark.parametrize(
    "y, m, kw, match",
    [
        ([1, 2], [2], {}, "trials: must have one count per cluster"),
        ([3], [2], {}, "successes: must be <= the cluster's trials"),
        ([0], [0], {}, "trials: must be >= 1 in every cluster"),
        ([-1], [2], {}, "successes: must be >= 0"),
        ([1.5], [2], {}, "successes: must be an integer"),
        (3, [2], {}, "successes: must be a sequence"),
        ([1], [2], {"confidence": float("nan")}, "confidence"),
        ([1], [2], {"confidence": 1.0}, "confidence: must be in"),
        ([1], [2], {"method": "bootstrap"}, "method"),
    ],
)
def test_clustered_rejects(y, m, kw, match):
    with pytest.raises(InvalidArgumentError, match=match):
        clustered_proportion(y, m, **kw)
