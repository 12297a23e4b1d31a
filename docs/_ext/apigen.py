"""Write the API reference pages of mpsensor from each public module's ``__all__``.

Run at every build (when the configuration is read), so that the reference can never miss
a public name: every public module (no ``_``-prefixed part) gets a page with
its docstring; each object is documented once, at its *canonical* module (the
shortest public module that exports it among the defining module and its
packages; ``mpsensor`` itself only for what nothing else exports), and listed
with a link on the page of every other module that re-exports it.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

#: Module pages, in the layer order of docs/DESIGN.md (a new module not listed
#: here is added at the end of its package's group).
ORDER = (
    "mpsensor",
    "mpsensor.errors",
    "mpsensor.status",
    "mpsensor.geometry",
    "mpsensor.scenario",
    "mpsensor.io",
    "mpsensor.bounds",
    "mpsensor.coverage",
    "mpsensor.tracks",
    "mpsensor.interception",
    "mpsensor.decomposition",
    "mpsensor.placement",
    "mpsensor.control",
    "mpsensor.channel",
    "mpsensor.sim",
    "mpsensor.plotting",
    "mpsensor.sweep",
    "mpsensor.envs",
    "mpsensor.cli",
)


def public_modules(package: str = "mpsensor") -> list[str]:
    """Every importable public module of ``package`` (itself included)."""
    pkg = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(pkg.__path__, prefix=package + "."):
        if any(part.startswith("_") for part in info.name.split(".")[1:]):
            continue
        try:
            importlib.import_module(info.name)
        except ImportError:  # an optional extra that is not installed
            continue
        names.append(info.name)

    def key(name: str) -> tuple[int, str]:
        top = ".".join(name.split(".")[:2])
        rank = ORDER.index(top) if top in ORDER else len(ORDER)
        return rank, name

    return sorted(names, key=key)


def _resolve(module: ModuleType, name: str) -> object:
    return getattr(module, name)


def _is_ancestor(package: str, module: str) -> bool:
    return module == package or module.startswith(package + ".")


@dataclass
class Entry:
    """One public object: where it is documented and who re-exports it."""

    name: str
    obj: object
    exporters: list[str] = field(default_factory=list)
    canonical: str = ""

    @property
    def target(self) -> str:
        return f"{self.canonical}.{self.name}"


def collect(modules: list[str]) -> tuple[dict[str, list[Entry]], list[Entry]]:
    """``{module: entries in its __all__}`` and the list of distinct objects."""
    entries: list[Entry] = []
    per_module: dict[str, list[Entry]] = {}
    for modname in modules:
        module = importlib.import_module(modname)
        rows = []
        for name in getattr(module, "__all__", ()):
            obj = _resolve(module, name)
            match = next((e for e in entries if e.name == name and e.obj is obj), None)
            if match is None:
                match = Entry(name, obj)
                entries.append(match)
            match.exporters.append(modname)
            rows.append(match)
        per_module[modname] = rows
    for e in entries:
        others = [m for m in e.exporters if m != "mpsensor"] or e.exporters
        home = getattr(e.obj, "__module__", None)
        if not (inspect.isclass(e.obj) or inspect.isfunction(e.obj)) or not isinstance(home, str):
            home = max(others, key=len)  # data: the deepest exporter defines it
        ancestors = [m for m in others if _is_ancestor(m, home)]
        e.canonical = min(ancestors or others, key=lambda m: (m.count("."), m))
    return per_module, entries


#: The API index: a heading per topic, the top-level modules under it (a public
#: top-level module missing here fails the build: :func:`check_topics`).
TOPICS = (
    ("Problems and files", ("mpsensor.scenario", "mpsensor.io", "mpsensor.examples")),
    (
        "Coverage, placement and bounds",
        ("mpsensor.coverage", "mpsensor.placement", "mpsensor.bounds"),
    ),
    (
        "Planning and pursuit",
        ("mpsensor.decomposition", "mpsensor.channel", "mpsensor.interception", "mpsensor.control"),
    ),
    ("Tracking", ("mpsensor.tracks", "mpsensor.association")),
    ("The game", ("mpsensor.sim", "mpsensor.plotting")),
    ("Studies", ("mpsensor.sweep", "mpsensor.stats")),
    ("The environment", ("mpsensor.envs",)),
    (
        "Foundations",
        (
            "mpsensor",
            "mpsensor.errors",
            "mpsensor.status",
            "mpsensor.geometry",
            "mpsensor.footprint",
            "mpsensor.budget",
        ),
    ),
    ("Command line", ("mpsensor.cli",)),
)

#: Abbreviations after which a period does not end a summary's first sentence.
ABBREVIATIONS = ("eq", "eqs", "Eq", "sec", "secs", "App", "Fig", "Figs", "cf", "e.g", "i.e", "vs")
_SENTENCE_END = re.compile(
    "".join(rf"(?<!\b{re.escape(a)})" for a in ABBREVIATIONS) + r"\.(?:\s+|$)"
)


def summary(obj: object) -> str:
    """The first sentence of ``obj``'s docstring, on one line (not cut at "eq.")."""
    doc = inspect.getdoc(obj) or ""
    paragraph = " ".join(doc.strip().split("\n\n")[0].split())
    match = _SENTENCE_END.search(paragraph)
    return paragraph if match is None else paragraph[: match.start() + 1]


