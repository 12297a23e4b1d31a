"""The silence test that counts the looks (``silence_hits``, issue 21): paired games.

Scenario 2 (``problems/scenario2.toml``, entry model by default, p_detect 0.7,
``redetect = true, search = true``) is played on each seed with the default
(``silence_hits = True``: a tentative hypothesis with more than two detection
times is dropped when a true line would have this many silent entries in its
looks with probability below ``min_silence_likelihood``,
:func:`mpsensor.association.silence.silence_tail`).  The setting is the only
change: it reaches one comparison, so a game in which no hypothesis was kept
that :math:`(1 - p)^n` alone would have dropped (the rule never "fired") is,
by construction, the game with the setting off; the "off" game
(``silence_hits = False``, before session 31) is played only where it fired,
plus the first ``--verify N`` other seeds (default 5), whose "off" event logs
must equal the "on" ones (checked and written).  Printed and written: the
terminated counts both ways with Clopper-Pearson 95 % intervals, the paired
table (gained, lost) with the exact McNemar p, the game-time difference of
the seeds that terminate both ways and the wall time per game.

Run: ``PYTHONPATH=$PWD python benchmarks/redetection_silence.py 1600-1799
--out benchmarks/results/redetection_s31_silence_1600.json`` (``--model
scan`` for the scan model); ``--merge A.json B.json --out C.json``: the
summary of several blocks together (their games and provenance kept).

Findings (session 31).  Dev seeds 1304 and 1356 (the two games of
``redetection_s31.py --oracle silence0``): target 2's 3-detection line had 6
and 7 silent entries, every one a real missed entry of the target (the
engine's own entry, same sensor and time; the line exact, no noise), one hit
among 7 and 8 looks: :math:`(1-p)^n` = 7.3e-4, 2.2e-4 dropped it; the tail
3.8e-3, 1.3e-3 keeps it and target 2 is captured in both (1356 terminates;
1304 does not, its target 1 never seen).  Fresh seeds 1600-1799, run once
(``results/redetection_s31_silence_1600.json``, two blocks of 100 merged):
on 174/200 = off 174/200 [0.815, 0.913]; the rule fired in 1 game (1622,
terminated both ways, t_f 14.20 -> 12.22 s); 5 of 5 identity checks equal.
Scan model, seeds 1820-1849: 23/30 both ways, fired in 0 games.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from _bench import finish, provenance

from mpsensor.association import associator as _assoc
from mpsensor.association.silence import silence_likelihood, silence_tail
from mpsensor.io import load_scenario
from mpsensor.sim import network

sys.path.insert(0, str(Path(__file__).parent))
import redetection_causes as causes  # noqa: E402
from _paired import paired_summary, play_game, play_paired  # noqa: E402

SCENARIO = "problems/scenario2.toml"


class Fired:
    """Counts the weighings in which the looks kept a hypothesis that
    :math:`(1 - p)^n` alone would have dropped; with ``off``, the game's
    settings have ``silence_hits = False``."""

    def __init__(self, off: bool):
        self.off, self.times = off, []

    def __enter__(self):
        fired = self

        def tail(n, h, p):
            out = silence_tail(n, h, p)
            if out >= 1e-3 > silence_likelihood(n, p):
                fired.times.append((n, h))
            return out

        def settings(scenario, config, _orig=network.association_settings):
            s = _orig(scenario, config)
            return dataclasses.replace(s, silence_hits=False) if fired.off else s

        self._saved = (_assoc.silence_tail, network.association_settings)
        _assoc.silence_tail, network.association_settings = tail, settings
        return self

    def __exit__(self, *exc):
        _assoc.silence_tail, network.association_settings = self._saved


def game(sc, seed: int, off: bool, model: str) -> tuple[dict, list[str]]:
    """One game's record and its event log, the silence test's new form off or on."""

    def fired(_, ctx):
        return {"fired": len(ctx.times), "fired_n_h": sorted(set(ctx.times))}

    return play_game(sc, seed, extra=fired, context=Fired(off), detection_model=model)


def _fired(row: dict) -> bool:
    return bool(row["fired"])


def play(seeds: list[int], verify: int, model: str) -> dict:
    sc = load_scenario(SCENARIO)
    return play_paired(
        seeds,
        verify,
        lambda s: game(sc, s, False, model),
        lambda s: game(sc, s, True, model),
        _fired,
    )


def summary(on: list[dict], off: list[dict]) -> dict:
    return paired_summary(on, off, _fired)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", nargs="*")
    ap.add_argument("--merge", nargs="+", type=Path, default=None)
    ap.add_argument("--verify", type=int, default=5)
    ap.add_argument("--model", choices=["entry", "scan"], default="entry")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    prov = provenance()
    if a.merge:
        parts = [json.loads(p.read_text()) for p in a.merge]
        g = {k: [r for d in parts for r in d["games"][k]] for k in ("on", "off", "identity_checks")}
        pairs = zip(a.merge, parts, strict=True)
        prov["parts"] = [{"file": str(p), "provenance": d["provenance"]} for p, d in pairs]
    else:
        g = play(causes.seeds_of(a.seeds), a.verify, a.model)
    s = summary(g["on"], g["off"])
    print(
        f"n {s['n']}: on {s['terminated_on']} {s['ci95_on']}, off {s['terminated_off']} "
        f"{s['ci95_off']}; gained {s['gained']} {s['gained_seeds']} lost {s['lost']} "
        f"{s['lost_seeds']}, McNemar exact p {s['mcnemar_exact_p']:.3g}; fired in "
        f"{s['fired_games']} games; t_f on - off {s['t_f_on_minus_off']}; identical "
        f"{[c['identical'] for c in g['identity_checks']]}"
    )
    rec = {"provenance": finish(prov), "model": a.model, "summary": s, "games": g}
    a.out.write_text(json.dumps(rec, indent=1, default=str) + "\n")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
