"""Missed detections as evidence (issue 21): an independent refutation checker.

For each random game (``SweepSpec(n_sensors=9, n_targets=3, t_max=120)``,
no noise, no false alarms) the game is played with the associator and with
ground-truth association; every grouping after every tracker update is
recorded (a spy on ``TrackBook.refresh``).  At the first update where the
groupings differ, every track mixing targets is checked against the
sensors' recorded trajectories (``SimulationResult.sensor_states``, linear
between samples) and the detection log, not against the gates: its
least-squares line, from its first detection to the update time, is
*refuted* when it enters some sensor's disk by more than ``TOL_DEPTH`` (a
fraction of the radius) and that sensor made no detection within
``TOL_TIME`` of the entry (p_detect = 1, entry model).

Also the associator's wall time per update with and without the evidence,
each game played both ways in turn (:func:`cost`).

Run: ``PYTHONPATH=$PWD python benchmarks/negative_evidence.py [n_seeds] [--out FILE]``;
writes ``benchmarks/results/negative_evidence.json`` (with the provenance of
``_bench.provenance``).  ``--positive-only``: the grouping alone, with the
trail reporting no silent entry (the tests' switch; ``--out`` elsewhere).
``--wait-ambiguous``: the grouping with a policy switch (:func:`wait_when_ambiguous`:
no deployment on a two-time track whose newest detection another one-time
track could have taken), with each game's end times; writes
``results/negative_evidence_s31_wait.json`` unless ``--out``.  ``--first S``:
the games ``S .. S + n_seeds - 1`` (a hold-out).  ``--ties older|newer``:
the grouping alone, with each game's end times, under the tie rule
``AssociationSettings.newer_wins_ties`` (False / True; the one change);
writes ``results/negative_evidence_s32_<first>_<rule>.json`` unless ``--out``.
``--likelihood on|off``: the grouping alone, with each game's end times, with
``AssociationSettings.likelihood_ties`` on / off (the one change; with
``on`` also the associator's wall time per update both ways, over the first
50 of the games, :func:`likelihood_cost`); writes
``results/negative_evidence_s34_<first>_<on|off>.json`` unless ``--out``.
(``--ties`` runs with the default ``likelihood_ties``: on since session 35, off before.)
``--paired A B [A B ...]``: from saved ``--ties`` or ``--likelihood`` records (pairs of the same
seeds), the identical counts, the seeds gained and lost from A to B and
McNemar's exact p (:func:`paired`); writes ``results/negative_evidence_s32_paired.json``
unless ``--out``.

Session 38's run, stated before it: five more fresh blocks, ``--first 3000``
to ``3400`` (never used by this benchmark), each run once with ``100 --ties
older`` at one commit; reported alone and pooled with session 37's ten
hold-outs (1300, 2000, 2200-2400, 2500-2900), whatever they give; no block
is run again or dropped.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mpsensor.footprint import DiskFootprint
from mpsensor.sim import simulate
from mpsensor.sim.network import TrackBook
from mpsensor.sweep import SweepSpec
from mpsensor.sweep.games import make_game

TOL_DEPTH = 1e-3  # of the radius
TOL_TIME = 1e-2  # s
PRIOR = "restricted"  # the issue's games (the earlier studies' prior)
OUT = Path(__file__).resolve().parent / "results" / "negative_evidence.json"


@dataclass(frozen=True)
class Silence:
    """A disk entry a line implies that its sensor did not report."""

    sensor: int
    entry: float  # s
    duration: float  # s inside
    depth: float  # m, deepest


def _key(e):
    return (str(e.kind), e.time, e.position, e.sensor, e.target, e.sensor_position)


def spied_games(scenario, config):
    """(tracker result, truth result, tracker log, truth log); a log is a list of
    (now, partition, {track id: Track}) after every refresh."""
    logs: dict[int, list] = {}
    orig = TrackBook.refresh

    def spy(self, update, now):
        out = orig(self, update, now)
        part = frozenset(
            frozenset((d.time, d.position, d.sensor) for d in rec.track.detections)
            for rec in self.live.values()
        )
        logs.setdefault(id(self), []).append(
            (now, part, {k: r.track for k, r in self.live.items()})
        )
        return out

    TrackBook.refresh = spy
    try:
        a = simulate(scenario, dataclasses.replace(config, association="tracker"))
        la = logs.pop(next(iter(logs))) if logs else []
        b = simulate(scenario, dataclasses.replace(config, association="truth"))
        lb = logs.pop(next(iter(logs))) if logs else []
    finally:
        TrackBook.refresh = orig
    return a, b, la, lb


def line_of(times, points):
    """Least-squares constant-velocity line (tc, p0, v) through detections."""
    t = np.asarray(times, float)
    z = np.asarray(points, float).reshape(-1, 2)
    tc = float(t.mean())
    dt = t - tc
    v = (dt @ (z - z.mean(axis=0))) / float(dt @ dt)
    return tc, z.mean(axis=0), v


def silences(line, t0, t1, times, positions, radii, reports):
    """The disk entries of ``line`` in ``(t0, t1]`` that no detection reported.

    Parameters
    ----------
    line : (tc, p0 (2,), v (2,))
    times : ndarray (T,), positions : ndarray (T, N, 2)
        The sensors' recorded positions (linear between samples).
    radii : sequence of float (N,)
    reports : dict sensor -> ndarray of detection times of that sensor
    """
    tc, p0, v = line
    out: list[Silence] = []
    k0 = max(0, int(np.searchsorted(times, t0, side="right")) - 1)
    k1 = min(len(times) - 1, int(np.searchsorted(times, t1, side="left")))
    for i, r in enumerate(radii):
        fp = DiskFootprint(float(r))
        spans = []  # (t_in, t_out, min distance)
        for k in range(k0, k1):
            a, b = max(times[k], t0), min(times[k + 1], t1)
            if b <= a:
                continue
            w = (np.array([a, b]) - times[k]) / (times[k + 1] - times[k])
            c = positions[k, i] + w[:, None] * (positions[k + 1, i] - positions[k, i])
            q = p0 + np.outer(np.array([a, b]) - tc, v)
            d0, d1 = q[0] - c[0], q[1] - c[1]
            iv = fp.inside_interval(d0, d1)
            if iv is None:
                continue
            e = d1 - d0
            s = float(np.clip(-(d0 @ e) / (e @ e), iv[0], iv[1])) if e @ e > 0 else iv[0]
            dmin = float(np.hypot(*(d0 + s * e)))
            ti, to = a + iv[0] * (b - a), a + iv[1] * (b - a)
            if spans and abs(spans[-1][1] - ti) < 1e-9:
                spans[-1] = (spans[-1][0], to, min(spans[-1][2], dmin))
            else:
                spans.append((ti, to, dmin))
        for ti, to, dmin in spans:
            if ti <= t0 + TOL_TIME or r - dmin <= TOL_DEPTH * r:
                continue  # inside at the start (entered earlier), or grazing
            rep = reports.get(i, np.empty(0))
            if not np.any(np.abs(rep - ti) <= TOL_TIME):
                out.append(Silence(i, ti, to - ti, r - dmin))
    return out


def refuted_tracks(result, tracks, now):
    """The tracks (Track records) refuted by a silent disk entry: [(track, silences)]."""
    times = np.asarray(result.times)
    pos = np.asarray(result.sensor_states)[:, :, :2]
    radii = [s.radius for s in result.scenario.sensors]
    reports: dict[int, list[float]] = {}
    for e in result.events_of("detect"):
        reports.setdefault(int(e.sensor), []).append(float(e.time))
    rep = {i: np.array(v) for i, v in reports.items()}
    out = []
    for tr in tracks:
        ts = [d.time for d in tr.detections]
        if max(ts) - min(ts) <= 1e-9:
            continue
        line = line_of(ts, [d.position for d in tr.detections])
        sil = silences(line, min(ts), now, times, pos, radii, rep)
        if sil:
            out.append((tr, sil))
    return out


def random_games(seeds):
    spec = SweepSpec(
        n_sensors=(9,), n_targets=(3,), seeds=tuple(seeds), t_max=(120.0,), target_prior=(PRIOR,)
    )
    for params in spec.games():
        cfg = params.game_config()
        yield params.seed, make_game(params), cfg


def check_game(sc, cfg):
    """(identical, refutable silences at the first departure or [], end times)."""
    a, b, la, lb = spied_games(sc, cfg)
    same = [_key(e) for e in a.events] == [_key(e) for e in b.events]
    if same:
        return True, [], (a.end_time, b.end_time)
    at = next((k for k, (x, y) in enumerate(zip(la, lb, strict=False)) if x[1] != y[1]), None)
    if at is None:
        return False, [], (a.end_time, b.end_time)
    now, _, tracks = la[at]
    # with the tracker's own log for the targets of its detections
    tmap = {(e.time, e.position, e.sensor): e.target for e in a.events_of("detect")}
    mixed = [
        tr
        for tr in tracks.values()
        if len({tmap.get((d.time, d.position, d.sensor)) for d in tr.detections}) > 1
    ]
    return False, refuted_tracks(a, mixed, now), (a.end_time, b.end_time)


def _clocked(fn, clocks: dict, state: dict, key: str = "update", count: str = "n", after=None):
    """``fn`` (a method) timed into ``clocks[state["on"]][key]``, its calls
    counted in ``[count]``; ``after(self)`` after each call."""

    def clocked(self, *args):
        c = clocks[state["on"]]
        t = time.perf_counter()
        try:
            return fn(self, *args)
        finally:
            c[key] += time.perf_counter() - t
            c[count] += 1
            if after is not None:
                after(self)

    return clocked


def _per_update(c: dict) -> dict:
    """The updates, their time and the time per update of a clock of :func:`_clocked`."""
    return dict(
        updates=c["n"],
        update_s=round(c["update"], 4),
        ms_per_update=round(1e3 * c["update"] / max(c["n"], 1), 3),
    )


def cost(n: int = 100) -> dict:
    """Wall time of the associator per update (``update`` calls), with and
    without the negative evidence, over the tracker's games; and of the
    trail's calls alone.  Each game is played both ways in turn (without
    first in even games, with first in odd ones), so that both settings meet
    the same load (their ratio is what
    a loaded machine leaves comparable)."""
    from mpsensor.association import Associator
    from mpsensor.sim.network import SensorTrail

    clocks = {on: {"update": 0.0, "n": 0, "trail": 0.0, "calls": 0} for on in (False, True)}
    state = {"on": False}
    up, call, init = Associator.update, SensorTrail.__call__, Associator.__init__

    timed_update = _clocked(up, clocks, state)
    timed_call = _clocked(call, clocks, state, "trail", "calls")

    def plain_init(self, settings, silence=None, _init=init):
        _init(self, settings, silence if state["on"] else None)

    Associator.update, SensorTrail.__call__ = timed_update, timed_call
    Associator.__init__ = plain_init
    try:
        for k, (_, sc, cfg) in enumerate(random_games(range(n))):
            for on in (False, True) if k % 2 == 0 else (True, False):
                state["on"] = on
                simulate(sc, dataclasses.replace(cfg, association="tracker"))
    finally:
        Associator.update, SensorTrail.__call__, Associator.__init__ = up, call, init
    out = {}
    for on, c in clocks.items():
        out["with" if on else "without"] = dict(
            **_per_update(c),
            trail_calls=c["calls"],
            us_per_trail_call=round(1e6 * c["trail"] / max(c["calls"], 1), 1),
        )
    w, wo = out["with"], out["without"]
    out["ratio_with_over_without"] = (
        round(w["update_s"] / wo["update_s"], 3) if wo["update_s"] else None
    )
    print(out)
    return out


def main(n: int = 100, *, ends_too: bool = False, first: int = 0) -> dict:
    t0 = time.perf_counter()
    identical, departures, refutable, end_times = 0, [], [], {}
    for seed, sc, cfg in random_games(range(first, first + n)):
        same, ref, ends = check_game(sc, cfg)
        end_times[seed] = [round(ends[0], 4), round(ends[1], 4)]
        identical += same
        if not same:
            departures.append(seed)
            if ref:
                refutable.append(seed)
                for tr, sil in ref:
                    for s in sil:
                        print(
                            f"seed {seed}: track {tr.id} sensor {s.sensor + 1} entry "
                            f"{s.entry:.2f} s, {s.duration:.1f} s inside, {s.depth:.3f} m deep; "
                            f"ends {ends[0]:.1f} s vs truth {ends[1]:.1f} s"
                        )
    out = dict(
        games=n,
        seeds=[first, first + n - 1],
        identical=identical,
        departures=departures,
        refutable=refutable,
        wall_s=round(time.perf_counter() - t0, 1),
    )
    print(out)
    if ends_too:  # per seed: [tracker, truth] end time, s
        out["end_times"] = end_times
    return out


def likelihood_cost(n: int, first: int) -> dict:
    """Wall time of ``Associator.update`` with and without ``likelihood_ties``
    over the tracker's games ``first .. first + n - 1``, each game played both
    ways in turn (off first in even games), and the silence calls the
    likelihood's survival grid made."""
    from _bench import association_fields

    from mpsensor.association import Associator

    clocks = {on: {"update": 0.0, "n": 0} for on in (False, True)}
    state = {"on": False}
    up = Associator.update
    calls = {"survival": 0}

    def survival_calls(self):
        if self._survival is not None:
            calls["survival"] += self._survival.calls
            self._survival.calls = 0

    Associator.update = _clocked(up, clocks, state, after=survival_calls)
    try:
        for k, (_, sc, cfg) in enumerate(random_games(range(first, first + n))):
            for on in (False, True) if k % 2 == 0 else (True, False):
                state["on"] = on
                with association_fields(likelihood_ties=on):
                    simulate(sc, dataclasses.replace(cfg, association="tracker"))
    finally:
        Associator.update = up
    out = {}
    for on, c in clocks.items():
        out["on" if on else "off"] = _per_update(c)
    out["survival_silence_calls"] = calls["survival"]
    out["ratio_on_over_off"] = round(out["on"]["update_s"] / out["off"]["update_s"], 3)
    print(out)
    return out


