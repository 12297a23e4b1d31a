r"""The parameter grid of a sweep: :class:`SweepSpec` and its TOML file.

A spec file's keys are documented in ``problems/README.md`` ("Sweep spec
files"); every key is optional and takes the default of :class:`SweepSpec`.

A spec may hold ``blocks`` (sub-grids that override some keys) and
``n_sensors = "theorem"`` (:func:`theorem_n_range`).  One game of the grid
is a :class:`~mpsensor.sweep.GameParams`.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from mpsensor._validation import (
    Checker,
    check_int,
    check_number_list,
    check_positive,
    check_real,
    fail,
    unknown_key_rule,
)
from mpsensor.bounds import ell_max, n_ell, n_min
from mpsensor.errors import InvalidArgumentError
from mpsensor.io import read_toml
from mpsensor.scenario import DetectionModel, PolicyName, game_problems
from mpsensor.scenario.motion import motion_names
from mpsensor.sweep._axes import (
    MAX_GAMES,
    bool_axis,
    choice_axis,
    collect,
    seed_tables,
    speed_ranges,
)
from mpsensor.sweep.motion_options import grid_problems, options_axis
from mpsensor.sweep.params import GameParams

__all__ = [
    "GRID_KEYS",
    "MAX_GAMES",
    "SCALAR_KEYS",
    "SensorLayout",
    "SweepSpec",
    "TargetPrior",
    "load_sweep_spec",
    "theorem_n_range",
]


class SensorLayout(StrEnum):
    """Where the sensors of a sweep's game start (:func:`mpsensor.sweep.make_game`)."""

    RING = "ring"
    """Below ``total_coverage_count``: the paper's boundary ring of N equally
    spaced sensors; from it on, the provable ``"sides"`` ring (total
    2-coverage, erratum B2) plus the rest uniform in S (seeded).  The default."""
    THEOREM = "theorem"
    r"""App. C's configurations: below ``total_coverage_count`` the paper's
    ring (the :math:`\lfloor 2L/r\rfloor`-sensor claim of App. C, checked
    by :math:`P_S^2`), from it on the concentric packing (C.2) / Fig. B.1
    (:func:`mpsensor.bounds.concentric_configuration`).  Deterministic."""
    SPREAD = "spread"
    r"""As ``"theorem"``, but no two sensors on one spot: the sensors that the
    concentric packing leaves at the centre of S (where no further ring fits)
    lie instead equally spaced on the circle of radius :math:`\min(r, L/4)`
    about the centre, the first at angle :math:`\pi/4` (one sensor: the
    centre itself) (:func:`mpsensor.sweep.games.sensor_layout`).
    Deterministic; the same as ``"theorem"`` where that stacks none."""


class TargetPrior(StrEnum):
    """Where a sweep's random targets enter and where they head
    (:func:`mpsensor.sweep.games.random_targets`)."""

    FULL = "full"
    r"""The paper's prior (sec. 3.1, ``CoverageModel.PAPER``): the entry point
    uniform on the whole perimeter of S (corners included), the heading
    uniform in :math:`(-\pi/2, \pi/2)` about the inward normal of its side.
    A spec's default."""
    RESTRICTED = "restricted"
    r"""The earlier studies' prior: a uniform side, the point uniform within
    :math:`[0.05 L, 0.95 L]` along it, the heading within
    :math:`\pm` ``heading_spread`` (default :math:`\pi/3`) of the normal.
    The records written before the key existed."""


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
    "target_motion",
    "motion_options",
    "layout",
    "policy",
    "target_prior",
    "detection_model",
    "reuse",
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
    "blocks",
)

#: The value of ``n_sensors`` that asks for :func:`theorem_n_range`.
THEOREM_N = "theorem"

#: Integer grid axes and their minimum.
_INT_AXES = {"k": 2, "n_sensors": 1, "n_targets": 1, "seeds": 0}
#: Grid axes of strings and their vocabularies.
_CHOICE_AXES: dict[str, type[StrEnum]] = {
    "layout": SensorLayout,
    "policy": PolicyName,
    "target_prior": TargetPrior,
    "detection_model": DetectionModel,
}
#: Grid axes of booleans.
_BOOL_AXES = ("reuse",)
#: ``heading_spread`` of the restricted prior when the spec gives none, rad.
RESTRICTED_SPREAD = math.pi / 3
_POSITIVE_AXES = ("side", "radius", "v_pursuer_max", "omega_max", "dt", "t_max")
#: Keys of a spec file that are read and ignored.
_IGNORED_KEYS = ("schema_version", "description")


