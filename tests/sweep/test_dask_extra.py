"""Dask is an extra (issue 24's first day): without it, ``--scheduler`` is one line
naming the extra, not a traceback or a cluster that "did not start"."""

from __future__ import annotations

import builtins
import sys

import pytest
from conftest import ROOT

from mpsensor.cli import main

SMOKE = str(ROOT / "problems" / "sweeps" / "smoke.toml")


@pytest.fixture
def no_dask(monkeypatch):
    real = builtins.__import__

    def fake(module, *args, **kwargs):
        if module.split(".")[0] in ("dask", "distributed"):
            raise ImportError(f"No module named {module!r}")
        return real(module, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake)
    for name in [m for m in sys.modules if m.split(".")[0] in ("dask", "distributed")]:
        monkeypatch.delitem(sys.modules, name)


@pytest.mark.parametrize("scheduler", ["local-dask", "tcp://127.0.0.1:1"])
def test_scheduler_without_the_dask_extra_is_one_line(no_dask, scheduler, tmp_path, capsys):
    out = tmp_path / "r.jsonl"
    status = main(["sweep", SMOKE, "--out", str(out), "--scheduler", scheduler, "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and "pip install 'mpsensor[dask]'" in err[0], err
    assert "__main__" not in err[0]  # not the script's main-guard hint
    assert not out.exists()


@pytest.mark.parametrize("value", ["-1", "0", "301", "nan", "inf"])
def test_connect_timeout_is_checked_without_a_scheduler_too(value, tmp_path, capsys):
    out = tmp_path / "r.jsonl"
    status = main(["sweep", SMOKE, "--out", str(out), "--connect-timeout", value, "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "--connect-timeout: must be in (0, 300]" in err[0]
    assert not out.exists()
