"""benchmarks/placement_profile.py (issue 23): the placement's work, its floor and its parts."""

from __future__ import annotations

import cProfile
import pstats
import sys

import pytest
from conftest import BENCHMARKS

sys.path.insert(0, str(BENCHMARKS))
import placement_profile as P  # noqa: E402


def _leaf():
    return sum(i * i for i in range(20_000))


def _parent():
    return _leaf() + _leaf()


def test_the_parts_sum_cumulative_times_of_the_named_functions():
    prof = cProfile.Profile()
    prof.enable()
    _parent()
    prof.disable()
    st = pstats.Stats(prof)
    here = "test_bench_placement_profile.py"
    leaf = P._cumulative(st, ((here, "_leaf"),))
    both = P._cumulative(st, ((here, "_leaf"), (here, "_parent")))
    assert 0 < leaf < both  # the parent's cumulative time includes its leaves
    assert P._cumulative(st, (("elsewhere.py", "_leaf"),)) == 0.0
    assert P._casadi_own(st) == 0.0  # no CasADi call profiled


@pytest.mark.slow
def test_a_measurement_has_its_floor_and_the_serial_solve_is_the_same():
    r = P.measure("iso_chord", 0)
    assert r["floor_s"] == pytest.approx((r["cpu_s"] + r["cpu_helper_s"]) / r["cores"])
    assert r["serial_same_objective"]  # the helper's results are the serial ones
    assert r["ipopt_own_s"] > 0 and r["surrogate_s"] > 0 and r["refine_s"] > 0
    assert 0 < sum(r["shares"][k] for k in ("ipopt_own_s", "surrogate_s", "refine_s")) <= 1.0
