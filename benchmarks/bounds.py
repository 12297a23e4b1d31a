"""Bounds benchmark (issue 14): a referee-grade study of Theorem 4.1, and sweep scaling.

1. **The study.** Runs the default sweep spec ``problems/sweeps/default.toml``
   (or ``--spec``; ``--seeds N`` keeps the first N seeds of every cell) on a
   local pool of ``--workers`` processes (default 2): records in
   ``benchmarks/results/bounds_records.jsonl`` (``--resume`` continues an
   interrupted file) and the report (verdicts, tables, figures, Parquet
   tables) in ``benchmarks/results/bounds_report/``.
2. **The worst-case search.** For each configuration of ``WORST_CASES``
   (targets at V_tau,min, simultaneous entry, differential evolution over
   their entry points and headings, seeded, the budget printed), the largest
   t_f / T_u found; the results go into the report too.
3. **Scaling.** The spec's first ``--scaling-seeds`` seeds (default 5):
   wall time of :func:`mpsensor.sweep.run_sweep` with 1 and 2 local worker
   processes and on a 2-process Dask ``LocalCluster``, measured side by side
   in this run.  Every executor is started and warmed (mpsensor imported in
   each worker) before its clock starts, as a running pool or cluster would
   be; the start-up times are printed apart.  Targets: >= 1.8x with 2 local
   workers and >= 1.7x on the Dask cluster, over 1 local worker.  The three
   runs must give the same records (timing fields aside); that is checked.

Prints the verdicts, the figures and a PASS/MISS table, writes
``benchmarks/results/bounds.json`` (``bounds_quick.json`` with ``--quick``,
``bounds_seedsN.json`` with ``--seeds N``: a reduced study never overwrites
the full one's files; ``--out FILE``: the JSON there, the records and the
report beside it), with its provenance (``_bench.provenance``).

Run: ``python benchmarks/bounds.py`` (``--quick``: 4 seeds, a small search
budget, scaling on 2 seeds).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import multiprocessing
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _bench import finish, provenance  # noqa: E402

from mpsensor.io import write_json  # noqa: E402
from mpsensor.sweep import (  # noqa: E402
    SweepSpec,
    load_sweep_spec,
    report,
    run_sweep,
    worst_case_search,
)

TARGETS = {"2 local workers": 1.8, "Dask LocalCluster, 2": 1.7}

#: (label, one game's parameters as SweepSpec keys) of the worst-case searches:
#: each block of the default study at N = N_min (and at App. C's N_min).
WORST_CASES = (
    ("L=10 r=2.5 k=3 M=1 N=9 (N_min)", dict(radius=(2.5,), k=(3,), n_sensors=(9,))),
    ("L=10 r=2.5 k=3 M=1 N=8 (App. C)", dict(radius=(2.5,), k=(3,), n_sensors=(8,))),
    ("L=10 r=3 k=3 M=1 N=8 (tcc)", dict(radius=(3.0,), k=(3,), n_sensors=(8,))),
    ("L=10 r=1.25 k=3 M=1 N=17 (N_min)", dict(radius=(1.25,), k=(3,), n_sensors=(17,))),
    ("L=10 r=5 k=8 M=1 N=8", dict(radius=(5.0,), k=(8,), n_sensors=(8,))),
)


def _strip(records):
    return sorted(
        ({k: v for k, v in r.items() if k != "wall_time"} for r in records),
        key=lambda r: r["game_id"],
    )


def _warm(_: object = None) -> int:
    """Import the game in a worker (what a running pool has done already)."""
    import mpsensor.sweep.run  # noqa: F401

    return os.getpid()


def _local_pool(workers: int) -> tuple[cf.ProcessPoolExecutor, float]:
    t0 = time.perf_counter()
    pool = cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    pids = set()
    while len(pids) < workers:  # every worker started and warm
        pids |= set(pool.map(_warm, range(4 * workers)))
    return pool, time.perf_counter() - t0


def _timed(spec, out: Path, **kw) -> tuple[float, list]:
    t0 = time.perf_counter()
    recs = run_sweep(spec, out=out, resume=False, progress=False, **kw)
    return time.perf_counter() - t0, recs


def _worst_cases(base: SweepSpec, maxiter: int, popsize: int, workers: int) -> list[dict]:
    out = []
    for label, axes in WORST_CASES:
        params = base.subset(blocks=(), seeds=(0,), n_targets=(1,), **axes).games()[0]
        t0 = time.perf_counter()
        res = worst_case_search(
            params, maxiter=maxiter, popsize=popsize, seeds=(0,), workers=workers
        )
        d = res.to_dict()
        d["label"] = label
        d["wall_time"] = time.perf_counter() - t0
        out.append(d)
        best = d["best"]
        print(
            f"  {label:<34} max t_f/T_u = {d['ratio']:.4f} "
            f"({'ended' if best['terminated'] else 'did not end'}; {d['evaluations']} games, "
            f"{d['wall_time']:.0f} s); entry {[round(c, 3) for c in best['entry_points'][0]]}, "
            f"heading {best['headings'][0]:.4f} rad"
        )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "problems/sweeps/default.toml"))
    ap.add_argument("--seeds", type=int, help="keep only the first N seeds of the spec")
    ap.add_argument("--workers", type=int, default=2, help="workers of the study and the search")
    ap.add_argument("--scaling-seeds", type=int, default=5, help="seeds of the scaling spec")
    ap.add_argument("--skip-study", action="store_true")
    ap.add_argument("--skip-search", action="store_true")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--search-maxiter", type=int, default=10, help="DE generations (default 10)")
    ap.add_argument("--search-popsize", type=int, default=8, help="DE popsize (default 8)")
    ap.add_argument("--resume", action="store_true", help="continue the records file")
    ap.add_argument("--quick", action="store_true", help="4 seeds, small search, scaling on 2")
    ap.add_argument(
        "--out",
        default=None,
        help="JSON output (default benchmarks/results/); the records and report beside it",
    )
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    if args.quick:
        args.seeds = args.seeds or 4
        args.scaling_seeds = 2
        args.search_maxiter = min(args.search_maxiter, 1)
        args.search_popsize = min(args.search_popsize, 3)
    # a reduced run (--seeds N) writes its own files, never the full study's
    suffix = "_quick" if args.quick else (f"_seeds{args.seeds}" if args.seeds else "")
    out_json = (
        Path(args.out) if args.out else ROOT / "benchmarks" / "results" / f"bounds{suffix}.json"
    )
    results = out_json.parent
    records_path = results / f"bounds_records{suffix}.jsonl"
    report_dir = results / f"bounds_report{suffix}"

    spec = load_sweep_spec(args.spec)
    if args.seeds is not None:
        spec = spec.subset(seeds=spec.seeds[: args.seeds])
    print(f"spec {args.spec}: {spec.n_games} games ({len(spec.seeds)} seeds per cell)")
    summary: dict = {"study": None, "worst_cases": [], "scaling": None, "verdicts": []}

    worst: list[dict] = []
    if not args.skip_search:
        print(
            f"worst-case search: DE maxiter {args.search_maxiter}, popsize "
            f"{args.search_popsize}, seed 0, {args.workers} workers"
        )
        worst = _worst_cases(spec, args.search_maxiter, args.search_popsize, args.workers)
        summary["worst_cases"] = worst

    if not args.skip_study:
        t0 = time.perf_counter()
        records = run_sweep(
            spec, out=records_path, resume=args.resume, workers=args.workers, progress=True
        )
        wall = time.perf_counter() - t0
        rep = report(records_path, report_dir, worst_cases=worst, parquet=True)
        print(f"study: {len(records)} games in {wall:.1f} s ({args.workers} workers)")
        print(
            f"  {rep.summary.premise_games} in scope (targets stay in S, layout totally "
            f"covers); fewest games per cell "
            f"{rep.summary.min_games_per_cell}"
        )
        for v in rep.verdicts:
            print(f"  {v.claim:<34} {v.verdict}")
        print("  every game (in scope or not):")
        for v in rep.all_games_verdicts:
            print(f"  {v.claim:<34} {v.verdict}")
        for s in rep.steps:
            print(
                f"  step {s.group:<38} all end from N = {s.all_terminate_from}, "
                f"plateau from N = {s.plateau_from}: {s.supported}"
            )
        summary["study"] = {
            "games": len(records),
            "wall_time": wall,
            "workers": args.workers,
            "records": str(records_path),
            "report_dir": str(report_dir),
            "summary": rep.summary.to_dict(),
            "verdicts": [v.to_dict() for v in rep.verdicts],
            "all_games_verdicts": [v.to_dict() for v in rep.all_games_verdicts],
            "steps": [s.to_dict() for s in rep.steps],
        }

    verdicts = []
    if not args.skip_scaling:
        small = spec.subset(seeds=spec.seeds[: args.scaling_seeds])
        tmp_dir = tempfile.TemporaryDirectory(prefix="bounds_scaling_")
        tmp = Path(tmp_dir.name)
        pool1, start1 = _local_pool(1)
        try:
            w1, r1 = _timed(small, tmp / "w1.jsonl", executor=pool1)
        finally:
            pool1.shutdown()
        pool2, start2 = _local_pool(2)
        try:
            w2, r2 = _timed(small, tmp / "w2.jsonl", executor=pool2)
        finally:
            pool2.shutdown()
        from mpsensor.sweep.run import _local_cluster

        t0 = time.perf_counter()
        client, cluster = _local_cluster(2)  # what executor="dask" starts
        client.run(_warm)
        dask_start = time.perf_counter() - t0
        try:
            wd, rd = _timed(small, tmp / "dask2.jsonl", executor=client)
        finally:
            client.close()
            cluster.close()
        same = _strip(r1) == _strip(r2) == _strip(rd)
        tmp_dir.cleanup()
        summary["scaling"] = {
            "games": small.n_games,
            "seeds": list(small.seeds),
            "wall_1_local": w1,
            "wall_2_local": w2,
            "wall_2_dask": wd,
            "start_1_local": start1,
            "start_2_local": start2,
            "start_2_dask": dask_start,
            "speedup_2_local": w1 / w2,
            "speedup_2_dask": w1 / wd,
            "game_seconds_1_local": sum(r["wall_time"] for r in r1),
            "game_seconds_2_local": sum(r["wall_time"] for r in r2),
            "game_seconds_2_dask": sum(r["wall_time"] for r in rd),
            "identical_records": same,
            "load_average": os.getloadavg(),
        }
        for (name, target), value in zip(TARGETS.items(), (w1 / w2, w1 / wd), strict=True):
            ok = value >= target
            text = "PASS" if ok else f"MISS: {target / value:.2f}x short of target"
            verdicts.append(
                {
                    "name": f"speed-up {name}",
                    "value": value,
                    "target": target,
                    "pass": ok,
                    "text": text,
                }
            )
        print()
        print(f"scaling spec: {small.n_games} games (load average {os.getloadavg()[0]:.2f})")
        print(f"{'run':<28}{'wall (s)':>10}{'speed-up':>10}  verdict")
        print(f"{'1 local worker':<28}{w1:>10.2f}{1.0:>10.2f}")
        for (label, wall), v in zip(
            (("2 local workers", w2), ("Dask LocalCluster, 2 proc.", wd)), verdicts, strict=True
        ):
            print(f"{label:<28}{wall:>10.2f}{v['value']:>10.2f}  {v['text']} (>= {v['target']}x)")
        print(
            f"(start-up, not in the wall times: pools {start1:.2f} s / {start2:.2f} s, "
            f"Dask cluster {dask_start:.2f} s)"
        )
        print(f"identical records on the three executors: {same}")
    summary["verdicts"] = verdicts

    write_json(
        out_json,
        {
            "provenance": finish(prov),
            "spec": args.spec,
            "seeds_per_cell": len(spec.seeds),
            **summary,
        },
    )
    print(f"wrote {out_json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
