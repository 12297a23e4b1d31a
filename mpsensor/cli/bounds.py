"""``mpsensor bounds``: N_min, T_u and the N_l, T_l table of Theorem 4.1."""

from __future__ import annotations

import argparse
from typing import Any

from mpsensor._validation import check_int
from mpsensor.cli._common import PathKind, flag_names, log

__all__ = ["BOUNDS_ROWS", "MAX_BOUNDS_ROWS", "register", "ring_rows", "run"]


#: Argument of :mod:`mpsensor.bounds` -> the flag of ``mpsensor bounds`` that sets it.
_BOUNDS_FLAGS = {
    "side": "--L",
    "radius": "--r",
    "k": "--k",
    "n_targets": "--M",
    "n_sensors": "--N",
    "v_target_min": "--vt-min",
    "v_target_mean": "--vt-mean",
    "v_pursuer_mean": "--vp-mean",
    "v_pursuer_max": "--vp-max",
}


#: Default and largest number of rows of the N_l, T_l table of ``mpsensor bounds``.
BOUNDS_ROWS, MAX_BOUNDS_ROWS = 20, 10_000


#: Namespace attribute of ``mpsensor bounds`` -> its flag (the JSON record's inputs).
_BOUNDS_ARGS = {
    "L": "--L",
    "r": "--r",
    "k": "--k",
    "M": "--M",
    "vt_min": "--vt-min",
    "vt_mean": "--vt-mean",
    "vp_mean": "--vp-mean",
    "vp_max": "--vp-max",
}


def ring_rows(top: int, limit: int) -> list[int]:
    """Which rings ``l`` the N_l, T_l table shows: all of ``1..top`` if they
    fit in ``limit`` rows, else ``limit`` values spread geometrically from 1
    to ``top`` (both included), so that the table stays short for any radius.

    Examples
    --------
    >>> ring_rows(3, 20)
    [1, 2, 3]
    >>> ring_rows(2_500_000_000, 5)
    [1, 224, 50059, 11186934, 2500000000]
    """
    if top <= limit:
        return list(range(1, top + 1))
    rows: list[int] = []
    for i in range(limit):
        left = limit - 1 - i  # rows still to come after this one
        if not rows:
            x = 1 if limit > 1 else top
        else:  # the geometric step from the last row to top over the rows left
            prev = rows[-1]
            x = max(round(prev * (top / prev) ** (1.0 / (left + 1))), prev + 1)
        rows.append(min(x, top - left))
    return rows


def run(args: argparse.Namespace) -> int:
    """Print the bounds of Theorem 4.1 (and write them as JSON with ``--json``)."""
    with flag_names(_BOUNDS_FLAGS):  # name the command-line flags, not the arguments
        return _bounds(args)


