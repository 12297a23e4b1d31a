"""The suite leaves the repository as it found it (see ``conftest.py``)."""

from __future__ import annotations

import shutil
import subprocess

import pytest
from conftest import git_status, status_change


def test_status_change_lists_only_the_difference():
    before = frozenset({" M a.py", "?? b.txt"})
    after = frozenset({" M a.py", "?? b.txt", "?? nope/report.md"})
    assert status_change(before, after) == ["?? nope/report.md"]
    assert status_change(before, before) == []
    assert status_change(None, after) == []


def test_a_file_written_into_a_work_tree_is_seen(tmp_path):
    git = shutil.which("git")
    if git is None:  # an unpacked sdist on a machine without git: conftest compares nothing then
        pytest.skip("git is not installed")
    subprocess.run([git, "init", "-q", str(tmp_path)], check=True)
    before = git_status(tmp_path)
    assert before == frozenset()
    (tmp_path / "nope").mkdir()
    (tmp_path / "nope" / "report.md").write_text("x\n")
    assert status_change(before, git_status(tmp_path)) == ["?? nope/report.md"]


def test_not_a_work_tree_gives_none(tmp_path):
    assert git_status(tmp_path) is None
