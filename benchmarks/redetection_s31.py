"""Late pursuit (``[game] late_pursuit``, issue 21): paired games at p_detect 0.7, off and on.

Scenario 2 (``problems/scenario2.toml``, entry model, p_detect 0.7,
``redetect = true, search = true``) is played on each seed with
``late_pursuit = true`` (every entry recorded, as in
``redetection_causes.py``).  The switch is the only change; a game in which
the rule never fired (no ``"pursue"`` event whose detail names the late
pursuit) is, by construction, the game with the switch off (the rule is the
only code the switch reaches, and it decides nothing in that game), so the
"off" game is played only where the rule fired, plus the first
``--verify N`` other seeds (default 5), whose "off" event logs must equal the
"on" ones (checked and written).  Printed and written: the terminated counts
with and without the switch and their Clopper-Pearson 95 % intervals, the
paired table (gained, lost) with the exact McNemar p (a two-sided binomial
test on the discordant seeds), the mean game time of the seeds that
terminate both ways (paired difference) and the wall time per game.

Run: ``PYTHONPATH=$PWD python benchmarks/redetection_s31.py 1400-1499 --out
benchmarks/results/redetection_s31_1400.json``; ``--merge A.json B.json
--out C.json``: the summary of several blocks together.

``--oracle NAME`` (with seeds, switch off): the experiments that isolate the
mechanisms of the lost games, each changing one thing (the truth used as an
oracle), printed per seed with the lost targets' classes:

- ``fan1``: the seen-once fan of a track whose detection is target 1's
  (:func:`mpsensor.sim.redetect_seen.hypotheses`) is its true velocity only;
- ``search``: the search's lines (:mod:`mpsensor.sim.search`) are the targets'
  true lines only, entering at t = 0 (no other batch);
- ``silence0``: the associator never drops a hypothesis for its silence
  (``AssociationSettings.min_silence_likelihood = 0``; the game's is 1e-3).

Findings (session 31).  Dev seeds 1300-1399 (``redetection_causes.py 1300-1399``
at c806055): 83/100; 18 lost targets, 13 of them target 1 (in S for 12.26 s).
(a) seen once at 1.7 s, the seen-once sweep's entry draws a miss and the next
sweeps cover other parts of the fan, the second detection comes at 10.8 s or
never: 5 (1310, 1373, 1376, 1384, 1342); ``--oracle fan1`` 5/5 terminate.
(b) never seen (its two natural entries, 1.7 s and 4.07 s, both missed): 5
(1304, 1314, 1352, 1372, 1379); ``--oracle search`` 1/5 (the search then gets
it entries, but three detections and a capture do not fit before 12.26 s).
(c) both first entries missed, detected late: 3 (1326, 1359, 1369).  Target 2:
3 detections whose line the associator drops after its sixth silent entry
(0.3^6 < 1e-3): 2 (1304, 1356), ``--oracle silence0`` captures both; seen
once or never with 3-4 misses: 3.  Fresh seeds 1400-1599, run once at 9e0a0c2
(``results/redetection_s31_paired.json``): off 180/200 [0.850, 0.938], on
182/200 [0.861, 0.946]; 2 gained, 0 lost, McNemar exact p = 0.5; the rule
fired in 10 games; where it fired and both terminate (7) t_f -1.42 s.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from _bench import finish, provenance

from mpsensor.io import load_scenario

sys.path.insert(0, str(Path(__file__).parent))
import redetection_causes as causes  # noqa: E402
from _paired import merged_arms, paired_summary, play_game, play_paired, write_paired  # noqa: E402

SCENARIO = "problems/scenario2.toml"


def game(sc, seed: int, on: bool) -> tuple[dict, list[str]]:
    """One game's record and its event log, ``late_pursuit`` on or off."""

    def late(r, _):
        found = [e for e in r.events if "late pursuit" in e.detail]
        return {"late_pursuits": [[e.time, e.sensor, e.target, e.detail] for e in found]}

    return play_game(sc, seed, extra=late, late_pursuit=on)


def _late(row: dict) -> bool:
    return bool(row["late_pursuits"])


