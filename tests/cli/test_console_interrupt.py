"""The console script (mpsensor._console): a Ctrl-C while the command line's
modules are still imported is one line and exit status 130, as later."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib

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