def top_level(modules: list[str]) -> list[str]:
    """The modules that the index lists: the package and its direct children."""
    return [m for m in modules if m.count(".") <= 1]


def parent_page(module: str, modules: list[str]) -> str | None:
    """The page that lists ``module`` (its nearest public ancestor), None for the index."""
    if module.count(".") <= 1:
        return None
    ancestors = [m for m in modules if module.startswith(m + ".") and m.count(".") >= 1]
    return max(ancestors, key=len)


def check_topics(modules: list[str]) -> None:
    """Raise if a top-level public module is in no topic of :data:`TOPICS` (or in two)."""
    listed = [m for _, group in TOPICS for m in group]
    missing = sorted(set(top_level(modules)) - set(listed))
    twice = sorted({m for m in listed if listed.count(m) > 1})
    if missing or twice:
        raise ValueError(f"apigen.TOPICS: not in a topic {missing}, in two {twice}")


def _module_table(names: list[str]) -> list[str]:
    rows = [".. list-table::", "   :widths: 30 70", ""]
    for name in names:
        text = summary(importlib.import_module(name)) or " "
        rows += [f"   * - :mod:`{name}`", f"     - {text}"]
    return [*rows, ""]


def _title(text: str, char: str = "=") -> str:
    return f"{text}\n{char * len(text)}\n"


def write_pages(out: Path, package: str = "mpsensor") -> list[str]:
    """Write ``out/index.rst`` and one page per public module; return the modules."""
    modules = public_modules(package)
    per_module, _ = collect(modules)
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.rst"):
        old.unlink()
    for modname in modules:
        rows = per_module[modname]
        here = [e for e in rows if e.canonical == modname]
        elsewhere = [e for e in rows if e.canonical != modname]
        lines = [
            f".. _api-{modname}:",
            "",
            _title(f"``{modname}``"),
            f".. automodule:: {modname}",
            "   :no-members:",
            "",
            f".. currentmodule:: {modname}",
            "",
        ]
        if here:
            lines += [
                _title("Documented here", "-"),
                ".. autosummary::",
                "   :toctree: generated/",
                "   :nosignatures:",
                "",
                *(f"   {e.name}" for e in here),
                "",
            ]
        if elsewhere:
            lines += [
                _title("Also available here", "-"),
                "Re-exported from the module that documents them "
                f"(``from {modname} import NAME`` works):",
                "",
                ".. currentmodule:: None",
                "",
                ".. autosummary::",
                "   :nosignatures:",
                "",
                *(f"   ~{e.target}" for e in elsewhere),
                "",
            ]
        children = [m for m in modules if parent_page(m, modules) == modname]
        if children:
            lines += [
                _title("Modules", "-"),
                *_module_table(children),
                ".. toctree::",
                "   :hidden:",
                "",
                *(f"   {m}" for m in children),
                "",
            ]
        (out / f"{modname}.rst").write_text("\n".join(lines))
    check_topics(modules)
    index = [
        ".. _api:",
        "",
        _title("API reference"),
        "Every public name of mpsensor, by topic: each package below has a page",
        "with its names and the modules it is made of (one page each). The Python",
        "API is **0-based**: sensor ``i`` is ``scenario.sensors[i]`` and events",
        "carry 0-based indices; the tables the command line prints number sensors",
        "and targets from 1.",
        "",
        "Each object is documented once, in the module that owns it; the",
        "packages re-export the names of their modules, and a page lists what",
        "it re-exports with links. The scenario and sweep files:",
        ":doc:`../reference/index`.",
        "",
        ".. toctree::",
        "   :hidden:",
        "   :maxdepth: 1",
        "",
        *(f"   {m}" for _, group in TOPICS for m in group if m in modules),
        "",
    ]
    for topic, group in TOPICS:
        present = [m for m in group if m in modules]
        if present:
            index += [_title(topic, "-"), *_module_table(present)]
    (out / "index.rst").write_text("\n".join(index))
    return modules


