"""The message grammar of a bad choice or key (``name: rule, got value``):
the allowed values, and the closest one when a string is a near miss
(mpsensor._validation: one rule for every caller)."""

from __future__ import annotations

import pytest

from mpsensor._validation import Checker, check_choice, unknown_key_rule
from mpsensor.errors import InvalidArgumentError
from mpsensor.scenario import PolicyName


@pytest.mark.parametrize(
    "value, hint",
    [
        ("rewrd", " (did you mean 'reward'?)"),  # a near miss
        ("nonsense", ""),  # nothing close
        (3, ""),  # not a string
    ],
)
def test_check_choice_suggests_the_closest_value(value, hint):
    rule = "must be one of 'faithful', 'reward', 'static'"
    for choices in (PolicyName, ("faithful", "reward", "static")):
        with pytest.raises(InvalidArgumentError) as info:
            check_choice("policy", value, choices)
        assert str(info.value) == f"policy: {rule}{hint}, got {value!r}"


def test_checker_choice_and_unknown_keys_suggest_too():
    chk = Checker()
    assert chk.choice("motion", "reflct", ("cross", "reflect")) is None
    assert chk.choice("motion", "cross", ("cross", "reflect")) == "cross"
    (problem,) = chk.problems
    assert (
        str(problem)
        == 'motion: must be one of "cross", "reflect" (did you mean "reflect"?), got \'reflct\''
    )
    assert unknown_key_rule("strat", ("count", "start")).endswith("(did you mean 'start'?)")
    assert unknown_key_rule("zzz", ("count", "start")) == "unknown key (allowed: count, start)"
