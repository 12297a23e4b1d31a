"""``benchmarks/_bench.py``: the provenance every benchmark record carries."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")


def _load_bench():
    spec = importlib.util.spec_from_file_location(
        "_bench_under_test", ROOT / "benchmarks" / "_bench.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


bench = _load_bench()


#: An identity and no signing, whatever the user's git configuration says.
_CFG = ("-c", "user.name=t", "-c", "user.email=t@t", "-c", "commit.gpgsign=false")


def _git(repo: Path, *args: str) -> str:
    done = subprocess.run(
        ["git", "-C", str(repo), *_CFG, *args],
        capture_output=True,
        text=True,
        check=True,
    )
    return done.stdout.strip()


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    """A git repository with one commit: ``mpsensor/__init__.py`` and ``benchmarks/results/``."""
    r = tmp_path / "repo"
    (r / "mpsensor").mkdir(parents=True)
    (r / "benchmarks" / "results").mkdir(parents=True)
    (r / "mpsensor" / "__init__.py").write_text("x = 1\n")
    (r / "benchmarks" / "results" / "a.json").write_text("{}\n")
    _git(r, "init", "-q")
    _git(r, "add", "-A")
    _git(r, "commit", "-q", "-m", "one")
    return r


def test_a_clean_tree_gives_its_head_and_not_dirty(repo):
    prov = bench.provenance(["benchmarks/x.py", "--out", "a b"], root=repo)
    assert prov["commit"] == _git(repo, "rev-parse", "HEAD")
    assert re.fullmatch(r"[0-9a-f]{40}", prov["commit"])
    assert prov["dirty"] is False
    assert prov["package_root"] == str(repo.resolve())
    assert prov["command"] == f"{sys.executable} benchmarks/x.py --out 'a b'"


def test_a_modified_or_untracked_file_makes_it_dirty(repo):
    (repo / "mpsensor" / "__init__.py").write_text("x = 2\n")
    assert bench.provenance([], root=repo)["dirty"] is True
    _git(repo, "checkout", "--", ".")
    assert bench.provenance([], root=repo)["dirty"] is False
    (repo / "mpsensor" / "new.py").write_text("y = 1\n")
    assert bench.provenance([], root=repo)["dirty"] is True


def test_benchmark_results_do_not_make_it_dirty(repo):
    (repo / "benchmarks" / "results" / "a.json").write_text('{"b": 1}\n')
    (repo / "benchmarks" / "results" / "new.json").write_text("{}\n")
    assert bench.provenance([], root=repo)["dirty"] is False
    (repo / "benchmarks" / "other.py").write_text("\n")
    assert bench.provenance([], root=repo)["dirty"] is True


def test_outside_git_the_commit_is_unknown(tmp_path):
    tree = tmp_path / "exported"
    (tree / "mpsensor").mkdir(parents=True)
    prov = bench.provenance([], root=tree)
    assert prov["commit"] == "unknown" and prov["dirty"] is None


def test_a_subfolder_of_a_repository_is_not_its_tree(repo):
    """A tree extracted inside another checkout must not borrow that checkout's commit."""
    inner = repo / "build" / "tree"
    (inner / "mpsensor").mkdir(parents=True)
    assert bench.provenance([], root=inner)["commit"] == "unknown"


def test_the_default_root_is_the_imported_package():
    import mpsensor

    prov = bench.provenance()
    assert prov["package_root"] == str(Path(mpsensor.__file__).resolve().parents[1])
    assert prov["command"].startswith(sys.executable)


def test_finish_adds_the_load_at_the_end_and_the_wall_time(repo):
    prov = bench.provenance([], root=repo)
    assert set(prov["machine"]) == {"cpus", "cpus_available", "python", "platform"}
    time.sleep(0.05)
    done = bench.finish(prov)
    assert "wall_s" not in prov and "load_at_end" not in prov  # a copy, not an update
    assert 0.04 <= done["wall_s"] < 60.0
    for key in ("load_at_start", "load_at_end"):
        assert done[key] is None or (len(done[key]) == 3 and min(done[key]) >= 0.0)
    assert {k: done[k] for k in prov} == prov


#: Scripts that write JSON but do not take ``_bench.provenance`` yet; each leaves
#: this set when it does (empty since session 31: every writer takes it).
PENDING: set[str] = set()

_WRITES = re.compile(r"write_json\(|\.write_text\(\s*json\.dumps|json\.dump\(")
_AD_HOC = re.compile(r"\"rev-parse\"|sweep\.provenance import|getloadavg\(\)\s*if|def machine_info")


def _scripts() -> dict[str, str]:
    folder = ROOT / "benchmarks"
    return {
        p.name: p.read_text() for p in sorted(folder.glob("*.py")) if not p.name.startswith("_")
    }


def test_every_benchmark_that_writes_json_takes_the_one_provenance():
    scripts = _scripts()
    assert PENDING <= set(scripts), sorted(PENDING - set(scripts))
    writers = {name for name, text in scripts.items() if _WRITES.search(text)}
    assert len(writers) >= 15  # the pattern still finds the writers
    missing = [
        name
        for name in sorted(writers - PENDING)
        if not re.search(r"from _bench import [^\n]*\bprovenance\b", scripts[name])
        or "finish(" not in scripts[name]
    ]
    assert missing == []
    ad_hoc = [name for name in sorted(set(scripts) - PENDING) if _AD_HOC.search(scripts[name])]
    assert ad_hoc == []


def test_bench_imports_beside_a_baseline_tree_without_the_helpers(tmp_path):
    """A benchmark worker puts a baseline tree first on sys.path and imports
    the suite, which imports this module: a tree older than the provenance
    helpers (22df380) must not break the import (they are imported on use)."""
    old = tmp_path / "old"
    (old / "mpsensor" / "sweep").mkdir(parents=True)
    (old / "mpsensor" / "__init__.py").write_text("")
    (old / "mpsensor" / "sweep" / "__init__.py").write_text("")
    (old / "mpsensor" / "sweep" / "provenance.py").write_text("")  # neither helper
    code = (
        "import sys; sys.path[:0] = [sys.argv[1], sys.argv[2]]; import _bench; "
        "print(_bench.stats([1.0, 2.0, 3.0])['median_s'])"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(old), str(ROOT / "benchmarks")],
        capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "2.0"
