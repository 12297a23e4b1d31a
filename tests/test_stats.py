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
from scipy.stats import binom, norm

from mpsensor.errors import InvalidArgumentError
from mpsensor.stats import (
    IntervalMethod,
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
