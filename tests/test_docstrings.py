"""Every name a docstring lists under Parameters / Attributes is a real one.

numpydoc reads every unindented line of a Parameters section as a new
parameter, so a paragraph of prose left inside the section is rendered as
four made-up parameters (``Sensor`` had one).  The check runs numpydoc's own
parser (``numpydoc.docscrape``, what the site's build uses) over every public
class, function and method of every module of the package: each entry name
of "Parameters", "Other Parameters" and (classes) "Attributes" must be an
argument of the signature, a dataclass field or an attribute of the class.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re
import warnings

import pytest

import mpsensor

docscrape = pytest.importorskip("numpydoc.docscrape")

SECTIONS = ("Parameters", "Other Parameters")


def _names(entry_name: str) -> list[str]:
    """The names of one entry: ``"x, y"`` is two, ``"*args"`` is ``args``."""
    return [n.strip().lstrip("*") for n in entry_name.split(",") if n.strip()]


def _signature_names(obj: object) -> set[str]:
    try:
        return set(inspect.signature(obj).parameters)
    except (TypeError, ValueError):
        return set()


def _class_names(cls: type, source: bool) -> set[str]:
    """Arguments, fields, class attributes (and ``self.x = ...`` in the source
    of ``cls`` and its bases when ``source``: slow, so only when needed)."""
    names = _signature_names(cls) | set(dir(cls))
    if dataclasses.is_dataclass(cls):
        names |= {f.name for f in dataclasses.fields(cls)}
    for klass in cls.__mro__:
        names |= set(getattr(klass, "__annotations__", {}))
        if source and klass.__module__.startswith("mpsensor"):
            text = inspect.getsource(klass)
            names |= set(re.findall(r"self\.(\w+)\s*(?::[^=\n]*)?=", text))
    return names


def _parse(obj: object, kind: type) -> object:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpydoc warns on unknown sections
        if kind is docscrape.ClassDoc:
            return kind(obj, config={"show_class_members": False})
        return kind(obj)


def unknown_entries(obj: object) -> list[str]:
    """Entry names of ``obj``'s docstring that name nothing of ``obj``."""
    if inspect.isclass(obj):
        doc, allowed = _parse(obj, docscrape.ClassDoc), _class_names(obj, source=False)
        sections = (*SECTIONS, "Attributes")
    else:
        doc, allowed = _parse(obj, docscrape.FunctionDoc), _signature_names(obj)
        sections = SECTIONS
    entries = [(section, entry.name) for section in sections for entry in doc[section]]
    if inspect.isclass(obj) and any(n not in allowed for _, e in entries for n in _names(e)):
        allowed = _class_names(obj, source=True)
    return [
        f"{section}: {name!r}"
        for section, name in entries
        if any(n not in allowed for n in _names(name))
    ]


def _public_objects() -> list[tuple[str, object]]:
    found: dict[int, tuple[str, object]] = {}
    for info in pkgutil.walk_packages(mpsensor.__path__, "mpsensor."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj):
                found[id(obj)] = (f"{module.__name__}.{name}", obj)
            elif inspect.isclass(obj):
                found[id(obj)] = (f"{module.__name__}.{name}", obj)
                for mname, member in vars(obj).items():
                    func = getattr(member, "__func__", member)
                    if not mname.startswith("_") and inspect.isfunction(func):
                        found[id(func)] = (f"{module.__name__}.{name}.{mname}", func)
    return sorted(found.values(), key=lambda item: item[0])


def test_every_documented_parameter_and_attribute_exists() -> None:
    objects = _public_objects()
    assert len(objects) > 800  # the walk found the package (939 on 2026-12-24)
    faults = {name: bad for name, obj in objects if (bad := unknown_entries(obj))}
    assert faults == {}


def test_sensor_parameters_are_exactly_its_fields() -> None:
    doc = _parse(mpsensor.Sensor, docscrape.ClassDoc)
    fields = [f.name for f in dataclasses.fields(mpsensor.Sensor)]
    assert [entry.name for entry in doc["Parameters"]] == fields


def test_prose_inside_parameters_is_caught() -> None:
    """The check finds the fault it is for (a paragraph in the section)."""

    @dataclasses.dataclass(frozen=True)
    class Toy:
        """A toy.

        Parameters
        ----------
        size : float
            Size, metres.

        Every number is finite.
        """

        size: float

    assert unknown_entries(Toy) == ["Parameters: 'Every number is finite.'"]
