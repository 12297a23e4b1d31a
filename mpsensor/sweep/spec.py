"""The parameter grid of a sweep: :class:`SweepSpec`, its TOML file and the game ids.

A spec file's keys are documented in ``problems/README.md`` ("Sweep spec
files"); every key is optional and takes the default of :class:`SweepSpec`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from mpsensor._validation import (
    Checker,
    check_int,
    check_number_list,
    check_positive,
    check_real,
    is_number,
)
from mpsensor.errors import InvalidArgumentError
from mpsensor.io import read_toml
from mpsensor.scenario import game_problems

__all__ = ["GRID_KEYS", "PARAM_KEYS", "SCALAR_KEYS", "SweepSpec", "game_id", "load_sweep_spec"]

#: Keys of a spec that are lists (the grid axes), in the order of the game id.
GRID_KEYS: tuple[str, ...] = (
    "side",
    "radius",
    "k",
    "n_sensors",
    "n_targets",
    "v_target",
    "v_pursuer_max",
    "omega_max",
    "dt",
    "t_max",
    "seeds",
)

#: Keys of a spec that are one value for every game.
SCALAR_KEYS: tuple[str, ...] = (
    "name",
    "t_max_factor",
    "target_interval",
    "heading_spread",
    "capture_radius",
    "capture_timeframe",
    "replan_interval",
)

#: Keys of the parameters of one game (an element of :meth:`SweepSpec.games`,
#: ``game_id`` aside), in order.
PARAM_KEYS: tuple[str, ...] = (
    "side",
    "radius",
    "k",
    "n_sensors",
    "n_targets",
    "v_target_min",
    "v_target_max",
    "v_pursuer_max",
    "omega_max",
    "dt",
    "t_max",
    "t_max_factor",
    "target_interval",
    "heading_spread",
    "capture_radius",
    "capture_timeframe",
    "replan_interval",
    "seed",
)

#: Integer grid axes and their minimum.
_INT_AXES = {"k": 2, "n_sensors": 1, "n_targets": 1, "seeds": 0}
_POSITIVE_AXES = ("side", "radius", "v_pursuer_max", "omega_max", "dt", "t_max")
#: Keys of a spec file that are read and ignored.
_IGNORED_KEYS = ("schema_version", "description")


def _collect(chk: Checker, check: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Run a raise-first check, recording its problem instead (None then)."""
    try:
        return check(*args, **kwargs)
    except InvalidArgumentError as exc:
        chk.extend(exc.problems)
        return None


def _speed_ranges(chk: Checker, value: Any) -> tuple[tuple[float, float], ...] | None:
    """``v_target``: a list of ``(min, max)`` pairs (one pair alone is a list of one)."""
    if not isinstance(value, (list, tuple)):
        chk.add("v_target", value, "must be a list of [min, max] pairs")
        return None
    pairs = [value] if len(value) == 2 and all(is_number(x) for x in value) else list(value)
    if not pairs:
        chk.add("v_target", value, "must not be empty")
        return None
    out = []
    for i, pair in enumerate(pairs):
        name = f"v_target[{i}]"
        numbers = _collect(chk, check_number_list, name, pair, float)
        if numbers is None:
            continue
        if len(numbers) != 2 or not 0 < numbers[0] <= numbers[1]:
            chk.add(name, pair, "must be a pair [min, max] with 0 < min <= max")
            continue
        out.append((numbers[0], numbers[1]))
    return tuple(out) if len(out) == len(pairs) else None


