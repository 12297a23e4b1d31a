"""Benchmark of ``load_records`` on the archived 12,600-game study (issue 23, "Records").

``mpsensor.sweep.load_records(benchmarks/results/bounds_records.jsonl.gz)``
(the default study of ``problems/sweeps/default.toml``, 12,600 games) on
this tree ("after") and on a baseline revision exported with ``git archive``
into a temporary directory outside the repository ("before"), beside
``pandas.read_json(path, lines=True)`` of the same file, each call in a fresh
interpreter (imports not timed), interleaved repeat by repeat so that the
ratios are side by side in one run.  Every archived records file
(``benchmarks/results/*records*``) is loaded by both trees and the frames are
compared (columns, dtypes, values: ``pandas.testing.assert_frame_equal``,
exact).

Target (issue 23): ``load_records`` within 2x of ``pandas.read_json``.

Run: ``python benchmarks/records.py`` (``--baseline REV``, ``--repeats N``,
``--quick`` for a smoke run, ``--out FILE``).  Writes
``benchmarks/results/records.json`` (with its provenance, ``_bench.provenance``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from _bench import export_tree, finish, provenance

ROOT = Path(__file__).resolve().parents[1]
STUDY = "benchmarks/results/bounds_records.jsonl.gz"
#: The last commit before the column-wise reader.
BASELINE = "22df380"

_TIMED = """
import sys, time, pickle
how, path = sys.argv[1], sys.argv[2]
if how == "pandas":
    import pandas as pd
    read = lambda p: pd.read_json(p, lines=True)
else:
    from mpsensor.sweep import load_records as read
    import pandas
t0 = time.perf_counter()
df = read(path)
print(time.perf_counter() - t0)
import mpsensor
print(mpsensor.__file__, file=sys.stderr)
if len(sys.argv) > 3:
    df.to_pickle(sys.argv[3])
"""


def _timed(how: str, tree: Path, path: Path, pickle_to: Path | None = None) -> float:
    """Seconds of one read in a fresh interpreter on ``tree`` (``how``: mpsensor or pandas)."""
    args = [sys.executable, "-c", _TIMED, how, str(path)]
    if pickle_to is not None:
        args.append(str(pickle_to))
    env = dict(os.environ, PYTHONPATH=str(tree))
    # run outside the repository: ``python -c`` puts the working directory first on sys.path
    res = subprocess.run(
        args, env=env, cwd=tempfile.gettempdir(), capture_output=True, text=True, check=True
    )
    if how == "mpsensor" and not res.stderr.strip().startswith(str(tree)):
        raise RuntimeError(f"{tree}: the interpreter imports {res.stderr.strip()}")
    return float(res.stdout.strip().splitlines()[-1])


def _same_frames(before: Path, after: Path, tmp: Path) -> dict[str, bool]:
    """Every archived records file loaded by both trees: identical frames?"""
    import pandas as pd

    out = {}
    for f in sorted((ROOT / "benchmarks" / "results").glob("*records*")):
        if f.suffix not in (".jsonl", ".gz"):
            continue
        a, b = tmp / "before.pkl", tmp / "after.pkl"
        _timed("mpsensor", before, f, a)
        _timed("mpsensor", after, f, b)
        try:
            pd.testing.assert_frame_equal(pd.read_pickle(b), pd.read_pickle(a), check_exact=True)
            out[f.name] = True
        except AssertionError:
            out[f.name] = False
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE, help="git revision of the 'before' tree")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None, help="JSON output (default: see above)")
    opts = ap.parse_args()
    prov = provenance(root=ROOT)  # the "after" tree
    if opts.quick:
        opts.repeats = 1
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "mpsensor")], check=True)
    study = ROOT / STUDY
    times: dict[str, list[float]] = {"before": [], "after": [], "pandas_read_json": []}
    loads = []
    with tempfile.TemporaryDirectory(prefix="records_") as name:
        tmp = Path(name)
        (tmp / "before").mkdir()
        commit = export_tree(opts.baseline, tmp / "before", package_only=True)
        for _ in range(opts.repeats):
            times["before"].append(_timed("mpsensor", tmp / "before", study))
            times["after"].append(_timed("mpsensor", ROOT, study))
            times["pandas_read_json"].append(_timed("pandas", ROOT, study))
            loads.append(os.getloadavg()[0])
        same = _same_frames(tmp / "before", ROOT, tmp)
    med = {k: statistics.median(v) for k, v in times.items()}
    ratio = med["after"] / med["pandas_read_json"]
    print(
        f"load_records({STUDY}): medians of {opts.repeats} interleaved repeats "
        f"(1-min load {min(loads):.1f}-{max(loads):.1f} on {os.cpu_count()} cores; not quiet)"
    )
    for key, value in med.items():
        print(f"{key:18s} {value:7.2f} s")
    print(f"before / after: {med['before'] / med['after']:.2f}x; after / read_json: {ratio:.2f}")
    print(f"target after <= 2 x read_json: {'met' if ratio <= 2 else 'MISSED'}")
    print("identical frames (before vs after): " + ", ".join(f"{k} {v}" for k, v in same.items()))
    result = {
        "benchmark": "records",
        "provenance": finish(prov),
        "load_1min_per_repeat": loads,
        "file": STUDY,
        "baseline_commit": commit,
        "repeats": opts.repeats,
        "times_s": times,
        "median_s": med,
        "speedup_before_over_after": med["before"] / med["after"],
        "after_over_read_json": ratio,
        "target_2x_read_json_met": ratio <= 2,
        "identical_frames": same,
    }
    name = "records_quick.json" if opts.quick else "records.json"
    out = opts.out or ROOT / "benchmarks" / "results" / name
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
