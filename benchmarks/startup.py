"""Benchmark of start-up and figure writing (issue 23, "Start-up").

Three figures, each in fresh interpreters on this tree ("after") and on a
baseline revision exported with ``git archive`` into a temporary directory
outside the repository ("before", byte-compiled first so that neither side
pays for compiling), interleaved repeat by repeat so that the ratios are side
by side in one run:

- ``import mpsensor.envs`` (wall time of ``python -c``);
- ``python -m mpsensor.cli run problems/scenario2.toml --out TMP`` end to end
  (process start to exit: imports, the game, events.csv, summary.json and
  the six PNGs; no ``--animate``);
- ``plotting.game_figures`` of Scenario 2's game alone (in-process, after the
  game and the imports).

Target (issue 23): the ``run`` command <= 3 s end to end on a quiet 2-core
machine.  The six PNGs of both trees are compared pixel by pixel.

Run: ``python benchmarks/startup.py`` (``--baseline REV``, ``--repeats N``,
``--quick`` for a smoke run, ``--out FILE``).  Writes
``benchmarks/results/startup.json`` (with its provenance, ``_bench.provenance``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import export_tree, finish, provenance

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "problems/scenario2.toml"
#: The last commit before this work (issue 23's "Records" and "Start-up" items).
BASELINE = "22df380"

_FIGURES = """
import sys, time
from mpsensor.io import load_scenario
from mpsensor.sim import GameConfig, simulate
from mpsensor import plotting
sc = load_scenario(sys.argv[1])
res = simulate(sc, GameConfig.from_scenario(sc))
t0 = time.perf_counter()
plotting.game_figures(res, sys.argv[2])
print(time.perf_counter() - t0)
"""


def _env(tree: Path) -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(tree))


def _wall(args: list[str], tree: Path, cwd: Path) -> float:
    """Wall time of a fresh interpreter running ``args`` in ``cwd``, s (``cwd``
    outside the repository: ``python -c`` and ``-m`` put it first on sys.path)."""
    t0 = time.perf_counter()
    subprocess.run(args, env=_env(tree), cwd=cwd, capture_output=True, text=True, check=True)
    return time.perf_counter() - t0


def measure(tree: Path, tmp: Path, tag: str) -> dict[str, float]:
    """One repeat of the three figures on ``tree``."""
    py = sys.executable
    out = tmp / f"run_{tag}"
    figs = tmp / f"figs_{tag}"
    check = "import mpsensor, sys; print(mpsensor.__file__)"
    where = subprocess.run(
        [py, "-c", check], env=_env(tree), cwd=tmp, capture_output=True, text=True
    )
    if not where.stdout.startswith(str(tree)):
        raise RuntimeError(f"{tree}: the interpreter imports {where.stdout.strip()}")
    res = subprocess.run(
        [py, "-c", _FIGURES, str(ROOT / SCENARIO), str(figs)],
        env=_env(tree),
        cwd=tmp,
        capture_output=True,
        text=True,
        check=True,
    )
    return {
        "import_envs_s": _wall([py, "-c", "import mpsensor.envs"], tree, tmp),
        "run_scenario2_s": _wall(
            [py, "-m", "mpsensor.cli", "run", str(ROOT / SCENARIO), "--out", str(out)], tree, tmp
        ),
        "game_figures_s": float(res.stdout.strip().splitlines()[-1]),
    }


def compare_pngs(a: Path, b: Path) -> dict[str, int]:
    """Differing pixels of each PNG of ``a`` against the same name in ``b``."""
    import numpy as np
    from PIL import Image

    out = {}
    for f in sorted(a.glob("*.png")):
        x = np.asarray(Image.open(f).convert("RGBA"), dtype=int)
        y = np.asarray(Image.open(b / f.name).convert("RGBA"), dtype=int)
        out[f.name] = -1 if x.shape != y.shape else int((np.abs(x - y).max(axis=2) > 0).sum())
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
    runs: dict[str, dict[str, list[float]]] = {"before": {}, "after": {}}
    loads = []
    with tempfile.TemporaryDirectory(prefix="startup_") as name:
        tmp = Path(name)
        (tmp / "before").mkdir()
        commit = export_tree(opts.baseline, tmp / "before", package_only=True)
        for _ in range(opts.repeats):
            for tag, tree in (("before", tmp / "before"), ("after", ROOT)):
                for key, value in measure(tree, tmp, tag).items():
                    runs[tag].setdefault(key, []).append(value)
            loads.append(os.getloadavg()[0])
        pixels = {
            "run": compare_pngs(tmp / "run_before", tmp / "run_after"),
            "game_figures": compare_pngs(tmp / "figs_before", tmp / "figs_after"),
        }
        events_same = (tmp / "run_before" / "events.csv").read_text() == (
            tmp / "run_after" / "events.csv"
        ).read_text()
    med = {t: {k: statistics.median(v) for k, v in r.items()} for t, r in runs.items()}
    print(
        f"start-up on {SCENARIO}: medians of {opts.repeats} interleaved repeats "
        f"(1-min load {min(loads):.1f}-{max(loads):.1f} on {os.cpu_count()} cores; not quiet)"
    )
    print(f"{'figure':18s} {'before s':>9s} {'after s':>9s} {'ratio':>7s}")
    for key in med["after"]:
        b, a = med["before"][key], med["after"][key]
        print(f"{key:18s} {b:9.2f} {a:9.2f} {b / a:7.2f}")
    differing = sum(n != 0 for d in pixels.values() for n in d.values())
    print(
        f"PNGs differing from the baseline's (pixels): {differing} of "
        f"{sum(len(d) for d in pixels.values())}"
    )
    print(f"events.csv identical to the baseline's: {events_same}")
    target = med["after"]["run_scenario2_s"] <= 3.0
    print(f"target run <= 3 s: {'met' if target else 'MISSED'} (at this load)")
    result = {
        "benchmark": "startup",
        "provenance": finish(prov),
        "load_1min_per_repeat": loads,
        "scenario": SCENARIO,
        "baseline_commit": commit,
        "repeats": opts.repeats,
        "times_s": runs,
        "median_s": med,
        "speedup_before_over_after": {k: med["before"][k] / med["after"][k] for k in med["after"]},
        "differing_pixels": pixels,
        "events_csv_identical": events_same,
        "target_run_3s_met": target,
    }
    name = "startup_quick.json" if opts.quick else "startup.json"
    out = opts.out or ROOT / "benchmarks" / "results" / name
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
