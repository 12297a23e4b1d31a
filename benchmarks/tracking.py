"""This project's associator against Stone Soup on the same detection streams (issue 21).

Streams: ``benchmarks/_streams.py`` (field, detection models, motions).
Trackers and scoring: ``benchmarks/_trackers.py`` (every tracker scored by
:func:`mpsensor.association.mot_metrics`: OSPA and GOSPA with c = 1 m,
p = 2, GOSPA alpha = 2; purity, completeness, identity switches,
fragmentations).

Stone Soup (the optional extra ``tracking``: ``pip install '.[tracking]'``):
a constant-velocity Kalman filter (``CombinedLinearGaussianTransitionModel``
of two ``ConstantVelocity(q)``, ``LinearGaussian`` measurements with
R = max(noise, r_floor)^2 I, ``KalmanPredictor``/``KalmanUpdater``), the
``MultiMeasurementInitiator`` (prior: position from the first detection,
velocity 0 +- v_max; its own GNN on a Mahalanobis ``DistanceHypothesiser``)
and the ``UpdateTimeDeleter``;

- ``gnn``: ``MultiTargetTracker`` + ``GNNWith2DAssignment`` on a
  ``DistanceHypothesiser(Mahalanobis, missed_distance=gate)``;
- ``jpda``: ``MultiTargetMixtureTracker`` + ``JPDA`` on a
  ``PDAHypothesiser(prob_detect, clutter_spatial_density)``, the density
  the expected false alarms per step over L^2 (floor 1e-3 / L^2).

Tuning (a fit, stated in the JSON): per detection model and Stone Soup
tracker, a grid over ``q``, the gate (GNN) or ``prob_detect`` (JPDA),
``min_points`` and the deleter's ``hold`` time, chosen by the lowest mean
GOSPA on tuning streams (seeds from ``TUNE_SEED``, false alarms 0.02,
noise 0.02 m, half straight, half manoeuvring); the report uses seeds
0..N-1 (hold-out).

Run: ``PYTHONPATH=$PWD python benchmarks/tracking.py [--streams N] [--quick]
[--settings SUBSTR] [--trackers assoc,gnn,...]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from _bench import finish, provenance  # noqa: E402
from _streams import FIELD, StreamSpec, make_stream  # noqa: E402
from _trackers import FRAME_DT, STEP_DT, SSParams, run  # noqa: E402

TRACKERS = ("assoc", "assoc_conf", "assoc_noneg", "gnn", "jpda")
EXTRA = (  # on request
    "assoc_bridge",
    "assoc_conf_bridge",
    "assoc_prov",
    "assoc_conf_prov",
    "assoc_noprov",
    "assoc_conf_noprov",
)
MODELS = ("entry", "scan")
FA_RATES = (0.0, 0.02, 0.1)
NOISES = (0.0, 0.02)
MOTIONS = ("cross", "manoeuvre")
TUNE_SEED = 100_000
METRICS = ("ospa", "gospa", "purity", "completeness", "switches_per_target", "fragmentations")
_Q = (1e-4, 1e-3, 1e-2, 1e-1)
GRID = {  # per detection model and Stone Soup tracker
    ("entry", "gnn"): dict(q=_Q, gate=(3.0, 5.0), min_points=(2, 3), hold=(5.0, 15.0, 30.0)),
    ("entry", "jpda"): dict(
        q=_Q, prob_detect=(0.3, 0.8), min_points=(2, 3), hold=(5.0, 15.0, 30.0)
    ),
    ("scan", "gnn"): dict(q=_Q, gate=(3.0, 5.0), min_points=(2, 3), hold=(2.0, 5.0, 15.0)),
    ("scan", "jpda"): dict(q=_Q, prob_detect=(0.3, 0.8), min_points=(2, 3), hold=(2.0, 5.0, 15.0)),
}


def settings() -> list[StreamSpec]:
    """The 24 settings: 2 models x 3 false-alarm rates x 2 noises x 2 motions."""
    return [
        StreamSpec(model=m, fa_rate=f, noise=s, motion=mo)
        for m, f, s, mo in itertools.product(MODELS, FA_RATES, NOISES, MOTIONS)
    ]


def _values(res, n_targets: int) -> dict[str, float]:
    m = res.metrics
    return {
        "ospa": m.ospa,
        "gospa": m.gospa,
        "purity": m.purity,
        "completeness": m.completeness,
        "switches_per_target": m.id_switches / n_targets,
        "fragmentations": float(m.fragmentations),
        "ms_per_update": res.ms_per_batch,
    }


def _summary(vals: list[float]) -> dict[str, float]:
    """Mean and a 95 % t interval (half-width) over streams."""
    a = np.asarray(vals, dtype=float)
    n = a.size
    if n < 2:
        return {"mean": float(a.mean()) if n else math.nan, "ci95": math.nan, "n": n}
    from scipy.stats import t as student

    half = float(student.ppf(0.975, n - 1) * a.std(ddof=1) / math.sqrt(n))
    return {"mean": float(a.mean()), "ci95": half, "n": n}


def tune(n_streams: int, trackers: list[str], models=MODELS) -> tuple[dict, dict]:
    """(best SSParams per (model, tracker), the full grid's scores)."""
    best: dict = {}
    scores: dict = {}
    for model in models:
        specs = [StreamSpec(model=model, fa_rate=0.02, noise=0.02, motion=mo) for mo in MOTIONS]
        streams = [
            make_stream(spec, TUNE_SEED + s) for spec in specs for s in range(n_streams // 2)
        ]
        for tr in trackers:
            if (model, tr) not in GRID:
                continue
            grid = GRID[(model, tr)]
            keys = list(grid)
            rows = []
            for combo in itertools.product(*(grid[k] for k in keys)):
                p = SSParams(**dict(zip(keys, combo, strict=True)))
                g = float(np.mean([run(st, tr, {tr: p}).metrics.gospa for st in streams]))
                rows.append((g, p))
            rows.sort(key=lambda r: r[0])
            best[(model, tr)] = rows[0][1]
            scores[f"{model}/{tr}"] = [{"gospa": g, **dataclasses.asdict(p)} for g, p in rows]
            print(
                f"tuned {model}/{tr}: {dataclasses.asdict(rows[0][1])} gospa {rows[0][0]:.4f}"
                f" ({len(rows)} values x {len(streams)} streams)",
                flush=True,
            )
    return best, scores


def _stonesoup_version() -> str | None:
    try:
        import stonesoup
    except ImportError:
        return None
    return stonesoup.__version__


def _stamp(doc: dict, key: str):
    """A provenance field of a saved run: ``doc["provenance"][key]`` (runs since the
    migration to ``_bench``), else the older top-level ``doc[key]``."""
    return doc.get("provenance", {}).get(key, doc.get(key))


def evaluate(specs, trackers, n_streams: int, params: dict, fld=FIELD, seed0: int = 0) -> dict:
    """Every tracker on the same streams of every setting (seeds ``seed0`` ..
    ``seed0 + n_streams - 1``): per-setting summaries."""
    out = {}
    for spec in specs:
        per = {tr: {k: [] for k in (*METRICS, "ms_per_update")} for tr in trackers}
        t0 = time.perf_counter()
        for seed in range(seed0, seed0 + n_streams):
            st = make_stream(spec, seed, fld)
            for tr in trackers:
                p = {tr: params[(spec.model, tr)]} if (spec.model, tr) in params else None
                for k, v in _values(run(st, tr, p), FIELD.n_targets).items():
                    per[tr][k].append(v)
        out[spec.name] = {
            "spec": dataclasses.asdict(spec),
            "wall_s": round(time.perf_counter() - t0, 1),
            "trackers": {tr: {k: _summary(v) for k, v in per[tr].items()} for tr in trackers},
        }
        print(_rows(spec.name, out[spec.name]["trackers"]), flush=True)
    return out


HEAD = (
    f"{'setting':<30} {'tracker':<11} {'OSPA':>12} {'GOSPA':>12} {'purity':>12}"
    f" {'complete':>12} {'sw/target':>12} {'frag':>12} {'ms/upd':>7}"
)


def _rows(name: str, res: dict) -> str:
    lines = []
    for tr, m in res.items():
        cells = [f"{m[k]['mean']:6.3f}+-{m[k]['ci95']:.3f}" for k in METRICS]
        lines.append(
            f"{name:<30} {tr:<11} "
            + " ".join(f"{c:>12}" for c in cells)
            + f" {m['ms_per_update']['mean']:7.2f}"
        )
    return "\n".join(lines)


def verdicts(results: dict) -> list[dict]:
    """The issue's targets per setting, for ``assoc``, ``assoc_conf`` and every
    tracker of ``EXTRA`` in the results: manoeuvring targets: switches per target
    <= and GOSPA <= the best Stone Soup tracker's; straight: every metric at least
    as good (OSPA, GOSPA, switches, fragmentations lower; purity, completeness higher)."""
    out = []
    lower = {"ospa", "gospa", "switches_per_target", "fragmentations"}
    for name, r in results.items():
        trs = r["trackers"]
        ss = [t for t in ("gnn", "jpda") if t in trs]
        keys = ("switches_per_target", "gospa") if r["spec"]["motion"] == "manoeuvre" else METRICS
        ours = [t for t in ("assoc", "assoc_conf", *EXTRA) if t in trs]  # extras when run
        for ours_name, k in itertools.product(ours, keys):
            if ours_name not in trs or not ss:
                continue
            best = (min if k in lower else max)(trs[t][k]["mean"] for t in ss)
            ours = trs[ours_name][k]["mean"]
            ok = ours <= best + 1e-12 if k in lower else ours >= best - 1e-12
            row = {"setting": name, "metric": k, "assoc": ours, "best_stonesoup": best}
            out.append(row | {"met": bool(ok), "tracker": ours_name})
    return out


def markdown(doc: dict) -> str:
    """The results of a saved run as a Markdown table (mean +- 95 % half-width)."""
    cols = ["OSPA", "GOSPA", "purity", "completeness", "switches/target", "fragm.", "ms/update"]
    lines = ["| setting | tracker | " + " | ".join(cols) + " |", "|---|---|" + "---:|" * len(cols)]
    for name, r in doc["results"].items():
        for tr, m in r["trackers"].items():
            cells = [f"{m[k]['mean']:.3f} ± {m[k]['ci95']:.3f}" for k in METRICS]
            cells.append(f"{m['ms_per_update']['mean']:.2f}")
            lines.append(f"| {name} | {tr} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def merge(paths: list[str], out: str | None) -> dict:
    """One document from runs on disjoint settings (same commit and streams)."""
    docs = [json.loads(Path(p).read_text()) for p in paths]
    doc = dict(docs[0])
    for key in ("results", "stonesoup_params"):
        doc[key] = {k: v for d in docs for k, v in d[key].items()}
    doc["tuning"] = dict(docs[0]["tuning"])
    doc["tuning"]["scores"] = {k: v for d in docs for k, v in d["tuning"]["scores"].items()}
    doc["verdicts"] = verdicts(doc["results"])
    doc["merged_from"] = [
        {k: _stamp(d, k) for k in ("commit", "command", "wall_s")}
        | {k: d[k] for k in ("seeds", "pooled_from") if k in d}
        for d in docs
    ]
    doc["wall_s"] = sum(_stamp(d, "wall_s") for d in docs)
    if len({json.dumps(d["seeds"]) for d in docs}) != 1:  # e.g. a pooled run
        doc["seeds"] = {k: d["seeds"] for d in docs for k in d["results"]}
        doc["streams_per_setting"] = {
            k: d["streams_per_setting"] for d in docs for k in d["results"]
        }
    if len({_stamp(d, "commit") for d in docs}) != 1:
        doc["commit"] = [_stamp(d, "commit") for d in docs]
    dest = out or str(Path(__file__).resolve().parent / "results" / "tracking.json")
    Path(dest).write_text(json.dumps(doc, indent=1, default=float))
    print(f"wrote {dest}: {len(doc['results'])} settings")
    return doc


def _pooled(parts: list[dict]) -> dict[str, float]:
    """One summary (mean, 95 % t half-width, n) from summaries of disjoint
    samples: the exact pooled mean and sample variance (each part's standard
    deviation recovered from its half-width)."""
    from scipy.stats import t as student

    ns = np.array([p["n"] for p in parts], dtype=float)
    ms = np.array([p["mean"] for p in parts])
    sd = [
        p["ci95"] * math.sqrt(p["n"]) / student.ppf(0.975, p["n"] - 1) if p["n"] > 1 else 0.0
        for p in parts
    ]
    n = int(ns.sum())
    mean = float((ns * ms).sum() / n)
    ss = float(((ns - 1) * np.square(sd) + ns * np.square(ms - mean)).sum())
    half = float(student.ppf(0.975, n - 1) * math.sqrt(ss / (n - 1) / n))
    return {"mean": mean, "ci95": half, "n": n}


def pool(paths: list[str], out: str | None) -> dict:
    """One document from runs of the same settings on disjoint seed ranges: the
    trackers every run has, pooled per metric (:func:`_pooled`); a tracker that
    only some runs have is left out (listed in ``pool_dropped``)."""
    docs = [json.loads(Path(p).read_text()) for p in paths]
    seeds = sorted(tuple(d["seeds"]) for d in docs)
    if any(a[1] >= b[0] for a, b in itertools.pairwise(seeds)):
        raise SystemExit(f"--pool: seed ranges overlap: {seeds}")
    if len({json.dumps(d["stonesoup_params"], sort_keys=True) for d in docs}) != 1:
        raise SystemExit("--pool: the runs' Stone Soup parameters differ")
    doc = dict(docs[-1])
    doc["results"], dropped = {}, {}
    for name in docs[0]["results"]:
        rs = [d["results"][name] for d in docs]  # KeyError: a setting not in every run
        common = [t for t in rs[0]["trackers"] if all(t in r["trackers"] for r in rs)]
        dropped[name] = sorted({t for r in rs for t in r["trackers"]} - set(common))
        doc["results"][name] = {
            "spec": rs[0]["spec"],
            "wall_s": round(sum(r["wall_s"] for r in rs), 1),
            "trackers": {
                t: {k: _pooled([r["trackers"][t][k] for r in rs]) for k in rs[0]["trackers"][t]}
                for t in common
            },
        }
    doc["seeds"] = [seeds[0][0], seeds[-1][1]]
    doc["streams_per_setting"] = sum(d["streams_per_setting"] for d in docs)
    doc["verdicts"] = verdicts(doc["results"])
    doc["pool_dropped"] = {k: v for k, v in dropped.items() if v}
    doc["pooled_from"] = [
        {"seeds": d["seeds"]} | {k: _stamp(d, k) for k in ("commit", "dirty", "command", "wall_s")}
        for d in docs
    ]
    doc["wall_s"] = sum(_stamp(d, "wall_s") for d in docs)
    doc["provenance"] = dict(doc["provenance"]) | {"wall_s": doc["wall_s"]}  # the last part's
    dest = out or str(Path(__file__).resolve().parent / "results" / "tracking.json")
    Path(dest).write_text(json.dumps(doc, indent=1, default=float))
    print(f"wrote {dest}: {len(doc['results'])} settings, seeds {doc['seeds']}")
    return doc


def graft(base: str, new: str, out: str | None) -> dict:
    """``base`` with the trackers of run ``new`` (same streams: same seeds) put in
    its settings; a tracker of ``base`` that ``new`` replaces is kept renamed
    ``<name>_<base's associator commit, 7 digits>``."""
    doc, add = (json.loads(Path(p).read_text()) for p in (base, new))
    if doc["seeds"] != add["seeds"]:
        raise SystemExit(f"--graft: seeds differ: {doc['seeds']} vs {add['seeds']}")
    old = str(doc.get("assoc_rows", {}).get("commit", _stamp(doc, "commit")))[:7]
    for name, r in add["results"].items():
        trs = doc["results"][name]["trackers"]
        for tr, m in r["trackers"].items():
            if tr in trs:
                trs[f"{tr}_{old}"] = trs.pop(tr)
            trs[tr] = m
    doc["verdicts"] = verdicts(doc["results"])
    doc["grafted"] = doc.get("grafted", []) + [
        {k: _stamp(add, k) for k in ("commit", "dirty", "command", "wall_s", "seeds")}
    ]
    dest = out or str(Path(__file__).resolve().parent / "results" / "tracking.json")
    Path(dest).write_text(json.dumps(doc, indent=1, default=float))
    print(f"wrote {dest}: {len(add['results'])} settings grafted from {new}")
    return doc


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--streams", type=int, default=200, help="streams per setting")
    ap.add_argument("--tune-streams", type=int, default=10, help="tuning streams per model")
    ap.add_argument("--quick", action="store_true", help="2 streams, no tuning (a smoke test)")
    ap.add_argument(
        "--settings",
        default="",
        help="only settings whose name contains this (comma-separated: each of them)",
    )
    ap.add_argument("--trackers", default=",".join(TRACKERS))
    ap.add_argument("--out", default=None)
    ap.add_argument(
        "--merge",
        nargs="+",
        default=None,
        metavar="JSON",
        help="merge the outputs of runs on disjoint settings into --out",
    )
    ap.add_argument(
        "--pool",
        nargs="+",
        default=None,
        metavar="JSON",
        help="pool runs of the same settings on disjoint seed ranges into --out",
    )
    ap.add_argument(
        "--graft",
        nargs=2,
        default=None,
        metavar=("BASE", "NEW"),
        help="BASE's results with NEW's trackers put in (same seeds) into --out",
    )
    ap.add_argument(
        "--table",
        default=None,
        metavar="JSON",
        help="print the Markdown table of a saved run and exit",
    )
    ap.add_argument(
        "--turn-sd",
        type=float,
        default=None,
        help="sd of the manoeuvres' turns, rad (default 0.8; for the cause experiment)",
    )
    ap.add_argument(
        "--seed-offset",
        type=int,
        default=0,
        help="first seed (default 0, the reported streams; develop on others, e.g. 1000)",
    )
    ap.add_argument(
        "--params-from",
        default=None,
        metavar="JSON",
        help="take the Stone Soup tuning from a saved run instead of tuning",
    )
    a = ap.parse_args(argv)
    if a.table:
        print(markdown(json.loads(Path(a.table).read_text())))
        return {}
    if a.merge:
        return merge(a.merge, a.out)
    if a.pool:
        return pool(a.pool, a.out)
    if a.graft:
        return graft(*a.graft, a.out)
    trackers = [t for t in a.trackers.split(",") if t]
    if a.quick:
        a.streams = 2
    parts = a.settings.split(",")
    specs = [s for s in settings() if all(p in s.name for p in parts)]
    prov = provenance(None if argv is None else [__file__, *argv])  # the code that runs
    root = Path(__file__).resolve().parent
    out = a.out or str(root / "results" / ("tracking_quick.json" if a.quick else "tracking.json"))
    t0 = time.perf_counter()
    ss_trackers = [t for t in trackers if t in ("gnn", "jpda")]
    if a.params_from:
        saved = json.loads(Path(a.params_from).read_text())["stonesoup_params"]
        params = {tuple(k.split("/")): SSParams(**v) for k, v in saved.items()}
        scores = {"from": a.params_from}
    elif a.quick or not ss_trackers:
        params, scores = {(m, t): SSParams() for m in MODELS for t in ss_trackers}, {}
    else:
        models = [m for m in MODELS if any(s.model == m for s in specs)]
        params, scores = tune(a.tune_streams, ss_trackers, models)
    fld = FIELD if a.turn_sd is None else dataclasses.replace(FIELD, turn_sd=a.turn_sd)
    print(f"field: {dataclasses.asdict(fld)}")
    print(f"frames every {FRAME_DT} s, empty steps every {STEP_DT} s; OSPA/GOSPA c = 1 m, p = 2")
    for (m, t), p in sorted(params.items()):
        print(f"stonesoup {m}/{t}: {dataclasses.asdict(p)}")
    seeds = [a.seed_offset, a.seed_offset + a.streams - 1]
    print(f"{a.streams} streams per setting (seeds {seeds[0]}..{seeds[1]})")
    print(HEAD)
    results = evaluate(specs, trackers, a.streams, params, fld, a.seed_offset)
    ver = verdicts(results)
    for v in ver:
        print(
            f"{'MET ' if v['met'] else 'MISS'} {v['setting']:<30} {v['metric']:<20}"
            f" assoc {v['assoc']:.4f} best Stone Soup {v['best_stonesoup']:.4f}"
        )
    doc = {
        "stonesoup_version": _stonesoup_version(),
        "streams_per_setting": a.streams,
        "seeds": seeds,
        "field": dataclasses.asdict(fld),
        "frame_dt_s": FRAME_DT,
        "step_dt_s": STEP_DT,
        "metrics": {
            "ospa_gospa_cutoff_m": 1.0,
            "order": 2,
            "gospa_alpha": 2,
            "interval": "95 % Student t over streams (half-width)",
        },
        "stonesoup_params": {f"{m}/{t}": dataclasses.asdict(p) for (m, t), p in params.items()},
        "tuning": {
            "grid": {f"{m}/{t}": g for (m, t), g in GRID.items()},
            "tune_streams_per_model": a.tune_streams,
            "seeds_from": TUNE_SEED,
            "setting": "fa 0.02, noise 0.02 m, cross + manoeuvre",
            "criterion": "mean GOSPA",
            "scores": scores,
        },
        "results": results,
        "verdicts": verdicts(results),
        "wall_s": round(time.perf_counter() - t0, 1),
        "provenance": finish(prov),
    }
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text(json.dumps(doc, indent=1, default=float))
    print(f"wrote {out} ({doc['wall_s']} s)")
    return doc


if __name__ == "__main__":
    main()
