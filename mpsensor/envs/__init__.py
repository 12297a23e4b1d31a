r"""The detection-pursuit game as a multi-agent environment (PettingZoo), an optional extra.

``pip install 'mpsensor[envs]'`` (PettingZoo and Gymnasium); importing
:mod:`mpsensor` does not need them.

:func:`parallel_env` builds a PettingZoo ``ParallelEnv``
(:class:`SensorNetworkEnv`) whose agents are the sensors; what they observe
and do, the rewards, the end and the seeding: :mod:`mpsensor.envs.game_env`
and :mod:`mpsensor.envs.spaces`.
:class:`PaperPolicyAgent` (the paper's policy, i.e. the game's own) replays
``mpsensor run``; :class:`RandomWaypointAgent` is the random-waypoint
mobility model; :func:`rollout` plays one episode.
``parallel_env(scenario, evaders="agents")`` adds the targets as a second
team, ``"evader_1"``, ... (:mod:`mpsensor.envs.evaders`);
:class:`FleeingEvader` is a scripted evader.
``parallel_env(scenario, flatten=True)`` gives every agent ``Box``
observations and actions (:mod:`mpsensor.envs.flat`: the layout, for
SuperSuit and single-vector learners); ``random_targets=True`` draws the
targets anew at every reset from the game's seed (:mod:`mpsensor.envs.drawn`).
"""

from __future__ import annotations

try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError as exc:  # pragma: no cover - depends on the installation
    raise ImportError(
        "mpsensor.envs needs PettingZoo and Gymnasium: pip install 'mpsensor[envs]'"
        " (in a clone of the repository: pip install '.[envs]')"
    ) from exc

from mpsensor.envs.agents import (
    FleeingEvader,
    PaperPolicyAgent,
    RandomWaypointAgent,
    Rollout,
    rollout,
)
from mpsensor.envs.drawn import draw_targets
from mpsensor.envs.evaders import EVADER_SENSOR_FIELDS, EvaderControl, evader_name
from mpsensor.envs.flat import EVADER_KEYS, SENSOR_KEYS, FlatField, FlatLayout
from mpsensor.envs.game_env import (
    MAX_SLOTS,
    RENDER_MODES,
    SensorNetworkEnv,
    agent_name,
    parallel_env,
)
from mpsensor.envs.held import HeldSensors
from mpsensor.envs.spaces import (
    DETECTION_FIELDS,
    SENSOR_FIELDS,
    TRACK_FIELDS,
    ActionMode,
    RewardWeights,
)

__all__ = [
    "DETECTION_FIELDS",
    "EVADER_KEYS",
    "EVADER_SENSOR_FIELDS",
    "MAX_SLOTS",
    "RENDER_MODES",
    "SENSOR_FIELDS",
    "SENSOR_KEYS",
    "TRACK_FIELDS",
    "ActionMode",
    "EvaderControl",
    "FlatField",
    "FlatLayout",
    "FleeingEvader",
    "HeldSensors",
    "PaperPolicyAgent",
    "RandomWaypointAgent",
    "RewardWeights",
    "Rollout",
    "SensorNetworkEnv",
    "agent_name",
    "draw_targets",
    "evader_name",
    "parallel_env",
    "rollout",
]
