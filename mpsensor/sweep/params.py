"""The parameters of one game of a sweep: :class:`GameParams` and its id."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mpsensor._validation import fail
from mpsensor.scenario import GameConfig
from mpsensor.sweep.motion_options import MotionOptions, normalise_options, options_label

__all__ = ["PARAM_KEYS", "GameParams", "game_id"]

#: Parameters left out of :func:`game_id`'s hash when they have this value,
#: so that the games of specs written before the key existed keep their ids.
_HASH_DEFAULTS: dict[str, Any] = {
    "target_motion": "cross",
    "layout": "ring",
    "policy": "reward",
    "target_prior": "restricted",
    "detection_model": "entry",
    "reuse": False,
    "motion_options": (),
}


@dataclass(frozen=True, kw_only=True)
class GameParams:
    r"""The parameters of one game of a sweep (one point of its grid).

    What :func:`~mpsensor.sweep.make_game` builds the scenario from and the
    first fields of the game's record; a frozen record of plain values (it
    pickles), kept as the spec normalised and checked them.

    Parameters
    ----------
    side, radius : float
        :math:`L` and :math:`r`, m.
    k, n_sensors, n_targets : int
        Required detections, :math:`N`, :math:`M`.
    v_target_min, v_target_max : float
        The range of the targets' speeds, m/s.
    v_pursuer_max, omega_max : float
        The sensors' limits, m/s and rad/s.
    dt : float
        Game time step, s.
    t_max : float or None
        Time limit, s; ``None``: ``t_max_factor`` times the game's corrected
        :math:`T_u`.
    t_max_factor : float or None
        Set only when ``t_max`` is None.
    target_motion, layout, policy, target_prior, detection_model : str
        Values of :class:`~mpsensor.scenario.TargetMotion`,
        :class:`~mpsensor.sweep.SensorLayout`,
        :class:`~mpsensor.scenario.PolicyName`,
        :class:`~mpsensor.sweep.TargetPrior`,
        :class:`~mpsensor.scenario.DetectionModel`; their defaults are those
        of the records written before these keys existed (``"restricted"``
        for the prior, where a spec's default is ``"full"``).
    reuse : bool
        :attr:`~mpsensor.scenario.GameConfig.sensor_reuse` (App. C's repeated
        deployment); default False.
    motion_options : tuple of (str, value)
        Parameters of the ``target_motion`` model (fields of its ``Params``
        but ``seed``; :mod:`mpsensor.sweep.motion_options`), as sorted
        pairs; a mapping or None is accepted and normalised.  Default
        ``()``: the model's defaults (a record's ``null``).
    target_interval : float
        ``t0`` of target ``j`` is ``j * target_interval``, s.
    heading_spread : float
        Half-width of the heading offset about the inward normal, rad.
    capture_radius : float or None
        m; ``None``: the simulator's default ``0.02 L``.
    capture_timeframe, replan_interval : float
        s, as in :class:`~mpsensor.scenario.GameConfig`.
    seed : int
        The game's seed (targets, layout and :class:`GameConfig`).
    game_id : str
        ``""`` (default): :func:`game_id` of the other fields.

    Examples
    --------
    >>> p = GameParams(side=10.0, radius=2.5, k=3, n_sensors=9, n_targets=1,
    ...                v_target_min=0.1, v_target_max=0.2, v_pursuer_max=1.0,
    ...                omega_max=2.0, dt=0.25, t_max=30.0, t_max_factor=None,
    ...                target_interval=5.0, heading_spread=1.0,
    ...                capture_radius=None, capture_timeframe=0.1,
    ...                replan_interval=1.0, seed=0)
    >>> p.game_config().t_max, p.game_id[:21]
    (30.0, 'L10-r2.5-k3-N9-M1-s0-')
    """

    side: float
    radius: float
    k: int
    n_sensors: int
    n_targets: int
    v_target_min: float
    v_target_max: float
    v_pursuer_max: float
    omega_max: float
    dt: float
    t_max: float | None
    t_max_factor: float | None
    target_motion: str = "cross"
    layout: str = "ring"
    policy: str = "reward"
    target_prior: str = "restricted"
    detection_model: str = "entry"
    reuse: bool = False
    motion_options: MotionOptions = ()
    target_interval: float
    heading_spread: float
    capture_radius: float | None
    capture_timeframe: float
    replan_interval: float
    seed: int
    game_id: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "motion_options", normalise_options(self.motion_options))
        if not self.game_id:
            object.__setattr__(self, "game_id", game_id(self))

    def to_dict(self) -> dict[str, Any]:
        """Field name -> value, in order (:data:`PARAM_KEYS`, then ``game_id``):
        the first keys of the game's record (``motion_options`` as a table,
        None when empty)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["motion_options"] = dict(self.motion_options) or None
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> GameParams:
        """The parameters in a dict of :meth:`to_dict` or a game's record (its other
        keys ignored; a parameter missing from a record written before the key
        existed takes the default)."""
        if not isinstance(data, Mapping):
            fail("params", "must be the parameters of one game (SweepSpec.games())", data)
        names = [f.name for f in dataclasses.fields(cls)]
        try:
            return cls(**{key: data[key] for key in names if key in data})
        except TypeError as exc:
            fail("params", f"must be the parameters of one game ({exc})", dict(data))

    def game_config(self, t_max: float | None = None) -> GameConfig:
        """The :class:`~mpsensor.scenario.GameConfig` of the game.

        Parameters
        ----------
        t_max : float, optional
            The time limit, s (default: :attr:`t_max`; needed when that is None:
            ``t_max_factor`` times the game's corrected :math:`T_u`).

        Returns
        -------
        GameConfig
        """
        t_max = self.t_max if t_max is None else t_max
        if t_max is None:
            fail("t_max", "must be given when the parameters' t_max is None", t_max)
        return GameConfig(
            dt=float(self.dt),
            t_max=float(t_max),
            capture_radius=self.capture_radius,
            capture_timeframe=float(self.capture_timeframe),
            replan_interval=float(self.replan_interval),
            seed=int(self.seed),
            policy=self.policy,
            detection_model=self.detection_model,
            sensor_reuse=bool(self.reuse),
        )


