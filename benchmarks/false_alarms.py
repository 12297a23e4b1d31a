"""False alarms at the paper's scale (issue 21): wall time with and without them.

``problems/large.toml`` (N = 50, M = 10, L = 100 km) is played with the
same seed at ``false_alarm_rate = 0`` and ``0.02`` per sensor-second, the
two settings alternating, ``repeats`` times each, in one process; the
machine's load average is recorded before and after.  The target: the
game with false alarms terminates in at most 3x the wall time of the game
without.  Also recorded: the expected false alarms against the game's
limit (:func:`mpsensor.sim.limits.false_alarm_limit`), the false alarms
made, the association time and the tracker's purity.

Run: ``PYTHONPATH=$PWD python benchmarks/false_alarms.py [repeats] [--out FILE]``;
writes ``benchmarks/results/false_alarms.json`` (with its provenance,
``_bench.provenance``: the load before and after is its ``load_at_start`` and
``load_at_end``).

``python benchmarks/false_alarms.py purity [n_seeds] [--off CHANGES] [--out FILE]``
prints and writes instead (``benchmarks/results/false_alarms_purity.json``)
the pooled purity of confirmed tracks (detections of each confirmed track's
majority target over their detections, tracks of false alarms only counted
apart) and the terminations: Scenario 2 at 0.1 and 0.02 per sensor-second
(game seeds 0..n-1), and the random games of ``benchmarks/negative_evidence.py``
at 0.1 with 2 cm noise (seeds 0..n-1 and the hold-out n..2n-1).  Then the
same games (Scenario 2 at 0.1, random seeds 0..n-1) with one change switched
off alone by a monkeypatch here (no setting exists): ``rim_gate`` (the rim gate
of disk entries, ``Gates.on_rim``) and ``tie_rule`` (37f9b9c: 2-point lines
rank with no fit instead of their round-off ``ssr``); ``--off`` picks from
``none,rim_gate,tie_rule`` (all by default).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

from _bench import finish, provenance, stats

from mpsensor.io import load_scenario
from mpsensor.sim import simulate
from mpsensor.sim.limits import false_alarm_limit

ROOT = Path(__file__).resolve().parent.parent
RATES = (0.0, 0.02)


def play(rate: float) -> dict:
    """One game of ``problems/large.toml`` at ``rate`` (seed of the file)."""
    sc = load_scenario(ROOT / "problems" / "large.toml")
    cfg = dataclasses.replace(sc.game, false_alarm_rate=rate)
    t0 = time.perf_counter()
    r = simulate(sc, cfg)
    wall = time.perf_counter() - t0
    m = r.summary.association.metrics
    n_steps = max(1, math.ceil(cfg.t_max / cfg.dt - 1e-9))
    return dict(
        wall_s=wall,
        terminated=bool(r.terminated),
        end_time_s=float(r.end_time),
        false_alarms=int(r.summary.false_alarms),
        expected_false_alarms=rate * sc.n_sensors * cfg.t_max,
        limit=false_alarm_limit(sc.n_sensors + sc.n_targets, n_steps),
        association_s=float(r.summary.module_time.get("association", 0.0)),
        confirmed_purity=float(m.confirmed_purity),
        false_tracks=int(m.false_tracks),
        captures=int(r.summary.captures),
    )


def _purity(games) -> dict:
    """Pooled purity of the confirmed tracks and terminations over ``games``."""
    from mpsensor.sim.network import TrackBook

    final: list = []
    orig = TrackBook.metrics

    def spy(self):
        final.append(self._labelled())
        return orig(self)

    TrackBook.metrics = spy
    num = den = only_false = term = n = 0
    try:
        for sc, cfg in games:
            r = simulate(sc, cfg)
            n, term = n + 1, term + bool(r.terminated)
            for tr in final.pop():
                if tr.confirmed is None:
                    continue
                counts: dict = {}
                for d in tr.detections:
                    if d.target is not None:
                        counts[d.target] = counts.get(d.target, 0) + 1
                if not counts:
                    only_false += 1
                    continue
                num, den = num + max(counts.values()), den + len(tr.detections)
    finally:
        TrackBook.metrics = orig
    return dict(
        games=n,
        terminated=term,
        confirmed_purity=num / den if den else 1.0,
        impure=den - num,
        scored=den,
        false_only_confirmed=only_false,
    )


def _old_score(self, h, reported, new):
    """``Associator._score`` before the tie rule of 37f9b9c: a 2-point line's
    ``ssr`` (round-off) ranks as a fit (the only change)."""
    sigma = self.settings.noise
    fit = -h.line.ssr / sigma**2 if (h.line is not None and sigma > 0) else 0.0
    kept = int(h.key in reported or (h.key - new) in reported)
    return (h.n_times, len(h.dets), -h.silent, fit, kept, -h.seq)


@contextlib.contextmanager
def switched_off(change: str):
    """One change switched off by a monkeypatch of the benchmark (no setting of
    ``AssociationSettings`` exists for either): ``"rim_gate"`` (``Gates.on_rim``
    passes every detection), ``"tie_rule"`` (:func:`_old_score`), ``"none"``."""
    from mpsensor.association.associator import Associator
    from mpsensor.association.gates import Gates

    target = {"rim_gate": (Gates, "on_rim", lambda self, entry, z: True)}
    target["tie_rule"] = (Associator, "_score", _old_score)
    if change == "none":
        yield
        return
    cls, name, repl = target[change]
    orig = getattr(cls, name)
    setattr(cls, name, repl)
    try:
        yield
    finally:
        setattr(cls, name, orig)


#: The changes :func:`purity` can switch off, one at a time.
CHANGES = ("none", "rim_gate", "tie_rule")


def _purity_sets(n: int, change: str):
    """(label, games) of :func:`purity`: with every change on, all four sets;
    with one off, the sets whose "before" figures were quoted (Scenario 2 at
    0.1, the random games of seeds 0..n-1)."""
    from negative_evidence import random_games

    sc2 = load_scenario(ROOT / "problems" / "scenario2.toml")
    for rate in (0.1, 0.02) if change == "none" else (0.1,):
        games = (
            (sc2, dataclasses.replace(sc2.game, seed=s, false_alarm_rate=rate)) for s in range(n)
        )
        yield f"scenario2 rate {rate} seeds 0-{n - 1}", games
    for lo in (0, n) if change == "none" else (0,):
        games = (
            (sc, dataclasses.replace(cfg, false_alarm_rate=0.1, measurement_noise=0.02))
            for _, sc, cfg in random_games(range(lo, lo + n))
        )
        yield f"random games rate 0.1 noise 0.02 seeds {lo}-{lo + n - 1}", games


def purity(n: int = 100, changes=CHANGES, out_path: Path | None = None, prov=None) -> dict:
    """Purity and terminations with every change on and with each of ``changes``
    switched off alone; written to ``out_path`` (default
    ``benchmarks/results/false_alarms_purity.json``)."""
    prov = provenance() if prov is None else prov
    rows: dict = {}
    for change in changes:
        with switched_off(change):
            for label, games in _purity_sets(n, change):
                row = _purity(games)
                rows.setdefault(change, {})[label] = row
                print(f"{change} off: {label}:", row, flush=True)
    result = dict(provenance=finish(prov), n_seeds=n, switched_off=rows)
    out = out_path or ROOT / "benchmarks" / "results" / "false_alarms_purity.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"written {out}")
    return result


def main(repeats: int = 3, out_path: Path | None = None, prov: dict | None = None) -> dict:
    """Play, print and write ``out_path`` (default ``benchmarks/results/false_alarms.json``)
    with the provenance ``prov`` (default: taken now)."""
    prov = provenance() if prov is None else prov
    runs: dict[float, list[dict]] = {r: [] for r in RATES}
    for k in range(repeats):
        for rate in RATES:
            row = play(rate)
            runs[rate].append(row)
            print(f"repeat {k}: rate {rate}: {row}", flush=True)
    walls = {r: [x["wall_s"] for x in runs[r]] for r in RATES}
    ratio = stats(walls[0.02])["median_s"] / stats(walls[0.0])["median_s"]
    result = dict(
        provenance=finish(prov),
        scenario="problems/large.toml",
        rates=list(RATES),
        repeats=repeats,
        runs={str(r): runs[r] for r in RATES},
        wall={str(r): stats(walls[r]) for r in RATES},
        ratio_median=ratio,
        target_ratio=3.0,
        met=bool(ratio <= 3.0 and all(x["terminated"] for x in runs[0.02])),
    )
    out = out_path or ROOT / "benchmarks" / "results" / "false_alarms.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"median wall ratio (0.02 / 0): {ratio:.2f}; written {out}")
    return result


def cli(argv: list[str] | None = None) -> None:
    """The command line (see the module docstring)."""
    args = sys.argv[1:] if argv is None else argv
    prov = provenance(None if argv is None else [__file__, *argv])
    if args[:1] == ["purity"]:
        ap = argparse.ArgumentParser(prog="false_alarms.py purity")
        ap.add_argument("n", nargs="?", type=int, default=100)
        ap.add_argument("--off", default=",".join(CHANGES), help="changes, comma-separated")
        ap.add_argument("--out", type=Path, default=None)
        a = ap.parse_args(args[1:])
        offs = tuple(a.off.split(","))
        bad = [c for c in offs if c not in CHANGES]
        if bad:
            ap.error(f"--off: one of {', '.join(CHANGES)}, got {bad[0]!r}")
        purity(a.n, offs, a.out, prov)
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("repeats", nargs="?", type=int, default=3)
    ap.add_argument("--out", type=Path, default=None, help="JSON output (default: see above)")
    a = ap.parse_args(args)
    main(a.repeats, a.out, prov)


if __name__ == "__main__":
    cli()