def _bounds(args: argparse.Namespace) -> int:
    from mpsensor import bounds

    rows_limit = check_int("--rows", args.rows, minimum=1, maximum=MAX_BOUNDS_ROWS)
    nmin = bounds.n_min(args.L, args.r, args.k)
    n = nmin if args.N is None else args.N
    # the speeds are checked with the flags' names (a rule may name another speed)
    speeds = bounds.check_speeds(
        args.vt_min, args.vt_mean, args.vp_mean, args.vp_max, names=_BOUNDS_FLAGS
    )
    terms = bounds.t_u_terms(args.L, args.r, args.k, args.M, n, speeds, as_printed=args.as_printed)
    form = "as printed in the paper" if args.as_printed else "corrected (errata B1-B8)"
    print(f"Theorem 4.1, {form}")
    print(f"  L = {args.L:g} m, r = {args.r:g} m, k = {args.k}, M = {args.M}")
    print(
        f"  V_tau,min = {args.vt_min:g}, mean V_tau = {args.vt_mean:g}, "
        f"mean V_p = {args.vp_mean:g}, V_p,max = {args.vp_max:g} m/s"
    )
    print(f"N_min = {nmin}")
    note = "" if n >= nmin else "  (N < N_min: not a guarantee, the game may never end)"
    print(f"T_u(N = {n}) = {terms.total:.6g} s{note}")
    print(f"  detection     {terms.detect:.6g} s")
    print(f"  observation   {terms.observe:.6g} s")
    print(f"  first capture {terms.capture_first:.6g} s")
    print(f"  later capture {terms.capture_rest:.6g} s")
    top = bounds.ell_max(args.L, args.r)
    rings = []
    if top == 0:
        print("N_l, T_l: no concentric ring beyond the boundary fits (r > L/4)")
    else:
        for ell in ring_rows(top, rows_limit):
            n_l = bounds.n_ell(args.L, args.r, args.k, args.M, ell, as_printed=args.as_printed)
            t_l = bounds.t_ell(args.L, args.r, ell, speeds, k=args.k, as_printed=args.as_printed)
            rings.append({"l": ell, "n_l": n_l, "t_l": t_l})
        cells = [(str(x["l"]), str(x["n_l"]), f"{x['t_l']:.6g}") for x in rings]
        w = [max(len(head), *(len(c[i]) for c in cells)) for i, head in enumerate(("l", "N_l"))]
        print(f"{'l':>{w[0] + 2}} {'N_l':>{w[1] + 2}} {'T_l (s)':>12}")
        for a, b, c in cells:
            print(f"{a:>{w[0] + 2}} {b:>{w[1] + 2}} {c:>12}")
        if len(rings) < top:
            print(f"({len(rings)} of the {top:,} rings l = 1..{top:,}; --rows to show more)")
        print(
            "(N_l sensors in l rings reach T_l, eq. (4.4) / (C.8); termination itself needs "
            "N >= N_min)"
        )
    if args.json:
        from mpsensor.io import write_json

        inputs = {flag.lstrip("-"): getattr(args, name) for name, flag in _BOUNDS_ARGS.items()}
        inputs["N"] = n
        record = {
            "form": "printed" if args.as_printed else "corrected",
            "inputs": inputs,
            "n_min": nmin,
            "t_u": terms._asdict(),
            "l_max": top,
            "rings": rings,
        }
        write_json(args.json, record)
        log.info("wrote %s", args.json)
    return 0


def register(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    """Add the ``bounds`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "bounds",
        parents=common,
        help="N_min, T_u and the N_l, T_l table of Theorem 4.1",
        description="Closed-form bounds of Theorem 4.1 (corrected unless --as-printed).",
        epilog=(
            "example: mpsensor bounds --L 100000 --r 5000 --k 3 --M 10 "
            "--vt-min 5 --vt-mean 7 --vp-mean 15 --vp-max 20"
        ),
    )
    p.add_argument("--L", type=float, required=True, help="side of the square, m")
    p.add_argument("--r", type=float, required=True, help="sensing radius, m")
    p.add_argument("--k", type=int, required=True, help="required detections (>= 2)")
    p.add_argument("--M", type=int, required=True, help="number of targets")
    p.add_argument("--vt-min", type=float, required=True, help="minimum target speed, m/s")
    p.add_argument("--vt-mean", type=float, required=True, help="mean target speed, m/s")
    p.add_argument("--vp-mean", type=float, required=True, help="mean pursuer speed, m/s")
    p.add_argument("--vp-max", type=float, required=True, help="maximum pursuer speed, m/s")
    p.add_argument("--N", type=int, help="number of sensors for T_u (default N_min)")
    p.add_argument("--as-printed", action="store_true", help="the paper's printed formulas")
    p.add_argument(
        "--rows",
        type=int,
        default=BOUNDS_ROWS,
        help=f"at most this many rows of the N_l, T_l table, spread over l = 1..floor(L/4r) "
        f"(default {BOUNDS_ROWS}, at most {MAX_BOUNDS_ROWS:,})",
    )
    p.add_path("--json", kind=PathKind.FILE, metavar="PATH", help="also write the bounds as JSON")
    p.set_defaults(func=run)
