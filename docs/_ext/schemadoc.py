"""The scenario and sweep file reference, written from the loaders' own key tables.

At every build (when the configuration is read) this writes
``reference/scenario.rst``, ``reference/sweep.rst`` and ``reference/problems.md``:

* the keys of every table come from the tuples the loaders check a file
  against (``mpsensor.io.loader._TOP_KEYS``, ``_SENSOR_KEYS``, ...,
  ``mpsensor.scenario.GAME_KEYS``, the motion models' parameter records,
  ``mpsensor.sweep.spec.GRID_KEYS`` / ``SCALAR_KEYS``), so a key the loader
  accepts cannot be missing from the page, nor a key it rejects be on it;
* each key's description is the ``Parameters`` (or ``Attributes``) entry of
  the record it fills (``numpydoc.docscrape``), its default the record field's
  default, its rule the field's :class:`~mpsensor.scenario.rules.Rule` where it
  has one; a key with no description fails the build;
* ``problems.md`` is the "Problems" part of ``problems/README.md`` (the
  provenance of every example file), which stays the reference on GitHub.

Every ``problems/README.md`` in a page (a docstring's literal) becomes a link to
the reference (:func:`on_doctree_resolved`).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from docutils import nodes
from numpydoc.docscrape import NumpyDocString
from sphinx.errors import ExtensionError

#: Keys that no record describes: their description.
EXTRA = {
    "schema_version": "The version of the file's schema; this mpsensor reads version {version}.",
    "square": "A square platform of this side (m), centred on the sensor "
    "(:meth:`~mpsensor.scenario.Platform.square`).",
}
#: The sweep spec's keys that are read and ignored.
IGNORED = "Read and ignored (a note for the reader of the file)."


@dataclass(frozen=True)
class Key:
    """One key of one table of a file."""

    name: str
    description: str
    default: str = ""
    rule: str = ""


@dataclass(frozen=True)
class Table:
    """One table of a file: its TOML header, the record it fills and its keys."""

    slug: str
    header: str
    intro: str
    module: str
    record: str
    keys: tuple[Key, ...]


def _descriptions(cls: type) -> dict[str, str]:
    """``Parameters`` and ``Attributes`` of a record's docstring, by name."""
    doc = NumpyDocString(inspect.getdoc(cls) or "")
    out: dict[str, str] = {}
    for section in ("Parameters", "Attributes"):
        for param in doc[section]:
            text = " ".join(line.strip() for line in param.desc).strip()
            for name in param.name.split(","):
                out.setdefault(name.strip(), text)
    return out