def paired(a: dict, b: dict) -> dict:
    """Two ``--ties`` (or two ``--likelihood``) records of the same seeds:
    identical counts, the seeds identical under ``b`` only (gained) and under
    ``a`` only (lost), McNemar's exact p (:func:`mpsensor.stats.mcnemar_exact`)."""
    from mpsensor.stats import mcnemar_exact

    ga, gb = a["grouping"], b["grouping"]
    if ga["seeds"] != gb["seeds"]:
        raise ValueError(f"seeds: must be the same, got {ga['seeds']} and {gb['seeds']}")
    seeds = range(ga["seeds"][0], ga["seeds"][1] + 1)
    same_a = [s not in ga["departures"] for s in seeds]
    same_b = [s not in gb["departures"] for s in seeds]
    test = mcnemar_exact(same_a, same_b)
    return dict(
        seeds=ga["seeds"],
        rules=[_rule(a), _rule(b)],
        identical=[ga["identical"], gb["identical"]],
        refutable=[ga["refutable"], gb["refutable"]],
        gained=sorted(set(ga["departures"]) - set(gb["departures"])),
        lost=sorted(set(gb["departures"]) - set(ga["departures"])),
        mcnemar_exact_p=round(test.p_value, 4),
        commits=[a["provenance"].get("commit"), b["provenance"].get("commit")],
    )


