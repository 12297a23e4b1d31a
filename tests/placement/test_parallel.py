"""The placement's helper process (mpsensor.placement.parallel): the same
placement as the serial solve, no process left behind, failures handled."""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from processes import left_after, session

from mpsensor.placement import NLPSettings, PlacementProblem, parallel, solve_placement
from mpsensor.scenario import Workspace

needs_fork = pytest.mark.skipif(
    not sys.platform.startswith("linux") or parallel.available_cores() < 2,
    reason="no helper on this machine (not Linux, or one core)",
)


def _fresh(check) -> None:
    """Run ``check`` here if a helper can be forked here, else in a fresh
    interpreter (a pytest-xdist worker runs threads, which rule the helper
    out): the parallel path is exercised in the default parallel run too."""
    if parallel._can_fork():
        check()
        return
    code = (
        f"import sys; sys.path[:0] = [{str(Path(__file__).parent)!r}, "
        f"{str(Path(__file__).parents[1])!r}]; "  # the module, and tests/ (shared helpers)
        f"import {Path(__file__).stem} as t; t.{check.__name__}()"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[2])}
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-3000:]


def _problem() -> PlacementProblem:
    return PlacementProblem(Workspace(10.0), (2.0, 2.0, 1.5), 2, boundary_step=0.5)


def _solve(problem, seed, on, **kw):
    return solve_placement(problem, rng=seed, nlp=NLPSettings(parallel=on, **kw), n_starts=4)


def _check_parallel_placement_is_the_serial_one() -> None:
    assert parallel._can_fork()
    problem = _problem()
    before = set(multiprocessing.active_children())
    sent: list[str] = []  # the helper's tasks, by name
    submit = parallel.Helper.submit

    def record(self, name, *args):
        sent.append(name)
        return submit(self, name, *args)

    parallel.Helper.submit = record
    try:
        _compare_serial_and_parallel(problem)
    finally:
        parallel.Helper.submit = submit
    # seed 0 refines its second outcome, in the helper while the first is refined
    assert {"start", "gain", "refine"} <= set(sent)
    assert set(multiprocessing.active_children()) <= before  # stopped and reaped


def _compare_serial_and_parallel(problem) -> None:
    for seed in (0, 1):
        serial, par = _solve(problem, seed, False), _solve(problem, seed, True)
        assert par.positions.tobytes() == serial.positions.tobytes()
        assert par.objective == serial.objective
        assert par.stats.iterations == serial.stats.iterations
        assert serial.stats.extra["helper_tasks"] == 0
        assert par.stats.extra["helper_tasks"] > 0  # the helper did work


def _check_rng_given_back_when_a_start_reaches_the_global_maximum() -> None:
    assert parallel._can_fork()
    # radii this large cover every track twice: the first random start has P = 1
    problem = PlacementProblem(Workspace(10.0), (9.0, 9.0, 9.0), 2, boundary_step=1.0)
    states = []
    for on in (False, True):
        rng = np.random.default_rng(5)
        res = _solve(problem, rng, on, constructive=False)
        assert res.objective == 1.0
        assert res.stats.extra["starts"] == 1
        states.append(rng.bit_generator.state)
    assert states[0] == states[1]


def _check_helper_results_errors_and_death() -> None:
    assert parallel._can_fork()
    with parallel.helping("owner", lambda: {"twice": lambda v: 2 * v, "bad": lambda: 1 / 0}) as s:
        h = parallel.current("owner")
        assert h is not None and parallel.current("other") is None
        assert h.map("twice", [(1,), (2,), (3,)]) == [2, 4, 6]
        assert h.ready()  # nothing submitted
        h.submit("bad")
        assert parallel.current("owner") is None  # busy: nested callers run serially
        assert h.ready(10.0)  # its answer arrives (an error, raised by result)
        with pytest.raises(ZeroDivisionError):
            h.result("bad")
        h._proc.kill()  # (before the task is sent: a helper killed after it may have answered)
        h._proc.join()
        h.submit("twice", 5)
        assert h.result("twice", 5) == 10  # computed here: the helper died
        assert not h.alive and parallel.current("owner") is None
    assert s.helper is not None and s.helper._proc.exitcode is not None  # reaped


def test_serial_when_disabled():
    with parallel.helping("owner", lambda: {}, enabled=False) as s:
        assert s is None and parallel.current("owner") is None


def test_parallel_must_be_a_bool():
    from mpsensor.errors import InvalidArgumentError

    with pytest.raises(InvalidArgumentError, match="parallel"):
        NLPSettings(parallel=2)


@needs_fork
def test_parallel_placement_is_the_serial_one():
    _fresh(_check_parallel_placement_is_the_serial_one)


@needs_fork
def test_rng_given_back_when_a_start_reaches_the_global_maximum():
    _fresh(_check_rng_given_back_when_a_start_reaches_the_global_maximum)


@needs_fork
def test_helper_results_errors_and_death():
    _fresh(_check_helper_results_errors_and_death)


def test_serial_when_no_process_can_be_made(monkeypatch):
    """A fork that fails (EAGAIN, ENOMEM) leaves a serial solve with the same placement."""
    problem = _problem()
    serial = _solve(problem, 0, False)

    def refuse(self):
        raise OSError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(parallel, "_can_fork", lambda: True)
    monkeypatch.setattr(multiprocessing.get_context("fork").Process, "start", refuse)
    res = _solve(problem, 0, True)
    assert res.positions.tobytes() == serial.positions.tobytes()
    assert res.stats.extra["helper_tasks"] == 0