def aliases(package: str = "mpsensor") -> dict[str, str]:
    """Every public path of every object -> the path where it is documented.

    ``mpsensor.sim.GameConfig`` -> ``mpsensor.scenario.GameConfig``, and the
    defining module's path too (``mpsensor.control.mpc.simulate_tracking`` ->
    ``mpsensor.control.simulate_tracking``), so that a docstring may name an
    object by any path it is importable from.
    """
    _, entries = collect(public_modules(package))
    table = {}
    for e in entries:
        homes = list(e.exporters)
        home = getattr(e.obj, "__module__", None)
        if isinstance(home, str):
            homes.append(home)
        for m in homes:
            table[f"{m}.{e.name}"] = e.target
    return table


_ALIASES: dict[str, str] = {}


def _alias_of(target: str, context: str | None) -> str | None:
    """The documented path of ``target`` (a full or a short name seen from
    module ``context``), for an object or one of its members."""
    candidates = [target]
    if context:
        parts = context.split(".")
        candidates += [".".join([*parts[:i], target]) for i in range(len(parts), 0, -1)]
    for full in candidates:
        pieces = full.split(".")
        for cut in range(len(pieces), 1, -1):  # an object, then a member of one
            head = ".".join(pieces[:cut])
            if head in _ALIASES:
                return ".".join([_ALIASES[head], *pieces[cut:]])
    # a short name seen from nowhere (a summary line quoted on another page):
    # the one public object of that name, if there is exactly one
    first, _, rest = target.partition(".")
    found = {v for k, v in _ALIASES.items() if k.rsplit(".", 1)[-1] == first}
    if len(found) == 1:
        return ".".join([found.pop(), *([rest] if rest else [])])
    return None


def _xref(app, env, node, contnode, reftype: str, target: str):
    domain = env.get_domain("py")
    return domain.resolve_xref(env, node["refdoc"], app.builder, reftype, target, node, contnode)


def on_missing_reference(app, env, node, contnode):  # pragma: no cover - run by Sphinx
    """Resolve a Python reference that Sphinx did not find.

    1. Through the documented path of a re-exported name (:func:`aliases`).
    2. A member (``Class.field``) that has no entry of its own (a dataclass
       field, described in the class's Attributes section): the class.
    3. A module constant outside ``__all__`` (``GAME_FIGURES``): its module.
    """
    if node.get("refdomain") != "py":
        return None
    target, reftype = node.get("reftarget", ""), node["reftype"]
    context = node.get("py:module")
    documented = _alias_of(target, context)
    if documented is not None and documented != target:
        found = _xref(app, env, node, contnode, reftype, documented)
        if found is not None:
            return found
    owner, _, member = (documented or target).rpartition(".")
    if not owner and node.get("py:class"):  # a member named from inside its class
        owner = node["py:class"]
    if owner and reftype in ("attr", "meth", "data"):
        owner_doc = _alias_of(owner, context) or owner
        found = _xref(app, env, node, contnode, "class", owner_doc)
        if found is not None:
            return found
    if "." not in target and context and reftype in ("data", "const", "attr"):
        module = importlib.import_module(context)
        public = [m for m in (context, *_parents(context)) if not _private(m)]
        if hasattr(module, target) and public:
            return _xref(app, env, node, contnode, "mod", public[0])
    return None


def _parents(module: str) -> list[str]:
    parts = module.split(".")
    return [".".join(parts[:i]) for i in range(len(parts) - 1, 0, -1)]


