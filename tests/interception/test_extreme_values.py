"""Hostile sizes in :func:`intercept` / :func:`intercept_holonomic`: refused or exact.

Numbers beyond mpsensor's limits (magnitude ``> 1e100``, a speed or turn rate
``< 1e-100``: :mod:`mpsensor.scenario.checks`) are refused with the argument
grammar; within them, problems of extreme sizes are solved in their own
units (powers of 2) without a floating-point warning.

Reference (independent of the code under test): eq. (3.16) is invariant
under a change of units: lengths times ``L`` and speeds times ``V`` (turn
rates times ``V / L``) give the time times ``L / V`` and the point times
``L``; with ``L`` and ``V`` powers of 2 every floating-point step scales
exactly, so the answers must agree bit for bit.
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest

from mpsensor.errors import InvalidArgumentError
from mpsensor.interception import InterceptOptions, intercept, intercept_holonomic

L, V = 2.0**300, 2.0**200  # 2.0e90 m, 1.6e60 m/s: within the limits
BIG = 1e100  # the limit


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: intercept([0, 0, 0], 1e300, 1.0, [3, 4], [1, 0]),
            "v_max: must have a magnitude <= 1e+100 (limit of mpsensor), got 1e+300",
        ),
        (
            lambda: intercept([0, 0, 0], 1e-300, 1.0, [3, 4], [1, 0]),
            "v_max: must be >= 1e-100 (limit of mpsensor), got 1e-300",
        ),
        (
            lambda: intercept([0, 0, 0], 1.0, [1.0, 1e101], [3, 4], [1, 0]),
            "omega_max[1]: must have a magnitude <= 1e+100 (limit of mpsensor), got 1e+101",
        ),
        (
            lambda: intercept([0, 0, 0], 1.0, 1.0, [[3, 4], [1e300, 0]], [1, 0]),
            "target_position[1]: must have a magnitude <= 1e+100 (limit of mpsensor), "
            "got [1e+300, 0.0]",
        ),
        (
            lambda: intercept([1e200, 0, 0], 1.0, 1.0, [3, 4], [1, 0]),
            "pursuer_pose: must have a magnitude <= 1e+100 (limit of mpsensor), "
            "got [1e+200, 0.0, 0.0]",
        ),
        (
            lambda: intercept_holonomic([0, 0], 1e300, [3, 4], [1, 0]),
            "v_max: must have a magnitude <= 1e+100 (limit of mpsensor), got 1e+300",
        ),
        (
            lambda: intercept_holonomic([0, 0], 1.0, [3, 4], [-1e150, 0]),
            "target_velocity: must have a magnitude <= 1e+100 (limit of mpsensor), "
            "got [-1e+150, 0.0]",
        ),
    ],
)
def test_numbers_beyond_the_limits_are_refused_with_the_grammar(call, message):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InvalidArgumentError) as info:
            call()
    assert str(info.value) == message


def test_an_infinite_turn_rate_is_still_the_holonomic_pursuer():
    sol = intercept([0, 0, 0], 2.0, np.inf, [6.0, 8.0], [0.0, 0.0])
    assert sol.time == 5.0 and str(sol.status) == "optimal"


def _problems(n: int = 200, seed: int = 0):
    rng = np.random.default_rng(seed)
    pose = np.column_stack([rng.uniform(-5, 5, (n, 2)), rng.uniform(-3, 3, n)])
    return (
        pose,
        rng.uniform(0.5, 2.0, n),  # v_max, m/s
        rng.uniform(0.2, 3.0, n),  # omega_max, rad/s
        rng.uniform(-10, 10, (n, 2)),
        rng.uniform(-1.5, 1.5, (n, 2)),  # some faster than the pursuer
    )


@pytest.mark.parametrize("method", ["newton", "bracket"])
def test_extreme_units_give_the_same_answer_bit_for_bit(method):
    pose, vm, om, pos, vel = _problems()
    opts = InterceptOptions(method=method)
    ref = intercept(pose, vm, om, pos, vel, options=opts)
    big_pose = np.column_stack([pose[:, :2] * L, pose[:, 2]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning leaks
        big = intercept(big_pose, vm * V, om * V / L, pos * L, vel * V, options=opts)
    assert [str(s) for s in big.status] == [str(s) for s in ref.status]
    solved = np.isfinite(ref.time)
    assert 100 < solved.sum() < len(solved)  # both kinds of answer are compared
    np.testing.assert_array_equal(big.time, ref.time * (L / V))
    np.testing.assert_array_equal(big.point, ref.point * L)
    np.testing.assert_array_equal(big.arc, ref.arc)
    np.testing.assert_array_equal(big.turn, ref.turn)


def test_extreme_units_holonomic():
    pose, vm, _, pos, vel = _problems(seed=1)
    ref = intercept_holonomic(pose[:, :2], vm, pos, vel)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        big = intercept_holonomic(pose[:, :2] * L, vm * V, pos * L, vel * V)
    np.testing.assert_array_equal(big.time, ref.time * (L / V))
    assert [str(s) for s in big.status] == [str(s) for s in ref.status]


def test_no_warning_anywhere_within_the_limits():
    """Every mix of the limit sizes: an answer or a status, never a warning."""
    sizes = [BIG, 1 / BIG, 1.0]
    positions = [(3.0, 4.0), (BIG, BIG), (1 / BIG, 0.0), (-BIG, 2.0)]
    velocities = [(1.0, 0.0), (BIG, 0.0), (0.0, -1 / BIG), (0.0, 0.0), (-BIG, BIG)]
    n = 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for vm, om, p, v in itertools.product(sizes, [*sizes, np.inf], positions, velocities):
            for method in ("newton", "bracket"):
                intercept([0, 0, 1.0], vm, om, p, v, options=InterceptOptions(method=method))
                n += 1
            intercept_holonomic([0.0, 0.0], vm, p, v)
    assert n == 3 * 4 * 4 * 5 * 2
