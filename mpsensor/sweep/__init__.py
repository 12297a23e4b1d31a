r"""Many games in parallel: benchmarking Theorem 4.1 (layer 6).

A :class:`SweepSpec` is a parameter grid (side :math:`L`, radius :math:`r`,
:math:`k`, :math:`N`, :math:`M`, target speed range, pursuer
``v_max``/``omega_max``, game ``dt``/``t_max``, seeds); every point of the
grid is one game with a deterministic :func:`game_id`.  :func:`run_sweep`
plays the games on a local process pool (default) or a Dask cluster and
writes one JSON Lines record per game; :func:`report` turns records into
tables, figures and the numbers that answer "does :math:`N \ge N_{\min}`
end the game, within :math:`T_u`?".

=======================  ===================================================
module                   holds
=======================  ===================================================
``sweep.spec``           :class:`SweepSpec`, :data:`GRID_KEYS`,
                         :func:`load_sweep_spec`, :func:`game_id`
``sweep.games``          :func:`make_game`, the seeded random game of one
                         parameter set (here, not in :mod:`mpsensor.scenario`:
                         it lays the sensors out with :mod:`mpsensor.bounds`)
``sweep.records``        :class:`GameRecord` (a line of the records file,
                         :data:`GAME_RECORD_FIELDS`), :func:`load_records`,
                         :class:`SweepReport` and its rows
``sweep.run``            :func:`play_game`, :func:`run_sweep` (local pool,
                         Dask, resume)
``sweep.reporting``      :func:`report` (its figures: :mod:`mpsensor.plotting`)
=======================  ===================================================

Every name is importable from ``mpsensor.sweep`` itself, imported on first
use: ``import mpsensor.sweep.reporting`` (or ``spec``) does not import the
simulator.  Imports flow ``spec``, ``games``, ``records`` -> ``run``,
``reporting``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mpsensor._lazy import lazy_namespace

if TYPE_CHECKING:
    from mpsensor.sweep.games import make_game
    from mpsensor.sweep.records import (
        GAME_RECORD_FIELDS,
        GameRecord,
        SweepAnswers,
        SweepReport,
        load_records,
    )
    from mpsensor.sweep.reporting import report
    from mpsensor.sweep.run import play_game, run_sweep
    from mpsensor.sweep.spec import GRID_KEYS, SweepSpec, game_id, load_sweep_spec

_LAZY = {
    "GRID_KEYS": "mpsensor.sweep.spec",
    "SweepSpec": "mpsensor.sweep.spec",
    "game_id": "mpsensor.sweep.spec",
    "load_sweep_spec": "mpsensor.sweep.spec",
    "make_game": "mpsensor.sweep.games",
    "GAME_RECORD_FIELDS": "mpsensor.sweep.records",
    "GameRecord": "mpsensor.sweep.records",
    "SweepAnswers": "mpsensor.sweep.records",
    "SweepReport": "mpsensor.sweep.records",
    "load_records": "mpsensor.sweep.records",
    "play_game": "mpsensor.sweep.run",
    "run_sweep": "mpsensor.sweep.run",
    "report": "mpsensor.sweep.reporting",
}
# private names other code imports from here (benchmarks/bounds.py)
_LAZY_PRIVATE = {"_local_cluster": "mpsensor.sweep.run"}

__all__ = [
    "GAME_RECORD_FIELDS",
    "GRID_KEYS",
    "GameRecord",
    "SweepAnswers",
    "SweepReport",
    "SweepSpec",
    "game_id",
    "load_records",
    "load_sweep_spec",
    "make_game",
    "play_game",
    "report",
    "run_sweep",
]


__getattr__, __dir__ = lazy_namespace(__name__, {**_LAZY, **_LAZY_PRIVATE}, globals())
