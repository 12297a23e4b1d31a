"""The documentation site builds with warnings as errors and documents everything.

The default run builds the site without running the gallery's examples
(``-D plot_gallery=0``, ~15 s; the examples themselves run in
``tests/test_examples.py``); the slow test builds it in full, with every
example run and its figures in the gallery (``.ci/run`` does that build too).
Both build a copy of ``docs/`` and ``examples/`` in a scratch folder, so
that nothing is written into the repository.

The reference is checked against the package, not against the generator:
every object named in the ``__all__`` of every public module is imported
and must be, by identity, an object of the inventory (``objects.inv``), and
its name must appear on its module's page.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
import shutil
import sys
from html import unescape
from pathlib import Path

import bounded  # CPU-time bounds, not wall-clock ones
import pytest
from conftest import ROOT
from sphinx.util.inventory import InventoryFile

import mpsensor
from mpsensor.cli import build_parser

DOCS = ROOT / "docs"
#: The pages docs/_ext/schemadoc.py writes at every build (not copied into a build).
GENERATED = ("scenario.rst", "sweep.rst", "problems.md")
GUIDE = [
    "conventions",
    "coverage",
    "bounds",
    "placement",
    "decomposition",
    "pursuit",
    "game",
    "study",
]
ERRATA = {
    "coverage": [f"A{i}" for i in range(1, 7)],
    "bounds": [f"B{i}" for i in range(1, 9)],
    "pursuit": ["C1", "C2", "C3"],
}
#: Equations of the paper each guide page must show (its parts of the paper).
EQUATIONS = {
    "coverage": ["3.6", "3.10", "3.11"],
    "bounds": ["4.1", "4.2-4.3", "4.4", "4.5"],
    "placement": ["3.2"],
    "decomposition": ["3.1", "3.3", "3.12", "3.13", "3.15", "3.17"],
    "pursuit": ["2.1", "3.16"],
}


def _build(tmp: Path, *, gallery: bool) -> Path:
    """Build a copy of docs/ (and examples/, problems/, CHANGELOG.md) in ``tmp``."""
    ignore = shutil.ignore_patterns(
        "_build", "api", "auto_examples", "sg_execution_times.rst", *GENERATED
    )
    shutil.copytree(ROOT / "docs", tmp / "docs", ignore=ignore)
    shutil.copytree(ROOT / "examples", tmp / "examples", ignore=shutil.ignore_patterns("*.png"))
    shutil.copy(ROOT / "CHANGELOG.md", tmp / "CHANGELOG.md")
    if gallery:
        shutil.copytree(ROOT / "problems", tmp / "problems")
    else:  # the provenance part of the file reference (docs/_ext/schemadoc.py)
        (tmp / "problems").mkdir()
        shutil.copy(ROOT / "problems" / "README.md", tmp / "problems" / "README.md")
    out = tmp / "html"
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
    cmd += [] if gallery else ["-D", "plot_gallery=0"]
    proc = bounded.run(
        [*cmd, str(tmp / "docs"), str(out)],
        capture_output=True,
        text=True,
        cpu=1500,
        check=False,
        cwd=tmp,
    )
    assert proc.returncode == 0, proc.stderr[-5000:]
    return out


#: The quick build, once per session (tests/test_docs_browser.py opens it too).
_SITES: dict[str, Path] = {}


def quick_site(tmp_path_factory) -> Path:
    """The site built without the gallery's examples, built on first use."""
    if "quick" not in _SITES:
        _SITES["quick"] = _build(tmp_path_factory.mktemp("docs"), gallery=False)
    return _SITES["quick"]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    return quick_site(tmp_path_factory)


def _public_modules() -> list[str]:
    names = ["mpsensor"]
    for info in pkgutil.walk_packages(mpsensor.__path__, prefix="mpsensor."):
        if not any(p.startswith("_") for p in info.name.split(".")[1:]):
            names.append(info.name)
    return names


