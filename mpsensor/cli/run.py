"""``mpsensor run``: the detection-pursuit game of a scenario (sec. 5, Algorithm 1)."""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mpsensor._validation import fail
from mpsensor.cli._common import PathKind, check_dpi, default_run_dir, flag_names, log
from mpsensor.scenario.settings import Controller, PolicyName

__all__ = [
    "RUN_OUTPUTS",
    "is_scenario2",
    "paper_table_5_1",
    "register",
    "run",
    "side_by_side",
    "stale_outputs",
]


def paper_table_5_1() -> list[str]:
    """Table 5.1 of the paper as lines of text (title, header, rule, 12 rows):
    :data:`mpsensor.sim.PAPER_TABLE_5_1` formatted by :func:`mpsensor.sim.event_table`."""
    from mpsensor.sim.records import PAPER_TABLE_5_1, event_table

    return ["Table 5.1 of the paper (Scenario 2)", *event_table(PAPER_TABLE_5_1).splitlines()]


def side_by_side(left: Sequence[str], right: Sequence[str], *, gap: str = "   |   ") -> str:
    """Two blocks of lines next to each other (the left one padded)."""
    width = max((len(x) for x in left), default=0)
    n = max(len(left), len(right))
    rows = []
    for i in range(n):
        a = left[i] if i < len(left) else ""
        b = right[i] if i < len(right) else ""
        rows.append(f"{a:<{width}}{gap}{b}".rstrip() if b else a.rstrip())
    return "\n".join(rows)


def is_scenario2(scenario: Any) -> bool:
    """Whether ``scenario`` is the paper's Scenario 2 (compared with Table 5.1).

    Its name is ``"scenario2"`` and its workspace, sensors and targets are
    those of the shipped file (``mpsensor.examples.path("scenario2")``): a
    copy with moved sensors (``mpsensor place --write-scenario``) is not.
    """
    if scenario.name != "scenario2":
        return False
    from mpsensor.examples import path
    from mpsensor.io import load_scenario

    ref = load_scenario(path("scenario2"))
    return (scenario.workspace, scenario.sensors, scenario.targets) == (
        ref.workspace,
        ref.sensors,
        ref.targets,
    )


def run(args: argparse.Namespace) -> int:
    """Play the game, print its event log (beside Table 5.1 for Scenario 2) and
    a summary, and write the event table, the summary and the figures."""
    from mpsensor.io import load_scenario

    scenario = load_scenario(args.scenario)
    # after the file is checked (exit 2 first)
    config = _config(args, scenario)
    # the default folder is runs/<name> with the name made safe (never outside the cwd)
    out = Path(args.out) if args.out is not None else default_run_dir(scenario.name, args.scenario)
    name = scenario.name or Path(args.scenario).stem
    # the game's modules (imported on first use) before its clock: the wall time
    # printed is the game's, not the imports' (about 1.3 s of a 1.6 s run before)
    import mpsensor.sim.engine  # noqa: F401

    t0 = time.perf_counter()
    result = _simulate(scenario, config, name, quiet=args.quiet)
    wall = time.perf_counter() - t0
    _print_game(result, scenario, config, wall)
    written = _write_files(result, out, args)
    print(f"wrote {len(written)} files to {out}: " + ", ".join(p.name for p in written))
    _warn_of_stale(out, written)
    return 0


#: Names of the files ``mpsensor run`` writes in one mode or another (globs).
RUN_OUTPUTS = ("events.csv", "summary.json", "game_*.png", "game.gif", "replay.html")


def stale_outputs(out: Path, written: Sequence[Path]) -> list[str]:
    """Names of the files in ``out`` that ``mpsensor run`` writes in some mode
    (:data:`RUN_OUTPUTS`) and that are not among ``written``: an earlier run's
    figures, GIF or replay page left beside this run's files (sorted)."""
    fresh = {p.name for p in written}
    found = {p.name for pattern in RUN_OUTPUTS for p in out.glob(pattern) if p.is_file()}
    return sorted(found - fresh)


def _warn_of_stale(out: Path, written: Sequence[Path]) -> None:
    """One warning naming the files of an earlier run left in ``out`` (never deleted)."""
    stale = stale_outputs(out, written)
    if stale:
        log.warning(
            "%s also holds files of an earlier run: %s (not rewritten)", out, ", ".join(stale)
        )


