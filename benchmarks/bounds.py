"""Bounds benchmark (issue 7): Theorem 4.1 against simulated games, and sweep scaling.

1. Runs the default sweep spec ``problems/sweeps/default.toml`` (or
   ``--spec``) on a local pool of ``--workers`` processes (default 2):
   records in ``benchmarks/results/bounds_records.jsonl`` (a fresh file;
   ``--resume`` continues an interrupted one) and the report (tables,
   figures, ``report.json``) in ``benchmarks/results/bounds_report/``.
   ``--seeds N`` keeps only the first N seeds (for a shorter run).
2. Scaling, on a smaller spec (the same grid with the first
   ``--scaling-seeds`` seeds, default 5): wall time of the whole
   :func:`mpsensor.sweep.run_sweep` call, pool start-up included, with 1 and
   2 local worker processes and with a Dask ``LocalCluster`` of 2 worker
   processes (one thread each, the workers' profiler off, as
   ``executor="dask"`` starts it; the cluster is started before the clock
   starts, as an existing cluster would be, and its start-up time is
   reported separately).  Target: speed-up >= 1.7x for 2 workers
   (local and Dask) over 1 local worker.  The three runs must give the same
   records (minus wall time); that is checked too.

Prints the answers of the report and a table with PASS/MISS and the factor,
writes ``benchmarks/results/bounds.json``.

Run: ``python benchmarks/bounds.py`` (``--quick``: 4 seeds, scaling on 2 seeds).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mpsensor.io import write_json  # noqa: E402
from mpsensor.sweep import load_sweep_spec, report, run_sweep  # noqa: E402

TARGET_SPEEDUP = 1.7


def _strip(records):
    return sorted(
        ({k: v for k, v in r.items() if k != "wall_time"} for r in records),
        key=lambda r: r["game_id"],
    )


def _timed(spec, out: Path, **kw) -> tuple[float, list]:
    t0 = time.perf_counter()
    recs = run_sweep(spec, out=out, resume=False, progress=False, **kw)
    return time.perf_counter() - t0, recs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "problems/sweeps/default.toml"))
    ap.add_argument("--seeds", type=int, help="keep only the first N seeds of the spec")
    ap.add_argument("--workers", type=int, default=2, help="workers of the main sweep")
    ap.add_argument("--scaling-seeds", type=int, default=5, help="seeds of the scaling spec")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--resume", action="store_true", help="continue the records file")
    ap.add_argument("--quick", action="store_true", help="4 seeds, scaling on 2 seeds")
    ap.add_argument("--out", default=None, help="JSON output (default benchmarks/results/)")
    args = ap.parse_args(argv)
    if args.quick:
        args.seeds = args.seeds or 4
        args.scaling_seeds = 2
    suffix = "_quick" if args.quick else ""
    results = ROOT / "benchmarks" / "results"
    out_json = Path(args.out) if args.out else results / f"bounds{suffix}.json"
    records_path = results / f"bounds_records{suffix}.jsonl"
    report_dir = results / f"bounds_report{suffix}"

    spec = load_sweep_spec(args.spec)
    if args.seeds is not None:
        spec = spec.subset(seeds=spec.seeds[: args.seeds])
    print(f"spec {args.spec}: {spec.n_games} games ({len(spec.seeds)} seeds per cell)")
    t0 = time.perf_counter()
    records = run_sweep(
        spec, out=records_path, resume=args.resume, workers=args.workers, progress=True
    )
    sweep_wall = time.perf_counter() - t0
    rep = report(records, report_dir)
    a = rep.answers.to_dict()
    print(f"main sweep: {len(records)} games in {sweep_wall:.1f} s ({args.workers} workers)")
    for key, value in a.items():
        print(f"  {key:<42} {value}")

    scaling = None
    verdicts = []
    if not args.skip_scaling:
        small = spec.subset(seeds=spec.seeds[: args.scaling_seeds])
        tmp_dir = tempfile.TemporaryDirectory(prefix="bounds_scaling_")
        tmp = Path(tmp_dir.name)
        w1, r1 = _timed(small, tmp / "w1.jsonl", workers=1)
        w2, r2 = _timed(small, tmp / "w2.jsonl", workers=2)
        from mpsensor.sweep import _local_cluster

        t0 = time.perf_counter()
        client, cluster = _local_cluster(2)  # what executor="dask" starts
        dask_start = time.perf_counter() - t0
        try:
            wd, rd = _timed(small, tmp / "dask2.jsonl", executor=client)
        finally:
            client.close()
            cluster.close()
        same = _strip(r1) == _strip(r2) == _strip(rd)
        tmp_dir.cleanup()
        scaling = {
            "games": small.n_games,
            "seeds": list(small.seeds),
            "wall_1_local": w1,
            "wall_2_local": w2,
            "wall_2_dask": wd,
            "dask_cluster_start": dask_start,
            "speedup_2_local": w1 / w2,
            "speedup_2_dask": w1 / wd,
            "identical_records": same,
        }
        for name, value in (("2 local workers", w1 / w2), ("Dask LocalCluster, 2", w1 / wd)):
            ok = value >= TARGET_SPEEDUP
            text = "PASS" if ok else f"MISS: {TARGET_SPEEDUP / value:.2f}x short of target"
            verdicts.append(
                {
                    "name": f"speed-up {name}",
                    "value": value,
                    "target": TARGET_SPEEDUP,
                    "pass": ok,
                    "text": text,
                }
            )
        print()
        print(f"scaling spec: {small.n_games} games")
        print(f"{'run':<28}{'wall (s)':>10}{'speed-up':>10}  verdict (target >= 1.7x)")
        print(f"{'1 local worker':<28}{w1:>10.2f}{1.0:>10.2f}")
        for (label, wall), v in zip(
            (("2 local workers", w2), ("Dask LocalCluster, 2 proc.", wd)), verdicts, strict=True
        ):
            print(f"{label:<28}{wall:>10.2f}{v['value']:>10.2f}  {v['text']}")
        print(f"(Dask cluster start-up, not in the wall time above: {dask_start:.2f} s)")
        print(f"identical records on the three executors: {same}")

    write_json(
        out_json,
        {
            "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
            "command": " ".join([sys.executable, *sys.argv]),
            "reproduce": "python benchmarks/bounds.py" + (" --quick" if args.quick else ""),
            "machine": {
                "platform": platform.platform(),
                "python": platform.python_version(),
                "cpu_count": os.cpu_count(),
            },
            "spec": args.spec,
            "seeds_per_cell": len(spec.seeds),
            "games": len(records),
            "sweep_wall_time": sweep_wall,
            "sweep_workers": args.workers,
            "records": str(records_path),
            "report_dir": str(report_dir),
            "answers": a,
            "scaling": scaling,
            "verdicts": verdicts,
        },
    )
    print(f"wrote {out_json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