def _lookup(path: str) -> object:
    """Import ``a.b.c`` as deep a module as possible, then getattr the rest."""
    parts = path.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attr in parts[cut:]:
            try:
                obj = getattr(obj, attr)
            except AttributeError:  # an instance attribute documented with ``#:``
                return object()
        return obj
    raise ImportError(path)


def test_every_public_name_is_in_the_reference(site):
    with open(site / "objects.inv", "rb") as f:
        inventory = InventoryFile.load(f, "", lambda a, b: b)
    documented = {}
    for kind, items in inventory.items():
        if kind.startswith("py:") and kind != "py:module":
            for name in items:
                obj = _lookup(name)
                documented.setdefault(id(obj), []).append(name)
    modules = _public_modules()
    assert set(modules) <= set(inventory["py:module"]), "a public module has no page"
    missing = []
    for modname in modules:
        module = importlib.import_module(modname)
        page = (site / "api" / f"{modname}.html").read_text()
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if id(obj) not in documented:
                missing.append(f"{modname}.{name}")
            elif not re.search(rf"\b{re.escape(name)}\b", page):
                missing.append(f"{modname}.{name} (not on its module's page)")
    assert missing == []


def test_the_guide_has_a_page_per_part_with_equations_and_errata(site):
    for page in GUIDE:
        html = (site / "guide" / f"{page}.html").read_text()
        text = re.sub(r"<[^>]+>", " ", html)
        assert "paper" in text.lower()
        for eq in EQUATIONS.get(page, []):
            assert f"\\tag{{{eq}}}" in html, f"{page}: equation ({eq})"
        for erratum in ERRATA.get(page, []):
            assert re.search(rf"\b{erratum}\b", text), f"{page}: erratum {erratum}"
    assert "math notranslate" in (site / "guide" / "coverage.html").read_text()


def test_the_cli_page_shows_every_flag_of_every_command(site):
    text = (site / "cli.html").read_text()
    sub = build_parser()._subparsers._group_actions[0]
    for command, parser in sub.choices.items():
        assert f"usage: mpsensor {command}" in text
        for action in parser._actions:
            for flag in action.option_strings:
                assert flag in text, f"mpsensor {command} {flag}"


def test_every_example_has_a_gallery_page(site):
    for script in sorted((ROOT / "examples").glob("*.py")):
        page = site / "auto_examples" / f"{script.stem}.html"
        assert page.is_file(), script.name


#: A tag attribute that the browser fetches when the page loads (links it does not).
_FETCHED = re.compile(
    r"<(?:script|link|img|iframe|source|video|audio|embed|object|track)\b[^>]*?"
    r"\b(?:src|href|data|srcset|poster)\s*=\s*[\"']?\s*((?:https?:)?//[^\"'\s>]+)",
    re.IGNORECASE,
)
_CSS_FETCHED = re.compile(r"(?:url\(\s*[\"']?|@import\s+[\"'])((?:https?:)?//[^\"')\s]+)")


def _remote_urls(site: Path) -> list[str]:
    """What a page of ``site`` would fetch from the network when it loads."""
    remote = set()
    for page in site.rglob("*.html"):
        html = page.read_text(encoding="utf-8")
        remote |= {f"{page.relative_to(site)}: {url}" for url in _FETCHED.findall(html)}
        for style in re.findall(r"<style\b.*?</style>", html, re.DOTALL | re.IGNORECASE):
            remote |= {f"{page.relative_to(site)}: {url}" for url in _CSS_FETCHED.findall(style)}
    for sheet in (site / "_static").rglob("*.css"):
        text = sheet.read_text(encoding="utf-8", errors="replace")
        remote |= {f"{sheet.relative_to(site)}: {url}" for url in _CSS_FETCHED.findall(text)}
    return sorted(remote)