def _config(args: argparse.Namespace, scenario: Any) -> Any:
    """The scenario's :class:`~mpsensor.sim.GameConfig` with the flags' overrides."""
    import dataclasses

    from mpsensor.sim import GameConfig

    overrides: dict[str, Any] = {}
    for flag, field, value in (
        ("--t-max", "t_max", args.t_max),
        ("--dt", "dt", args.dt),
    ):
        if value is not None:
            if not value > 0:
                fail(flag, "must be > 0", value)
            overrides[field] = value
    for field, value in (
        ("seed", args.seed),
        ("policy", args.policy),
        ("controller", args.controller),
    ):
        if value is not None:
            overrides[field] = value
    if args.fps is not None and args.fps < 1:
        fail("--fps", "must be >= 1", args.fps)
    check_dpi("--dpi", args.dpi, animate=bool(getattr(args, "animate", False)))
    config = GameConfig.from_scenario(scenario)
    if overrides:  # a rule a flag's value breaks names the flag
        flags = {"t_max": "--t-max", "dt": "--dt"}
        names = {f: flags.get(f, f"--{f}") for f in overrides}
        names.setdefault("dt", "[game] dt")  # the file's, against a --t-max
        with flag_names(names):
            config = dataclasses.replace(config, **overrides)
    return config


def _simulate(scenario: Any, config: Any, name: str, *, quiet: bool) -> Any:
    """:func:`mpsensor.simulate` with a progress bar of the simulated time on stderr
    (a plain line every 30 s when stderr is not a terminal)."""
    from mpsensor.cli._progress import progress_bar
    from mpsensor.sim import simulate

    bar = progress_bar(
        f"simulating {name}",
        float(config.t_max),
        quiet=quiet,
        unit="s",
        bar_format=(
            "{desc}: {percentage:3.0f}%|{bar}| t = {n:.2f}/{total:g} s [{elapsed}<{remaining}]"
        ),
    )

    def progress(t: float, t_max: float) -> None:
        if bar.total != t_max:
            bar.total = float(t_max)
        step = min(float(t), float(t_max)) - bar.n
        if step > 0:
            bar.update(step)

    try:
        return simulate(scenario, config, progress=progress)
    finally:
        bar.close()


def _print_game(result: Any, scenario: Any, config: Any, wall: float) -> None:
    """Print the event log (beside Table 5.1 for Scenario 2) and the game's summary."""
    from mpsensor.sim import compare_events
    from mpsensor.sim.outcomes import GameEnd

    s = result.summary
    if is_scenario2(scenario):
        comparison = compare_events(result.events)
        print(comparison.format(left=f"this run (seed {config.seed}, policy {s.policy})"))
    else:
        print(result.event_table())
        if scenario.name == "scenario2":
            log.info("not Scenario 2's sensors and targets: not compared with Table 5.1")
    if any(e.kind == "capture" for e in result.events):  # (EventKind, a StrEnum) not x, y
        print(
            "Position: the measured point of a detection, the goal of a deployment, the pursuer "
            "at a capture (events.csv: x, y the target; sensor_x, sensor_y the pursuer)"
        )
    if result.terminated:
        state = f"terminated at t = {result.end_time:.2f} s"
    elif s.end_reason == GameEnd.CLEARED:  # nothing left in S, a target escaped
        state = (  # "terminated" is the paper's: every target captured (sec. 2)
            f"NOT terminated: {s.escapes} of {len(scenario.targets)} targets escaped; "
            f"no target left in S at t = {result.end_time:.2f} s"
        )
    else:
        state = f"NOT terminated at t_max = {config.t_max:g} s (end time {result.end_time:.2f} s)"
    speed = f" ({s.simulated_time / wall:.0f}x real time)" if wall > 0 else ""
    ended = result.terminated or s.end_reason == GameEnd.CLEARED
    # only the rearrangement plays on past the step that ended the game
    played_on = s.simulated_time > result.end_time + config.dt * (1.0 + 1e-9)
    if ended and config.final_rearrangement and played_on:
        speed += ", including the final rearrangement after the game"
    if s.placement is not None:
        print(_placement_line(s.placement, result.scenario))
    print(
        f"game {state}; captures {s.captures}/{scenario.n_targets}, detections "
        f"{s.detections}; simulated {s.simulated_time:.2f} s in {wall:.2f} s of wall time{speed}"
    )
    fates = ", ".join(f"target {o.target + 1} {o.fate} ({o.stage})" for o in s.outcomes)
    if fates:
        print(f"targets: {fates}")
    c = s.control
    if c.controller == Controller.MPC:
        counts = ", ".join(f"{k} {v}" for k, v in sorted(c.status_counts.items()))
        print(
            f"MPC: {c.steps} steps every {c.period:g} s ({counts}), {c.fallbacks} fallbacks; "
            f"tracking error rms {c.tracking_rms:.3f} m, max {c.tracking_max:.3f} m"
        )


