"""Late pursuit by default (``[game] late_pursuit``, issue 21): paired games at p_detect 0.7.

Scenario 2 (``problems/scenario2.toml``, entry model, p_detect 0.7,
``redetect = true, search = true``) is played on each seed twice: with
``late_pursuit = true`` ("on", the candidate default) and ``late_pursuit =
false`` ("off", the default before session 37), the only change; both arms
set it explicitly, so the run does not depend on the default.  Both arms are
played on every seed.  ``--remaining`` also turns on
``mpsensor.sim.redetect_seen.REMAINING`` in the "on" arm (an experiment).
Printed and written (``_paired``): the terminated counts with their
Clopper-Pearson 95 % intervals, gained and lost seeds with the exact McNemar
p, the games whose event logs differ, the paired difference of the game time
where both terminate, and the wall time per game.

The rule, stated before the fresh run: late pursuit becomes the default if,
on the fresh seeds 2600-2799 run once, it loses no more games than it gains;
the figure reported for issue 21 is then the "on" arm's count on those seeds.

Run: ``PYTHONPATH=$PWD python benchmarks/redetection_s37.py 2600-2699 --out
/tmp/a.json`` (and 2700-2799 in a second process), then ``--merge A.json
B.json --out benchmarks/results/redetection_s37_paired.json``.

Dev findings (session 37, ``redetection_causes.py --game late_pursuit=true``
on seeds 2000-2299 and 2500-2599, all used before as hold-outs, at a9125b2):
358/400 against 351/400 (7 gained, 0 lost); with ``REMAINING`` too, 361/400 (against
late pursuit alone 10 gained, 7 of them one draw pattern's copies, and 7 lost): so
the candidate is late pursuit alone.  Session 31's fresh 1400-1599: 182 against 180
of 200 (2 gained, 0 lost).

Fresh seeds 2600-2799, run once at 89b5171 (``results/redetection_s37_paired.json``,
parts ``_2600``, ``_2700``): on 176/200 = 0.88 [0.827, 0.922], off 170/200 = 0.85
[0.793, 0.896]; 6 gained, 0 lost, McNemar exact p = 0.031; 14 games changed; where
both terminate (170) the game time on - off -0.07 s [-0.13, -0.02]; wall per game
2.28 s on, 2.14 s off.  By the rule above, late pursuit is the default since
session 37 (``GameConfig.late_pursuit = None``: on wherever the re-detection rule
acts).  Issue 21's >= 90 % is still missed: 0.88 on these seeds.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from _bench import provenance

from mpsensor.io import load_scenario

sys.path.insert(0, str(Path(__file__).parent))
import _paired as paired  # noqa: E402

SCENARIO = "problems/scenario2.toml"


@contextlib.contextmanager
def _remaining(on: bool):
    """``redetect_seen.REMAINING`` set to ``on`` inside the block."""
    from mpsensor.sim import redetect_seen

    old = redetect_seen.REMAINING
    redetect_seen.REMAINING = on
    try:
        yield
    finally:
        redetect_seen.REMAINING = old


def play(seeds: list[int], remaining: bool) -> dict:
    """Every seed on and off; ``changed``: the event logs differ."""
    sc = load_scenario(SCENARIO)

    def arm(on: bool):
        return lambda s: paired.play_game(
            sc, s, context=_remaining(on and remaining), late_pursuit=on
        )

    return paired.play_both(seeds, arm(True), arm(False))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", nargs="*")
    ap.add_argument("--remaining", action="store_true")
    ap.add_argument("--merge", nargs="+", type=Path, default=None)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    prov = provenance()
    paired.run_or_merge(a, prov, lambda seeds: play(seeds, a.remaining), {"remaining": a.remaining})


if __name__ == "__main__":
    main()