def theorem_n_range(side: float, radius: float, k: int, n_targets: int) -> tuple[int, ...]:
    r"""The sensor counts that probe Theorem 4.1 for one :math:`(L, r, k, M)`.

    Every integer :math:`N` from :math:`\max(1, \lfloor 2L/r\rfloor - 2)` to
    :math:`\max(N_{\ell_{\max}}, N_{\min}) + 2` (eq. 4.4 with the largest
    ring count :math:`\ell_{\max} = \lfloor L/4r\rfloor`, when there is one;
    eq. 4.1 without App. C's exception), so that both :math:`N_{\min}` (with
    and without the exception), the :math:`\ell \ge 2` rings and two counts
    beyond are in the grid.

    Examples
    --------
    >>> theorem_n_range(10.0, 2.5, 3, 1)     # floor(8) - 2 .. N_min 9 + 2
    (6, 7, 8, 9, 10, 11)
    >>> theorem_n_range(10.0, 1.25, 3, 1)    # N_2 = 2 * 16 - 8 = 24
    (14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26)
    """
    low, stop = _theorem_ends(side, radius, k, n_targets)
    if stop - low > MAX_GAMES:
        fail(
            "n_sensors",
            f'"{THEOREM_N}" would give {stop - low} values of N for (L, r, k, M) = '
            f"({side:g}, {radius:g}, {k}, {n_targets}), more than {MAX_GAMES}",
            THEOREM_N,
        )
    return tuple(range(low, stop))


def _theorem_ends(side: float, radius: float, k: int, n_targets: int) -> tuple[int, int]:
    """``(first, stop)`` of :func:`theorem_n_range`, without building it."""
    if 2.0 * side / radius > MAX_GAMES:
        fail(
            "n_sensors",
            f'"{THEOREM_N}" needs 2 side / radius <= {MAX_GAMES} '
            f"(side {side:g}, radius {radius:g})",
            THEOREM_N,
        )
    low = max(1, math.floor(2.0 * side / radius + 1e-9) - 2)
    top = n_min(side, radius, k)
    lm = ell_max(side, radius)
    if lm >= 1:
        top = max(top, n_ell(side, radius, k, n_targets, lm))
    return low, top + 3


#: Keys a block may not set.
_NOT_IN_BLOCKS = ("name", "blocks")


