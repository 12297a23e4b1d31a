"""Concurrent sweeps of a seen-once track (``[game] seen_sweeps``, issue 21): paired games.

Scenario 2 (``problems/scenario2.toml``, entry model, p_detect 0.7,
``redetect = true, search = true``) is played on each seed twice:
``seen_sweeps = 1`` (off, today's rule) and ``seen_sweeps = N`` (on, default
2), the only change.  Both are played on every seed (no earlier record of
these seeds exists); a game whose event log is the same both ways is one the
switch did not change.  Printed and written: the terminated counts with their
Clopper-Pearson 95 % intervals, the paired table (gained, lost) with the exact
McNemar p (a two-sided binomial test on the discordant seeds), the games the
switch changed, the mean paired difference of the game time of the seeds that
terminate both ways, and the wall time per game.

Run: ``PYTHONPATH=$PWD python benchmarks/redetection_s32.py 2000-2099 --out
/tmp/a.json``; ``--merge A.json B.json --out C.json``: the summary of
several blocks together.

Findings (session 32).  Dev seeds 1300-1399 (``redetection_causes.py``,
diagnosis only): the base 84/100.  The five games lost to a seen-once target 1
(1310, 1373, 1376, 1384 one draw pattern; 1342): the true velocity is in the
fan (nearest fan velocity within 1e-7 m/s), the first sweep covers the true
line (0.86 m and 0.71 m from its goal, inside 0.95 r) and its entry draws a
miss (3.52 s; 3.40 s and 3.91 s in 1342); the next sweeps, one at a time, go
to the other parts of the fan (the true line's weight is then 0.3 of the
others', the silence of the missed entry); the next sweep over the true line
is planned at 8.5 s for 12.0 s and detects at 10.77 s, too late for a
capture before the exit at 12.26 s.  One change each, on 1300-1399:
``redetect_seen.MAX_SWEEPS=2`` 82/100 (6 gained, 8 lost: the lost are the
other targets' first detections that come late, posts emptied);
the same with the second sweep only by a sensor away from its post (the
switch, ``--set redetect_seen.MAX_SWEEPS=2 --set
redetect_seen.CONCURRENT_OFF_POST=1``) 87/100 (9 gained: 1310, 1326, 1342,
1352, 1369, 1373, 1379, 1383, 1384, four of the five seen-once games; 6 lost:
1320, 1328, 1332, 1355, 1356, 1390); ranking the options by share per second
(``RATE``, stopped at 66 seeds) 58/66 vs 58/66; the second sweep only by a
sensor at rest (``IDLE_ONLY``, stopped at 26) 22/26 vs 22/26.  Every change
of a sensor's motion re-deals the entry draws of the rest of the game, so
gained and lost seeds are mostly that noise: the switch's measure is the
paired run on fresh seeds.  Fresh seeds 2000-2199, run once at 5f13a6d
(``results/redetection_s32_paired.json``, parts ``_2000``, ``_2100``): on
174/200 [0.815, 0.913], off 177/200 [0.832, 0.926]; 16 gained, 19 lost,
McNemar exact p = 0.74; every game changed; t_f on - off +0.24 s [-0.04,
0.52] (158 both terminate).  Target 1 lost seen once: on 8, off 5; seen
twice or more and not captured: on 15, off 5.  Not adopted (default 1).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from _bench import provenance

from mpsensor.io import load_scenario

sys.path.insert(0, str(Path(__file__).parent))
import redetection_causes as causes  # noqa: E402
from _paired import (  # noqa: E402
    merged_arms,
    paired_summary,
    play_both,
    play_game,
    print_summary,
    write_paired,
)

SCENARIO = "problems/scenario2.toml"
SEEN = "re-detection (seen once)"


def game(sc, seed: int, sweeps: int) -> tuple[dict, list[str]]:
    """One game's record and its event log, ``seen_sweeps = sweeps``."""

    def sweeps_sent(r, _):
        return {"seen_sweeps": sum(e.detail.startswith(SEEN) for e in r.events)}

    return play_game(sc, seed, extra=sweeps_sent, seen_sweeps=sweeps)


def play(seeds: list[int], sweeps: int) -> dict:
    """Every seed off and on; ``changed``: the event logs differ."""
    sc = load_scenario(SCENARIO)
    both = play_both(seeds, lambda s: game(sc, s, sweeps), lambda s: game(sc, s, 1))
    return {**both, "seen_sweeps_on": sweeps}


def summary(on: list[dict], off: list[dict]) -> dict:
    return paired_summary(on, off, lambda r: r["changed"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", nargs="*")
    ap.add_argument("--sweeps", type=int, default=2)
    ap.add_argument("--merge", nargs="+", type=Path, default=None)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    prov = provenance()
    if a.merge:
        on, off, parts = merged_arms(a.merge)
        res = {"merged": [str(p) for p in a.merge], "parts": [d["provenance"] for d in parts]}
    else:
        g = play(causes.seeds_of(a.seeds), a.sweeps)
        on, off, res = g["on"], g["off"], {"games": g}
    s = summary(on, off)
    print_summary(s)
    write_paired(a.out, prov, s, res)


if __name__ == "__main__":
    main()