def _placement_line(placement: Any, scenario: Any) -> str:
    """What the scenario's ``[game] placement`` did before the game: the
    sensors' new positions (numbered from 1), or why they stayed."""
    what = f"{placement.method} (P_S^{scenario.k_partial} = {placement.objective:.4f})"
    if not placement.used:
        why = f": {placement.message}" if placement.message else ""
        return f"placement: {what} not used, the sensors start where the file puts them{why}"
    spots = [s.position for s in scenario.sensors]
    at = ", ".join(f"{i + 1} ({x:.2f}, {y:.2f})" for i, (x, y) in enumerate(spots))
    return f"placement: the sensors were moved before the game by {what} to: {at}"


def _write_files(result: Any, out: Path, args: argparse.Namespace) -> list[Path]:
    """Write events.csv, summary.json, the figures, the GIF and the replay page into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "events.csv", out / "summary.json"]
    result.to_csv(written[0])
    result.to_json(written[1])
    if not args.no_figures or args.animate:
        from mpsensor import plotting

        dpi = {} if args.dpi is None else {"dpi": args.dpi}
        if not args.no_figures:
            written += plotting.game_figures(result, out, **dpi)
        if args.animate:
            written.append(_animate(result, out / "game.gif", args, dpi))
    if args.html:
        from mpsensor.plotting.replay_html import write_replay_html

        written.append(write_replay_html(result, out / "replay.html"))
    return written


def _animate(result: Any, path: Path, args: argparse.Namespace, dpi: dict[str, int]) -> Path:
    """:func:`mpsensor.plotting.animate_game` with a progress bar of the frames on
    stderr (a plain line every 30 s when stderr is not a terminal)."""
    from mpsensor import plotting
    from mpsensor.cli._progress import progress_bar

    fps = {} if args.fps is None else {"fps": args.fps}
    bar = progress_bar(f"writing {path.name}", 0, quiet=args.quiet, unit="frames")

    def progress(done: int, total: int) -> None:
        if bar.total != total:
            bar.total = total
        if done > bar.n:
            bar.update(done - bar.n)

    try:
        return plotting.animate_game(result, path, progress=progress, **fps, **dpi)
    finally:
        bar.close()


def register(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    """Add the ``run`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "run",
        parents=common,
        help="play the detection-pursuit game (sec. 5, Algorithm 1)",
        description=(
            "Simulate the detection-pursuit game of a scenario (Algorithm 1): print the "
            "event log (for the paper's Scenario 2, next to Table 5.1 with a verdict per row) "
            "and a summary, and write events.csv and summary.json (sensors and targets "
            "numbered from 1), figures in the style of Figs. 5.2-5.7 and optionally a GIF "
            "and a replay page for the browser (replay.html) into --out."
        ),
        epilog="example: mpsensor run problems/scenario2.toml --out runs/scenario2 --animate",
    )
    p.add_scenario()
    p.add_path(
        "--out",
        kind=PathKind.FOLDER,
        metavar="DIR",
        help="output directory (default runs/<scenario name>)",
    )
    p.add_argument("--seed", type=int, help="random seed (default: the scenario's)")
    p.add_argument("--t-max", type=float, metavar="S", help="time limit, s (default: scenario)")
    p.add_argument("--dt", type=float, metavar="S", help="time step, s (default: scenario)")
    p.add_argument(
        "--policy",
        choices=[m.value for m in PolicyName],
        help="decision rules (default: the scenario's [game] policy, else reward)",
    )
    p.add_argument(
        "--controller",
        choices=[m.value for m in Controller],
        help="path following: the reference's controls or the tracking MPC (default: scenario)",
    )
    p.add_argument(
        "--animate",
        action="store_true",
        help="also write game.gif (slow: up to 200 frames drawn one by one; Scenario 2 took "
        "about 40 s here)",
    )
    p.add_argument("--fps", type=int, metavar="N", help="frames per second of game.gif (10)")
    p.add_argument(
        "--dpi",
        type=int,
        metavar="N",
        help="resolution of the figures and the GIF (default: 120 for the figures, 80 for the GIF)",
    )
    p.add_argument("--no-figures", action="store_true", help="do not write the PNG figures")
    p.add_argument(
        "--html",
        action="store_true",
        help="also write replay.html: the game in a browser, one file with no network use",
    )
    p.set_defaults(func=run)