@dataclass(frozen=True)
class SweepSpec:
    r"""A parameter grid of games (the games: :func:`mpsensor.sweep.make_game`).

    Every grid axis is a tuple; the games are the Cartesian product of the
    axes, in the order of :data:`GRID_KEYS`, ``seeds`` varying fastest.
    Grid values are normalised (floats, ints); the scalars are checked but
    kept as given, since :func:`game_id` hashes them.

    Parameters
    ----------
    side, radius : tuple of float
        :math:`L` and :math:`r`, m.
    k : tuple of int
        Required detections (>= 2).
    n_sensors, n_targets : tuple of int
        :math:`N` and :math:`M` (>= 1).
    v_target : tuple of (float, float)
        Target speed ranges ``(v_target_min, v_target_max)``, m/s.
    v_pursuer_max, omega_max : tuple of float
        Sensor limits, m/s and rad/s (``v_pursuer_max`` must exceed the
        target maximum speed: a game that breaks it records the error).
    dt : tuple of float
        Game time step, s.
    t_max : tuple of float
        Time limit, s.  Empty: ``t_max_factor`` times the corrected
        :math:`T_u` of the game.
    seeds : tuple of int
        Game seeds (>= 0), the seed of :class:`mpsensor.sim.GameConfig` too.
    t_max_factor : float or None
        Used when ``t_max`` is empty (> 0 then).
    target_interval : float
        ``t0`` of target ``j`` is ``j * target_interval``, s (>= 0).
    heading_spread : float
        Half-width of the heading offset about the inward normal, rad
        (``0 < spread <= pi/2``).
    capture_radius : float or None
        m (> 0); ``None``: the simulator's default ``0.02 L``.
    capture_timeframe, replan_interval : float
        s (>= 0 and > 0), passed to :class:`mpsensor.sim.GameConfig`.
    name : str

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Listing every bad field, by name (``"k: must be >= 2, got 1"``).

    Examples
    --------
    >>> spec = SweepSpec(n_sensors=(6, 9), seeds=(0, 1))
    >>> spec.n_games
    4
    >>> [(g["n_sensors"], g["seed"]) for g in spec.games()]
    [(6, 0), (6, 1), (9, 0), (9, 1)]
    >>> spec.v_target
    ((0.1, 0.2),)
    """

    side: tuple[float, ...] = (10.0,)
    radius: tuple[float, ...] = (2.5,)
    k: tuple[int, ...] = (3,)
    n_sensors: tuple[int, ...] = (9,)
    n_targets: tuple[int, ...] = (1,)
    v_target: tuple[tuple[float, float], ...] = ((0.1, 0.2),)
    v_pursuer_max: tuple[float, ...] = (1.0,)
    omega_max: tuple[float, ...] = (2.0,)
    dt: tuple[float, ...] = (0.25,)
    t_max: tuple[float, ...] = ()
    seeds: tuple[int, ...] = (0,)
    t_max_factor: float | None = 2.0
    target_interval: float = 5.0
    heading_spread: float = math.pi / 3
    capture_radius: float | None = None
    capture_timeframe: float = 0.1
    replan_interval: float = 1.0
    name: str = ""

    def __post_init__(self) -> None:
        chk = Checker()
        for key in GRID_KEYS:
            value = getattr(self, key)
            if key == "v_target":
                axis = _speed_ranges(chk, value)
            elif key == "t_max" and isinstance(value, (list, tuple)) and not value:
                axis = ()
            else:
                kind = int if key in _INT_AXES else float
                axis = _collect(chk, check_number_list, key, value, kind)
            if axis is None:
                continue
            for x in axis:
                if key in _INT_AXES:
                    _collect(chk, check_int, key, x, minimum=_INT_AXES[key])
                elif key in _POSITIVE_AXES:
                    _collect(chk, check_positive, key, x)
            object.__setattr__(self, key, axis)
        if isinstance(self.t_max, tuple) and not self.t_max:
            if self.t_max_factor is None:
                chk.add("t_max_factor", None, "must be > 0 when t_max is empty")
            else:
                _collect(chk, check_positive, "t_max_factor", self.t_max_factor)
        _collect(chk, check_positive, "target_interval", self.target_interval, allow_zero=True)
        spread = _collect(chk, check_real, "heading_spread", self.heading_spread)
        if spread is not None and not 0 < spread <= math.pi / 2:
            chk.add("heading_spread", self.heading_spread, "must be in (0, pi/2]")
        problems, _ = game_problems(
            {
                "capture_radius": self.capture_radius,
                "capture_timeframe": self.capture_timeframe,
                "replan_interval": self.replan_interval,
            }
        )
        chk.extend(problems)
        chk.string("name", self.name)
        chk.raise_if_any(InvalidArgumentError)

    @property
    def n_games(self) -> int:
        """Number of games of the grid."""
        axes = [getattr(self, key) or (None,) for key in GRID_KEYS]
        return math.prod(len(a) for a in axes)

    def games(self) -> list[dict[str, Any]]:
        """The parameters of every game, in grid order.

        Returns
        -------
        list of dict
            Plain dicts (they cross process boundaries), with the keys of
            :data:`PARAM_KEYS` and ``"game_id"``.
        """
        axes = [getattr(self, key) or (None,) for key in GRID_KEYS]
        out = []
        for combo in itertools.product(*axes):
            g = dict(zip(GRID_KEYS, combo, strict=True))
            v_lo, v_hi = g.pop("v_target")
            seed = g.pop("seeds")
            params = {
                "side": g["side"],
                "radius": g["radius"],
                "k": g["k"],
                "n_sensors": g["n_sensors"],
                "n_targets": g["n_targets"],
                "v_target_min": v_lo,
                "v_target_max": v_hi,
                "v_pursuer_max": g["v_pursuer_max"],
                "omega_max": g["omega_max"],
                "dt": g["dt"],
                "t_max": g["t_max"],
                "t_max_factor": None if g["t_max"] is not None else self.t_max_factor,
                "target_interval": self.target_interval,
                "heading_spread": self.heading_spread,
                "capture_radius": self.capture_radius,
                "capture_timeframe": self.capture_timeframe,
                "replan_interval": self.replan_interval,
                "seed": seed,
            }
            params["game_id"] = game_id(params)
            out.append(params)
        return out

    def subset(self, **axes: Any) -> SweepSpec:
        """A copy with some grid axes replaced (e.g. ``seeds=(0, 1)``)."""
        return dataclasses.replace(self, **axes)