@dataclass(frozen=True)
class SweepSpec:
    r"""A parameter grid of games (the games: :func:`mpsensor.sweep.make_game`).

    Every grid axis is a tuple; the games are the Cartesian product of the
    axes, in the order of :data:`GRID_KEYS`, ``seeds`` varying fastest.
    With ``blocks``, the games are those of every block in turn (a block is
    this spec with some keys replaced), each game once.  Grid values are
    normalised (floats, ints, enum values); the scalars are checked but kept
    as given, since :func:`game_id` hashes them.

    Parameters
    ----------
    side, radius : tuple of float
        :math:`L` and :math:`r`, m.
    k : tuple of int
        Required detections (>= 2).
    n_sensors : tuple of int or "theorem"
        :math:`N` (>= 1); ``"theorem"``: :func:`theorem_n_range` of each
        :math:`(L, r, k, M)`.
    n_targets : tuple of int
        :math:`M` (>= 1).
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
    target_motion, layout, policy, target_prior, detection_model : tuple of str
        Values of :class:`~mpsensor.scenario.TargetMotion` (default
        ``"cross"``), :class:`SensorLayout` (``"ring"``),
        :class:`~mpsensor.scenario.PolicyName` (``"reward"``),
        :class:`TargetPrior` (``"full"``) and
        :class:`~mpsensor.scenario.DetectionModel` (``"entry"``).
    reuse : tuple of bool
        :attr:`~mpsensor.scenario.GameConfig.sensor_reuse` (default
        ``(False,)``): App. C's repeated deployment on or off.
    motion_options : tuple of mapping
        Parameters of the ``target_motion`` model (any registered one), one
        cell each, e.g. ``({"rate": 0.02}, {"rate": 0.05})``
        (:func:`mpsensor.sweep.motion_options.options_axis`).  Default
        ``((),)``: the models' defaults, games and ids as before the key.
    seeds : tuple of int
        Game seeds (>= 0), the seed of :class:`mpsensor.sim.GameConfig` too.
    t_max_factor : float or None
        Used when ``t_max`` is empty (> 0 then).
    target_interval, capture_radius, capture_timeframe, replan_interval
        One value for every game, as in :class:`~mpsensor.sweep.GameParams`
        (``target_interval >= 0``, the others as
        :class:`~mpsensor.scenario.GameConfig` checks them).
    heading_spread : float or None
        Of the restricted prior only (``0 < heading_spread <= pi/2``; None:
        :data:`RESTRICTED_SPREAD`); the full prior's is :math:`\pi/2` and a
        spec that plays it may not set this key.
    blocks : tuple of dict
        Sub-grids: each maps some of the other keys (not ``name``) to
        values; empty: this spec is one grid.
    name : str

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Listing every bad field, by name (``"k: must be >= 2, got 1"``,
        ``"blocks[1].radius: ..."``), or a grid of more than
        :data:`MAX_GAMES` games.

    Examples
    --------
    >>> spec = SweepSpec(n_sensors=(6, 9), seeds=(0, 1))
    >>> spec.n_games
    4
    >>> [(g.n_sensors, g.seed) for g in spec.games()]
    [(6, 0), (6, 1), (9, 0), (9, 1)]
    >>> spec.v_target
    ((0.1, 0.2),)
    >>> two = SweepSpec(blocks=({"radius": 2.5, "k": 3}, {"radius": 5.0, "k": 8}),
    ...                 n_sensors="theorem")
    >>> sorted({(g.radius, g.k, g.n_sensors) for g in two.games()})[-3:]
    [(5.0, 8, 6), (5.0, 8, 7), (5.0, 8, 8)]
    """

    side: tuple[float, ...] = (10.0,)
    radius: tuple[float, ...] = (2.5,)
    k: tuple[int, ...] = (3,)
    n_sensors: tuple[int, ...] | str = (9,)
    n_targets: tuple[int, ...] = (1,)
    v_target: tuple[tuple[float, float], ...] = ((0.1, 0.2),)
    v_pursuer_max: tuple[float, ...] = (1.0,)
    omega_max: tuple[float, ...] = (2.0,)
    dt: tuple[float, ...] = (0.25,)
    t_max: tuple[float, ...] = ()
    target_motion: tuple[str, ...] = ("cross",)
    motion_options: tuple[tuple[tuple[str, Any], ...], ...] = ((),)
    layout: tuple[str, ...] = ("ring",)
    policy: tuple[str, ...] = ("reward",)
    target_prior: tuple[str, ...] = ("full",)
    detection_model: tuple[str, ...] = ("entry",)
    reuse: tuple[bool, ...] = (False,)
    seeds: tuple[int, ...] = (0,)
    t_max_factor: float | None = 2.0
    target_interval: float = 5.0
    heading_spread: float | None = None
    capture_radius: float | None = None
    capture_timeframe: float = 0.1
    replan_interval: float = 1.0
    blocks: tuple[Mapping[str, Any], ...] = field(default=())
    name: str = ""

    def __post_init__(self) -> None:
        chk = Checker()
        for key in GRID_KEYS:
            value = getattr(self, key)
            if key == "v_target":
                axis = speed_ranges(chk, value)
            elif key == "t_max" and isinstance(value, (list, tuple)) and not value:
                axis = ()
            elif key == "n_sensors" and isinstance(value, str) and value == THEOREM_N:
                axis = THEOREM_N
            elif key == "target_motion":  # any registered model (issue 22)
                axis = choice_axis(chk, key, value, motion_names())
            elif key == "motion_options":
                axis = collect(chk, options_axis, value)
            elif key in _CHOICE_AXES:
                axis = choice_axis(chk, key, value, _CHOICE_AXES[key])
            elif key in _BOOL_AXES:
                axis = bool_axis(chk, key, value)
            else:
                kind = int if key in _INT_AXES else float
                axis = collect(chk, check_number_list, key, value, kind)
            if axis is None:
                continue
            if isinstance(axis, tuple) and len(set(axis)) < len(axis):
                chk.add(key, value, "must not repeat a value (each game once)")
                continue
            if isinstance(axis, tuple):
                for x in axis:
                    if key in _INT_AXES:
                        collect(chk, check_int, key, x, minimum=_INT_AXES[key])
                    elif key in _POSITIVE_AXES:
                        collect(chk, check_positive, key, x)
            object.__setattr__(self, key, axis)
        if isinstance(self.t_max, tuple) and not self.t_max:
            if self.t_max_factor is None:
                chk.add("t_max_factor", None, "must be > 0 when t_max is empty")
            else:
                collect(chk, check_positive, "t_max_factor", self.t_max_factor)
        collect(chk, check_positive, "target_interval", self.target_interval, allow_zero=True)
        self._check_spread(chk)
        chk.extend(grid_problems(self.target_motion, self.motion_options))
        problems, _ = game_problems(
            {
                "capture_radius": self.capture_radius,
                "capture_timeframe": self.capture_timeframe,
                "replan_interval": self.replan_interval,
            }
        )
        chk.extend(problems)
        chk.string("name", self.name)
        subs = self._check_blocks(chk)
        if not chk.problems and not subs and self.n_sensors == THEOREM_N:
            for side, radius in itertools.product(self.side, self.radius):
                collect(chk, _theorem_ends, side, radius, 3, 1)
        chk.raise_if_any(InvalidArgumentError)
        object.__setattr__(self, "_subs", subs)
        count = self._count()
        if count > MAX_GAMES:
            name, value = (
                ("n_sensors", THEOREM_N)
                if self.n_sensors == THEOREM_N
                else ("seeds", len(self.seeds))
            )
            fail(name, f"the grid has {count} games, more than {MAX_GAMES}", value)

    def _check_spread(self, chk: Checker) -> None:
        """``heading_spread``: in (0, pi/2], and only with the restricted prior."""
        if self.heading_spread is None:
            return
        spread = collect(chk, check_real, "heading_spread", self.heading_spread)
        if spread is not None and not 0 < spread <= math.pi / 2:
            chk.add("heading_spread", self.heading_spread, "must be in (0, pi/2]")
        elif isinstance(self.target_prior, tuple) and TargetPrior.FULL in self.target_prior:
            chk.add(
                "heading_spread",
                self.heading_spread,
                'applies to target_prior = "restricted" only (the full prior\'s heading is '
                "uniform in (-pi/2, pi/2))",
            )

    def _check_blocks(self, chk: Checker) -> tuple[SweepSpec, ...]:
        """The sub-specs of ``blocks`` (their problems recorded as ``blocks[i].key``)."""
        if not isinstance(self.blocks, (list, tuple)):
            chk.add("blocks", self.blocks, "must be a list of tables")
            return ()
        if chk.problems:
            return ()
        subs = []
        allowed = [f.name for f in dataclasses.fields(self) if f.name not in _NOT_IN_BLOCKS]
        for i, block in enumerate(self.blocks):
            where = f"blocks[{i}]"
            if not isinstance(block, Mapping) or not block:
                chk.add(where, block, "must be a non-empty table of spec keys")
                continue
            bad = [key for key in block if key not in allowed]
            for key in bad:
                chk.add(f"{where}.{key}", block[key], unknown_key_rule(key, allowed))
            if bad:
                continue
            try:
                subs.append(dataclasses.replace(self, blocks=(), name=self.name, **dict(block)))
            except InvalidArgumentError as exc:
                chk.extend(exc.problems, prefix=where)
        object.__setattr__(
            self, "blocks", tuple(dict(b) if isinstance(b, Mapping) else b for b in self.blocks)
        )
        return tuple(subs)

    def _axes(self) -> list[tuple[Any, ...]]:
        return [getattr(self, key) or (None,) for key in GRID_KEYS]

    def _count(self) -> int:
        subs: tuple[SweepSpec, ...] = getattr(self, "_subs", ())
        if subs:
            return sum(s._count() for s in subs)
        if self.n_sensors != THEOREM_N:
            return math.prod(len(a) for a in self._axes())
        rest = math.prod(
            len(a)
            for key, a in zip(GRID_KEYS, self._axes(), strict=True)
            if key not in ("side", "radius", "k", "n_targets", "n_sensors")
        )
        per = 0
        for s, r, k, m in itertools.product(self.side, self.radius, self.k, self.n_targets):
            low, stop = _theorem_ends(s, r, k, m)
            per += stop - low
            if per > MAX_GAMES:
                break
        return per * rest

    @property
    def n_games(self) -> int:
        """Number of games of the grid (each game once)."""
        if getattr(self, "_subs", ()):
            return len(self.games())
        return self._count()

    def games(self) -> list[GameParams]:
        """The parameters of every game, in grid order (block by block).

        Returns
        -------
        list of GameParams
            A game that two blocks share is listed once (where it first
            appears).
        """
        subs: tuple[SweepSpec, ...] = getattr(self, "_subs", ())
        if subs:
            seen: set[str] = set()
            out = []
            for sub in subs:
                for g in sub.games():
                    if g.game_id not in seen:
                        seen.add(g.game_id)
                        out.append(g)
            return out
        axes = self._axes()
        if self.n_sensors == THEOREM_N:
            axes[GRID_KEYS.index("n_sensors")] = (THEOREM_N,)
        out = []
        for combo in itertools.product(*axes):
            g = dict(zip(GRID_KEYS, combo, strict=True))
            counts = (
                theorem_n_range(g["side"], g["radius"], g["k"], g["n_targets"])
                if g["n_sensors"] == THEOREM_N
                else (g["n_sensors"],)
            )
            for n in counts:
                out.append(self._params({**g, "n_sensors": n}))
        if self.n_sensors == THEOREM_N:  # seeds fastest within each N, as in a plain grid
            order = {key: i for i, key in enumerate(GRID_KEYS)}
            grid_pos = {
                key: {v: i for i, v in enumerate(getattr(self, key) or (None,))}
                for key in GRID_KEYS
                if key not in ("n_sensors", "v_target", "seeds")
            }

            def key_of(p: GameParams) -> tuple:
                return (
                    *(
                        grid_pos[k][getattr(p, k)]
                        for k in sorted(grid_pos, key=order.__getitem__)
                        if order[k] < order["n_sensors"]
                    ),
                    p.n_sensors,
                )

            out.sort(key=key_of)  # stable: the later axes keep their order
        return out

    def _params(self, g: Mapping[str, Any]) -> GameParams:
        v_lo, v_hi = g["v_target"]
        return GameParams(
            side=g["side"],
            radius=g["radius"],
            k=g["k"],
            n_sensors=g["n_sensors"],
            n_targets=g["n_targets"],
            v_target_min=v_lo,
            v_target_max=v_hi,
            v_pursuer_max=g["v_pursuer_max"],
            omega_max=g["omega_max"],
            dt=g["dt"],
            t_max=g["t_max"],
            t_max_factor=None if g["t_max"] is not None else self.t_max_factor,
            target_motion=g["target_motion"],
            motion_options=g["motion_options"],
            layout=g["layout"],
            policy=g["policy"],
            target_prior=g["target_prior"],
            detection_model=g["detection_model"],
            reuse=g["reuse"],
            target_interval=self.target_interval,
            heading_spread=self._spread(g["target_prior"]),
            capture_radius=self.capture_radius,
            capture_timeframe=self.capture_timeframe,
            replan_interval=self.replan_interval,
            seed=g["seeds"],
        )

    def _spread(self, prior: str) -> float:
        """The heading half-width of a game of ``prior``, rad."""
        if prior == TargetPrior.FULL:
            return math.pi / 2
        return RESTRICTED_SPREAD if self.heading_spread is None else self.heading_spread

    def subset(self, **axes: Any) -> SweepSpec:
        """A copy with some keys replaced (e.g. ``seeds=(0, 1)``); blocks keep
        their own values of the keys they set."""
        return dataclasses.replace(self, **axes)


def load_sweep_spec(path: str | os.PathLike[str]) -> SweepSpec:
    """Read a sweep spec from TOML (keys: ``problems/README.md``, "Sweep spec files").

    Every key is optional (defaults of :class:`SweepSpec`); a grid key may be
    a scalar or a list; ``seeds`` may also be ``{ count = n, start = s }``;
    ``[[blocks]]`` tables are sub-grids.  ``schema_version`` and
    ``description`` are read and ignored.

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
            chk.add(key, data.pop(key), unknown_key_rule(key, allowed))
    seed_tables(chk, data, "seeds")
    if isinstance(data.get("blocks"), list):
        blocks = []
        for i, block in enumerate(data["blocks"]):
            if isinstance(block, Mapping):
                block = dict(block)
                seed_tables(chk, block, f"blocks[{i}].seeds")
            blocks.append(block)
        data["blocks"] = tuple(blocks)
    spec = collect(chk, SweepSpec, **data)
    if chk.problems:
        exc = InvalidArgumentError(chk.problems)
        exc.source = os.fspath(path)  # type: ignore[attr-defined]
        exc.add_note(f"(while reading {exc.source})")
        raise exc
    return spec
