"""Pursuit benchmark (issue 5): interception, MPC step, and closed-loop capture.

Runs, in one process and one run:

1. ``benchmarks/pursuit_intercept.py``: 10,000 interception problems (3.16)
   vectorized, median time per problem (target <= 20 us) and agreement with
   the bracketing reference;
2. ``benchmarks/pursuit_mpc.py``: the unicycle MPC step (horizon 20,
   dt = 0.1), median and p99 (target <= 2 ms median, warm starts);
3. closed loop (this file): 100 random initial conditions; every step the
   pursuer re-solves the interception from its current state, follows the
   turn-then-straight path of (3.16) with the MPC, and the run ends at
   capture (distance < 0.1 m) or at 3x the predicted time + 5 s.  Reports the
   capture rate and the capture time against the (3.16) prediction.

Run: ``python benchmarks/pursuit.py`` (``--quick`` for a smoke run; ``--out FILE``
to write the JSON elsewhere than ``benchmarks/results/``, parts 1 and 2 then
write theirs beside it).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _bench import finish, provenance  # noqa: E402

from mpsensor.control import Reference, UnicycleMPC, unicycle_step  # noqa: E402
from mpsensor.interception import intercept  # noqa: E402

V_MAX, OMEGA_MAX, DT, HORIZON, CAPTURE = 1.0, 2.0, 0.1, 20, 0.1


def pursuit_reference(pose, sol, t_span):
    """The (3.16) path as a unicycle reference: turn at omega_max, then straight."""
    turn_time = float(sol.arc) / OMEGA_MAX
    omega = OMEGA_MAX if str(sol.turn) == "L" else -OMEGA_MAX
    times = np.arange(0.0, t_span + DT / 2, DT)
    states = np.empty((len(times), 3))
    controls = np.empty((len(times), 2))
    s = np.asarray(pose, float)
    for i, t in enumerate(times):
        states[i] = s
        # split the step at the end of the turn so the reference is exact
        t_turn = min(max(turn_time - t, 0.0), DT)
        u = np.array([V_MAX, omega if t_turn > 0 else 0.0])
        controls[i] = u
        if t_turn > 0:
            s = unicycle_step(s, [V_MAX, omega], t_turn)
            if DT - t_turn > 0:
                s = unicycle_step(s, [V_MAX, 0.0], DT - t_turn)
        else:
            s = unicycle_step(s, [V_MAX, 0.0], DT)
    return Reference(times, states, controls)


def closed_loop(rng, n_runs):
    mpc = UnicycleMPC(V_MAX, OMEGA_MAX, horizon=HORIZON, dt=DT)
    rows = []
    for _ in range(n_runs):
        pose = np.array([*rng.uniform(2, 8, 2), rng.uniform(-math.pi, math.pi)])
        ang = rng.uniform(0, 2 * math.pi)
        tau = pose[:2] + rng.uniform(2, 5) * np.array([math.cos(ang), math.sin(ang)])
        hv = rng.uniform(0, 2 * math.pi)
        vel = rng.uniform(0.2, 0.6) * np.array([math.cos(hv), math.sin(hv)])
        predicted = float(intercept(pose, V_MAX, OMEGA_MAX, tau, vel).time)
        t, state, target = 0.0, pose.copy(), tau.copy()
        mpc.reset()
        captured, fails = False, 0
        t_max = 3 * predicted + 5
        while t < t_max:
            if np.linalg.norm(state[:2] - target) < CAPTURE:
                captured = True
                break
            sol = intercept(state, V_MAX, OMEGA_MAX, target, vel)
            ref = pursuit_reference(state, sol, (HORIZON + 1) * DT)
            step = mpc.step(state, ref.window(0.0, HORIZON, DT))
            fails += not step.status.ok
            state = unicycle_step(state, step.control, DT)
            target = target + DT * vel
            t += DT
        rows.append(
            {
                "predicted": predicted,
                "time": t if captured else None,
                "captured": captured,
                "mpc_failures": fails,
            }
        )
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--runs", type=int, default=None, help="closed-loop runs (100; 10 quick)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--skip-parts", action="store_true", help="only the closed loop")
    ap.add_argument("--out", type=Path, default=None, help="JSON output of part 3")
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    suffix = "_quick.json" if args.quick else ".json"
    out = args.out or ROOT / "benchmarks" / "results" / f"pursuit{suffix}"
    quick = ["--quick"] if args.quick else []
    if not args.skip_parts:
        import pursuit_intercept
        import pursuit_mpc

        def part(name: str) -> list[str]:
            return [*quick, "--out", str(out.parent / f"{name}{suffix}")] if args.out else quick

        print("=" * 30, "1. interception", "=" * 30)
        pursuit_intercept.main(part("pursuit_intercept"))
        print("=" * 30, "2. MPC step", "=" * 30)
        pursuit_mpc.main(part("pursuit_mpc"))
    print("=" * 30, "3. closed-loop capture", "=" * 30)
    n = args.runs or (10 if args.quick else 100)
    rows = closed_loop(np.random.default_rng(args.seed), n)
    cap = [r for r in rows if r["captured"]]
    ratios = [r["time"] / r["predicted"] for r in cap if r["predicted"] > 0]
    over = [r["time"] - r["predicted"] for r in cap]
    print(
        f"runs {n}, captured {len(cap)} ({100 * len(cap) / n:.0f} %), capture radius "
        f"{CAPTURE} m, dt {DT} s, v_max {V_MAX}, omega_max {OMEGA_MAX}"
    )
    if ratios:
        print(
            f"capture time / (3.16) prediction: median {statistics.median(ratios):.3f}, "
            f"min {min(ratios):.3f}, max {max(ratios):.3f}; excess: median "
            f"{statistics.median(over):.2f} s, max {max(over):.2f} s"
        )
    print(f"MPC steps that fell back: {sum(r['mpc_failures'] for r in rows)}")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        json.dumps(
            {
                "provenance": finish(prov),
                "closed_loop": {
                    "runs": n,
                    "captured": len(cap),
                    "capture_radius": CAPTURE,
                    "ratio_median": statistics.median(ratios) if ratios else None,
                    "ratio_max": max(ratios) if ratios else None,
                    "rows": rows,
                },
            },
            indent=2,
        )
    )
    print(f"JSON written to {out}")
    print(f"Reproduce with: {prov['command']}")


if __name__ == "__main__":
    main()