def game_id(params: Mapping[str, Any]) -> str:
    """Deterministic id of a game.

    A readable prefix plus 8 hex digits of the SHA-1 of every parameter (so
    games differing in a fixed key differ too).

    Parameters
    ----------
    params : mapping
        One element of :meth:`SweepSpec.games` (its ``"game_id"`` is ignored).

    Returns
    -------
    str

    Examples
    --------
    >>> game_id(SweepSpec(n_targets=(3,), seeds=(7,)).games()[0])
    'L10-r2.5-k3-N9-M3-s7-612a0123'
    """
    body = {k: v for k, v in params.items() if k != "game_id"}
    digest = hashlib.sha1(json.dumps(body, sort_keys=True).encode()).hexdigest()[:8]
    p = params
    return (
        f"L{p['side']:g}-r{p['radius']:g}-k{p['k']}-N{p['n_sensors']}-M{p['n_targets']}"
        f"-s{p['seed']}-{digest}"
    )


def _seed_range(chk: Checker, table: Mapping[str, Any]) -> tuple[int, ...] | None:
    """``seeds = { count = n, start = s }``."""
    for key in table:
        if key not in ("count", "start"):
            chk.add(f"seeds.{key}", table[key], "unknown key (allowed: count, start)")
    if "count" not in table:
        chk.add("seeds.count", None, "required key is missing")
        return None
    count = _collect(chk, check_int, "seeds.count", table["count"], minimum=1)
    start = _collect(chk, check_int, "seeds.start", table.get("start", 0), minimum=0)
    if count is None or start is None:
        return None
    return tuple(range(start, start + count))


def load_sweep_spec(path: str | os.PathLike[str]) -> SweepSpec:
    """Read a sweep spec from TOML (keys: ``problems/README.md``, "Sweep spec files").

    Every key is optional (defaults of :class:`SweepSpec`); a grid key may be
    a scalar or a list; ``seeds`` may also be ``{ count = n, start = s }``.
    ``schema_version`` and ``description`` are read and ignored.

    Parameters
    ----------
    path : str or path-like
        The spec file.

    Returns
    -------
    SweepSpec

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For an unreadable file or invalid TOML (naming ``path``), or listing
        every unknown key and bad value by key; the file name is in a note.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "tiny.toml"
    >>> _ = path.write_text("k = [3, 4]\\nseeds = { count = 3, start = 5 }\\n")
    >>> spec = load_sweep_spec(path)
    >>> spec.k, spec.seeds, spec.n_games
    ((3, 4), (5, 6, 7), 6)
    """
    data = dict(read_toml(path, what="sweep spec"))
    chk = Checker()
    allowed = (*GRID_KEYS, *SCALAR_KEYS, *_IGNORED_KEYS)
    for key in list(data):
        if key in _IGNORED_KEYS:
            del data[key]
        elif key not in allowed:
            chk.add(key, data.pop(key), f"unknown key (allowed: {', '.join(allowed)})")
    if isinstance(data.get("seeds"), Mapping):
        seeds = _seed_range(chk, data["seeds"])
        data["seeds"] = (0,) if seeds is None else seeds
    spec = _collect(chk, SweepSpec, **data)
    if chk.problems:
        exc = InvalidArgumentError(chk.problems)
        exc.add_note(f"(while reading {os.fspath(path)})")
        raise exc
    return spec