def _rule(record: dict) -> str:
    """The one change a record was made under (``--ties`` or ``--likelihood``)."""
    if "likelihood_ties" in record:
        return f"likelihood_ties={record['likelihood_ties']}"
    return f"newer_wins_ties={record.get('newer_wins_ties')}"


def pooled_p(gained: int, lost: int) -> float:
    """McNemar's exact p of ``gained`` and ``lost`` discordant pairs."""
    from mpsensor.stats import mcnemar_exact

    a = [True] * lost + [False] * gained
    return round(mcnemar_exact(a, [not x for x in a]).p_value, 4)


def _times(track) -> list[float]:
    """A track's distinct detection times, s (within 1e-9)."""
    out: list[float] = []
    for t in sorted(d.time for d in track.detections):
        if not out or t - out[-1] > 1e-9:
            out.append(t)
    return out


def ambiguous(game, tid: int) -> bool:
    """Whether live track ``tid`` of two detection times has a newest detection
    that another live track of one detection time could have taken as well:
    within the settings' speed annulus (``speed_min``, ``speed_max``, plus 3
    noise deviations) of that track's detection.  Only what the network
    knows: its live tracks and the association settings."""
    rec = game.live_tracks[tid]
    if len(_times(rec.track)) != 2:
        return False
    st = game.book.settings
    new = max(rec.track.detections, key=lambda d: d.time)
    for other, orec in game.live_tracks.items():
        if other == tid or len(_times(orec.track)) != 1:
            continue
        d0 = orec.track.detections[0]
        dt = new.time - d0.time
        if dt <= 0:
            continue
        dist = float(np.hypot(new.position[0] - d0.position[0], new.position[1] - d0.position[1]))
        lo, hi = st.speed_min * dt * (1 - 1e-9), st.speed_max * dt * (1 + 1e-9)
        if lo - 3 * st.noise <= dist <= hi + 3 * st.noise:  # the associator's rounding
            return True
    return False


