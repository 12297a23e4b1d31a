"""Where the placement NLP's time goes, and two solvers tried instead (issue 23).

Three measurements, each side by side in one process:

1. **IPOPT's own cost per iteration**: the suite problem's NLP (the default
   settings) solved from random starts with ``max_iter`` 0, 1, 5 and 20 at
   smoothing 1; the time less the surrogate's (CasADi's ``t_wall_nlp_*``
   statistics) per iteration.  And a toy NLP (20 variables, bounds only, an
   SX objective) with the limited-memory and the exact Hessian.
2. **The exact Hessian** (``far_pairs=True``: the CasADi expression, whose
   Hessian CasADi differentiates) against the default (limited-memory,
   numpy pairs; and limited-memory on the CasADi expression), on the same
   random starts, both continuation stages: time, iterations and the exact
   :math:`P_S^k` of the results.
3. **CasADi's ``sqpmethod`` + ``qrqp``** (``method="sqp"``) against IPOPT on
   the same starts.

Run: ``python benchmarks/placement_nlp_solvers.py --problems s2_box,hetero_k3
--starts 8 --out benchmarks/results/placement_nlp_solvers.json``.

Findings (session 37, load 0.6-1.7, a slow machine state): IPOPT's own work is
about 1.0-1.4 ms per iteration on these problems (10-20 variables) besides the
surrogate's; on the toy 0.67 ms per iteration limited-memory, 0.3 ms exact.
The exact Hessian takes 20-35 % fewer iterations, several times the time and
gives lower mean exact values; ``sqpmethod`` is faster on s2_box and far
slower and worse on hetero_k3 (65 constraints).  Neither is adopted.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from _bench import finish, provenance

sys.path.insert(0, str(Path(__file__).parent))
import placement as suite  # noqa: E402

from mpsensor.placement import NLPSettings  # noqa: E402
from mpsensor.placement.nlp import _get_nlp  # noqa: E402
from mpsensor.scenario import PlacementMethod  # noqa: E402


def _fn_time(stats: dict) -> float:
    return sum(stats.get(f"t_wall_nlp_{k}", 0.0) for k in ("f", "g", "grad_f", "jac_g"))


def per_iteration(name: str, starts: int) -> dict:
    """IPOPT's time per iteration beside the surrogate's, from ``max_iter`` 0-20."""
    _, build, kw = suite.PROBLEMS[name]
    problem, s = build(), NLPSettings(**kw)
    rows = {}
    for max_iter in (0, 1, 5, 20):
        nlp = _get_nlp(
            problem, PlacementMethod.IPOPT, {"max_iter": max_iter}, s.n_headings, s.max_tracks
        )
        rng = np.random.default_rng(0)
        walls, fns, its = [], [], []
        for _ in range(starts):
            x0 = nlp.lbx + (nlp.ubx - nlp.lbx) * rng.random(len(nlp.lbx))
            t0 = time.perf_counter()
            nlp.solve(x0, 1.0)
            walls.append(time.perf_counter() - t0)
            st = nlp.solver.stats()
            fns.append(_fn_time(st))
            its.append(int(st["iter_count"]))
        rows[max_iter] = {
            "wall_ms": 1e3 * statistics.median(walls),
            "surrogate_ms": 1e3 * statistics.median(fns),
            "iterations": statistics.median(its),
        }
    a, b = rows[1], rows[20]
    own = ((b["wall_ms"] - b["surrogate_ms"]) - (a["wall_ms"] - a["surrogate_ms"])) / 19
    return {"by_max_iter": rows, "ipopt_own_ms_per_iteration": own, "n_g": nlp.n_g}


def toy() -> dict:
    """A 20-variable NLP with bounds only: IPOPT's ms per iteration, both Hessians."""
    import casadi as ca

    n = 20
    x = ca.SX.sym("x", n)
    f = ca.sum1((x - ca.DM(np.arange(n) / n)) ** 4) + ca.sum1(ca.sin(3 * x))
    out = {}
    rng = np.random.default_rng(0)
    for hess in ("limited-memory", "exact"):
        opts = {
            "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.hessian_approximation": hess, "ipopt.max_iter": 20, "ipopt.tol": 1e-12,
        }  # fmt: skip
        solver = ca.nlpsol("toy", "ipopt", {"x": x, "f": f}, opts)
        ms = []
        for _ in range(20):
            t0 = time.perf_counter()
            solver(x0=rng.random(n), lbx=-1, ubx=2)
            its = max(int(solver.stats()["iter_count"]), 1)
            ms.append(1e3 * (time.perf_counter() - t0) / its)
        out[hess] = statistics.median(ms)
    return out


def compare(name: str, starts: int) -> dict:
    """Default, limited-memory on the CasADi expression, exact Hessian and sqpmethod
    from the same random starts (both continuation stages)."""
    _, build, kw = suite.PROBLEMS[name]
    problem, s = build(), NLPSettings(**kw)
    arms = {
        "ipopt_lbfgs_pairs": (PlacementMethod.IPOPT, {}, True),
        "ipopt_lbfgs_sx": (PlacementMethod.IPOPT, {}, False),
        "ipopt_exact_sx": (PlacementMethod.IPOPT, {"hessian_approximation": "exact"}, False),
        "sqp_pairs": (PlacementMethod.SQP, {}, True),
    }
    nlps = {
        k: _get_nlp(problem, m, o, s.n_headings, s.max_tracks, p) for k, (m, o, p) in arms.items()
    }
    ref = nlps["ipopt_lbfgs_pairs"]
    rng = np.random.default_rng(1)
    x0s = [ref.lbx + (ref.ubx - ref.lbx) * rng.random(len(ref.lbx)) for _ in range(starts)]
    out = {}
    for key, nlp in nlps.items():
        total, iters, values = 0.0, 0, []
        for x0 in x0s:
            x = x0
            t0 = time.perf_counter()
            for smoothing in s.smoothing:
                st = nlp.solve(x, smoothing)
                x, iters = st.x, iters + st.iterations
            total += time.perf_counter() - t0
            values.append(float(problem.objective(x.reshape(-1, 2))))
        out[key] = {
            "time_s": total,
            "iterations": iters,
            "mean_exact": float(np.mean(values)),
            "exact": values,
        }
        print(f"{name} {key:18s} {total:7.3f} s {iters:5d} it  mean P {np.mean(values):.5f}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", default="s2_box,hetero_k3")
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument(
        "--out", type=Path, default=Path("benchmarks/results/placement_nlp_solvers.json")
    )
    a = ap.parse_args()
    prov = provenance()
    res = {"toy_ms_per_iteration": toy(), "problems": {}}
    print(f"toy: ms per iteration {res['toy_ms_per_iteration']}")
    for name in a.problems.split(","):
        row = {"per_iteration": per_iteration(name, a.starts), "solvers": compare(name, a.starts)}
        print(f"{name}: IPOPT's own {row['per_iteration']['ipopt_own_ms_per_iteration']:.2f} ms/it")
        res["problems"][name] = row
    a.out.write_text(json.dumps({"provenance": finish(prov), **res}, indent=1) + "\n")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
