r"""Many games in parallel: benchmarking Theorem 4.1 (layer 6).

A :class:`SweepSpec` is a parameter grid; every point of it is one game with
a deterministic :func:`game_id`.  :func:`run_sweep` plays the games on a
local process pool (default) or a Dask cluster and writes one JSON Lines
record per game; :func:`report` turns records into tables, figures and the
numbers that answer "does :math:`N \ge N_{\min}` end the game, within
:math:`T_u`?"; :func:`worst_case_search` attacks the bound.

Every name is importable from ``mpsensor.sweep`` itself, imported on first
use: ``import mpsensor.sweep.reporting`` (or ``spec``) does not import the
simulator.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mpsensor._lazy import lazy_namespace

if TYPE_CHECKING:
    from mpsensor.scenario import TargetMotion
    from mpsensor.sim.outcomes import TargetFate, TargetStage
    from mpsensor.sweep.files import load_records, read_record_dicts, target_table
    from mpsensor.sweep.games import layout_coverage, make_game
    from mpsensor.sweep.params import PARAM_KEYS, GameParams, game_id
    from mpsensor.sweep.pool import MainGuardError
    from mpsensor.sweep.quarantine import Quarantined, quarantine_records
    from mpsensor.sweep.records import (
        GAME_RECORD_FIELDS,
        TARGET_FIELDS,
        GameRecord,
        TargetRecord,
    )
    from mpsensor.sweep.remote import connect_dask
    from mpsensor.sweep.reporting import report
    from mpsensor.sweep.results import (
        CellRow,
        ClaimVerdict,
        EscapeRow,
        PhaseRow,
        StepRow,
        SweepReport,
        SweepSummary,
        TEllRow,
    )
    from mpsensor.sweep.run import play_game, run_sweep, target_records
    from mpsensor.sweep.spec import (
        GRID_KEYS,
        SensorLayout,
        SweepSpec,
        TargetPrior,
        load_sweep_spec,
        theorem_n_range,
    )
    from mpsensor.sweep.worst import WorstCaseResult, worst_case_search

_LAZY = {
    "GRID_KEYS": "mpsensor.sweep.spec",
    "SensorLayout": "mpsensor.sweep.spec",
    "SweepSpec": "mpsensor.sweep.spec",
    "TargetPrior": "mpsensor.sweep.spec",
    "TargetMotion": "mpsensor.scenario",
    "GameParams": "mpsensor.sweep.params",
    "PARAM_KEYS": "mpsensor.sweep.params",
    "game_id": "mpsensor.sweep.params",
    "load_sweep_spec": "mpsensor.sweep.spec",
    "theorem_n_range": "mpsensor.sweep.spec",
    "layout_coverage": "mpsensor.sweep.games",
    "make_game": "mpsensor.sweep.games",
    "GAME_RECORD_FIELDS": "mpsensor.sweep.records",
    "TARGET_FIELDS": "mpsensor.sweep.records",
    "GameRecord": "mpsensor.sweep.records",
    "TargetFate": "mpsensor.sim.outcomes",
    "TargetRecord": "mpsensor.sweep.records",
    "TargetStage": "mpsensor.sim.outcomes",
    "load_records": "mpsensor.sweep.files",
    "read_record_dicts": "mpsensor.sweep.files",
    "quarantine_records": "mpsensor.sweep.quarantine",
    "Quarantined": "mpsensor.sweep.quarantine",
    "target_table": "mpsensor.sweep.files",
    "CellRow": "mpsensor.sweep.results",
    "ClaimVerdict": "mpsensor.sweep.results",
    "EscapeRow": "mpsensor.sweep.results",
    "PhaseRow": "mpsensor.sweep.results",
    "StepRow": "mpsensor.sweep.results",
    "SweepReport": "mpsensor.sweep.results",
    "SweepSummary": "mpsensor.sweep.results",
    "TEllRow": "mpsensor.sweep.results",
    "connect_dask": "mpsensor.sweep.remote",
    "MainGuardError": "mpsensor.sweep.pool",
    "play_game": "mpsensor.sweep.run",
    "run_sweep": "mpsensor.sweep.run",
    "target_records": "mpsensor.sweep.run",
    "report": "mpsensor.sweep.reporting",
    "WorstCaseResult": "mpsensor.sweep.worst",
    "worst_case_search": "mpsensor.sweep.worst",
}

__all__ = [
    "CellRow",
    "ClaimVerdict",
    "EscapeRow",
    "GAME_RECORD_FIELDS",
    "GRID_KEYS",
    "GameParams",
    "GameRecord",
    "MainGuardError",
    "PARAM_KEYS",
    "PhaseRow",
    "Quarantined",
    "SensorLayout",
    "StepRow",
    "SweepReport",
    "SweepSpec",
    "SweepSummary",
    "TARGET_FIELDS",
    "TEllRow",
    "TargetFate",
    "TargetMotion",
    "TargetPrior",
    "TargetRecord",
    "TargetStage",
    "WorstCaseResult",
    "connect_dask",
    "game_id",
    "layout_coverage",
    "load_records",
    "load_sweep_spec",
    "make_game",
    "play_game",
    "quarantine_records",
    "read_record_dicts",
    "report",
    "run_sweep",
    "target_records",
    "target_table",
    "theorem_n_range",
    "worst_case_search",
]


__getattr__, __dir__ = lazy_namespace(__name__, _LAZY, globals())
