"""Write the API reference pages of mpsensor from each public module's ``__all__``.

Run by ``docs/conf.py`` at every build, so that the reference can never miss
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
    "mpsensor.intercept",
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
    obj = getattr(module, name)
    # mpsensor.intercept is both a module and a verb: the package attribute may
    # be the (callable) module once it is imported; the verb is its namesake
    if inspect.ismodule(obj) and hasattr(obj, name):
        obj = getattr(obj, name)
    return obj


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
        (out / f"{modname}.rst").write_text("\n".join(lines))
    index = [
        ".. _api:",
        "",
        _title("API reference"),
        "Every public name of mpsensor, one page per public module (in the",
        "layer order of :doc:`../DESIGN`). The Python API is **0-based**: sensor",
        "``i`` is ``scenario.sensors[i]`` and events carry 0-based indices; the",
        "tables the command line prints number sensors and targets from 1.",
        "",
        "Each object is documented once, in the module that owns it; the",
        "packages re-export the names of their modules, and a page lists what",
        "it re-exports with links.",
        "",
        ".. toctree::",
        "   :maxdepth: 1",
        "",
        *(f"   {m}" for m in modules),
        "",
    ]
    (out / "index.rst").write_text("\n".join(index))
    return modules


def on_builder_inited(app) -> None:  # pragma: no cover - run by Sphinx
    write_pages(Path(app.srcdir) / "api")


def setup(app):  # pragma: no cover - run by Sphinx
    # before autosummary writes the stubs of the pages (priority 500)
    app.connect("builder-inited", on_builder_inited, priority=100)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
