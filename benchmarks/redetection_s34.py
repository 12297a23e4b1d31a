"""The likelihood ranking of competing pairings (``AssociationSettings.likelihood_ties``,
issue 21) at p_detect 0.7: paired games.

Scenario 2 (``problems/scenario2.toml``, entry model, p_detect 0.7,
``redetect = true, search = true``) is played on each seed twice: with the
association's ``likelihood_ties`` on (the default since session 35) and off, the only change
(``_bench.association_fields``).  Both arms are played on
every seed.  Printed and written (``_paired``): the terminated counts with
their Clopper-Pearson 95 % intervals, gained and lost seeds with the exact
McNemar p, the games whose event logs differ, the paired difference of the
game time where both terminate, and the wall time per game.

Run: ``PYTHONPATH=$PWD python benchmarks/redetection_s34.py 2200-2249 --out
/tmp/a.json`` (and the other half in a second process), then ``--merge
A.json B.json --out benchmarks/results/redetection_s34_paired.json``.

Findings (session 34, fresh seeds 2200-2299, run once at 8b760c4, where the
rule was briefly the default): the rule changed none of the 100 games (their
event logs are identical both ways); 89/100 terminate either way.  Session 35, fresh seeds
2500-2599 at 43703ff (``results/redetection_s35_2500.json``): 85/100 either way, one game's
events changed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from _bench import association_fields, provenance

from mpsensor.io import load_scenario

sys.path.insert(0, str(Path(__file__).parent))
import _paired as paired  # noqa: E402

SCENARIO = "problems/scenario2.toml"


def play(seeds: list[int]) -> dict:
    """Every seed on and off; ``changed``: the event logs differ."""
    sc = load_scenario(SCENARIO)

    def arm(on: bool):
        return lambda s: paired.play_game(sc, s, context=association_fields(likelihood_ties=on))

    return paired.play_both(seeds, arm(True), arm(False))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", nargs="*")
    ap.add_argument("--merge", nargs="+", type=Path, default=None)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    paired.run_or_merge(a, provenance(), play)


if __name__ == "__main__":
    main()
