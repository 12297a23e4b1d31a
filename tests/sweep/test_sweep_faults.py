"""Sweeps that cannot lose records (issue 25): the main guard, failures counted,
workers that die with their parent, Ctrl-C, a peer that is not Dask, and the
same records on 1 and 2 workers."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest
from conftest import ROOT
from processes import left_after, session

from mpsensor.cli import main
from mpsensor.errors import InvalidArgumentError
from mpsensor.sweep import (
    SweepSpec,
    connect_dask,
    load_sweep_spec,
    read_record_dicts,
    run_sweep,
)

SMOKE = ROOT / "problems" / "sweeps" / "smoke.toml"
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _strip(records):
    drop = ("wall_time", "spec_hash")
    return sorted(
        ({k: v for k, v in r.items() if k not in drop} for r in records),
        key=lambda r: r["game_id"],
    )


# --------------------------------------------------------------------------
# the main guard


_SCRIPT = """
from mpsensor.sweep import load_sweep_spec, run_sweep

spec = load_sweep_spec({spec!r})
run_sweep(spec, out="records.jsonl", resume=False, workers=2, progress=False)
print("returned")
"""


def test_an_unguarded_script_is_one_line_and_leaves_the_records(tmp_path):
    records = tmp_path / "records.jsonl"
    records.write_text('{"game_id": "kept"}\n')
    script = tmp_path / "script.py"
    script.write_text(_SCRIPT.format(spec=str(SMOKE)))
    proc = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=ENV, capture_output=True, text=True
    )
    assert proc.returncode != 0 and "returned" not in proc.stdout
    err = proc.stderr.strip().splitlines()
    assert err[-1].startswith("mpsensor.sweep.pool.MainGuardError: ")
    assert 'if __name__ == "__main__":' in err[-1] and 'executor="serial"' in err[-1]
    assert proc.stderr.count("Traceback") == 1  # the parent's; no worker printed one
    assert records.read_text() == '{"game_id": "kept"}\n'  # not truncated


def test_a_script_from_standard_input_is_one_line_before_any_worker_starts(tmp_path):
    """``python - < script``: the workers could not re-run a script without a
    file; the parent says so before it starts them (no worker's
    FileNotFoundError, no broken pool)."""
    records = tmp_path / "records.jsonl"
    records.write_text('{"game_id": "kept"}\n')
    proc = subprocess.run(
        [sys.executable, "-"],
        input=_SCRIPT.format(spec=str(SMOKE)),
        cwd=tmp_path, env=ENV, capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode != 0 and "returned" not in proc.stdout
    err = proc.stderr.strip().splitlines()
    assert err[-1].startswith("mpsensor.sweep.pool.MainGuardError: ")
    assert "'<stdin>' is not a file" in err[-1] and 'executor="serial"' in err[-1]
    assert "FileNotFoundError" not in proc.stderr and proc.stderr.count("Traceback") == 1
    assert records.read_text() == '{"game_id": "kept"}\n'  # not truncated


@pytest.mark.slow
def test_an_unguarded_script_on_a_dask_local_cluster_leaves_the_records(tmp_path):
    pytest.importorskip("distributed")
    records = tmp_path / "records.jsonl"
    records.write_text('{"game_id": "kept"}\n')
    script = tmp_path / "script.py"
    body = _SCRIPT.format(spec=str(SMOKE)).replace("progress=False", 'executor="dask"')
    script.write_text(body)
    proc = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=ENV, capture_output=True, text=True
    )
    assert proc.returncode != 0 and proc.stderr.count("Traceback") == 1
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("RuntimeError: the Dask LocalCluster did not start")
    assert 'if __name__ == "__main__":' in last
    assert records.read_text() == '{"game_id": "kept"}\n'


def test_a_guarded_script_runs(tmp_path):
    script = tmp_path / "script.py"
    lines = _SCRIPT.format(spec=str(SMOKE)).strip().splitlines()
    guarded = [*lines[:2], 'if __name__ == "__main__":', *("    " + x for x in lines[2:])]
    script.write_text("\n".join(guarded) + "\n")
    proc = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=ENV, capture_output=True, text=True
    )
    assert proc.returncode == 0 and "returned" in proc.stdout, proc.stderr
    assert len(read_record_dicts(tmp_path / "records.jsonl")) == 8


# --------------------------------------------------------------------------
# failures


def test_failures_are_counted_and_all_failed_exits_3(tmp_path, capsys):
    bad = SweepSpec(n_sensors=(9,), v_target=((0.1, 0.2),), v_pursuer_max=(0.15,), seeds=(0,))
    with pytest.warns(RuntimeWarning, match=r"^1 of 1 games failed .*InvalidArgumentError"):
        run_sweep(bad, executor="serial", out=tmp_path / "a.jsonl", progress=False)
    spec = tmp_path / "bad.toml"
    spec.write_text(SMOKE.read_text().replace("v_pursuer_max = 1.0", "v_pursuer_max = 0.15"))
    code = main(["sweep", str(spec), "--out", str(tmp_path / "b.jsonl"), "--workers", "1"])
    captured = capsys.readouterr()
    assert code == 3 and "8 errors" in captured.out  # a negative result (EXIT_NEGATIVE)
    assert "every game failed (8 of 8)" in captured.err and "8 of 8 games failed" in captured.err
    assert "Traceback" not in captured.err


# --------------------------------------------------------------------------
# workers die with their parent; Ctrl-C


def _start_sweep(tmp_path, n: int):
    spec = tmp_path / "long.toml"
    spec.write_text(SMOKE.read_text().replace("seeds = [0, 1]", f"seeds = {{ count = {n} }}"))
    out = tmp_path / "r.jsonl"
    cmd = [sys.executable, "-m", "mpsensor.cli", "sweep", str(spec), "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--workers", "2", "--quiet"],
        cwd=ROOT,
        env=ENV,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    # a backstop only (the loop ends at the first record): at load 19 a process of
    # the suite got 2.6 % of a core, and the start-up's few CPU seconds took minutes
    deadline = time.monotonic() + 900
    while time.monotonic() < deadline:  # the pool is up: a record was written
        if out.exists() and out.read_text().count("\n") >= 1:
            break
        time.sleep(0.05)
    assert len(session(proc.pid)) >= 3  # the sweep, 2 workers (+ the resource tracker)
    return proc, out


def _kill_and_count(tmp_path) -> int:
    proc, out = _start_sweep(tmp_path, 20)
    os.kill(proc.pid, signal.SIGKILL)  # the parent only, as the OOM killer would
    proc.wait()
    proc.stderr.close()
    left = left_after(proc.pid)
    for p in left:  # clean up before failing
        p.kill()
    return len(left)


def test_a_killed_sweep_leaves_no_process(tmp_path):
    assert _kill_and_count(tmp_path) == 0


@pytest.mark.slow
def test_ten_killed_sweeps_leave_no_process(tmp_path):
    counts = []
    for i in range(10):
        folder = tmp_path / str(i)
        folder.mkdir()
        counts.append(_kill_and_count(folder))
    assert counts == [0] * 10


def test_ctrl_c_is_one_line_exit_130_and_resumes(tmp_path):
    proc, out = _start_sweep(tmp_path, 20)
    os.killpg(proc.pid, signal.SIGINT)  # the terminal sends it to the whole group
    _, err = proc.communicate(timeout=600)  # a backstop: it ends in seconds
    assert proc.returncode == 130
    assert err.strip().count("\n") == 0 and "interrupted" in err and "Traceback" not in err, err
    assert left_after(proc.pid) == []
    kept = read_record_dicts(out)
    assert 1 <= len(kept) < 80


# --------------------------------------------------------------------------
# a peer that is not Dask; the timeout's bound


def _server(mode: str):
    srv = socket.socket()
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(("127.0.0.1", 0))
    srv.listen()
    held = []

    def serve():
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            held.append(conn)
            if mode == "http":
                conn.recv(100)
                conn.sendall(b"HTTP/1.1 200 OK\r\nContent-Length: 2\r\n\r\nok" * 20)
            elif mode == "garbage":
                conn.sendall(b"\xff" * 4096)
            elif mode == "close":
                conn.close()
            # "silent": accept and never answer

    threading.Thread(target=serve, daemon=True).start()
    return srv, f"tcp://127.0.0.1:{srv.getsockname()[1]}"


@pytest.mark.parametrize("mode", ["http", "garbage", "close", "silent"])
def test_a_peer_that_is_not_dask_is_one_line(mode, tmp_path, capsys):
    pytest.importorskip("distributed")
    srv, address = _server(mode)
    try:
        t0 = time.perf_counter()
        with pytest.raises(InvalidArgumentError) as info:
            connect_dask(address, timeout=1.5)
        assert time.perf_counter() - t0 < 10
        assert info.value.argument == "scheduler" and "\n" not in str(info.value)
        argv = ["sweep", str(SMOKE), "--out", str(tmp_path / "x.jsonl"), "--quiet"]
        code = main([*argv, "--scheduler", address, "--connect-timeout", "1"])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and "--scheduler" in err
        assert "Traceback" not in err and not (tmp_path / "x.jsonl").exists()
    finally:
        srv.close()


@pytest.mark.parametrize("value", ["1e9", "301", "nan", "inf", "0", "-1"])
def test_the_connect_timeout_is_bounded_and_named(value, tmp_path, capsys):
    argv = ["sweep", str(SMOKE), "--out", str(tmp_path / "x.jsonl"), "--quiet"]
    code = main([*argv, "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", value])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--connect-timeout" in err, err
    with pytest.raises(InvalidArgumentError, match="^timeout: "):
        connect_dask("tcp://127.0.0.1:9", timeout=float(value))


# --------------------------------------------------------------------------
# determinism


def test_the_same_records_on_one_and_two_workers(tmp_path):
    spec = load_sweep_spec(SMOKE)
    one = run_sweep(spec, out=tmp_path / "1.jsonl", workers=1, progress=False)
    two = run_sweep(spec, out=tmp_path / "2.jsonl", workers=2, progress=False)
    assert _strip(one) == _strip(two)
    assert [json.loads(x)["game_id"] for x in (tmp_path / "2.jsonl").read_text().splitlines()]


# --------------------------------------------------------------------------
# progress off a terminal


def test_a_sweep_says_its_size_first_and_its_progress_off_a_terminal(tmp_path, monkeypatch, capsys):
    """Under nohup or into a log, a sweep says how many games it has at once and
    a line every PROGRESS_INTERVAL seconds (here every game), not only at the end."""
    import mpsensor.sweep.run as run_module

    monkeypatch.setattr(run_module, "PROGRESS_INTERVAL", 0.0)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    out = tmp_path / "s.jsonl"
    assert main(["sweep", str(SMOKE), "--out", str(out), "--workers", "1"]) == 0
    captured = capsys.readouterr()
    err = captured.err.splitlines()
    assert err[0] == "mpsensor sweep: smoke: 8 games to play"
    lines = [x.split(": ", 2)[2].split(" after")[0] for x in err if "games) after" in x]
    assert lines[:8] == [f"{100 * k / 8:.0f}% ({k}/8 games)" for k in range(1, 9)]
    assert "1 not terminated by t_max" in captured.out  # 7 of the 8 games terminate
    # --quiet: neither
    assert main(["sweep", str(SMOKE), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_stop_pool_waits_for_the_pools_manager_thread():
    """After stop_pool the pool's manager thread has finished its teardown, so the
    interpreter's exit does not race it (an EBADF traceback on Python 3.11)."""
    from mpsensor.sweep.pool import start_pool, stop_pool, submit

    pool = start_pool(1)
    running = submit(pool, time.sleep, 60)
    manager = pool._executor_manager_thread
    assert manager is not None and manager.is_alive()
    t0 = time.monotonic()
    stop_pool(pool)
    assert not manager.is_alive()
    assert time.monotonic() - t0 < 30  # the game was not waited for
    assert running.done()


