"""The cost of ``AssociationSettings.likelihood_ties`` at the paper's scale (issue 21).

``problems/large.toml`` (N = 50, M = 10, no false alarms, the file's seed) is
played with the switch off and on, alternating, ``repeats`` times each, in
one process (:func:`false_alarms.play`; the switch by ``_bench.association_fields``,
the only change).  Printed
and written: wall time, association time (the game's own module clock), end
time and captures of each game.

Run: ``PYTHONPATH=$PWD python benchmarks/likelihood_cost.py [repeats] [--out FILE]``;
writes ``benchmarks/results/likelihood_cost.json`` unless ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from _bench import association_fields, finish, provenance, stats
from false_alarms import play

OUT = Path(__file__).resolve().parent / "results" / "likelihood_cost.json"


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("repeats", nargs="?", type=int, default=1)
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    runs: dict[str, list[dict]] = {"off": [], "on": []}
    for k in range(a.repeats):
        for name in ("off", "on"):
            with association_fields(likelihood_ties=name == "on"):
                row = play(0.0)
            runs[name].append(row)
            print(f"repeat {k}: likelihood_ties {name}: {row}", flush=True)
    result = dict(
        provenance=finish(prov),
        scenario="problems/large.toml",
        runs=runs,
        wall={n: stats([r["wall_s"] for r in v]) for n, v in runs.items()},
        association={n: stats([r["association_s"] for r in v]) for n, v in runs.items()},
    )
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"written {a.out}")
    return result


if __name__ == "__main__":
    main()
