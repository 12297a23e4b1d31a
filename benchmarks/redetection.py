"""Re-detection sweeps (issue 21): Scenario 2 under the entry model with p_detect < 1.

For each detection probability (0.5, 0.7, 0.9 and 1) and each game seed
(500-529; the hold-out 600-629 at 0.7), Scenario 2 (``problems/scenario2.toml``,
its faithful policy, ``detection_model = "entry"``) is played with
``redetect = false`` (the paper's rules: a planned entry is never retried)
and ``redetect = true`` (:mod:`mpsensor.sim.redetect`: path sweeps, the
seen-once sweeps of :mod:`mpsensor.sim.redetect_seen`, late rounds, returns
to posts; the columns ``sweeps``, ``seen1`` and ``posts`` count them per game);
at 0.7 also ``redetect = true, search = true`` (key ``..._search_...``: the
search for targets not yet seen, :mod:`mpsensor.sim.search`; column
``search``: its moves per game), paired against ``redetect`` without it.  "Terminated": every
target captured (``SimulationResult.terminated``).  Printed and written to
``benchmarks/results/redetection.json`` with its provenance (``_bench.provenance``): the terminated
counts, every game's outcome and end time, the mean game time ``t_f`` of
the terminated games with a 95 % t-interval, paired against p_detect = 1 on
the same seeds and against its base (``vs_base``: ``redetect = false`` for
the redetect rows, ``redetect`` without the search for the search rows) on
the seeds that terminate with both, and the wall time per game.

Run: ``PYTHONPATH=$PWD python benchmarks/redetection.py`` (about fifteen minutes;
``--p07``: only p_detect 0.7 and the p = 1 reference, about eight).

``--holdout [A-B ...]`` (default ``700-759``, seeds never used for design):
only ``redetect = true, search = true`` at p_detect 0.7 and the p = 1
reference on the same seeds, the terminated count with its Clopper-Pearson
95 % interval, ``t_f`` paired against p = 1 and the wall time per game;
written to ``benchmarks/results/redetection_holdout.json`` (``--out PATH``: elsewhere).
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from scipy import stats

from mpsensor import simulate
from mpsensor.io import load_scenario
from mpsensor.scenario import GameConfig

sys.path.insert(0, str(Path(__file__).parent))
import redetection_causes as causes  # noqa: E402
from _bench import finish, provenance  # noqa: E402

SCENARIO = "problems/scenario2.toml"
SEEDS = range(500, 530)
HOLDOUT = range(600, 630)
P_CURVE = (0.5, 0.7, 0.9, 1.0)
OUT = Path(__file__).parent / "results" / "redetection.json"
OUT_HOLDOUT = Path(__file__).parent / "results" / "redetection_holdout.json"
RAW = Path("/tmp") / "redetection_games.json"


def play(sc, p: float, seeds, redetect: bool, search: bool = False) -> list[dict]:
    """One record per seed: terminated, end time, sweeps, wall time."""
    out = []
    for s in seeds:
        cfg = GameConfig.from_scenario(
            sc, p_detect=p, seed=s, detection_model="entry", redetect=redetect, search=search
        )
        t0 = time.perf_counter()
        r = simulate(sc, cfg)
        wall = time.perf_counter() - t0
        redet = [e for e in r.events if "re-detection" in e.detail]
        seen = sum(1 for e in redet if e.kind == "deploy" and "(seen once)" in e.detail)
        path = sum(1 for e in redet if e.kind == "deploy" and "(seen once)" not in e.detail)
        posts = sum(1 for e in redet if e.kind == "update")
        moves = sum(1 for e in r.events if e.kind == "update" and e.detail.startswith("search:"))
        out.append(
            {
                "seed": s,
                "terminated": bool(r.terminated),
                "end_time": float(r.end_time),
                "sweeps": path,
                "seen_sweeps": seen,
                "returns": posts,
                "search_moves": moves,
                "wall_s": wall,
            }
        )
    return out


def mean_ci(x: list[float]) -> dict:
    """Mean and 95 % t-interval (NaN bounds with fewer than 2 values)."""
    a = np.asarray(x, dtype=float)
    n = len(a)
    if n == 0:
        return {"n": 0, "mean": math.nan, "lo": math.nan, "hi": math.nan}
    m = float(a.mean())
    if n < 2:
        return {"n": 1, "mean": m, "lo": math.nan, "hi": math.nan}
    h = float(stats.t.ppf(0.975, n - 1) * a.std(ddof=1) / math.sqrt(n))
    return {"n": n, "mean": m, "lo": m - h, "hi": m + h}


def paired(a: list[dict], b: list[dict]) -> dict:
    """t_f of ``a`` minus ``b`` on the seeds that terminate in both."""
    bb = {r["seed"]: r for r in b}
    d = [
        r["end_time"] - bb[r["seed"]]["end_time"]
        for r in a
        if r["terminated"] and r["seed"] in bb and bb[r["seed"]]["terminated"]
    ]
    return mean_ci(d)


def tf(rows: list[dict]) -> dict:
    return mean_ci([r["end_time"] for r in rows if r["terminated"]])


def main(p_curve=P_CURVE, prov: dict | None = None) -> dict:
    prov = provenance() if prov is None else prov
    sc = load_scenario(SCENARIO)
    runs: dict[str, list[dict]] = {}
    for p in p_curve:
        for rd in (False, True):
            runs[f"p{p}_{'on' if rd else 'off'}_500"] = play(sc, p, SEEDS, rd)
    runs["p0.7_search_500"] = play(sc, 0.7, SEEDS, True, search=True)
    for rd in (False, True):
        runs[f"p0.7_{'on' if rd else 'off'}_600"] = play(sc, 0.7, HOLDOUT, rd)
    runs["p0.7_search_600"] = play(sc, 0.7, HOLDOUT, True, search=True)
    ref = runs["p1.0_off_500"]
    table = []
    for key, rows in runs.items():
        p = float(key.split("_")[0][1:])
        rd, block = key.split("_")[1], key.split("_")[2]
        base = {"on": "_off_", "search": "_on_"}
        other = runs[key.replace(f"_{rd}_", base[rd])] if rd in base else None
        row = {
            "key": key,
            "p_detect": p,
            "redetect": rd != "off",
            "search": rd == "search",
            "seeds": f"{block}-{int(block) + 29}",
            "terminated": sum(r["terminated"] for r in rows),
            "n": len(rows),
            "t_f": tf(rows),
            "vs_p1_same_seeds": paired(rows, ref) if block == "500" else None,
            "vs_base": paired(rows, other) if other is not None else None,
            "sweeps_mean": float(np.mean([r["sweeps"] for r in rows])),
            "seen_sweeps_mean": float(np.mean([r["seen_sweeps"] for r in rows])),
            "returns_mean": float(np.mean([r["returns"] for r in rows])),
            "search_moves_mean": float(np.mean([r["search_moves"] for r in rows])),
            "wall_per_game_s": float(np.mean([r["wall_s"] for r in rows])),
        }
        table.append(row)
    RAW.write_text(json.dumps(runs, default=str) + "\n")  # the games, before any printing
    result = {
        "provenance": finish(prov),
        "scenario": SCENARIO,
        "policy": sc.game.policy.value if hasattr(sc.game.policy, "value") else str(sc.game.policy),
        "detection_model": "entry",
        "summary": table,
        "games": runs,
    }
    print(
        f"{'setting':22s} {'term':>6s}  {'mean t_f [95% CI] (s)':28s} "
        f"{'vs p=1':22s} {'vs base':22s} sweeps seen1 posts search wall/game"
    )
    for row in table:

        def fmt(c):
            if c is None or not c["n"]:
                return "-"
            return f"{c['mean']:+.2f} [{c['lo']:+.2f}, {c['hi']:+.2f}] n={c['n']}"

        t = row["t_f"]
        tf_s = f"{t['mean']:.2f} [{t['lo']:.2f}, {t['hi']:.2f}] n={t['n']}" if t["n"] else "-"
        print(
            f"{row['key']:22s} {row['terminated']:>2d}/{row['n']:<3d}  {tf_s:28s} "
            f"{fmt(row['vs_p1_same_seeds']):22s} {fmt(row['vs_base']):22s} "
            f"{row['sweeps_mean']:5.2f} {row['seen_sweeps_mean']:5.2f} {row['returns_mean']:5.2f}"
            f" {row['search_moves_mean']:6.2f}"
            f"  {row['wall_per_game_s']:.3f} s"
        )
    print(f"commit {result['provenance']['commit']} (dirty: {result['provenance']['dirty']})")
    return result


def clopper_pearson(k: int, n: int) -> tuple[float, float]:
    """Exact binomial 95 % interval of k successes in n trials."""
    lo = 0.0 if k == 0 else float(stats.beta.ppf(0.025, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(0.975, k + 1, n - k))
    return lo, hi


def holdout(blocks: list[str], prov: dict | None = None) -> dict:
    """The search at p_detect 0.7 and the p = 1 reference on the seed blocks given."""
    prov = provenance() if prov is None else prov
    sc = load_scenario(SCENARIO)
    table, games = [], {}
    for block in blocks:
        a, _, b = block.partition("-")
        seeds = range(int(a), int(b or a) + 1)
        rows = causes.run(seeds, search=True)  # the games of play(), every entry recorded
        ref = play(sc, 1.0, seeds, False)
        games[f"p0.7_search_{block}"], games[f"p1.0_off_{block}"] = rows, ref
        k, n = sum(r["terminated"] for r in rows), len(rows)
        lo, hi = clopper_pearson(k, n)
        row = {
            "seeds": block,
            "terminated": k,
            "n": n,
            "share": k / n,
            "ci95": [lo, hi],
            "t_f": tf(rows),
            "t_f_p1": tf(ref),
            "vs_p1_same_seeds": paired(rows, ref),
            "wall_per_game_s": float(np.mean([r["wall_s"] for r in rows])),
            "wall_per_game_p1_s": float(np.mean([r["wall_s"] for r in ref])),
            "lost_by_class": dict(Counter(t["class"] for r in rows for t in r["lost"])),
        }
        table.append(row)
        d = row["vs_p1_same_seeds"]
        print(
            f"seeds {block}: terminated {k}/{n} = {k / n:.3f} [95 % CI {lo:.3f}, {hi:.3f}]; "
            f"t_f vs p=1 {d['mean']:+.2f} s [{d['lo']:+.2f}, {d['hi']:+.2f}] n={d['n']}; "
            f"wall/game {row['wall_per_game_s']:.2f} s (p=1: {row['wall_per_game_p1_s']:.2f} s); "
            f"lost targets {row['lost_by_class']}",
            flush=True,
        )
    return {
        "provenance": finish(prov),
        "scenario": SCENARIO,
        "setting": "p_detect 0.7, entry model, redetect = true, search = true",
        "summary": table,
        "games": games,
    }


if __name__ == "__main__":
    prov = provenance()
    if "--holdout" in sys.argv:
        blocks = [a for a in sys.argv[sys.argv.index("--holdout") + 1 :] if a[0].isdigit()]
        res, out = holdout(blocks or ["700-759"], prov), OUT_HOLDOUT
        if "--out" in sys.argv:  # another file (the earlier hold-outs stay)
            out = Path(sys.argv[sys.argv.index("--out") + 1])
    else:
        res, out = main((0.7, 1.0) if "--p07" in sys.argv else P_CURVE, prov), OUT
    if "--no-write" not in sys.argv:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(res, indent=1, default=str) + "\n")
        print(f"wrote {out}")
