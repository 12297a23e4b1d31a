"""Rates of the arms study counted per target draw, not per game.

Every arm of ``problems/sweeps/arms.toml`` meets the same 300 target draws
(seeds), so the games of one draw at several N or arms are not independent
replicates: a Wilson interval on the number of games overstates the
precision.  This script reads ``benchmarks/results/arms_records.jsonl.gz`` and
prints, for the baseline and for the in-scope games of each k, the pooled
rate with a cluster bootstrap over the draws (10,000 resamples, seed 0) and
the count of draws that end at every N, with its Wilson interval.

Run: ``python benchmarks/arms_clusters.py`` (a few seconds); writes
``benchmarks/results/arms_clusters.json``.
"""

from __future__ import annotations

import gzip
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
from _bench import finish, provenance

from mpsensor.stats import proportion

ROOT = Path(__file__).resolve().parents[1]
RECORDS = ROOT / "benchmarks/results/arms_records.jsonl.gz"
OUT = ROOT / "benchmarks/results/arms_clusters.json"


def _baseline(r: dict) -> bool:
    return (
        r["target_motion"] == "reflect"
        and r["detection_model"] == "entry"
        and not r["reuse"]
        and r["layout"] == "theorem"
        and r["target_prior"] == "full"
    )


def _in_scope(r: dict) -> bool:
    return r["target_motion"] == "reflect" and bool(r["total_coverage"])


def clustered(games: list[dict], ok, rng: np.random.Generator, resamples: int = 10_000) -> dict:
    """Pooled rate of ``ok`` over ``games`` with a cluster bootstrap over their seeds."""
    by_draw: dict[int, list[bool]] = defaultdict(list)
    for r in games:
        by_draw[r["seed"]].append(bool(ok(r)))
    hits = np.array([sum(v) for v in by_draw.values()])
    sizes = np.array([len(v) for v in by_draw.values()])
    idx = rng.integers(0, len(hits), size=(resamples, len(hits)))
    boot = hits[idx].sum(axis=1) / sizes[idx].sum(axis=1)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    failing = sorted(s for s, v in by_draw.items() if not all(v))
    every = proportion(len(by_draw) - len(failing), len(by_draw))
    return {
        "games": int(sizes.sum()),
        "hits": int(hits.sum()),
        "rate": float(hits.sum() / sizes.sum()),
        "cluster_bootstrap_95": [float(lo), float(hi)],
        "draws": len(by_draw),
        "draws_failing": failing[:20],
        "n_draws_failing": len(failing),
        "draws_ending_every_game": every.text(),
    }


def main() -> None:
    prov = provenance()
    records = [json.loads(line) for line in gzip.open(RECORDS, "rt")]
    rng = np.random.default_rng(0)
    rows = {}
    for label, scope in (("baseline", _baseline), ("in-scope", _in_scope)):
        for k in (3, 8):
            games = [
                r
                for r in records
                if scope(r) and r["k"] == k and r["n_sensors"] >= r["n_min"] and r["error"] is None
            ]
            for what, ok in (
                ("terminated", lambda r: r["terminated"]),
                ("t_f <= T_u", lambda r: r["terminated"] and r["t_f"] <= r["t_u_corrected"]),
            ):
                row = clustered(games, ok, rng)
                rows[f"{label} k={k} {what}"] = row
                lo, hi = row["cluster_bootstrap_95"]
                print(
                    f"{label:8s} k={k} {what:10s}: "
                    f"{row['hits']}/{row['games']} = {row['rate']:.4f}, "
                    f"cluster bootstrap over {row['draws']} draws [{lo:.3f}, {hi:.3f}]; "
                    f"draws with a failing game: {row['n_draws_failing']}; "
                    f"draws whose every game holds: {row['draws_ending_every_game']}"
                )
    OUT.write_text(
        json.dumps(
            {
                "benchmark": "arms_clusters",
                "provenance": finish(prov),
                "records": str(RECORDS.relative_to(ROOT)),
                "records_commit": sorted({r["commit"] for r in records}),
                "rows": rows,
            },
            indent=1,
        )
        + "\n"
    )


if __name__ == "__main__":
    main()
