"""Ctrl-C stops a command cleanly, also inside a CasADi solver (issue 25).

CasADi catches the ``KeyboardInterrupt`` raised inside an IPOPT solve and returns
``NonIpopt_Exception_Thrown``, and it runs the JIT compiler through ``system()``,
which ignores SIGINT in the caller: before, a Ctrl-C during ``mpsensor place``
was swallowed (the next start ran, exit 0) or reported as "options: not accepted
by ipopt"; during ``mpsensor run`` it ended in a traceback.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time

import psutil
import pytest
from conftest import ROOT

from mpsensor import _interrupt
from mpsensor.status import from_nlpsol


def _long_ipopt():
    import casadi as ca

    n = 3000
    x = ca.SX.sym("x", n)
    f = ca.sum1(ca.sin(x) ** 2 * ca.cos(3 * x) ** 2 + 1e-3 * x**4)
    opts = {
        "print_time": 0,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": 100000,
        "ipopt.tol": 1e-300,
        "ipopt.acceptable_iter": 0,
        "ipopt.hessian_approximation": "limited-memory",
    }
    return ca.nlpsol("long", "ipopt", {"x": x, "f": f}, opts), ca.DM.ones(n) * 3


def test_a_ctrl_c_inside_ipopt_is_raised_once_the_solver_returns():
    solver, x0 = _long_ipopt()
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    with _interrupt.catching():
        assert _interrupt.active()
        timer.start()
        t0 = time.perf_counter()
        solver(x0=x0)  # CasADi swallows the KeyboardInterrupt and returns
        assert time.perf_counter() - t0 < 30  # it did stop early
        assert solver.stats()["return_status"] == "NonIpopt_Exception_Thrown"
        with pytest.raises(KeyboardInterrupt):
            from_nlpsol("ipopt", solver.stats())
        from_nlpsol("ipopt", solver.stats())  # raised once, then cleared
    assert not _interrupt.active()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.parametrize("interrupted", [True, False])
def test_a_ctrl_c_while_the_placement_nlp_is_built_is_an_interrupt(monkeypatch, interrupted):
    # CasADi wraps a KeyboardInterrupt raised in a callback's Jacobian while it
    # builds the NLP as a RuntimeError; it was reported as "options: not accepted
    # by ipopt" (a CI run's Ctrl-C test at 6dc66d6). A RuntimeError without a
    # Ctrl-C still names the options.
    import mpsensor.placement.nlp as nlp
    from mpsensor.errors import InvalidArgumentError
    from mpsensor.placement import PlacementProblem
    from mpsensor.scenario import PlacementMethod, Workspace

    def build(*args, **kwargs):
        if interrupted:
            _interrupt._pending = True  # what the handler records before raising
        raise RuntimeError("Error in Call::ad_reverse ... KeyboardInterrupt, got {}")

    monkeypatch.setattr(nlp, "_NLP", build)
    problem = PlacementProblem(Workspace(10.0), (2.0, 1.5), 1, 1.0)
    with _interrupt.catching():
        expected = KeyboardInterrupt if interrupted else InvalidArgumentError
        with pytest.raises(expected):
            nlp._get_nlp(problem, PlacementMethod.IPOPT, {}, 8, 64)
        _interrupt.check()  # raised once, then cleared


def test_catching_does_nothing_where_sigint_is_not_python_s_default():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # a sweep's pool worker
    try:
        with _interrupt.catching():
            assert not _interrupt.active()
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_a_failed_jit_compile_falls_back_to_the_vm_with_a_warning():
    import casadi as ca

    from mpsensor.placement.nlp import _nlpsol

    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "f": ca.sumsqr(x - 1)}
    opts = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "jit": True,
        "compiler": "shell",
        "jit_options": {"compiler": "/bin/false", "flags": ["-O2"]},
    }
    with pytest.warns(RuntimeWarning, match="JIT's C compile failed"):
        solver = _nlpsol(nlp, "ipopt", opts)
    assert [round(v, 6) for v in solver(x0=[0, 0])["x"].nonzeros()] == [1.0, 1.0]


def _cpu_seconds(proc: psutil.Process) -> float:
    times = proc.cpu_times()
    return times.user + times.system


def _interrupted(args, cpu, tmp_path):
    """Run ``mpsensor *args``; Ctrl-C its process group once it has used ``cpu``
    seconds of CPU time: (exit status, stderr).

    CPU time, not a wall-clock delay: the command's start-up (imports, ~0.75 s
    of CPU) took 4 s of wall time at load 9, so a fixed delay meets it in its
    imports on a slower or busier machine (a traceback, status -2) and after
    its end on a faster one; the child's CPU time is the same at any load."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "mpsensor", *args],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a terminal's Ctrl-C reaches
    )
    child = psutil.Process(proc.pid)
    deadline = time.monotonic() + 600  # a backstop only
    while proc.poll() is None and time.monotonic() < deadline:
        with contextlib.suppress(psutil.Error):
            if _cpu_seconds(child) >= cpu:
                break
        time.sleep(0.05)
    assert proc.poll() is None, "the command ended before the Ctrl-C"
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=600)
    return proc.returncode, err


@pytest.mark.parametrize(
    ("args", "cpu"),
    [
        (["run", str(ROOT / "problems" / "large.toml"), "--no-figures", "--out", "o"], 4.0),
        # 60 starts (37 s quiet): the default placement ended before the Ctrl-C on a quiet machine
        (
            ["place", str(ROOT / "problems" / "large.toml"), "--method", "ipopt", "--starts", "60"],
            4.0,
        ),
    ],
    ids=["run", "place"],
)
def test_ctrl_c_ends_a_command_with_one_line_and_status_130(args, cpu, tmp_path):
    status, err = _interrupted(args, cpu, tmp_path)
    assert status == 130, err
    assert err.strip().splitlines()[-1] == f"mpsensor {args[0]}: interrupted (Ctrl-C)"
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())