def wait_when_ambiguous() -> dict:
    """The policy switch ``--wait-ambiguous``: no deployment for a partially
    observed track that :func:`ambiguous` flags; it is decided again at its
    next detection time.  Patches ``Decisions.decide`` (a benchmark switch,
    not a game setting); returns the counter of deferred decisions."""
    from mpsensor.sim.decisions import Decisions
    from mpsensor.sim.records import TargetMode

    count = {"deferred": 0}
    orig = Decisions.decide

    def decide(self, tracks, _orig=orig):
        keep = []
        for tid in tracks:
            rec = self.g.live_tracks.get(tid)
            if (
                rec is not None
                and rec.mode is TargetMode.PARTIALLY_OBSERVED
                and ambiguous(self.g, tid)
            ):
                count["deferred"] += 1
                continue
            keep.append(tid)
        _orig(self, keep)

    Decisions.decide = decide
    return count


def cli(argv: list[str] | None = None) -> dict:
    """The command line: ``[n_seeds] [--out FILE]``; writes the JSON record."""
    # here: the tests import this module as a package's
    from _bench import association_fields, finish, provenance

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n_seeds", nargs="?", type=int, default=100)
    ap.add_argument("--out", type=Path, default=None, help=f"JSON output (default {OUT})")
    ap.add_argument(
        "--positive-only",
        action="store_true",
        help="the grouping without the missed-detection evidence (no cost part)",
    )
    ap.add_argument(
        "--first",
        type=int,
        default=0,
        help="the first game seed (default 0; a hold-out: 1300 and on); the cost part plays 0..n-1",
    )
    ap.add_argument(
        "--wait-ambiguous",
        action="store_true",
        help="the policy defers deploying on an ambiguous two-time track (no cost part)",
    )
    ap.add_argument(
        "--ties",
        choices=("older", "newer"),
        default=None,
        help="the grouping under this tie rule (newer_wins_ties False / True; no cost part)",
    )
    ap.add_argument(
        "--likelihood",
        choices=("on", "off"),
        default=None,
        help="the grouping with likelihood_ties on / off (the one change; with the "
        "association's wall time per update both ways)",
    )
    ap.add_argument("--paired", nargs="+", type=Path, default=None, metavar="JSON")
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    if a.paired is not None:
        docs = [json.loads(p.read_text()) for p in a.paired]
        rows = [paired(x, y) for x, y in zip(docs[::2], docs[1::2], strict=True)]
        if len(rows) > 1:  # all the pairs pooled (disjoint seeds)
            g, lo = sum(len(r["gained"]) for r in rows), sum(len(r["lost"]) for r in rows)
            pooled = dict(
                games=sum(r["seeds"][1] - r["seeds"][0] + 1 for r in rows),
                identical=[sum(r["identical"][k] for r in rows) for k in (0, 1)],
                gained=g,
                lost=lo,
                mcnemar_exact_p=pooled_p(g, lo),
            )
            rows.append({"pooled": pooled})
        for row in rows:
            print(row)
        record = {"provenance": finish(prov), "paired": rows}
        out = a.out or OUT.with_name("negative_evidence_s32_paired.json")
        out.write_text(json.dumps(record, indent=1) + "\n")
        print(f"written {out}")
        return record
    if a.likelihood is not None:
        on = a.likelihood == "on"
        with association_fields(likelihood_ties=on):
            grouping = main(a.n_seeds, ends_too=True, first=a.first)
        record = dict(
            likelihood_ties=on,
            grouping=grouping,
            cost=likelihood_cost(min(a.n_seeds, 50), a.first) if on else None,
        )
        record = {"provenance": finish(prov), "prior": PRIOR, **record}
        out = a.out or OUT.with_name(f"negative_evidence_s34_{a.first}_{a.likelihood}.json")
        out.write_text(json.dumps(record, indent=1) + "\n")
        print(f"written {out}")
        return record
    if a.ties is not None:
        with association_fields(newer_wins_ties=a.ties == "newer"):
            grouping = main(a.n_seeds, ends_too=True, first=a.first)
        record = dict(newer_wins_ties=a.ties == "newer", grouping=grouping)
        record = {"provenance": finish(prov), "prior": PRIOR, **record}
        out = a.out or OUT.with_name(f"negative_evidence_s32_{a.first}_{a.ties}.json")
        out.write_text(json.dumps(record, indent=1) + "\n")
        print(f"written {out}")
        return record
    if a.wait_ambiguous:
        deferred = wait_when_ambiguous()
        record = dict(
            wait_ambiguous=True,
            grouping=main(a.n_seeds, ends_too=True, first=a.first),
            deferred=deferred,
        )
        record = {"provenance": finish(prov), "prior": PRIOR, **record}
        out = a.out or OUT.with_name("negative_evidence_s31_wait.json")
        out.write_text(json.dumps(record, indent=1) + "\n")
        print(f"written {out}")
        return record
    if a.positive_only:  # the one change: the trail reports no silent entry
        from mpsensor.sim.network import SensorTrail

        SensorTrail.__call__ = lambda self, line, t0, t1: 0
        SensorTrail.counts = lambda self, lines, t0, t1: np.zeros(len(lines), dtype=int)
        record = dict(positive_evidence_only=True, grouping=main(a.n_seeds, first=a.first))
    else:
        record = dict(grouping=main(a.n_seeds, first=a.first), cost=cost(a.n_seeds))
    record = {"provenance": finish(prov), "prior": PRIOR, **record}
    out = a.out or OUT
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(record, indent=1) + "\n")
    print(f"written {out}")
    return record


if __name__ == "__main__":
    cli()
