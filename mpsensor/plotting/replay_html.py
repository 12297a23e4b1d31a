"""A game's replay as one self-contained HTML page (``mpsensor run --html``).

:func:`replay_data` turns a :class:`~mpsensor.sim.SimulationResult` into the
plain data the page draws (the records that ``events.csv`` and the figures
of :mod:`mpsensor.plotting.game` are made from); :func:`replay_html` puts that
data, as JSON, and the page's script (``mpsensor.plotting._replay_page``)
into one HTML document; :func:`write_replay_html` writes it with the
symlink-safe writer (:func:`mpsensor.io.atomic_write_text`).

The page needs no server and makes no network request: no CDN, no font, no
image; its Content-Security-Policy (``default-src 'none'``) forbids any.
Every text from the scenario (names, event details) is data: the JSON sits
in a ``<script type="application/json">`` with ``<``, ``>`` and ``&``
written as ``\\u003c`` ... (so no ``</script>`` can end it early), and the
script sets text only through ``textContent``, never ``innerHTML``.
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from mpsensor.io.files import atomic_write_text
from mpsensor.plotting._replay_page import PAGE_SCRIPT, PAGE_STYLE

__all__ = ["DIGITS", "replay_data", "replay_html", "write_replay_html"]

#: Decimals kept of every coordinate, time and angle in the page's data
#: (0.01 mm, 10 us, 1e-5 rad: far below what the page can show).
DIGITS = 5

#: Sensor modes in the order of their codes in ``modes`` (0, 1, ...).
_MODES = ("detection", "pursuit")


def _num(x: Any) -> float | None:
    """``x`` rounded to :data:`DIGITS`, ``None`` when not finite (JSON null)."""
    v = float(x)
    return round(v, DIGITS) if math.isfinite(v) else None


def _nums(a: Any) -> Any:
    """An array as nested lists of :func:`_num` values."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        return _num(arr)
    rounded = np.round(arr, DIGITS)
    out = rounded.tolist()
    if np.all(np.isfinite(rounded)):
        return out
    return _nulls(out)


def _nulls(x: Any) -> Any:
    if isinstance(x, list):
        return [_nulls(v) for v in x]
    return x if math.isfinite(x) else None


def _point(p: Any) -> list[float | None] | None:
    return None if p is None else [_num(p[0]), _num(p[1])]


def _one(i: int | None) -> int | None:
    """A 0-based index numbered from 1 (the files' numbering)."""
    return None if i is None else int(i) + 1


def _sensors(sc: Any) -> list[dict[str, Any]]:
    out = []
    for i, s in enumerate(sc.sensors):
        body = None
        if s.platform is not None:  # body-frame vertices: the pose at the origin, heading 0
            body = _nums(s.platform.placed((0.0, 0.0), 0.0))
        out.append(
            {"number": i + 1, "name": str(s.name), "radius": _num(s.radius), "platform": body}
        )
    return out


def _tracks(result: Any, side: float) -> list[dict[str, Any]]:
    """Every track's estimates: ``[time, chord in S or None]`` (None: deleted)."""
    out = []
    for tid, history in sorted(result.tracks.items(), key=lambda kv: str(kv[0])):
        estimates = []
        for when, est in history:
            chord = None if est is None else est.chord(side)
            estimates.append([_num(when), None if chord is None else _nums(chord)])
        target = result.track_targets.get(tid)
        out.append({"id": str(tid), "target": _one(target), "estimates": estimates})
    return out


def _paths(result: Any) -> list[dict[str, Any]]:
    return [
        {
            "time": _num(p.time),
            "end_time": _num(p.end_time),
            "sensor": int(p.sensor) + 1,
            "kind": str(p.kind.value if hasattr(p.kind, "value") else p.kind),
            "waypoints": _nums(np.asarray(p.waypoints, dtype=float).reshape(-1, 2)),
        }
        for p in result.paths
        if len(p.waypoints)
    ]


def _events(result: Any) -> list[dict[str, Any]]:
    """The events as the rows of ``events.csv`` (sensors and targets from 1)."""
    return [
        {
            "kind": str(e.kind.value),
            "time": _num(e.time),
            "position": _point(e.position),
            "sensor": _one(e.sensor),
            "target": _one(e.target),
            "sensor_position": _point(e.sensor_position),
            "detail": str(e.detail),
            "track": None if e.track is None else str(e.track),
        }
        for e in result.events
    ]


