"""Coverage of two cluster-aware intervals of a pooled rate (the sweep report's choice).

The sweep report pools games that share a target draw (every arm and every
N meets the same draws), so a rate's interval must count draws, not games.
Two candidates, on clustered Bernoulli data with a known rate p and
intra-cluster correlation rho (cluster rates p_i ~ Beta with mean p and
correlation rho, y_i ~ Bin(m_i, p_i)):

- **design effect** (:func:`mpsensor.stats.clustered_proportion`, Korn &
  Graubard 1998): Wilson (and Clopper-Pearson) at n_eff = n / deff,
  deterministic;
- **cluster bootstrap**: percentile interval of the pooled rate over
  clusters resampled with replacement (999 resamples, seeded), as in
  ``benchmarks/arms_clusters.py``;

and, for reference, Wilson on the trials (the report's old interval).
Prints the coverage of each at 95 % and its mean width per cell, and writes
``benchmarks/results/cluster_coverage.json``.

``--holdout`` runs other cells (other seeds, shapes and correlations than
those the choice was made on) and, as a one-change experiment, the same
Clopper-Pearson interval at the model's true effective sample size
n^2 / sum_i m_i (1 + (m_i - 1) rho) instead of the estimated one;
writes ``benchmarks/results/cluster_coverage_holdout.json``.

Run: ``python benchmarks/cluster_coverage.py`` (about 2 min of CPU;
``--quick`` for a few seconds; ``--holdout`` about 1 min).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from _bench import finish, provenance
from scipy import stats as st

from mpsensor.stats import IntervalMethod, clustered_proportion, proportion

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks/results/cluster_coverage.json"
HOLDOUT = ROOT / "benchmarks/results/cluster_coverage_holdout.json"


def holdout_layouts() -> list[tuple[str, np.ndarray, float, float]]:
    """(name, sizes, p, rho) of the hold-out cells."""
    return [
        ("300 x 20", np.full(300, 20), 0.333, 0.2),  # the arms study's k = 8 shape
        ("300 x 20", np.full(300, 20), 0.998, 0.2),
        ("300 x 20", np.full(300, 20), 0.998, 0.8),
        ("300 x 11", np.full(300, 11), 0.998, 0.5),
        ("300 x 11", np.full(300, 11), 0.995, 0.8),
        ("100 x 3..30", np.random.default_rng(99).integers(3, 31, size=100), 0.99, 0.5),
    ]


def true_n_eff_cp(y: np.ndarray, sizes: np.ndarray, rho: float) -> tuple[float, float]:
    """Clopper-Pearson at the model's n_eff (with Korn and Graubard's df factor)."""
    n, c = int(sizes.sum()), sizes.size
    z = st.norm.ppf(0.975)
    n_eff = min(n, n * n / float(np.sum(sizes * (1 + (sizes - 1) * rho))))
    n_eff *= (z / st.t.ppf(0.975, c - 1)) ** 2
    p, x = y.sum() / n, y.sum() / n * n_eff
    lo = 0.0 if p == 0 else st.beta.ppf(0.025, x, n_eff - x + 1)
    hi = 1.0 if p == 1 else st.beta.ppf(0.975, x + 1, n_eff - x)
    return float(min(lo, p)), float(max(hi, p))


def draw(rng: np.random.Generator, p: float, rho: float, sizes: np.ndarray) -> np.ndarray:
    """Successes per cluster: beta-binomial with mean p and correlation rho."""
    if rho == 0.0:
        pi = np.full(sizes.size, p)
    else:
        s = (1 - rho) / rho
        pi = rng.beta(p * s, (1 - p) * s, size=sizes.size)
    return rng.binomial(sizes, pi)


def bootstrap(y: np.ndarray, m: np.ndarray, rng: np.random.Generator, b: int) -> tuple:
    idx = rng.integers(0, y.size, size=(b, y.size))
    boot = y[idx].sum(axis=1) / m[idx].sum(axis=1)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return float(lo), float(hi)


def cell(
    p: float, rho: float, sizes: np.ndarray, reps: int, b: int, seed: int, oracle: bool = False
) -> dict:
    rng = np.random.default_rng(seed)
    boot_rng = np.random.default_rng(seed + 1)
    hit = {"wilson_trials": 0, "deff_wilson": 0, "deff_cp": 0, "bootstrap": 0}
    if oracle:
        hit["cp_true_n_eff"] = 0
    width = dict.fromkeys(hit, 0.0)
    for _ in range(reps):
        y = draw(rng, p, rho, sizes)
        ivs = {
            "wilson_trials": proportion(int(y.sum()), int(sizes.sum())),
            "deff_wilson": clustered_proportion(y.tolist(), sizes.tolist()),
            "deff_cp": clustered_proportion(
                y.tolist(), sizes.tolist(), method=IntervalMethod.CLOPPER_PEARSON
            ),
        }
        ends = {k: (v.low, v.high) for k, v in ivs.items()}
        ends["bootstrap"] = bootstrap(y, sizes, boot_rng, b)
        if oracle:
            ends["cp_true_n_eff"] = true_n_eff_cp(y, sizes, rho)
        for k, (lo, hi) in ends.items():
            hit[k] += lo <= p <= hi
            width[k] += hi - lo
    return {
        "p": p,
        "rho": rho,
        "clusters": int(sizes.size),
        "trials": int(sizes.sum()),
        "reps": reps,
        "coverage": {k: v / reps for k, v in hit.items()},
        "mean_width": {k: v / reps for k, v in width.items()},
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=1000)
    ap.add_argument("--resamples", type=int, default=999)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--holdout", action="store_true")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    reps = 100 if args.quick else args.reps
    if args.holdout:
        rows = []
        for i, (name, sizes, p, rho) in enumerate(holdout_layouts()):
            row = cell(p, rho, sizes, reps, args.resamples, 5000 + 17 * i, oracle=True)
            row["layout"] = name
            rows.append(row)
            cov = "  ".join(f"{k} {v:.3f}" for k, v in row["coverage"].items())
            print(f"{name:>11} p={p:<5} rho={rho:<3}: {cov}", flush=True)
        out = Path(args.out or HOLDOUT)
        out.write_text(
            json.dumps(
                {
                    "benchmark": "cluster_coverage --holdout",
                    "provenance": finish(prov),
                    "rows": rows,
                },
                indent=1,
            )
            + "\n"
        )
        print("wrote", out)
        return
    layouts = {
        "300 x 11": np.full(300, 11),  # the arms study's in-scope k = 3 games
        "30 x 11": np.full(30, 11),
        "40 x 3..20": np.random.default_rng(7).integers(3, 21, size=40),
    }
    rows = []
    seed = 0
    for name, sizes in layouts.items():
        for p in (0.5, 0.9, 0.99, 0.998):
            for rho in (0.0, 0.2, 0.8):
                seed += 10
                row = cell(p, rho, sizes, reps, args.resamples, seed)
                row["layout"] = name
                rows.append(row)
                cov = "  ".join(f"{k} {v:.3f}" for k, v in row["coverage"].items())
                print(f"{name:>10} p={p:<5} rho={rho:<3}: {cov}", flush=True)
    summary = {}
    for k in rows[0]["coverage"]:
        c = [r["coverage"][k] for r in rows]
        low = sum(x < 0.93 for x in c)
        summary[k] = {"min": min(c), "mean": float(np.mean(c)), "below_0.93": low}
    print("summary over", len(rows), "cells:", json.dumps(summary))
    if not args.quick:
        out = Path(args.out or OUT)
        out.write_text(
            json.dumps(
                {
                    "benchmark": "cluster_coverage",
                    "provenance": finish(prov),
                    "confidence": 0.95,
                    "resamples": args.resamples,
                    "summary": summary,
                    "rows": rows,
                },
                indent=1,
            )
            + "\n"
        )
        print("wrote", out)


if __name__ == "__main__":
    main()
