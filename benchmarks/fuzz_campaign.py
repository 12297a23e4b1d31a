"""The fuzz campaign of issue 25: thousands of ``mpsensor`` command lines on hostile files.

Each case is a scenario file made by one grammar-aware strategy of
``tests/fuzz_grammar.py`` (type confusion per field, duplicated tables, unicode
names, long arrays, degenerate obstacles, sensors and targets inside obstacles,
extreme speeds, ``k > N``, crowds of sensors or targets, tiny steps, every
``[game]`` option with hostile values, BOM/CRLF, deep inline tables), or a
valid file with hostile flags, run through one of ``coverage``, ``run``,
``place``, ``decompose``.

Every case runs in its own process, forked from a parent that imported
mpsensor once (so a case costs its own work, not the ~1 s import; the child
calls ``mpsensor.cli.main`` as the console script does), with a wall-time
bound (60 s by default: a case still running is killed and counted a
*hang*), and its peak resident memory read from ``wait4`` (``ru_maxrss``).
To protect the shared machine the child's address space is capped
(``--as-cap-gb``, 6 by default); a case that reaches it fails its
allocation and is counted in the ``> 1 GB`` column all the same.

Outcomes counted: exit 0; exit 2 with a clean refusal (the last lines of
stderr are ``mpsensor VERB: error: ...`` plus, for a scenario file, one
indented line per problem; no traceback); exit 2 otherwise; a traceback
(``Traceback`` on stderr, an exception escaping ``main``, or death by a
signal); a hang; exit 3 with one error line (a negative result: no feasible
placement); exit 1 (an operating-system error); and, across all of them,
runs above 1 GB.  Each case records its wall and CPU seconds and the load
average when it ended: on a loaded machine a case can pass 60 s of wall time
with far less CPU, so every hang is run again alone afterwards (one job, the
same timeout) and the second outcome is recorded beside it (``hangs_alone``).
The JSON carries its provenance (``_bench.provenance``: commit, state of the
tree, command, machine, load before and after).  Usage::

    nice python benchmarks/fuzz_campaign.py --runs 2000 --seed 2500 --jobs 2 \\
        --out benchmarks/results/fuzz_campaign.json
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import os
import resource
import shutil
import signal
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from _bench import finish, provenance  # noqa: E402
from fuzz_grammar import SEEDS, grammar_mutants  # noqa: E402

VERBS = ("run", "coverage", "place", "decompose")
HOSTILE_FLAGS = ("0", "-1", "1e-9", "1e300", "nan", "inf", "x", "", "2", "0.05", "3", "1e-300")
HOSTILE_FLAGS += ("99999999999999999999", "0x10", "1_000", "\u0661", "--", "-0")
PLACE_METHODS = ("greedy",) * 6 + ("boundary", "lattice", "lloyd", "sqp", "ipopt")
PLACE_METHODS += ("differential_evolution", "all")
GIB = 2**30


def _flag(rng) -> str:
    return HOSTILE_FLAGS[int(rng.integers(len(HOSTILE_FLAGS)))]


def _argv(verb: str, path: str, out: Path, rng, hostile: float) -> list[str]:
    """The command line of a case; each optional flag hostile with probability ``hostile``."""

    def maybe(name: str, normal: str | None) -> list[str]:
        if rng.random() < hostile:
            return [name, _flag(rng)]
        return [name, normal] if normal is not None else []

    if verb == "run":
        argv = ["run", path, "--no-figures", "--quiet", "--out", str(out / "run")]
        argv += maybe("--t-max", None if rng.random() < 0.25 else str(rng.choice(["2", "5", "20"])))
        argv += maybe("--seed", None) + maybe("--dt", None)
        if rng.random() < 0.15:
            argv.remove("--no-figures")
            argv += maybe("--dpi", "40")
        if rng.random() < 0.1:
            argv += ["--controller", "mpc"]
    elif verb == "coverage":
        argv = ["coverage", path, *maybe("--k", None), *maybe("--step", None)]
        if rng.random() < 0.2:
            argv += ["--method", str(rng.choice(["sweep", "cone_union", "inclusion_exclusion"]))]
        if rng.random() < 0.1:
            argv += ["--limit"]
        if rng.random() < 0.2:
            argv += ["--json", str(out / "c.json")]
    elif verb == "place":
        method = PLACE_METHODS[int(rng.integers(len(PLACE_METHODS)))]
        argv = ["place", path, "--method", method, "--quiet", *maybe("--starts", "1")]
        argv += maybe("--k", None) + maybe("--separation", None) + maybe("--seed", None)
        if rng.random() < 0.2:
            argv += ["--json", str(out / "p.json"), "--write-scenario", str(out / "w.toml")]
    else:
        argv = ["decompose", path, *maybe("--sensor", None), "--json", str(out / "d.json")]
        if rng.random() < 0.3:
            argv += ["--tracks", str(rng.choice(["targets", "none"]))]
    return argv


def cases(n: int, seed: int, tmp: Path) -> list[dict]:
    """``n`` cases: 85 % grammar-aware files with sane flags (10 % hostile), 15 %
    valid seed files with hostile flags (50 %)."""
    rng = np.random.default_rng(seed)
    n_files = int(round(0.85 * n))
    files = grammar_mutants(n_files, seed)
    out = []
    for i in range(n):
        case_dir = tmp / f"c{i:05d}"
        case_dir.mkdir(parents=True)
        if i < n_files:
            name, strategy, text = files[i]
            path = case_dir / "s.toml"
            path.write_bytes(text.encode("utf-8", errors="surrogatepass"))
            hostile = 0.1
        else:
            src = SEEDS[int(rng.integers(len(SEEDS)))]
            name, strategy, path, hostile = f"flags-{src.stem}-{i}", "hostile_flags", src, 0.5
        verb = VERBS[int(rng.integers(len(VERBS)))]
        argv = _argv(verb, str(path), case_dir, rng, hostile)
        out.append({"id": i, "name": name, "strategy": strategy, "verb": verb, "argv": argv})
    return out


def _child(argv: list[str], case_dir: Path, as_cap: int) -> None:
    """In the forked child: run the command with stdout/stderr to files; never return."""
    code = 70
    try:
        resource.setrlimit(resource.RLIMIT_AS, (as_cap, as_cap))
        for fd, name in ((1, "stdout"), (2, "stderr")):
            f = os.open(case_dir / name, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            os.dup2(f, fd)
            os.close(f)
        os.chdir(case_dir)
        from mpsensor.cli import main

        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 2
        except BaseException:
            import traceback

            traceback.print_exc()
            code = 70
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code if isinstance(code, int) else 70)


def _clean_refusal(lines: list[str], verb: str) -> bool:
    """The error line, then only indented problem lines (a scenario's problems)."""
    starts = [i for i, line in enumerate(lines) if line.startswith(f"mpsensor {verb}: error:")]
    if len(starts) != 1 and not any(line.startswith("usage:") for line in lines):
        return False
    if not starts:
        return False
    return all(line.startswith("  ") for line in lines[starts[0] + 1 :])


def classify(case: dict, status: int | None, err: str, hung: bool) -> str:
    """The outcome of a case (see the module docstring)."""
    if hung:
        return "hang"
    if "Traceback" in err or status is None or status == 70:
        return "traceback"
    if status < 0:
        return "traceback"  # killed by a signal of its own (SIGSEGV, SIGABRT)
    if status == 0:
        return "exit0"
    lines = [line for line in err.splitlines() if line.strip()]
    if status == 2:
        return "exit2_clean" if _clean_refusal(lines, case["verb"]) else "exit2_other"
    if status == 3:  # a negative result (no feasible placement): one error line, last
        return "exit3_negative" if _clean_refusal(lines, case["verb"]) else "exit3_other"
    return f"exit{status}"


def _status(raw: int) -> int:
    return -os.WTERMSIG(raw) if os.WIFSIGNALED(raw) else os.WEXITSTATUS(raw)


def campaign(
    todo: list[dict], tmp: Path, jobs: int, timeout: float, as_cap: int, log_name: str = "cases"
) -> list[dict]:
    """Run every case (``jobs`` at a time); each gains outcome, seconds, rss_mb, stderr
    (and is appended to ``tmp/<log_name>.jsonl`` as it ends, for a campaign cut short)."""
    log = (tmp / f"{log_name}.jsonl").open("a", encoding="utf-8")
    running: dict[int, tuple[dict, float, bool]] = {}
    queue = collections.deque(todo)
    done = []
    t_report = time.monotonic()
    while queue or running:
        while queue and len(running) < jobs:
            case = queue.popleft()
            case_dir = tmp / f"c{case['id']:05d}"
            pid = os.fork()
            if pid == 0:
                _child(case["argv"], case_dir, as_cap)
            running[pid] = (case, time.monotonic(), False)
        time.sleep(0.01)
        for pid, (case, t0, killed) in list(running.items()):
            got, raw, usage = os.wait4(pid, os.WNOHANG)
            if got == 0:
                if not killed and time.monotonic() - t0 > timeout:
                    os.kill(pid, signal.SIGKILL)
                    running[pid] = (case, t0, True)
                continue
            del running[pid]
            case_dir = tmp / f"c{case['id']:05d}"
            err = (case_dir / "stderr").read_text(errors="replace")
            cpu = usage.ru_utime + usage.ru_stime
            case.update(seconds=round(time.monotonic() - t0, 3), rss_mb=usage.ru_maxrss / 1024)
            case.update(cpu_seconds=round(cpu, 3), load=round(os.getloadavg()[0], 2))
            case["status"] = _status(raw)
            case["outcome"] = classify(case, None if killed else case["status"], err, killed)
            case["stderr_tail"] = err[-400:]
            done.append(case)
            log.write(json.dumps(case, ensure_ascii=True) + "\n")
            log.flush()
        if time.monotonic() - t_report > 30:
            t_report = time.monotonic()
            print(f"  {len(done)}/{len(todo)} cases", file=sys.stderr, flush=True)
    log.close()
    return sorted(done, key=lambda c: c["id"])


def summary(done: list[dict]) -> dict:
    """Counts overall, per verb and per strategy; the cases that are not clean."""
    big = [c for c in done if c["rss_mb"] > 1024]
    counts = collections.Counter(c["outcome"] for c in done)
    by = {
        key: {
            k: dict(collections.Counter(c["outcome"] for c in done if c[key] == k))
            for k in sorted({c[key] for c in done})
        }
        for key in ("verb", "strategy")
    }
    clean = ("exit0", "exit2_clean", "exit3_negative")
    bad = [c for c in done if c["outcome"] not in clean or c["rss_mb"] > 1024]
    loads = [c.get("load", math.nan) for c in done]
    return {
        "runs": len(done),
        "counts": dict(counts),
        "above_1GB": len(big),
        "max_rss_mb": max(c["rss_mb"] for c in done),
        "max_seconds": max(c["seconds"] for c in done),
        "total_seconds": round(sum(c["seconds"] for c in done), 1),
        "max_cpu_seconds": max(c.get("cpu_seconds", math.nan) for c in done),
        "load_at_case_end": {"median": float(np.median(loads)), "max": max(loads)},
        "by_verb": by["verb"],
        "by_strategy": by["strategy"],
        "not_clean": [
            {k: c.get(k) for k in ("id", "name", "strategy", "argv", "outcome", "status")}
            | {k: c.get(k) for k in ("seconds", "cpu_seconds", "load")}
            | {"rss_mb": round(c["rss_mb"]), "stderr_tail": c["stderr_tail"]}
            for c in bad
        ],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=2500)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--as-cap-gb", type=float, default=6.0)
    ap.add_argument("--tmp", type=Path, default=Path("/tmp/mpsensor_fuzz_campaign"))
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/fuzz_campaign.json")
    ap.add_argument("--label", default="")
    ap.add_argument("--from-jsonl", type=Path, help="only summarize the cases of a cut-short run")
    args = ap.parse_args()
    prov = provenance()
    if args.from_jsonl:
        done = [json.loads(line) for line in args.from_jsonl.read_text().splitlines()]
        report(args, prov, done, math.nan, math.nan, [])
        return
    os.environ.setdefault("MPLBACKEND", "Agg")
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    tmp = args.tmp / f"seed{args.seed}"
    shutil.rmtree(tmp, ignore_errors=True)
    todo = cases(args.runs, args.seed, tmp)
    import mpsensor.cli  # noqa: F401  (imported once, before the forks)
    import mpsensor.placement  # noqa: F401
    import mpsensor.sim  # noqa: F401

    t0 = time.monotonic()
    load0 = os.getloadavg()[0]
    done = campaign(todo, tmp, args.jobs, args.timeout, int(args.as_cap_gb * GIB))
    wall = time.monotonic() - t0
    hangs = [c for c in done if c["outcome"] == "hang"]
    alone = []
    if hangs:  # each again, alone: load or work?
        again = [{k: c[k] for k in ("id", "name", "strategy", "verb", "argv")} for c in hangs]
        for c in again:
            shutil.rmtree(tmp / f"c{c['id']:05d}" / "run", ignore_errors=True)
        alone = campaign(again, tmp, 1, args.timeout, int(args.as_cap_gb * GIB), "alone")
    report(args, prov, done, wall, load0, alone)


def report(
    args: argparse.Namespace,
    prov: dict,
    done: list[dict],
    wall: float,
    load0: float,
    alone: list[dict],
) -> None:
    """Write the JSON of a campaign (with its provenance, ``_bench``) and print its counts."""
    result = {
        "provenance": finish(prov),
        "label": args.label,
        "seed": args.seed,
        "jobs": args.jobs,
        "timeout_s": args.timeout,
        "as_cap_gb": args.as_cap_gb,
        "wall_s": round(wall, 1),
        "load_at_start": round(load0, 2),
    } | summary(done)
    result["hangs_alone"] = [
        {k: c.get(k) for k in ("id", "name", "outcome", "status", "seconds", "cpu_seconds")}
        for c in alone
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1, ensure_ascii=True) + "\n")
    keys = ("runs", "counts", "above_1GB", "max_rss_mb", "load_at_start", "load_at_case_end")
    print(json.dumps({k: result[k] for k in keys}))
    print("hangs run again alone:", json.dumps(result["hangs_alone"]))
    print(json.dumps(result["by_strategy"]))
    for c in result["not_clean"][:60]:
        tail = c["stderr_tail"].strip().splitlines()[-1:] or [""]
        print(
            f"{c['id']} {c['outcome']} {c['strategy']} {c['argv'][0]} {c['seconds']}s "
            f"{c['rss_mb']}MB: {tail[0][:200]!r}"
        )


if __name__ == "__main__":
    main()