def replay_data(result: Any) -> dict[str, Any]:
    """The data of a game's replay page, as plain JSON-ready values.

    Parameters
    ----------
    result : mpsensor.sim.SimulationResult
        Or any object with the same fields.

    Returns
    -------
    dict
        ``name``, ``side`` (m), ``obstacles`` (vertex lists, m), ``times``
        (shape (T,), s), ``states`` (shape (T, N, 3): x, y in m, heading in
        rad), ``modes`` (shape (T, N), codes into ``mode_names``),
        ``target_positions`` (shape (T, M, 2), m; ``None`` when a target is
        not in the game), ``sensors`` (number from 1, name, radius in m,
        body-frame platform vertices), ``targets`` (number, name),
        ``tracks``, ``paths`` and ``events`` (sensors and targets numbered
        from 1, like ``events.csv``), ``end_time`` (s) and ``terminated``.
        Numbers are rounded to :data:`DIGITS` decimals; NaN becomes ``None``.
    """
    sc = result.scenario
    side = float(sc.workspace.side)
    times = np.asarray(result.times, dtype=float)
    if len(times) == 0:
        raise ValueError("result: has no stored states (times is empty)")
    code = {m: k for k, m in enumerate(_MODES)}
    modes = [[code.get(str(m), 0) for m in row] for row in np.asarray(result.sensor_modes)]
    return {
        "name": str(sc.name or ""),
        "side": _num(side),
        "obstacles": [_nums(obs.array) for obs in sc.workspace.obstacles],
        "times": _nums(times),
        "states": _nums(result.sensor_states),
        "mode_names": list(_MODES),
        "modes": modes,
        "target_positions": _nums(result.target_positions),
        "sensors": _sensors(sc),
        "targets": [
            {"number": j + 1, "name": str(getattr(t, "name", "") or "")}
            for j, t in enumerate(sc.targets)
        ],
        "tracks": _tracks(result, side),
        "paths": _paths(result),
        "events": _events(result),
        "end_time": _num(result.end_time),
        "terminated": bool(result.terminated),
    }


def _script_json(data: dict[str, Any]) -> str:
    """JSON safe inside ``<script type="application/json">``: ``<``, ``>``, ``&``
    and the line separators escaped as ``\\uXXXX`` (still the same JSON)."""
    text = json.dumps(data, ensure_ascii=True, allow_nan=False, separators=(",", ":"))
    for ch, esc in (("<", "\\u003c"), (">", "\\u003e"), ("&", "\\u0026")):
        text = text.replace(ch, esc)
    return text


#: No request of any kind: inline script and style only, pictures as data: URLs.
_CSP = "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:"


def replay_html(result: Any) -> str:
    """A game's replay as one self-contained HTML document.

    A time slider, play/pause and the speed, an SVG of the workspace with
    the sensors at time ``t`` (positions linearly interpolated between the
    stored states; sensing disks coloured by the mode at the end of the step
    that holds ``t``, as in the figures; platforms, trails), the
    targets and their tracks so far, the detections, the hypothesized
    tracks, the planned paths being followed, the captures, and the event
    list: clicking an event sets the time to it.

    Parameters
    ----------
    result : mpsensor.sim.SimulationResult

    Returns
    -------
    str
        The page (UTF-8 text; data as in :func:`replay_data`).
    """
    data = replay_data(result)
    title = html.escape(f"mpsensor replay: {data['name'] or 'game'}", quote=True)
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{title}</title>\n<style>{PAGE_STYLE}</style>\n</head>\n<body>\n"
        f'<script type="application/json" id="replay-data">{_script_json(data)}</script>\n'
        f"<script>{PAGE_SCRIPT}</script>\n</body>\n</html>\n"
    )


def write_replay_html(result: Any, path: str | Path) -> Path:
    """Write :func:`replay_html` to ``path`` atomically, never through a symlink
    (:func:`mpsensor.io.atomic_write_text`).

    Parameters
    ----------
    result : mpsensor.sim.SimulationResult
    path : str or Path
        The page to write (``replay.html``).

    Returns
    -------
    Path
        ``path``.
    """
    return atomic_write_text(path, replay_html(result))
