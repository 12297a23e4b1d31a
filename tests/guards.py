"""Guards for tests that check a command refuses before it works."""

from __future__ import annotations

from typing import Any


def _started(*args: Any, **kwargs: Any) -> None:
    raise AssertionError("the work started before the output path was checked")


def forbid_work(monkeypatch: Any) -> None:
    """Make every command's work (coverage, placement, decomposition, the game,
    sweeps, reports, bounds) fail the test if it starts."""
    import mpsensor.coverage
    import mpsensor.decomposition
    import mpsensor.placement
    import mpsensor.sim
    import mpsensor.sweep
    from mpsensor import bounds

    for module, name in [
        (mpsensor.coverage, "coverage_report"),
        (mpsensor.placement, "solve_placement"),
        (mpsensor.decomposition, "decompose"),
        (mpsensor.sim, "simulate"),
        (mpsensor.sweep, "run_sweep"),
        (mpsensor.sweep, "report"),
        (bounds, "n_min"),
    ]:
        monkeypatch.setattr(module, name, _started)