def toml_value(value: Any) -> str:
    """A default as a file would spell it (``"cross"``, ``true``, ``[0.1, 0.2]``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):  # a StrEnum member too: its file spelling
        return f'"{value}"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + " }"
    return repr(value)


def _default(field: dataclasses.Field) -> str:
    if field.default is not dataclasses.MISSING:
        value = field.default
    elif field.default_factory is not dataclasses.MISSING:
        value = field.default_factory()
    else:
        return ""
    if value is None:
        return "none"
    if dataclasses.is_dataclass(value):
        return "every key of the table at its default"
    return f"``{toml_value(value)}``"


def describe_rule(rule: Any) -> str:
    """A :class:`~mpsensor.scenario.rules.Rule` in words (``number > 0``)."""
    if rule is None:
        return ""
    kind = type(rule).__name__.lower()
    words = []
    for f in dataclasses.fields(rule):
        value = getattr(rule, f.name)
        if f.name in ("in_table", "optional") or value is None:
            continue
        if isinstance(value, type) and hasattr(value, "__members__"):
            words.append("one of " + ", ".join(f'``"{m.value}"``' for m in value))
            continue
        sign = {"gt": ">", "ge": ">=", "le": "<=", "lt": "<"}.get(f.name)
        words.append(f"{sign} {value}" if sign else f"{f.name} {value}")
    text = " ".join([kind, *words]) if kind not in ("oneof",) else ", ".join(words)
    return text + ("; or none" if rule.optional else "")


def table(slug, header, intro, cls, keys, required=(), extra=None) -> Table:
    """The :class:`Table` of ``keys`` that fill the record ``cls``."""
    described = _descriptions(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else {}
    rows = []
    for name in keys:
        text = (extra or {}).get(name) or described.get(name) or EXTRA.get(name, "")
        if not text:
            raise ExtensionError(f"schemadoc: key {header} {name} has no description")
        field = fields.get(name)
        default = "required" if name in required else (_default(field) if field else "")
        rule = describe_rule(field.metadata.get("rule")) if field is not None else ""
        rows.append(Key(name, text, default, rule))
    record = f"{cls.__module__}.{cls.__qualname__}"
    return Table(slug, header, intro, cls.__module__, record, tuple(rows))


def scenario_tables() -> list[Table]:
    """The tables of a scenario file, in the order of the file."""
    from mpsensor.io import loader as L
    from mpsensor.scenario import (
        GAME_KEYS,
        CoverageSettings,
        GameConfig,
        Obstacle,
        Platform,
        Scenario,
        Sensor,
        Target,
        Workspace,
    )

    version = {"schema_version": EXTRA["schema_version"].format(version=L.SCHEMA_VERSION)}
    motions = tuple(L._params_tables())  # the models with parameters
    out = [
        table(
            "top",
            "(top level)",
            "The keys outside any table.",
            Scenario,
            L._TOP_KEYS,
            L._TOP_REQUIRED,
            version,
        ),
        table(
            "coverage",
            "[coverage]",
            "How coverage is computed (optional).",
            CoverageSettings,
            L._COVERAGE_KEYS,
        ),
        table(
            "workspace",
            "[workspace]",
            "The square S and its obstacles.",
            Workspace,
            L._WORKSPACE_KEYS,
            ("side",),
        ),
        table(
            "obstacles",
            "[[workspace.obstacles]]",
            "One table per obstacle.",
            Obstacle,
            L._OBSTACLE_KEYS,
            ("vertices",),
        ),
        table(
            "sensors",
            "[[sensors]]",
            "One table per sensor (sensor 1 first).",
            Sensor,
            L._SENSOR_KEYS,
            L._SENSOR_REQUIRED,
        ),
        table(
            "platform",
            "sensors.platform = { ... }",
            "A sensor's platform: exactly one of the keys.",
            Platform,
            L._PLATFORM_KEYS,
        ),
        table(
            "targets",
            "[[targets]]",
            "One table per target (target 1 first); one of ``entry_point``, ``start``.",
            Target,
            (*L._TARGET_KEYS, *motions),
            L._TARGET_REQUIRED,
            {
                name: f'The parameters of ``motion = "{name}"``, an inline table: '
                f":ref:`schema-scenario-motion-{name}`."
                for name in motions
            },
        ),
    ]
    for name, params in L._params_tables().items():
        keys = tuple(f.name for f in dataclasses.fields(params))
        intro = f'The parameters of ``motion = "{name}"`` (an inline table of its target).'
        out.append(table(f"motion-{name}", f"targets.{name} = {{ ... }}", intro, params, keys))
    out.append(table("game", "[game]", "How the game is played (optional).", GameConfig, GAME_KEYS))
    return out


def sweep_tables() -> list[Table]:
    """The keys of a sweep spec file (one table, the top level)."""
    from mpsensor.sweep import spec as S

    grid = table("grid", "(top level): grid axes",
                 "Lists (one value: a list of one); every combination is a game.",
                 S.SweepSpec, S.GRID_KEYS)  # fmt: skip
    ignored = {k: IGNORED for k in S._IGNORED_KEYS}
    ignored["name"] = "The spec's name (a string; not allowed in ``blocks``)."
    scalar = table("scalar", "(top level): one value", "One value for every game.",
                   S.SweepSpec, (*S.SCALAR_KEYS, *S._IGNORED_KEYS), extra=ignored)  # fmt: skip
    return [grid, scalar]


def _cell(text: str) -> str:
    return text.replace("\n", " ")


def render(title: str, intro: list[str], tables: list[Table], group: str) -> str:
    """One reference page (reStructuredText)."""
    lines = [f".. _schema-{group}:", "", title, "=" * len(title), "", *intro, ""]
    for t in tables:
        head = f"``{t.header}``"
        lines += [f".. _schema-{group}-{t.slug}:", "", head, "-" * len(head), "", t.intro, ""]
        lines += [f".. currentmodule:: {t.module}", ""]
        for key in t.keys:
            facts = [f"default {key.default}" if key.default not in ("", "required") else "",
                     "**required**" if key.default == "required" else "", key.rule]  # fmt: skip
            facts = [f for f in facts if f]
            lines += [
                ".. raw:: html",
                "",
                f'   <span class="schema-key" data-table="{group}-{t.slug}"'
                f' data-key="{key.name}"></span>',
                "",
                f"``{key.name}``" + (f" ({'; '.join(facts)})" if facts else ""),
                f"   {_cell(key.description)}",
                "",
            ]
    return "\n".join(lines)


_SCENARIO_INTRO = [
    "Every key a scenario file (``problems/*.toml``, ``mpsensor run FILE``) may",
    "hold, generated from the loader (:func:`mpsensor.io.load_scenario`): a key",
    "not here is refused with ``unknown key (allowed: ...)``. Numbers are SI",
    "(m, s, rad); sensors and targets are numbered from 1 in messages. The",
    "annotated example and the limits: ``problems/README.md`` in the repository;",
    "the example files: :doc:`problems`.",
]
_SWEEP_INTRO = [
    "Every key a sweep spec (``problems/sweeps/*.toml``, ``mpsensor sweep SPEC``)",
    "may hold, generated from :func:`mpsensor.sweep.load_sweep_spec`.",
    "``seeds`` may also be ``{ count = N, start = S }``; ``blocks`` is an array of",
    "tables of grid keys, each a grid of its own. Records number sensors and",
    "targets from 0.",
]


def problems_page(readme: Path) -> str:
    """The "Problems" part of problems/README.md, with its file links as text."""
    text = readme.read_text(encoding="utf-8")
    start, end = text.index("\n## Problems"), text.index("\n## What the game writes")
    part = re.sub(r"\[([^\]]+)\]\([^)]+\)", r"\1", text[start:end])
    head = "# The example problems\n\nFrom `problems/README.md` (the provenance of every file).\n"
    part = part.replace("\n## Problems\n", "\n", 1).replace("\n### ", "\n## ")
    return head + part


def write_pages(out: Path, readme: Path | None) -> None:
    """Write the generated reference pages into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    scenario = render("Scenario files", _SCENARIO_INTRO, scenario_tables(), "scenario")
    (out / "scenario.rst").write_text(scenario)
    sweep = render("Sweep spec files", _SWEEP_INTRO, sweep_tables(), "sweep")
    (out / "sweep.rst").write_text(sweep)
    body = problems_page(readme) if readme is not None and readme.is_file() else (
        "# The example problems\n\nSee `problems/README.md` in the repository.\n"
    )  # fmt: skip
    (out / "problems.md").write_text(body)


