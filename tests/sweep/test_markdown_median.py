"""The report's median cell when too few games give an interval (``[-inf, inf]`` before)."""

from __future__ import annotations

import math
from types import SimpleNamespace

from mpsensor.sweep.markdown import _median_cell


def test_an_unbounded_lower_end_says_too_few_games():
    cell = _median_cell(SimpleNamespace(estimate=36.4, low=-math.inf, high=math.inf))
    assert "too few games" in cell and "inf" not in cell and cell.startswith("36.4")


def test_a_real_interval_is_printed_and_a_censored_upper_end_stays_inf():
    assert _median_cell(SimpleNamespace(estimate=2.0, low=1.5, high=3.0)) == "2 [1.5, 3]"
    assert _median_cell(SimpleNamespace(estimate=2.0, low=1.5, high=math.inf)).endswith("inf]")
