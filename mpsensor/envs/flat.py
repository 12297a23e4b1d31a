r"""The flat (``Box``) form of the environment's spaces: ``parallel_env(..., flatten=True)``.

With ``flatten=True`` every agent observes one ``float32`` vector and acts
with one ``float32`` vector (``gymnasium.spaces.Box``), the spaces that
SuperSuit's wrappers (``dtype_v0``, ``flatten_v0``, ...) and single-vector
learners (Stable-Baselines3, CleanRL) take.  The vectors hold exactly the
values of the ``Dict`` form (:mod:`mpsensor.envs.spaces`,
:mod:`mpsensor.envs.evaders`), concatenated in a fixed order; a 2-D entry is
flattened row by row (C order).  A sensor's observation, with ``N``
sensors, ``T = max_tracks``, ``D = max_detections``:

======================  =====================  ======================================
slice                   key                    content (units)
======================  =====================  ======================================
``[0:3]``               ``pose``               own ``x, y`` (m), heading (rad)
``[3]``                 ``mode``               0 detection, 1 pursuit
``[4]``                 ``time``               the game's clock (s)
``[5 : 5+4(N-1)]``      ``others``             ``N - 1`` rows ``x, y, heading, mode``
then ``7 T``            ``tracks``             ``T`` rows ``x, y, vx, vy, times,
                                               level, pursuer`` (m, m/s, -)
then ``T``              ``tracks_mask``        1 for a real row of ``tracks``
then ``4 D``            ``detections``         ``D`` rows ``age, x, y, mine`` (s, m, -)
then ``D``              ``detections_mask``    1 for a real row
======================  =====================  ======================================

An evader's (``evaders="agents"``): ``own`` (4: ``x, y, vx, vy``, m, m/s),
``in_game`` (1), ``time`` (1, s), ``sensors`` (``4 N``: rows ``x, y,
heading, distance``), ``sensors_mask`` (``N``).  :attr:`FlatLayout.fields`
gives every slice, and :meth:`FlatLayout.unflatten` turns a vector back
into the ``Dict`` form.

A sensor's action is a ``Box`` of shape (3,), low ``[0, 0, 0]``, high
``[1, L, L]``: ``[mode, x, y]``.  ``mode < 0.5`` follows the game's own
policy (:attr:`~mpsensor.envs.spaces.ActionMode.POLICY`), ``mode >= 0.5``
holds the sensor and sends it to the waypoint ``(x, y)`` (m;
:attr:`~mpsensor.envs.spaces.ActionMode.WAYPOINT`).  Any finite value is
accepted: the mode is thresholded, the waypoint clipped into ``[0, L]^2``
by the environment's rule (``infos[agent]["clipped"]``,
:mod:`mpsensor.envs.game_env`).  A ``Dict`` action (``{"mode": 0}``, ...)
is still accepted, so that :class:`~mpsensor.envs.PaperPolicyAgent` and
:func:`~mpsensor.envs.rollout` play the flat environment too.  An evader's
action is already a ``Box`` and is unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from mpsensor._validation import fail
from mpsensor.envs.spaces import ActionMode

__all__ = [
    "EVADER_KEYS",
    "SENSOR_KEYS",
    "FlatField",
    "FlatLayout",
    "flat_action",
    "flat_action_space",
]

#: The order of a sensor's observation keys in the flat vector.
SENSOR_KEYS = (
    "pose",
    "mode",
    "time",
    "others",
    "tracks",
    "tracks_mask",
    "detections",
    "detections_mask",
)
#: The order of an evader's observation keys in the flat vector.
EVADER_KEYS = ("own", "in_game", "time", "sensors", "sensors_mask")

_F32 = np.float32


@dataclass(frozen=True)
class FlatField:
    """Where one key of a ``Dict`` observation sits in the flat vector.

    Parameters
    ----------
    key : str
        The key of the ``Dict`` form.
    start, stop : int
        The slice ``[start:stop]`` of the flat vector.
    shape : tuple of int
        The entry's shape in the ``Dict`` form (``()`` for a ``Discrete``).
    discrete : bool
        The entry is an integer (``Discrete`` or ``MultiBinary``) in the ``Dict`` form.
    """

    key: str
    start: int
    stop: int
    shape: tuple[int, ...]
    discrete: bool


@dataclass(frozen=True)
class FlatLayout:
    """The layout of a flat observation (module docstring) and its ``Box``.

    Parameters
    ----------
    fields : tuple of FlatField
        In the vector's order.
    space : gymnasium.spaces.Box
        The flat observation space, shape ``(size,)``, ``float32``.
    """

    fields: tuple[FlatField, ...]
    space: spaces.Box

    @classmethod
    def of(cls, space: spaces.Dict, keys: tuple[str, ...]) -> FlatLayout:
        """The layout of a ``Dict`` observation space, its keys in the order ``keys``."""
        out, lows, highs, start = [], [], [], 0
        for key in keys:
            sub = space[key]
            if isinstance(sub, spaces.Box):
                lo, hi, shape, disc = sub.low.ravel(), sub.high.ravel(), sub.shape, False
            elif isinstance(sub, spaces.Discrete):
                lo = np.array([sub.start], dtype=float)
                hi = lo + sub.n - 1
                shape, disc = (), True
            else:  # MultiBinary
                shape, disc = tuple(sub.shape), True
                lo, hi = np.zeros(int(np.prod(shape))), np.ones(int(np.prod(shape)))
            size = int(np.prod(shape))
            out.append(FlatField(key, start, start + size, tuple(shape), disc))
            lows.append(lo)
            highs.append(hi)
            start += size
        low = np.concatenate(lows).astype(_F32)
        high = np.concatenate(highs).astype(_F32)
        return cls(tuple(out), spaces.Box(low, high, dtype=_F32))

    @property
    def size(self) -> int:
        """The length of the flat vector."""
        return self.fields[-1].stop if self.fields else 0

    def field(self, key: str) -> FlatField:
        """The :class:`FlatField` of ``key``."""
        for f in self.fields:
            if f.key == key:
                return f
        fail("key", f"must be one of {[f.key for f in self.fields]}", key)

    def flatten(self, obs: dict) -> np.ndarray:
        """The flat vector of a ``Dict`` observation, shape ``(size,)``, ``float32``."""
        out = np.empty(self.size, dtype=_F32)
        for f in self.fields:
            out[f.start : f.stop] = np.asarray(obs[f.key], dtype=_F32).ravel()
        return out

    def unflatten(self, vector: np.ndarray) -> dict:
        """The ``Dict`` form of a flat vector (the inverse of :meth:`flatten`)."""
        vec = np.asarray(vector)
        if vec.shape != (self.size,):
            fail("vector", f"must have shape ({self.size},)", vec.shape)
        out: dict = {}
        for f in self.fields:
            part = vec[f.start : f.stop].reshape(f.shape)
            if f.discrete:
                out[f.key] = int(part) if f.shape == () else part.astype(np.int8)
            else:
                out[f.key] = part.astype(_F32)
        return out


def flat_action_space(side: float) -> spaces.Box:
    """A sensor's flat action space, ``[mode, x, y]`` in ``[0, 1] x [0, L]^2``."""
    return spaces.Box(np.zeros(3, dtype=_F32), np.array([1.0, side, side], dtype=_F32), dtype=_F32)


def flat_action(agent: str, action) -> dict:
    """The ``Dict`` action of a sensor's flat action (module docstring).

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Unless the action is 3 finite numbers.
    """
    try:
        vec = np.asarray(action, dtype=float)
    except (TypeError, ValueError):
        vec = None
    if vec is None or vec.shape != (3,) or not np.all(np.isfinite(vec)):
        fail(f"actions[{agent!r}]", "must be 3 finite numbers [mode, x, y] (flatten=True)", action)
    mode = ActionMode.WAYPOINT if vec[0] >= 0.5 else ActionMode.POLICY
    return {"mode": int(mode), "waypoint": vec[1:]}
