"""Shared paths of the test suite, and the check that it leaves the clone untouched.

Every test module takes the repository's folders from here (``from conftest
import ROOT, PROBLEMS``) instead of defining its own ``Path(__file__)``
arithmetic, so a test file can move between the folders of ``tests/``.

At the end of a run the working tree's ``git status`` must equal the one at
its start: a test that writes into the repository (instead of ``tmp_path``)
fails the run, naming the paths it left behind.

The default run is parallel (pytest-xdist, ``--numprocesses logical --dist loadgroup`` in
``pyproject.toml``); ``-n 0`` runs it in one process.  A test that uses a
module-scoped fixture of the suite runs on the worker of its module (an
``xdist_group``), so the fixture is built once per run, as in a serial run;
:data:`SHARED_GROUPS` adds the files that share a cache outside fixtures.
Without pytest-xdist (not installed, or ``-p no:xdist``) the
``-n``/``--numprocesses``/``--dist`` of ``addopts`` or the command line are accepted and
the run is serial.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from hypothesis import settings

#: Property tests draw the same examples on every run (CI included): a failing
#: example is reproducible, and the suite's verdict does not depend on the draw.
#: ``HYPOTHESIS_PROFILE=explore`` draws new random examples for a search.
settings.register_profile("ci", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

#: the repository's root (the folder holding ``pyproject.toml``)
ROOT = Path(__file__).resolve().parent.parent
#: the scenario files
PROBLEMS = ROOT / "problems"
#: the gallery's scripts
EXAMPLES = ROOT / "examples"
#: the benchmark scripts
BENCHMARKS = ROOT / "benchmarks"
#: small files the tests read
DATA = Path(__file__).resolve().parent / "data"


def git_status(root: Path = ROOT) -> frozenset[str] | None:
    """The working tree's status lines (untracked files included), or None.

    None when ``root`` is not a git work tree or git is missing (an unpacked
    sdist): there is then nothing to compare.
    """
    git = shutil.which("git")
    if git is None or not (root / ".git").exists():
        return None
    out = subprocess.run(
        [git, "status", "--porcelain", "--untracked-files=all"],
        cwd=root,
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode != 0:
        return None
    return frozenset(line for line in out.stdout.splitlines() if line.strip())


def status_change(before: frozenset[str] | None, after: frozenset[str] | None) -> list[str]:
    """The status lines that differ between two snapshots (sorted; [] if equal)."""
    if before is None or after is None:
        return []
    return sorted(before ^ after)


_STATUS_AT_START: list[frozenset[str] | None] = []


def pytest_addoption(parser: pytest.Parser, pluginmanager: pytest.PytestPluginManager) -> None:
    if pluginmanager.hasplugin("xdist"):
        return
    # the options of addopts, so that the suite runs serially without pytest-xdist
    group = parser.getgroup("xdist", "without pytest-xdist (the run is serial)")
    # pytest reserves lowercase short options for itself; xdist registers "-n" the same way
    group._addoption("-n", "--numprocesses", dest="numprocesses", default=None, help="ignored")
    group.addoption("--dist", dest="dist", default="no", help="ignored")


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config: pytest.Config) -> None:
    if not config.pluginmanager.hasplugin("xdist"):  # the options taken above: nothing
        config.option.numprocesses = None  # distributes, as other plugins that read them see
        config.option.dist = "no"


def pytest_report_header(config: pytest.Config) -> str | None:
    if config.pluginmanager.hasplugin("xdist"):
        return None
    return "pytest-xdist is not installed or disabled: the tests run in one process"


def pytest_sessionstart(session: pytest.Session) -> None:
    if getattr(session.config, "workerinput", None) is None:  # the controller (or no xdist)
        _STATUS_AT_START.append(git_status())


#: Test files (relative to ``tests/``) that share a value built outside a fixture,
#: so they run on one worker under xdist: the quick documentation build
#: (``test_docs.quick_site``, about 15 s) that the browser test opens too.
SHARED_GROUPS = {
    "test_docs.py": "docs-site",
    "test_docs_browser.py": "docs-site",
}


def xdist_group_of(item: pytest.Item) -> str | None:
    """The worker group of a test: :data:`SHARED_GROUPS`, else its module's when
    it uses a module-scoped fixture of the suite, else None (a session-scoped
    fixture is built once per worker: grouping its users would serialise them)."""
    path = Path(str(item.path))
    try:
        rel = path.relative_to(Path(__file__).resolve().parent).as_posix()
    except ValueError:
        rel = None
    if rel in SHARED_GROUPS:
        return SHARED_GROUPS[rel]
    info = getattr(item, "_fixtureinfo", None)
    for name in getattr(item, "fixturenames", ()):
        defs = info.name2fixturedefs.get(name) if info is not None else None
        if not defs:
            continue
        fdef = defs[-1]
        # a fixture of the suite's files has a base id (plugins' have none; pytest 9
        # deprecates FixtureDef.has_location, which said the same)
        if fdef.scope == "module" and bool(fdef.baseid):
            # built once per test module (a conftest's too): the module's group
            return f"{item.nodeid.split('::')[0]}:module"
    return None


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if not config.pluginmanager.hasplugin("xdist"):
        return  # ``-p no:xdist``: the mark would be unknown, and there are no workers
    for item in items:
        group = xdist_group_of(item)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    if not _STATUS_AT_START or getattr(session.config, "workerinput", None) is not None:
        return
    changed = status_change(_STATUS_AT_START[0], git_status())
    if changed:
        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        lines = ["the test run changed the repository's git status:", *changed]
        if reporter is not None:
            reporter.write_line("")
            reporter.write_line("\n".join(lines), red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture(scope="session")
def scenario2_game():
    """``(scenario, result)``: Scenario 2 played with its file's settings, once per
    session (per worker); the tests only read it (the records are frozen)."""
    from mpsensor.io import load_scenario
    from mpsensor.sim import GameConfig, simulate

    scenario = load_scenario(PROBLEMS / "scenario2.toml")
    return scenario, simulate(scenario, GameConfig.from_scenario(scenario))
