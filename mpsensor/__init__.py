"""mpsensor: mobile sensor networks that detect and intercept moving targets.

The public API lives in the modules (``mpsensor.coverage``,
``mpsensor.bounds``, ``mpsensor.scenario``, ``mpsensor.io``, ...); the most
used names are also available here, imported on first use so that
``import mpsensor`` stays cheap.
"""

from __future__ import annotations

from mpsensor._lazy import lazy_namespace

#: The version of this mpsensor (PEP 440).
__version__ = "0.1.0"

_LAZY = {
    # the main verbs
    "simulate": "mpsensor.sim",
    "solve_placement": "mpsensor.placement",
    "intercept": "mpsensor.interception",
    "decompose": "mpsensor.decomposition",
    "plan_detection": "mpsensor.channel",
    "fit_track": "mpsensor.tracks",
    # records and helpers
    "GameConfig": "mpsensor.scenario",
    "CoverageSettings": "mpsensor.scenario",
    "track_coverage": "mpsensor.coverage",
    "track_coverage_montecarlo": "mpsensor.coverage",
    "coverage_gain": "mpsensor.coverage",
    "coverage_profile": "mpsensor.coverage",
    "n_min": "mpsensor.bounds",
    "t_u": "mpsensor.bounds",
    "n_ell": "mpsensor.bounds",
    "t_ell": "mpsensor.bounds",
    "load_scenario": "mpsensor.io",
    "write_json": "mpsensor.io",
    "Scenario": "mpsensor.scenario",
    "Sensor": "mpsensor.scenario",
    "Target": "mpsensor.scenario",
    "Workspace": "mpsensor.scenario",
    "Platform": "mpsensor.scenario",
    "Obstacle": "mpsensor.scenario",
    "Status": "mpsensor.status",
    "ScenarioError": "mpsensor.errors",
    "MpsensorError": "mpsensor.errors",
    "InvalidArgumentError": "mpsensor.errors",
}

__all__ = ["__version__", *_LAZY]


__getattr__, __dir__ = lazy_namespace(__name__, _LAZY, globals())
