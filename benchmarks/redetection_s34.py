"""The likelihood ranking of competing pairings (``AssociationSettings.likelihood_ties``,
issue 21) at p_detect 0.7: paired games.

Scenario 2 (``problems/scenario2.toml``, entry model, p_detect 0.7,
``redetect = true, search = true``) is played on each seed twice: with the
association's ``likelihood_ties`` on and off (the default), the only change
(a context manager patches
:func:`mpsensor.sim.network.association_settings`).  Both arms are played on
every seed.  Printed and written (``_paired``): the terminated counts with
their Clopper-Pearson 95 % intervals, gained and lost seeds with the exact
McNemar p, the games whose event logs differ, the paired difference of the
game time where both terminate, and the wall time per game.

Run: ``PYTHONPATH=$PWD python benchmarks/redetection_s34.py 2200-2249 --out
/tmp/a.json`` (and the other half in a second process), then ``--merge
A.json B.json --out benchmarks/results/redetection_s34_paired.json``.

Findings (session 34, fresh seeds 2200-2299, run once at 8b760c4, where the
rule was briefly the default): the rule changed none of the 100 games (their
event logs are identical both ways); 89/100 terminate either way.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import sys
from pathlib import Path

from _bench import provenance

from mpsensor.io import load_scenario

sys.path.insert(0, str(Path(__file__).parent))
import redetection_causes as causes  # noqa: E402
from _paired import merged_arms, paired_summary, play_game, write_paired  # noqa: E402

SCENARIO = "problems/scenario2.toml"


@contextlib.contextmanager
def likelihood(on: bool):
    """The games' association settings with ``likelihood_ties = on``."""
    import mpsensor.sim.network as network

    orig = network.association_settings

    def settings(scenario, config):
        return dataclasses.replace(orig(scenario, config), likelihood_ties=on)

    network.association_settings = settings
    try:
        yield None
    finally:
        network.association_settings = orig


def play(seeds: list[int]) -> dict:
    """Every seed on and off; ``changed``: the event logs differ."""
    sc = load_scenario(SCENARIO)
    on, off = [], []
    for s in seeds:
        a, log_a = play_game(sc, s, context=likelihood(True))
        b, log_b = play_game(sc, s, context=likelihood(False))
        a["changed"] = b["changed"] = log_a != log_b
        b["played"] = True
        on.append(a)
        off.append(b)
        print(
            f"seed {s}: on {a['terminated']} off {b['terminated']} changed {a['changed']} "
            f"({a['wall_s']:.1f} + {b['wall_s']:.1f} s)",
            file=sys.stderr,
            flush=True,
        )
    return {"on": on, "off": off}


def report(s: dict) -> None:
    print(
        f"n {s['n']}: terminated on {s['terminated_on']} {s['ci95_on']}, off {s['terminated_off']} "
        f"{s['ci95_off']}; gained {s['gained']} lost {s['lost']}, McNemar exact p "
        f"{s['mcnemar_exact_p']:.3g}; changed {s['fired_games']} games; t_f on - off "
        f"{s['t_f_on_minus_off']}; wall/game on {s['wall_per_game_on_s']:.2f} s, off "
        f"{s['wall_per_game_off_played_s']:.2f} s"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", nargs="*")
    ap.add_argument("--merge", nargs="+", type=Path, default=None)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    prov = provenance()
    if a.merge:
        on, off, parts = merged_arms(a.merge)
        res = {"merged": [str(p) for p in a.merge], "parts": [d["provenance"] for d in parts]}
    else:
        g = play(causes.seeds_of(a.seeds))
        on, off, res = g["on"], g["off"], {"games": g}
    s = paired_summary(on, off, lambda r: r["changed"])
    report(s)
    write_paired(a.out, prov, s, res)


if __name__ == "__main__":
    main()