def _private(module: str) -> bool:
    return any(part.startswith("_") for part in module.split(".")[1:])


def is_data(obj: object) -> bool:
    """A constant (not a module, class or function; an ``lru_cache``-d function is one)."""
    if inspect.ismodule(obj) or inspect.isclass(obj) or inspect.isroutine(obj):
        return False
    return not (callable(obj) and inspect.isfunction(getattr(obj, "__wrapped__", None)))


def _all_modules(package: str = "mpsensor") -> list[ModuleType]:
    """Every importable module of ``package``, private ones too (where constants live)."""
    pkg = importlib.import_module(package)
    found = [pkg]
    for info in pkgutil.walk_packages(pkg.__path__, prefix=package + "."):
        try:
            found.append(importlib.import_module(info.name))
        except ImportError:  # an optional extra that is not installed
            continue
    return found


def constant_docs(package: str = "mpsensor") -> tuple[dict[str, list[str]], list[str]]:
    """The ``#:`` comment of every public constant, by documented path, and the
    public constants that have none.

    A constant's comment is the one at its definition, in whichever module
    (private ones too) binds the same object under the same name; the module
    that documents it (:attr:`Entry.canonical`) may be another.
    """
    from sphinx.pycode import ModuleAnalyzer

    comments: dict[str, list[tuple[object, list[str]]]] = {}
    for module in _all_modules(package):
        try:
            attr_docs = ModuleAnalyzer.for_module(module.__name__).find_attr_docs()
        except Exception:  # noqa: BLE001 - no source (a compiled module)
            continue
        for (scope, name), lines in attr_docs.items():
            if scope == "" and hasattr(module, name):
                comments.setdefault(name, []).append((getattr(module, name), list(lines)))
    _, entries = collect(public_modules(package))
    docs, missing = {}, []
    for e in entries:
        if not is_data(e.obj):
            continue
        found = [lines for obj, lines in comments.get(e.name, ()) if obj is e.obj]
        if found and any(line.strip() for line in found[0]):
            docs[e.target] = found[0]
        else:
            missing.append(e.target)
    return docs, sorted(missing)


def backreference_names(package: str = "mpsensor") -> dict[str, str]:
    """Documented path -> every path an example may reach the object by (for the
    page's minigallery: sphinx-gallery files an example under the shortest)."""
    names: dict[str, set[str]] = {}
    for alias, target in aliases(package).items():
        names.setdefault(target, {target}).add(alias)
    return {target: " ".join(sorted(found)) for target, found in names.items()}


_CONSTANT_DOCS: dict[str, list[str]] = {}


def on_process_docstring(app, what, name, obj, options, lines):  # pragma: no cover
    """A constant's docstring is its ``#:`` comment, not its type's docstring."""
    if what in ("data", "attribute") and name in _CONSTANT_DOCS:
        lines[:] = [*_CONSTANT_DOCS[name], ""]


def on_config_inited(app, config) -> None:  # pragma: no cover - run by Sphinx
    from sphinx.errors import ExtensionError

    write_pages(Path(app.srcdir) / "api")
    _ALIASES.clear()
    _ALIASES.update(aliases())
    docs, missing = constant_docs()
    if missing:
        raise ExtensionError(f"public constants without a '#:' comment: {', '.join(missing)}")
    _CONSTANT_DOCS.clear()
    _CONSTANT_DOCS.update(docs)
    config.autosummary_context = {
        **(config.autosummary_context or {}),
        "backreference_names": backreference_names(),
    }


def setup(app):  # pragma: no cover - run by Sphinx
    # before Sphinx lists the source files (autosummary then writes the stubs)
    app.connect("config-inited", on_config_inited)
    app.connect("missing-reference", on_missing_reference)
    app.connect("autodoc-process-docstring", on_process_docstring)
    # a summary line is not cut at "eq." (autosummary's tables; the index: summary())
    from sphinx.ext import autosummary

    autosummary.WELL_KNOWN_ABBREVIATIONS = tuple(
        {*autosummary.WELL_KNOWN_ABBREVIATIONS, *(f"{a}." for a in ABBREVIATIONS)}
    )
    return {"parallel_read_safe": True, "parallel_write_safe": True}
