"""``mpsensor decompose``: the cells of C_free and their connectivity graph (sec. 3.2)."""

from __future__ import annotations

import argparse
import enum
import time
from typing import Any

from mpsensor import budget
from mpsensor._validation import fail
from mpsensor.cli._common import PathKind, log, print_rows

__all__ = ["TrackSource", "register", "run"]


class TrackSource(enum.StrEnum):
    """Where the hypothesized tracks of ``mpsensor decompose --tracks`` come from."""

    #: The targets' true lines (their chords of S).
    TARGETS = "targets"
    #: No track: no C-target.
    NONE = "none"


def run(args: argparse.Namespace) -> int:
    """Print the decomposition of one sensor's C_free (a figure and JSON on request)."""
    import networkx as nx

    from mpsensor.decomposition import decompose
    from mpsensor.io import load_scenario, write_json

    scenario = load_scenario(args.scenario)
    n = scenario.n_sensors
    if not 1 <= args.sensor <= n:
        fail("--sensor", f"must be in 1..{n} (sensors are numbered from 1)", args.sensor)
    sensor = scenario.sensors[args.sensor - 1]
    side = scenario.workspace.side
    tracks = []
    if args.tracks == TrackSource.TARGETS:  # the targets' true lines as hypothesized tracks
        chords = (t.chord(side) for t in scenario.targets)
        tracks = [c for c in chords if c is not None]
        n = len(tracks)  # the file's key, before decompose names its argument
        limit = budget.MAX_CTARGET_PAIRS
        budget.check_work("targets", f"{n} tracks", n * n, limit, "C-target pairs (--tracks none)")
    t0 = time.perf_counter()
    dec = decompose(scenario.workspace, sensor.platform, sensor.radius, tracks)
    elapsed = time.perf_counter() - t0
    g = dec.graph
    rows = [
        ("scenario", f"{scenario.name or '-'} ({args.scenario})"),
        ("sensor", f"{args.sensor}: {sensor.name} (radius {sensor.radius:g} m)"),
        ("tracks", str(len(tracks))),
        ("cells", str(g.number_of_nodes())),
        ("observation", str(len(dec.observation_cells()))),
        ("arcs", str(g.number_of_edges())),
        ("components", str(nx.number_connected_components(g))),
        ("C_free area", f"{dec.free_space.area:.6g} m^2"),
        ("time", f"{elapsed * 1e3:.2f} ms"),
    ]
    print_rows(rows)
    if args.plot:
        from mpsensor.plotting import decomposition_figure

        decomposition_figure(dec, scenario.workspace, path=args.plot)
        log.info("wrote %s", args.plot)
    if args.json:
        write_json(args.json, dec.to_dict())
        log.info("wrote %s", args.json)
    return 0


def register(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    """Add the ``decompose`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "decompose",
        parents=common,
        help="cell decomposition and connectivity graph of a sensor (sec. 3.2)",
        description="Void and observation cells of C_free and their connectivity graph.",
        epilog="example: mpsensor decompose problems/scenario2.toml --sensor 2 --plot cells.png",
    )
    p.add_scenario()
    p.add_argument("--sensor", type=int, default=1, help="sensor number, from 1 (default 1)")
    p.add_argument(
        "--tracks",
        choices=[m.value for m in TrackSource],
        default=TrackSource.TARGETS.value,
        help="C-targets from the targets' lines (default) or none",
    )
    p.add_path(
        "--plot", kind=PathKind.FIGURE, metavar="PNG", help="save a Figs. 3.3/3.4-style figure"
    )
    p.add_path("--json", kind=PathKind.FILE, metavar="PATH", help="write cells and arcs as JSON")
    p.set_defaults(func=run)
