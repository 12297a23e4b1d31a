"""Impure confirmed tracks of ``benchmarks/tracking.py``'s streams, listed (issue 21).

For each stream of a setting (``_streams.make_stream``) the associator runs
as the game builds it (``_trackers.run_associator``'s loop) and its
confirmed tracks (those ``assoc_conf`` scores) are checked against the
truth: every track whose detections are not all one target's is printed
with its detections (time, sensor, true target, leg), its confirmation
time and the associator's changes to it.  The same streams go through
Stone Soup (``gnn``, ``jpda``, the tuning of a saved run) and purity is
computed for every tracker by one function, :func:`purities`, two ways:
the tracking table's (the mean over tracks of each track's purity,
:func:`mpsensor.association.mot_metrics`) and pooled over detections (the
dominant target's detections over all the tracks' detections).

``--off RULE`` switches one rule of the associator off alone (the one-change
experiment): ``tie_rule`` and ``rim_gate`` (``false_alarms.switched_off``),
``silence`` (no silence model), ``manoeuvres`` (one straight leg per track:
``AssociationSettings.manoeuvres`` off), ``provisional`` (provisional legs
off), ``bridge`` (no bridge legs: :func:`mpsensor.association.legs.bridge`
never within reach), ``bridge_stay`` (a bridge's odds without the silence of
the old line continued, ``n_stay = 0``: with ``p_detect = 1`` that silence
alone makes them infinite), ``none``.  Under the rule off the table's other
metrics of ``assoc`` and ``assoc_conf`` (``_trackers.run``) are printed too.

Run: ``PYTHONPATH=$PWD python benchmarks/tracking_purity.py [--settings S]
[--seeds A B] [--off RULE] [--stonesoup] [--quiet]``; prints, and with
``--out FILE`` writes the counts as JSON (through ``_bench``).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from _bench import finish, provenance  # noqa: E402
from _streams import StreamSpec, make_stream  # noqa: E402
from _trackers import SSParams, _steps, record_sensors, run, run_stonesoup  # noqa: E402
from tracking import METRICS, _summary, _values  # noqa: E402

from mpsensor.association import Associator, mot_metrics  # noqa: E402
from mpsensor.sim.network import TrackBook  # noqa: E402

RULES = (
    "none",
    "tie_rule",
    "rim_gate",
    "silence",
    "manoeuvres",
    "provisional",
    "bridge",
    "bridge_stay",
)


def _counts(tr) -> dict:
    out: dict = {}
    for d in tr.detections:
        if d.target is not None:
            out[d.target] = out.get(d.target, 0) + 1
    return out


def purities(tracks) -> dict:
    """Purity of ``tracks`` (detections labelled with their truth) two ways, and
    the impure ones.

    Returns
    -------
    dict
        ``track_mean``: the tracking table's purity (:func:`mot_metrics`:
        mean over the tracks with >= 2 detections holding one of a target);
        ``pooled``: the dominant targets' detections over those tracks'
        detections; ``n_tracks``, ``n_impure``, ``dets``, ``foreign`` (the
        detections not of their track's dominant target).
    """
    m = mot_metrics([], list(tracks), [d for tr in tracks for d in tr.detections])
    num = den = impure = 0
    for tr in tracks:
        c = _counts(tr)
        if not c or len(tr.detections) < 2:
            continue
        num, den = num + max(c.values()), den + len(tr.detections)
        impure += max(c.values()) < len(tr.detections)
    n = sum(1 for tr in tracks if _counts(tr) and len(tr.detections) >= 2)
    return dict(
        track_mean=m.purity,
        pooled=num / den if den else 1.0,
        n_tracks=n,
        n_impure=impure,
        dets=den,
        foreign=den - num,
    )


@contextlib.contextmanager
def rule_off(rule: str):
    """The associator with ``rule`` switched off alone (module docstring); yields
    a function ``TrackBook -> None`` that applies the settings part."""
    from false_alarms import switched_off

    def book_rule(book: TrackBook) -> None:
        s = book.settings
        if rule == "manoeuvres":
            book.settings = dataclasses.replace(s, manoeuvres=False, provisional_legs=False)
        elif rule == "provisional":
            book.settings = dataclasses.replace(s, provisional_legs=False)
        silence = None if rule == "silence" else book.trail
        book.tracker = Associator(book.settings, silence=silence)

    if rule in ("tie_rule", "rim_gate"):
        with switched_off(rule):
            yield book_rule
    elif rule in ("bridge", "bridge_stay"):
        with _patched(rule):
            yield book_rule
    else:
        yield book_rule


@contextlib.contextmanager
def _patched(rule: str):
    """``bridge``: no bridge is within reach; ``bridge_stay``: a bridge's odds
    (``point.start`` set) with ``n_stay = 0`` (monkeypatches of
    :mod:`mpsensor.association.manoeuvre`'s names)."""
    from mpsensor.association import manoeuvre

    name = "bridge" if rule == "bridge" else "odds"
    orig = getattr(manoeuvre, name)

    def no_bridge(gates, old, new, t_last, t_first):
        return dataclasses.replace(orig(gates, old, new, t_last, t_first), ok=False)

    def odds(point, side, p_detect, n_change, n_stay, entered):
        stay = 0 if point.start is not None else n_stay
        return orig(point, side, p_detect, n_change, stay, entered)

    setattr(manoeuvre, name, no_bridge if rule == "bridge" else odds)
    try:
        yield
    finally:
        setattr(manoeuvre, name, orig)


def play(stream, book_rule, everything: bool = False) -> tuple[list, dict]:
    """The associator on ``stream`` (``_trackers.run_associator``'s loop): (its
    confirmed tracks labelled with the truth, track id -> its changes);
    ``everything``: its tracks with >= 2 detection times too (those ``assoc``
    scores: a track with one time never has an estimate)."""
    sc, fld = stream.scenario, stream.fld
    book = TrackBook(sc, sc.game)
    book_rule(book)
    turns = list(fld.sensor_turns(0.0, fld.t_max + 1.0))
    log: dict = {}
    for t, batch in _steps(stream):
        record_sensors(book.trail, fld, turns, t)
        up, _ = book.update(batch, t) if batch else book.advance(t)
        for c in up.changes:
            log.setdefault(c.track, []).append((round(t, 3), str(c.event), c.detail))
    tracks = [
        tr
        for tr in book._labelled()
        if tr.confirmed is not None or (everything and tr.n_times >= 2)
    ]
    return tracks, log


def describe(tr, log: dict) -> str:
    """One impure track: its detections (time, sensor, target, leg) and changes."""
    leg_of = {}
    for k, leg in enumerate(tr.legs):
        for d in leg.detections:
            leg_of[(d.time, d.sensor)] = k
    dets = " ".join(
        f"{d.time:.2f}/s{d.sensor}/T{d.target}/L{leg_of.get((d.time, d.sensor), 0)}"
        for d in tr.detections
    )
    ends = ["-" if lg.end is None else f"{lg.end:.2f}" for lg in tr.legs]
    legs = " ".join(f"[{lg.start:.2f},{e}]" for lg, e in zip(tr.legs, ends, strict=True))
    ev = "; ".join(f"{t} {e}{' (' + w + ')' if w else ''}" for t, e, w in log.get(tr.id, []))
    return (
        f"  track {tr.id} confirmed {'-' if tr.confirmed is None else f'{tr.confirmed:.2f}'}"
        f" counts {_counts(tr)} legs {legs or '1'}\n"
        f"    dets {dets}\n    changes {ev}"
    )


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--settings", default="entry/fa0/sd0/cross,scan/fa0/sd0/cross")
    ap.add_argument("--seeds", type=int, nargs=2, default=(1000, 1039), metavar=("A", "B"))
    ap.add_argument("--off", default="none", choices=RULES)
    ap.add_argument("--stonesoup", action="store_true", help="also gnn and jpda")
    ap.add_argument("--params-from", default="benchmarks/results/tracking.json")
    ap.add_argument("--quiet", action="store_true", help="counts only")
    ap.add_argument("--all", action="store_true", help="tentative tracks too (assoc's)")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    saved = json.loads(Path(a.params_from).read_text())["stonesoup_params"]
    params = {k: SSParams(**v) for k, v in saved.items()}
    rows = {}
    for name in a.settings.split(","):
        model, fa, sd, motion = name.split("/")
        spec = StreamSpec(model=model, fa_rate=float(fa[2:]), noise=float(sd[2:]), motion=motion)
        assert spec.name == name, (spec.name, name)
        pooled: dict = {"assoc_conf": []}
        if a.stonesoup:
            pooled |= {"gnn": [], "jpda": []}
        impure_seeds = []
        table: dict = {"assoc": [], "assoc_conf": []}
        with rule_off(a.off) as book_rule:
            for seed in range(a.seeds[0], a.seeds[1] + 1):
                st = make_stream(spec, seed)
                if a.off in ("silence", "manoeuvres", "provisional"):
                    pass  # settings rules: _trackers.run builds its own book
                else:
                    for kind in table:
                        table[kind].append(_values(run(st, kind), st.fld.n_targets))
                tracks, log = play(st, book_rule, a.all)
                pooled["assoc_conf"].append(tracks)
                bad = [tr for tr in tracks if len(_counts(tr)) > 1]
                if bad:
                    impure_seeds.append(seed)
                    if not a.quiet:
                        print(f"{name} seed {seed}:")
                        for tr in bad:
                            print(describe(tr, log))
        if a.stonesoup:
            for seed in range(a.seeds[0], a.seeds[1] + 1):
                st = make_stream(spec, seed)
                for kind in ("gnn", "jpda"):
                    pooled[kind].append(_ss_tracks(st, kind, params[f"{model}/{kind}"]))
        rows[name] = {k: _stream_mean(v) for k, v in pooled.items()}
        rows[name]["impure_seeds"] = impure_seeds
        rows[name]["metrics"] = {
            k: {m: _summary([r[m] for r in v]) for m in METRICS} for k, v in table.items() if v
        }
        print(f"{name} off={a.off} seeds {a.seeds[0]}-{a.seeds[1]}:")
        for k, v in rows[name].items():
            print(f"  {k}: {v}")
    doc = dict(seeds=list(a.seeds), off=a.off, results=rows, provenance=finish(prov))
    if a.out:
        Path(a.out).write_text(json.dumps(doc, indent=1, default=float))
        print(f"wrote {a.out}")
    return doc


def _stream_mean(per_stream: list) -> dict:
    """The table's purity (mean over streams of each stream's track mean) and
    the pooled one over all streams, with the counts."""
    if not per_stream or isinstance(per_stream[0], int):
        return per_stream
    each = [purities(tracks) for tracks in per_stream]
    dets = sum(e["dets"] for e in each)
    return dict(
        table=sum(e["track_mean"] for e in each) / len(each),
        pooled=1.0 - sum(e["foreign"] for e in each) / dets if dets else 1.0,
        tracks=sum(e["n_tracks"] for e in each),
        impure=sum(e["n_impure"] for e in each),
        dets=dets,
        foreign=sum(e["foreign"] for e in each),
    )


def _ss_tracks(stream, kind: str, p: SSParams) -> list:
    """Stone Soup's scored tracks on ``stream`` (``_trackers.run_stonesoup``)."""
    captured: list = []
    import _trackers

    orig = _trackers.mot_metrics

    def spy(frames, tracks, dets, **kw):
        captured.extend(tracks)
        return orig(frames, tracks, dets, **kw)

    _trackers.mot_metrics = spy
    try:
        run_stonesoup(stream, kind, p)
    finally:
        _trackers.mot_metrics = orig
    return captured


if __name__ == "__main__":
    main()