#: The records whose docstrings a reference page quotes (their members' short names).
_RECORDS: list[str] = []


def on_config_inited(app, config) -> None:  # pragma: no cover - run by Sphinx
    src = Path(app.srcdir)
    write_pages(src / "reference", src.parent / "problems" / "README.md")
    _RECORDS[:] = sorted({t.record for t in (*scenario_tables(), *sweep_tables())})


def on_missing_reference(app, env, node, contnode):  # pragma: no cover - run by Sphinx
    """A record's member named by its short name in a quoted description."""
    if node.get("refdomain") != "py" or not node.get("refdoc", "").startswith("reference/"):
        return None
    import apigen

    domain = env.get_domain("py")
    target = node.get("reftarget", "")
    for record in _RECORDS:
        documented = apigen._alias_of(f"{record}.{target}", None)
        if documented is None:
            continue
        found = domain.resolve_xref(
            env, node["refdoc"], app.builder, node["reftype"], documented, node, contnode
        )
        owner = documented.rpartition(".")[0]
        if found is None and node["reftype"] in ("attr", "meth") and "." not in target:
            # a dataclass field (no entry of its own: the record's Parameters): the record
            module, _, name = record.rpartition(".")
            cls = getattr(importlib.import_module(module), name)
            is_record = dataclasses.is_dataclass(cls)
            fields = {f.name for f in dataclasses.fields(cls)} if is_record else ()
            if target in fields or hasattr(cls, target):
                found = domain.resolve_xref(
                    env, node["refdoc"], app.builder, "class", owner, node, contnode
                )
        if found is not None:
            return found
    return None


def on_doctree_resolved(app, doctree, docname) -> None:  # pragma: no cover - run by Sphinx
    """``problems/README.md`` (a literal) -> a link to the file reference."""
    if docname.startswith("reference/"):
        return
    uri = app.builder.get_relative_uri(docname, "reference/index")
    for literal in list(doctree.findall(nodes.literal)):
        if literal.astext() == "problems/README.md" and not isinstance(
            literal.parent, nodes.reference
        ):
            link = nodes.reference("", "", internal=True, refuri=uri)
            literal.replace_self(link)
            link.append(literal)


def setup(app):  # pragma: no cover - run by Sphinx
    app.connect("config-inited", on_config_inited)
    app.connect("doctree-resolved", on_doctree_resolved)
    app.connect("missing-reference", on_missing_reference, priority=600)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
