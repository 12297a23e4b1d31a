r"""Arms of a study compared paired: :func:`arm_rows`.

An arm changes one cause against a baseline (``problems/sweeps/arms.toml``):
two groups of games that differ in one of :data:`ARM_KEYS` only played the
same target draws (:func:`mpsensor.sweep.claims.draw_of`), so each draw's
outcome under both arms is a pair: the exact McNemar test and the paired
difference with its interval (:func:`mpsensor.sweep.claims.paired_difference`),
a verdict at :data:`mpsensor.sweep.claims.ALPHA`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from mpsensor.stats import proportion
from mpsensor.sweep.claims import ALPHA, draw_of, game_within, paired_difference
from mpsensor.sweep.records import GameRecord
from mpsensor.sweep.results import ArmRow

__all__ = ["ARM_BASELINES", "ARM_KEYS", "arm_rows"]

#: Always in a label, with their short names.
_LABEL_KEYS = {"side": "L", "radius": "r", "k": "k", "n_targets": "M"}

#: The keys whose groups are paired arms (same draws, one cause changed),
#: with the baseline value (arm A of a comparison; problems/sweeps/arms.toml).
ARM_BASELINES: dict[str, Any] = {
    "target_motion": "reflect",
    "detection_model": "entry",
    "reuse": False,
    "layout": "theorem",
}
#: The keys of :data:`ARM_BASELINES`, in its order.
ARM_KEYS = tuple(ARM_BASELINES)


def _arm_label(key: tuple, arm: str, names: Sequence[str]) -> str:
    """The label of the groups of one arm comparison (``arm`` left out)."""
    parts = [f"{short}={key[names.index(name)]:g}" for name, short in _LABEL_KEYS.items()]
    parts += [
        f"{name}={key[names.index(name)]}" for name in ARM_KEYS if name != arm and name in names
    ]
    parts.append(f"prior={key[names.index('target_prior')]}")
    return " ".join(parts)


def arm_rows(
    groups: Mapping[tuple, Mapping[int, Sequence[GameRecord]]], names: Sequence[str]
) -> list[ArmRow]:
    """Every pair of groups that differ in one arm key only (:data:`ARM_KEYS`),
    at every N both played, on the draws both played.

    Parameters
    ----------
    groups : mapping
        Group key (the values of ``names``) -> N -> the games of that cell.
    names : sequence of str
        The parameter of each position of a group key.

    Returns
    -------
    list of ArmRow
        For each pair and N, one row per outcome (``"terminated"``,
        ``"t_f <= T_u"``); arm A is the baseline value (:data:`ARM_BASELINES`).
    """
    keys = sorted(groups, key=lambda k: tuple(str(x) for x in k))
    rows = []
    for i, ka in enumerate(keys):
        for kb in keys[i + 1 :]:
            diff = [j for j, (x, y) in enumerate(zip(ka, kb, strict=True)) if x != y]
            if len(diff) != 1 or names[diff[0]] not in ARM_KEYS:
                continue
            arm = names[diff[0]]
            a_key, b_key = sorted(
                (ka, kb), key=lambda k: (k[diff[0]] != ARM_BASELINES[arm], str(k[diff[0]]))
            )
            for n in sorted(set(groups[a_key]) & set(groups[b_key])):
                rows += _arm_pair(a_key, b_key, (arm, n, names), groups[a_key][n], groups[b_key][n])
    return rows


def _arm_pair(
    a_key: tuple,
    b_key: tuple,
    where: tuple[str, int, Sequence[str]],
    a_games: Sequence[GameRecord],
    b_games: Sequence[GameRecord],
) -> list[ArmRow]:
    """The :class:`ArmRow` of each outcome at one N (``where``: the arm, N, the key names)."""
    arm, n, names = where
    b_by = {draw_of(r): r for r in b_games}
    pairs = [(r, b_by[draw_of(r)]) for r in a_games if draw_of(r) in b_by]
    if not pairs:
        return []
    j = names.index(arm)
    out = []
    outcomes = {
        "terminated": lambda r: bool(r.terminated),
        "t_f <= T_u": lambda r: game_within(r, r.t_u_corrected),
    }
    for name, test in outcomes.items():
        a = [test(ra) for ra, _ in pairs]
        b = [test(rb) for _, rb in pairs]
        mc, d, low, high = paired_difference(a, b)
        if mc.p_value < ALPHA:
            verdict = (
                f"{b_key[j]} {'higher' if mc.b_only > mc.a_only else 'lower'} "
                f"(p = {mc.p_value:.3g} < alpha = {ALPHA:g})"
            )
        else:
            verdict = f"no difference shown at alpha = {ALPHA:g} (p = {mc.p_value:.3g})"
        out.append(
            ArmRow(
                group=_arm_label(a_key, arm, names),
                arm=arm,
                a=str(a_key[j]),
                b=str(b_key[j]),
                n_sensors=n,
                outcome=name,
                pairs=len(pairs),
                rate_a=proportion(sum(a), len(a)),
                rate_b=proportion(sum(b), len(b)),
                difference=d,
                low=low,
                high=high,
                test=mc,
                verdict=verdict,
            )
        )
    return out