_HELD = """
import os, signal, sys
from mpsensor.sweep.pool import _sigint_held

try:
    with _sigint_held():
        os.kill(os.getpid(), signal.SIGINT)
        print("inside", flush=True)  # not interrupted here
except KeyboardInterrupt:
    print("delivered after the window", flush=True)
    sys.exit(130)
print("lost", flush=True)
"""


def test_a_ctrl_c_while_workers_spawn_is_held_not_lost():
    """A SIGINT in the spawn window (SIGINT blocked, so that the children
    inherit it blocked) is delivered as a KeyboardInterrupt when the window
    closes."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-c", _HELD], env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.stdout.split() == ["inside", "delivered", "after", "the", "window"], proc.stderr
    assert proc.returncode == 130


_CHILD = """
import signal, sys
import multiprocessing as mp
from mpsensor.sweep.pool import _sigint_held


def blocked():
    return signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, set())


if __name__ == "__main__":
    ctx = mp.get_context("spawn")
    with ctx.Pool(1) as pool:  # spawned outside the window
        outside = pool.apply(blocked)
    with _sigint_held():
        pool = ctx.Pool(1)  # spawned inside it
    inside = pool.apply(blocked)
    pool.close()
    pool.join()
    print(outside, inside)
"""


def test_a_worker_spawned_in_the_window_starts_with_sigint_blocked(tmp_path):
    script = tmp_path / "child.py"
    script.write_text(_CHILD)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=300
    )
    assert proc.stdout.split() == ["False", "True"], proc.stderr


_RELAY = """
import os, signal
from mpsensor.sweep.pool import interrupt_as_future

before = signal.getsignal(signal.SIGINT)
with interrupt_as_future() as interrupt:
    os.kill(os.getpid(), signal.SIGINT)  # no KeyboardInterrupt here
    interrupt.result(timeout=10)
    print("completed", flush=True)
print("restored", signal.getsignal(signal.SIGINT) is before, flush=True)
with interrupt_as_future() as quiet:
    pass
print("quiet", quiet.done(), flush=True)
"""


def test_a_ctrl_c_during_the_pool_wait_completes_the_interrupt_future():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-c", _RELAY], env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.stdout.split() == ["completed", "restored", "True", "quiet", "False"], proc.stderr
    assert proc.returncode == 0


def test_a_pool_sweep_ends_when_its_games_do(tmp_path):
    # the interrupt future is waited on with the games' futures, never alone
    spec = load_sweep_spec(ROOT / "problems" / "sweeps" / "smoke.toml")
    t0 = time.monotonic()
    recs = run_sweep(spec, out=tmp_path / "r.jsonl", workers=2, progress=False)
    assert len(recs) == len(spec.games())
    assert time.monotonic() - t0 < 300
