"""The console script (mpsensor._console): a Ctrl-C while the command line's
modules are still imported is one line and exit status 130, as later."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib

import pytest
from conftest import ROOT

#: A Ctrl-C raised exactly while ``mpsensor.cli.parser`` is imported: a
#: finder on sys.meta_path raises KeyboardInterrupt when asked for it (the
#: signal itself cannot be timed to that window reliably).
_CODE = """
import sys

class Interrupt:
    def find_spec(self, name, path=None, target=None):
        if name == "mpsensor.cli.parser":
            raise KeyboardInterrupt
        return None

sys.meta_path.insert(0, Interrupt())
from mpsensor._console import main
args = "bounds --L 10 --r 2 --k 2 --M 1 --vt-min 0.5 --vt-mean 0.6 --vp-mean 1 --vp-max 1.5"
sys.exit(main(args.split()))
"""


def _run(code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600
    )


def test_ctrl_c_during_the_imports_is_one_line_and_130():
    proc = _run(_CODE)
    assert proc.returncode == 130
    assert proc.stderr == "mpsensor: interrupted (Ctrl-C)\n"
    assert "Traceback" not in proc.stderr


def test_without_an_interrupt_the_command_runs():
    proc = _run(_CODE.replace("raise KeyboardInterrupt", "return None"))
    assert proc.returncode == 0, proc.stderr
    assert "N_min" in proc.stdout


def test_the_console_script_and_python_m_use_it():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["mpsensor"] == "mpsensor._console:main"
    assert "from mpsensor._console import main" in (ROOT / "mpsensor" / "__main__.py").read_text()


#: An interrupted command whose interpreter exit hangs: a non-daemon thread
#: that never ends (as a process pool's manager thread deadlocked in its
#: teardown, CPython gh-125451), with the exit guard's grace cut to 0.5 s.
_HANG = """
import sys, threading
import mpsensor._console as console
import mpsensor.cli.parser as parser

console.EXIT_GRACE = 0.5

def run(argv):
    threading.Thread(target=threading.Event().wait, name="stuck").start()
    return STATUS

parser.main = run
sys.exit(console.main([]))
"""


def test_a_hung_exit_after_an_interrupt_is_ended_by_the_guard():
    proc = _run(_HANG.replace("STATUS", "130"))
    assert proc.returncode == 130
    assert "did not exit within 0.5 s of the interrupt" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_the_guard_is_armed_only_after_an_interrupt():
    # the same stuck thread after a normal command: no guard, the thread holds
    # the exit (the child is killed by the timeout)
    with pytest.raises(subprocess.TimeoutExpired):
        subprocess.run(
            [sys.executable, "-c", _HANG.replace("STATUS", "0")],
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            capture_output=True,
            text=True,
            timeout=5,
        )


def test_an_interrupt_that_exits_normally_says_nothing_more():
    stuck = '    threading.Thread(target=threading.Event().wait, name="stuck").start()\n'
    proc = _run(_HANG.replace(stuck, "").replace("STATUS", "130"))
    assert proc.returncode == 130
    assert proc.stderr == ""