#: Keys of the parameters of one game (the fields of :class:`GameParams`,
#: ``game_id`` aside), in order.
PARAM_KEYS: tuple[str, ...] = tuple(
    f.name for f in dataclasses.fields(GameParams) if f.name != "game_id"
)


def game_id(params: GameParams) -> str:
    """Deterministic id of a game.

    A readable prefix (the motion when not ``"cross"``; ``-spread``,
    ``-scan``, ``-reuse`` for those arms; the motion options, as
    ``-rate0.05``) plus 8 hex digits of the SHA-1 of every parameter but
    ``target_motion = "cross"``, ``layout = "ring"``, ``policy = "reward"``,
    ``target_prior = "restricted"``, ``detection_model = "entry"``,
    ``reuse = false`` and empty ``motion_options`` (so that games of specs
    without these keys keep their ids and resume).

    Parameters
    ----------
    params : GameParams
        Its ``game_id`` is ignored.

    Returns
    -------
    str

    Examples
    --------
    >>> from mpsensor.sweep import SweepSpec
    >>> params = SweepSpec(n_targets=(3,), seeds=(7,), target_prior="restricted").games()[0]
    >>> game_id(params)   # the id of this game before target_prior existed
    'L10-r2.5-k3-N9-M3-s7-612a0123'
    >>> game_id(dataclasses.replace(params, target_motion="reflect"))
    'L10-r2.5-k3-N9-M3-s7-reflect-7439c5f7'
    >>> game_id(dataclasses.replace(params, target_prior="full", reuse=True))
    'L10-r2.5-k3-N9-M3-s7-reuse-556edeb8'
    >>> game_id(dataclasses.replace(params, target_motion="manoeuvre",
    ...                             motion_options={"rate": 0.05}))[:36]
    'L10-r2.5-k3-N9-M3-s7-manoeuvre-rate0'
    """
    body = {
        key: getattr(params, key)
        for key in PARAM_KEYS
        if not (key in _HASH_DEFAULTS and getattr(params, key) == _HASH_DEFAULTS[key])
    }
    if "motion_options" in body:
        body["motion_options"] = dict(body["motion_options"])
    digest = hashlib.sha1(json.dumps(body, sort_keys=True).encode()).hexdigest()[:8]
    p = params
    motion = "" if p.target_motion == "cross" else f"-{p.target_motion}"
    motion += f"-{options_label(p.motion_options)}" if p.motion_options else ""
    motion += "-spread" if p.layout == "spread" else ""
    motion += "-scan" if p.detection_model == "scan" else ""
    motion += "-reuse" if p.reuse else ""
    return (
        f"L{p.side:g}-r{p.radius:g}-k{p.k}-N{p.n_sensors}-M{p.n_targets}-s{p.seed}{motion}-{digest}"
    )
