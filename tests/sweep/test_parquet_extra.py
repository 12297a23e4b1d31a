"""The Parquet tables are an extra (issue 24): without pyarrow, one line naming the extra."""

from __future__ import annotations

import builtins

import pytest

from mpsensor.errors import MissingExtraError, MpsensorError, require_extra


def _without(monkeypatch, name):
    real = builtins.__import__

    def fake(module, *args, **kwargs):
        if module == name or module.startswith(name + "."):
            raise ImportError(f"No module named {name!r}")
        return real(module, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake)
    monkeypatch.delitem(__import__("sys").modules, name, raising=False)


def test_require_extra_names_the_feature_and_the_install_command(monkeypatch):
    _without(monkeypatch, "pyarrow")
    with pytest.raises(MissingExtraError) as err:
        require_extra("pyarrow", "parquet", "Parquet tables (report --parquet)")
    text = str(err.value)
    assert "\n" not in text
    assert text.startswith("Parquet tables (report --parquet) needs pyarrow")
    assert "pip install 'mpsensor[parquet]'" in text
    assert isinstance(err.value, MpsensorError) and isinstance(err.value, ImportError)


def test_require_extra_returns_the_module_when_installed():
    import json

    assert require_extra("json", "none", "a test") is json


def test_report_parquet_without_pyarrow_is_one_line_and_status_2(tmp_path, monkeypatch, capsys):
    from conftest import ROOT

    from mpsensor.cli import main

    records = ROOT / "tests" / "data" / "replay_records.jsonl.gz"  # read only
    _without(monkeypatch, "pyarrow")
    status = main(["report", str(records), "--out", str(tmp_path / "rep"), "--parquet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and "mpsensor[parquet]" in err[0], err
    assert not (tmp_path / "rep" / "games.parquet").exists()
