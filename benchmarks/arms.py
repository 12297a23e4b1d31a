"""The arms study of issue 20: each arm isolates one cause, paired on the same targets.

1. **The study.** ``problems/sweeps/arms.toml`` (59 cells, 300 seeds each,
   17,700 games): a baseline (the paper's full target prior, reflecting
   targets, entry detection, no sensor reuse, App. C's layouts) and four arms
   (straight vs reflecting targets, entry vs scan detection, reuse off vs on,
   stacked vs spread layouts), every arm meeting the same target draws.
   The records (with their commit) go to ``benchmarks/results/arms_records.jsonl.gz``;
   an interrupted run resumes (``--records`` names a plain ``.jsonl`` to play into).
2. **The worst-case searches.** For each cell of ``WORST_CELLS`` the search
   of :func:`mpsensor.sweep.worst_case_search` over the full prior, >= 1,000
   games, three optimiser seeds, started from the cell's worst random games
   (it finds at least the sample's worst ``t_f / T_u``).
3. **The report** (``benchmarks/results/arms_report/``: ``report.md``,
   ``report.json``, the figures) and ``benchmarks/results/arms.json`` (the
   provenance, the records' commits, the study's wall time, the searches, and
   the report named by path and sha256, not copied).

Run: ``python benchmarks/arms.py --workers 2`` (about 45 min on 2 shared cores).
From the stored records without playing a game: ``python benchmarks/arms.py
--skip-study --reuse-searches`` (the report again; the searches and their
provenance taken from the previous ``arms.json``; ``study_wall_time`` None).
"""

from __future__ import annotations

import argparse
import gzip
import hashlib
import json
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _bench import finish, provenance  # noqa: E402

from mpsensor.sweep import load_sweep_spec, report, run_sweep, worst_case_search  # noqa: E402
from mpsensor.sweep.files import read_record_dicts  # noqa: E402
from mpsensor.sweep.params import GameParams  # noqa: E402

#: (label, the cell's keys) of the worst-case searches: each block at N_min,
#: App. C's N_min of the k = 3 block, and the straight-target arm at N_min.
WORST_CELLS = (
    ("r=2.5 k=3 N=9 (N_min) reflect", dict(radius=2.5, k=3, n_sensors=9, target_motion="reflect")),
    ("r=2.5 k=3 N=8 (App. C) reflect", dict(radius=2.5, k=3, n_sensors=8, target_motion="reflect")),
    ("r=2.5 k=3 N=9 (N_min) cross", dict(radius=2.5, k=3, n_sensors=9, target_motion="cross")),
    ("r=5 k=8 N=6 (N_min) reflect", dict(radius=5.0, k=8, n_sensors=6, target_motion="reflect")),
)
#: the baseline's other keys (a cell of the searches is a baseline cell)
BASELINE = dict(detection_model="entry", reuse=False, layout="theorem", n_targets=1)


def _cell(records: list[dict], keys: dict) -> list[dict]:
    want = {**BASELINE, **keys}
    return [
        r for r in records if r.get("error") is None and all(r.get(k) == v for k, v in want.items())
    ]


def _searches(records: list[dict], workers: int, cells=WORST_CELLS) -> list[dict]:
    out = []
    for label, keys in cells:
        sample = _cell(records, keys)
        if not sample:
            print(f"  {label}: no records of this cell, skipped")
            continue
        params = GameParams.from_dict(sample[0])
        t0 = time.perf_counter()
        res = worst_case_search(params, sample=sample, workers=workers)
        d = res.to_dict()
        d["label"] = label
        d["sample_games"] = len(sample)
        d["wall_time"] = time.perf_counter() - t0
        out.append(d)
        print(
            f"  {label:<32} max t_f/T_u = {d['ratio']:.4f}"
            f"{' (censored: not ended by c T_u)' if d['best'].get('censored') else ''}; "
            f"sample's worst {d['sample_worst']}; {d['evaluations']} games, "
            f"{d['wall_time']:.0f} s",
            flush=True,
        )
    return out


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _previous(path: Path) -> dict:
    """The ``arms.json`` a run with ``--skip-study`` / ``--reuse-searches`` takes from."""
    return json.loads(path.read_text()) if path.exists() else {}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "problems/sweeps/arms.toml"))
    ap.add_argument("--records", default=None, help="a .jsonl to play into (resumes)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-study", action="store_true", help="report the records as they are")
    ap.add_argument("--skip-search", action="store_true")
    ap.add_argument(
        "--reuse-searches",
        action="store_true",
        help="the worst-case searches of the previous arms.json (none run)",
    )
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results"))
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    previous = _previous(out / "arms.json")
    archive = out / "arms_records.jsonl.gz"
    plain = Path(args.records) if args.records else out / "arms_records.jsonl"
    spec = load_sweep_spec(args.spec)
    print(f"spec {args.spec}: {spec.n_games} games ({len(spec.seeds)} seeds per cell)")
    summary: dict = {"provenance": prov, "spec": args.spec, "games": spec.n_games}
    if not args.skip_study:
        t0 = time.perf_counter()
        run_sweep(spec, out=plain, resume=True, workers=args.workers, progress=True)
        summary["study_wall_time"] = time.perf_counter() - t0
        with open(plain, "rb") as src, gzip.open(archive, "wb") as dst:
            shutil.copyfileobj(src, dst)
    else:
        summary["study_wall_time"] = None  # no game played by this run
    records = list(read_record_dicts(archive if archive.exists() else plain))
    commits = sorted({str(r.get("commit")) for r in records})
    print(f"{len(records)} records; commits {commits}")
    summary["commits"] = commits
    summary["games_wall_time_sum"] = sum(float(r.get("wall_time") or 0.0) for r in records)
    if args.reuse_searches:
        worst = previous.get("worst_cases", [])
        summary["worst_cases_from"] = previous.get("worst_cases_from") or {
            "file": "arms.json",
            "provenance": previous.get("provenance"),
            "commits": previous.get("commits"),
        }
    else:
        worst = [] if args.skip_search else _searches(records, args.workers)
    summary["worst_cases"] = worst
    rep = report(records, out / "arms_report", worst_cases=worst)
    report_json = out / "arms_report" / "report.json"
    summary["report"] = {"path": "arms_report/report.json", "sha256": _sha256(report_json)}
    summary["provenance"] = finish(prov)
    (out / "arms.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")
    for v in rep.verdicts:
        print(f"  {v.claim:<34} {v.verdict}")
    print(f"wrote {archive}, {out / 'arms_report'}, {out / 'arms.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