@needs_fork
def test_a_killed_placement_leaves_no_helper(tmp_path):
    """SIGKILL of ``mpsensor place`` while its helper runs (as the OOM killer
    would: the parent only) leaves no process: the helper dies with it."""
    import signal
    import time

    root = Path(__file__).parents[2]
    cmd = [sys.executable, "-m", "mpsensor.cli", "place", str(root / "problems" / "large.toml")]
    proc = subprocess.Popen(
        [*cmd, "--quiet", "--json", str(tmp_path / "p.json")],
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(root)},
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 600  # a backstop: the helper starts in seconds
        while len(session(proc.pid)) < 2 and proc.poll() is None:
            assert time.monotonic() < deadline, "no helper process appeared"
            time.sleep(0.05)
        assert proc.poll() is None, proc.stderr.read()[-2000:]  # still placing, with its helper
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        left = left_after(proc.pid)
        for p in left:  # clean up before failing
            p.kill()
        assert left == []
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stderr.close()


@needs_fork
def test_the_cli_places_with_the_helper(tmp_path):
    """``mpsensor place`` gets the second core: no thread of its own (tqdm's
    monitor was one) rules the helper out, and the placement is the serial one."""
    import json

    from mpsensor.io import load_scenario

    root = Path(__file__).parents[2]
    scenario = root / "problems" / "scenario2.toml"
    out = tmp_path / "p.json"
    proc = subprocess.run(
        [sys.executable, "-m", "mpsensor.cli", "place", str(scenario), "--json", str(out)],
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(root)},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(out.read_text())["results"]["ipopt"]
    assert res["stats"]["extra"]["helper_tasks"] > 0
    sc = load_scenario(scenario)
    problem = PlacementProblem.from_scenario(sc, k=sc.k_partial)  # as the command builds it
    serial = solve_placement(problem, rng=0, nlp=NLPSettings(parallel=False))  # --seed 0
    assert res["objective"] == serial.objective


class _FakeHelper:
    """A stand-in for the helper: records what the refinement sends it; its
    result is ready after ``waits`` polls."""

    def __init__(self, second_value: float, waits: int = 0):
        self.calls: list[str] = []
        self.busy = False
        self.second_value = second_value
        self.waits = waits

    def submit(self, name, *args):
        self.calls.append(f"submit {name}")
        self.busy = True

    def ready(self, timeout=0.0):
        self.waits -= 1
        return self.waits < 0

    def result(self, name, positions):
        from mpsensor.placement.refine import Refinement

        self.calls.append(f"result {name}")
        self.busy = False
        return Refinement(positions, self.second_value, 0.0, 1, 1, True)

    def abandon(self):
        self.calls.append("abandon")
        self.busy = False


def _outcomes(values):
    from mpsensor.placement.multistart import _StartOutcome

    return [
        _StartOutcome(f"o{i}", (True, v), np.full((3, 2), float(i)), None, "", 0.0, v)
        for i, v in enumerate(values)
    ]


#: A first outcome, a second in a lower binade, and a climb to ``TOP``: the
#: trigger ``TOP - K1 > K1 - K2`` holds, and so does the serial rule's skip
#: ``TOP - K2 >= 2 (TOP - K1)`` (both sides 0.8424463133366856: rounding;
#: found by a referee helper's random search).
K1, K2, TOP = 0.4238528103957013, 0.00262965372735851, 0.8450759670640441


@pytest.mark.parametrize(
    "keys, climb, final, expected, refined_here",
    [
        # the first climbs past the gap (0.01): the second is sent and used
        ((0.5, 0.49), [0.52, 0.56], 0.6, ["submit refine", "result refine"], 1),
        # it passes the gap only at its end: the second is refined here
        ((0.5, 0.49), [0.505, 0.509], 0.52, [], 2),
        # it passes the gap, then reaches the global maximum: the second is dropped
        ((0.5, 0.49), [0.55], 1.0, ["submit refine", "abandon"], 1),
        # the trigger holds but the serial rule, rounded, skips the second: dropped
        ((K1, K2), [TOP], TOP, ["submit refine", "abandon"], 1),
    ],
)
def test_the_second_refinement_is_sent_only_once_it_is_needed(
    monkeypatch, keys, climb, final, expected, refined_here
):
    import mpsensor.placement.polish as polish
    from mpsensor.placement.refine import Refinement

    assert (TOP - K1 > K1 - K2) and (TOP - K2 >= 2.0 * (TOP - K1))  # the rounding case
    fake = _FakeHelper(second_value=keys[1] + 0.02, waits=3)
    monkeypatch.setattr(polish, "current", lambda problem: None if fake.busy else fake)
    here: list[int] = []

    def refine(problem, positions, progress=None, on_value=None):
        i = int(positions[0, 0])
        here.append(i)
        for v in climb if on_value is not None else ():
            on_value(v)
        value = final if i == 0 else keys[1] + 0.02
        return Refinement(positions, value, keys[i], 1, 1, True)

    monkeypatch.setattr(polish, "refine_exact", refine)
    outcomes = _outcomes([*keys, 0.0])
    ticks: list[int] = []
    best, refined = polish._refine_outcomes("problem", outcomes, ticks.append)
    assert fake.calls == expected
    assert here == [0, 1][:refined_here]  # what this process refined
    assert best is outcomes[0] and refined.objective == final
    # while it waited for the helper's result, the progress moved (3 polls)
    assert ticks == ([0, 0, 0] if "result refine" in expected else [])


def test_the_outcomes_refined_are_the_distinct_feasible_ones():
    from mpsensor.placement.polish import _distinct

    outs = _outcomes([0.5, 0.5, 0.49, 0.49, 0.3])
    assert [o.label for o in _distinct(outs)] == ["o0", "o2", "o4"]  # equal values once
    infeasible = [*outs[:2], dataclasses.replace(outs[2], violation=0.1), *outs[3:]]
    assert [o.label for o in _distinct(infeasible)] == ["o0"]  # a feasible prefix only