def play(seeds: list[int], verify: int) -> dict:
    sc = load_scenario(SCENARIO)
    return play_paired(
        seeds, verify, lambda s: game(sc, s, True), lambda s: game(sc, s, False), _late
    )


def summary(on: list[dict], off: list[dict]) -> dict:
    return paired_summary(on, off, _late)


def report(s: dict) -> None:
    print(
        f"n {s['n']}: terminated on {s['terminated_on']} {s['ci95_on']}, off {s['terminated_off']} "
        f"{s['ci95_off']}; gained {s['gained']} lost {s['lost']}, McNemar exact p "
        f"{s['mcnemar_exact_p']:.3g}; rule fired in {s['fired_games']} games; t_f on - off "
        f"{s['t_f_on_minus_off']}; wall/game on {s['wall_per_game_on_s']:.2f} s"
    )


def _true_lines(sc) -> tuple[np.ndarray, np.ndarray]:
    """The targets' start points and velocities, shapes (M, 2), m and m/s (the truth)."""
    v = [(t.speed * math.cos(t.heading), t.speed * math.sin(t.heading)) for t in sc.targets]
    return np.array([t.start for t in sc.targets], dtype=float), np.array(v, dtype=float)


def oracle(name: str, seeds: list[int]) -> list[dict]:
    """Play the seeds (switch off) with one oracle (module docstring) in place."""
    import dataclasses

    from mpsensor.sim import network, redetect_seen, search

    sc = load_scenario(SCENARIO)
    start, vel = _true_lines(sc)
    if name == "fan1":
        orig = redetect_seen.hypotheses

        def fan(game, track):
            out = orig(game, track)
            if out is not None and np.hypot(*(start[0] + out[0] * vel[0] - out[1])) < 1e-6:
                return out[0], out[1], vel[:1], np.ones(1)
            return out

        redetect_seen.hypotheses = fan
    elif name == "search":
        search.ENTRY_TICKS = 10**9  # one batch, replaced by the true lines

        def spawn(game, hyp, _orig=search._spawn):
            first = hyp is None
            hyp = _orig(game, hyp)
            if first:
                m, n = len(start), game.scenario.n_sensors
                hyp.t_enter, hyp.start, hyp.velocity = np.zeros(m), start.copy(), vel.copy()
                hyp.weight, hyp.inside = np.ones(m), np.zeros((m, n), bool)
            return hyp

        search._spawn = spawn
    elif name == "silence0":
        orig_s = network.association_settings

        def settings(scenario, config):
            return dataclasses.replace(orig_s(scenario, config), min_silence_likelihood=0.0)

        network.association_settings = settings
    else:
        raise SystemExit(f"--oracle: one of fan1, search, silence0, got {name!r}")
    rows = causes.run(seeds)
    for r in rows:
        lost = [(t["target"] + 1, t["class"], t["detect_times"]) for t in r["lost"]]
        print(f"seed {r['seed']}: terminated {r['terminated']} lost {lost}")
    print(f"oracle {name}: terminated {sum(r['terminated'] for r in rows)}/{len(rows)}")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", nargs="*")
    ap.add_argument("--verify", type=int, default=5)
    ap.add_argument("--merge", nargs="+", type=Path, default=None)
    ap.add_argument("--oracle", default=None)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    prov = provenance()
    if a.oracle:
        rows = oracle(a.oracle, causes.seeds_of(a.seeds))
        if a.out:
            rec = {"provenance": finish(prov), "oracle": a.oracle, "games": rows}
            a.out.write_text(json.dumps(rec, indent=1, default=str) + "\n")
        return
    if a.out is None:
        raise SystemExit("--out: required")
    if a.merge:
        on, off, parts = merged_arms(a.merge)
        checks = [c for d in parts for c in d["games"]["identity_checks"]]
        res = {"merged": [str(p) for p in a.merge], "identity_checks": checks}
    else:
        g = play(causes.seeds_of(a.seeds), a.verify)
        on, off, res = g["on"], g["off"], {"games": g}
    s = summary(on, off)
    report(s)
    write_paired(a.out, prov, s, res)


if __name__ == "__main__":
    main()