def test_no_page_loads_anything_from_the_network(site):
    assert _remote_urls(site) == []
    page = (site / "guide" / "coverage.html").read_text(encoding="utf-8")
    scripts = re.findall(r'<script[^>]*src="([^"]*mathjax[^"]*)"', page)
    assert scripts == ["../_static/mathjax/tex-chtml.js"]
    mathjax = site / "_static" / "mathjax"
    assert (mathjax / "tex-chtml.js").stat().st_size > 500_000  # the real script, not a stub
    assert list((mathjax / "output" / "chtml" / "fonts" / "woff-v2").glob("*.woff"))
    assert (mathjax / "input" / "tex" / "extensions" / "boldsymbol.js").is_file()


def test_the_readme_picture_is_scenario2_as_the_script_draws_it(tmp_path):
    """docs/_static/scenario2.png is what docs/_ext/readme_figure.py draws today."""
    import importlib.util

    import numpy as np
    from PIL import Image

    spec = importlib.util.spec_from_file_location("readme_figure", DOCS / "_ext/readme_figure.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    fig = script.scenario2_figure()
    assert [ax.get_title() for ax in fig.axes] == ["t = 6.30 s: first pursuit", "t = 9.40 s: end"]
    fresh = script.main([str(tmp_path / "scenario2.png")])
    with Image.open(fresh) as a, Image.open(DOCS / "_static" / "scenario2.png") as b:
        new, old = np.asarray(a.convert("RGB"), float), np.asarray(b.convert("RGB"), float)
    assert new.shape == old.shape == (531, 900, 3)
    # the same picture, up to the font rendering of another matplotlib or FreeType
    assert np.mean(np.abs(new - old).max(axis=2) > 32) < 0.002, "regenerate the README picture"


#: The guide pages that show an example's figure inline (``.. example-figure::``).
GUIDE_FIGURES = {
    "coverage": "coverage_and_bounds",
    "placement": "placement",
    "decomposition": "decomposition_channel",
    "pursuit": "interception",
    "game": "game",
    "study": "sweep_report",
    "envs": "plot_env_agents",
}


def test_guide_pages_point_to_their_figure_without_the_gallery(site):
    for page, stem in GUIDE_FIGURES.items():
        html = (site / "guide" / f"{page}.html").read_text(encoding="utf-8")
        assert "a build with the gallery shows it here" in html, page
        assert f"../auto_examples/{stem}.html" in html, page


def test_the_design_and_the_changelog_are_pages(site):
    assert "Where does X live" in (site / "DESIGN.html").read_text()
    assert "Unreleased" in (site / "changelog.html").read_text()


@pytest.mark.slow
def test_full_build_runs_every_example_and_shows_its_figures(tmp_path):
    out = _build(tmp_path, gallery=True)
    for script in sorted((ROOT / "examples").glob("*.py")):
        html = (out / "auto_examples" / f"{script.stem}.html").read_text()
        figures = re.findall(r'class="sphx-glr-(?:single|multi)-img"', html)
        animated = "animation" in html and "<img" in html
        assert figures or animated, f"{script.name}: no figure in the gallery"
    assert _remote_urls(out) == []  # the gallery's pages too (animations are inline)
    for page, stem in GUIDE_FIGURES.items():  # the guide shows the gallery's figure inline
        html = (out / "guide" / f"{page}.html").read_text(encoding="utf-8")
        assert f'src="../_images/sphx_glr_{stem}_001.png"' in html, page
        assert (out / "_images" / f"sphx_glr_{stem}_001.png").is_file(), page


def _ext(name: str):
    """A module of docs/_ext/ (the folder is on the path, as in conf.py)."""
    if str(DOCS / "_ext") not in sys.path:
        sys.path.insert(0, str(DOCS / "_ext"))
    return importlib.import_module(name)


def _text(html: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", html))


#: The topics of the API index and a package each must list (a package's page
#: lists its modules; the index lists none of them).
TOPICS = {
    "Problems and files": "mpsensor.scenario",
    "Coverage, placement and bounds": "mpsensor.coverage",
    "Planning and pursuit": "mpsensor.interception",
    "Tracking": "mpsensor.tracks",
    "The game": "mpsensor.sim",
    "Studies": "mpsensor.sweep",
    "Foundations": "mpsensor.errors",
    "Command line": "mpsensor.cli",
}


def test_the_api_index_lists_packages_by_topic_with_whole_summaries(site):
    html = (site / "api" / "index.html").read_text(encoding="utf-8")
    html = re.search(r"<article.*?</article>", html, re.DOTALL).group(0)  # not the sidebar
    text = _text(html)
    for topic, package in TOPICS.items():
        assert topic in text, topic
        assert f'href="{package}.html#' in html, package
    # the first sentence, not cut at "eq." (autosummary's cut)
    assert "by a unicycle pursuer, eq. (3.16) (layer 2)." in text
    submodules = [m for m in _public_modules() if m.count(".") >= 2]
    assert submodules
    first_cells = r'<tr[^>]*>\s*<td><p><a class="reference internal" href="(mpsensor[\w.]*)\.html#'
    listed = set(re.findall(first_cells, html))
    assert listed.isdisjoint(submodules), "a submodule in the index"
    assert {m for m in _public_modules() if m.count(".") <= 1} <= listed
    coverage = (site / "api" / "mpsensor.coverage.html").read_text(encoding="utf-8")
    children = [m for m in submodules if m.rsplit(".", 1)[0] == "mpsensor.coverage"]
    for child in children:  # the package's page lists its modules
        assert f'href="{child}.html#' in coverage, child
    bounds = _text((site / "api" / "mpsensor.bounds.html").read_text(encoding="utf-8"))
    assert "guarantees termination, eq. (4.1) / (C.1)." in bounds  # autosummary's table


def test_every_public_constant_has_a_comment():
    docs, missing = _ext("apigen").constant_docs()
    assert missing == []
    assert len(docs) > 100
    assert docs["mpsensor.cli.EXIT_USAGE"][0].startswith("Exit status of bad input")


def test_constant_pages_show_their_comment_and_value(site):
    html = (site / "api" / "generated" / "mpsensor.cli.EXIT_USAGE.html").read_text("utf-8")
    text = _text(html)
    assert "Exit status of bad input" in text
    assert "= 2" in text
    assert "int([x])" not in text
    builtin_docs = ("int([x]) -&gt; integer", "Convert a string or number to a floating",
                    "Built-in immutable sequence", "str(object='') -&gt; str")  # fmt: skip
    offenders = []
    for page in (site / "api" / "generated").glob("*.html"):
        body = page.read_text(encoding="utf-8")
        offenders += [page.name for doc in builtin_docs if doc in body]
    assert offenders == []
    git_state = site / "api" / "generated" / "mpsensor.sweep.provenance.git_state.html"
    assert 'class="py function"' in git_state.read_text(encoding="utf-8")


def _allowed(message: str, key: str) -> list[str]:
    """The allowed keys that an "unknown key" message lists for ``key``."""
    found = re.search(rf"{re.escape(key)}: unknown key \(allowed: ([^)]*)\)", message)
    assert found is not None, message
    return [k.strip() for k in found.group(1).split(",")]


_BOGUS = "zz_not_a_key"


def _scenario_allowed() -> dict[str, list[str]]:
    """Table -> the keys the scenario loader accepts, read from its own refusals."""
    import copy

    from mpsensor.errors import ScenarioError
    from mpsensor.io import parse_scenario
    from mpsensor.scenario.motion import MOTIONS

    base = {
        "schema_version": 1,
        "k": 1,
        "workspace": {"side": 10.0, "obstacles": [{"vertices": [[1, 1], [2, 1], [1, 2]]}]},
        "sensors": [{"position": [5.0, 5.0], "radius": 1.0, "platform": {"square": 0.1}}],
        "targets": [{"entry_point": [0.0, 5.0], "heading": 0.0, "speed": 1.0}],
        "coverage": {},
        "game": {},
    }
    where = {
        "top": ([], ""),
        "coverage": (["coverage"], "coverage."),
        "workspace": (["workspace"], "workspace."),
        "obstacles": (["workspace", "obstacles", 0], "workspace.obstacles[0]."),
        "sensors": (["sensors", 0], "sensors[0]."),
        "platform": (["sensors", 0, "platform"], "sensors[0].platform."),
        "targets": (["targets", 0], "targets[0]."),
        "game": (["game"], "game."),
    }
    for name, cls in MOTIONS.items():
        if cls.Params is not None:
            where[f"motion-{name}"] = (["targets", 0, name], f"targets[0].{name}.")
    out = {}
    for table, (path, prefix) in where.items():
        doc = copy.deepcopy(base)
        node = doc
        for part in path:
            if part not in ("obstacles",) and isinstance(node, dict) and part not in node:
                node[part] = {}
            node = node[part]
        node[_BOGUS] = 1
        if table.startswith("motion-"):
            doc["targets"][0]["motion"] = table.removeprefix("motion-")
        with pytest.raises(ScenarioError) as err:
            parse_scenario(doc)
        out[table] = _allowed(str(err.value), prefix + _BOGUS)
    return out


def _page_keys(html: str) -> dict[str, list[str]]:
    keys: dict[str, list[str]] = {}
    for table, key in re.findall(r'data-table="([\w-]+)" data-key="(\w+)"', html):
        keys.setdefault(table, []).append(key)
    return keys


def test_the_file_reference_has_every_key_the_loaders_accept(site, tmp_path):
    from mpsensor.sweep import load_sweep_spec

    page = _page_keys((site / "reference" / "scenario.html").read_text(encoding="utf-8"))
    accepted = {f"scenario-{t}": keys for t, keys in _scenario_allowed().items()}
    assert {t: sorted(k) for t, k in page.items()} == {t: sorted(k) for t, k in accepted.items()}
    spec = tmp_path / "spec.toml"
    spec.write_text(f"k = [3]\n{_BOGUS} = 1\n")
    with pytest.raises(Exception) as err:  # noqa: PT011 - the message is checked
        load_sweep_spec(spec)
    sweep = _page_keys((site / "reference" / "sweep.html").read_text(encoding="utf-8"))
    on_page = sorted(k for keys in sweep.values() for k in keys)
    assert on_page == sorted(_allowed(str(err.value), _BOGUS))
    text = _text((site / "reference" / "scenario.html").read_text(encoding="utf-8"))
    assert "capture_radius" in text and "number &gt; 0" in text  # a rule
    plain = unescape(text).replace(" ", "")
    assert 'motion(default"cross")' in plain  # defaults as a file spells them
    assert "GameConfig(" not in plain and "<CoverageObjective" not in plain  # no repr
    problems = _text((site / "reference" / "problems.html").read_text(encoding="utf-8"))
    assert "Calibrated" in problems and "scenario2.toml" in problems


def test_pages_that_name_the_file_reference_link_it(site):
    linked = 0
    for page in site.rglob("*.html"):
        html = page.read_text(encoding="utf-8")
        if "problems/README.md" not in html or page.parts[-2] == "reference":
            continue
        bare = re.findall(
            r'(?<!">)<code[^>]*><span class="pre">problems/README.md</span></code>', html
        )
        assert bare == [], page
        linked += 1
    assert linked >= 15  # the guide's, the API's (docstrings) and the getting-started page


def test_function_pages_list_the_examples_using_them(site):
    """Backreferences: track_coverage's page shows the examples that call it."""
    uses = [
        p.stem
        for p in sorted((ROOT / "examples").glob("*.py"))
        if "track_coverage(" in p.read_text()
    ]
    assert uses
    html = (site / "api" / "generated" / "mpsensor.coverage.track_coverage.html").read_text("utf-8")
    assert "Examples using this" in html
    for stem in uses:
        assert f"../../auto_examples/{stem}.html" in html, stem
