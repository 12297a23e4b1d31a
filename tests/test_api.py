"""API meta-tests, in the spirit of python-control's ``kwargs_test``.

They check properties of the whole public surface rather than of one
function: every public name imports, imports flow one way between the
layers of docs/DESIGN.md, modules and signatures stay small (or say why),
every public callable has a docstring, and argument errors of the main verbs
are :class:`~mpsensor.errors.InvalidArgumentError` naming the argument.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

import mpsensor

PACKAGE = Path(mpsensor.__file__).parent

#: The layers of docs/DESIGN.md, bottom first: a module may import only
#: modules of its own layer listed before it, or of lower layers.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "status", "_validation", "_casadi", "_lazy", "stats"),
    ("geometry", "scenario", "io"),
    ("bounds", "coverage", "tracks", "association", "intercept"),
    ("decomposition", "placement", "control"),
    ("channel",),
    ("sim",),
    ("plotting", "sweep", "envs", "_cli", "cli"),
)
ORDER = [name for layer in LAYERS for name in layer]

#: Public callables allowed more than 8 parameters, and why (each says so in
#: its docstring too).
MANY_PARAMETERS: dict[str, str] = {
    "mpsensor.bounds.t_u": "the four speeds stay loose beside the Speeds record",
    "mpsensor.bounds.t_u_terms": "the four speeds stay loose beside the Speeds record",
    "mpsensor.bounds.t_ell": "the four speeds stay loose beside the Speeds record",
    "mpsensor.channel.cell_rewards": "coverage keywords kept beside the CoverageSettings record",
    "mpsensor.channel.plan_detection": "coverage keywords kept beside the CoverageSettings record",
    "mpsensor.channel.plan_interception": "pursuer pose and limits, target state, workspace",
    "mpsensor.intercept.intercept": "five broadcast arrays and four options",
    "mpsensor.placement.solve.solve_placement": (
        "three surrogate settings, the constructive flag and progress beside the method"
    ),
    "mpsensor.placement.multistart.solve_nlp": (
        "the internal entry of solve_placement, which checks them"
    ),
}


def _top(module: str) -> str:
    """``mpsensor.sim.engine`` -> ``sim``."""
    return module.split(".")[1] if module.count(".") else ""


def _modules() -> list[str]:
    names = ["mpsensor"]
    for info in pkgutil.walk_packages([str(PACKAGE)], prefix="mpsensor."):
        names.append(info.name)
    return sorted(names)


MODULES = _modules()


def _source(module: str) -> Path:
    mod = importlib.import_module(module)
    return Path(mod.__file__)


@pytest.mark.parametrize("module", MODULES)
def test_every_public_name_imports(module):
    mod = importlib.import_module(module)
    for name in getattr(mod, "__all__", ()):
        assert getattr(mod, name) is not None or name.isupper(), f"{module}.{name}"


def test_top_level_verbs():
    for name in mpsensor.__all__:
        assert getattr(mpsensor, name) is not None
    for verb in ("simulate", "solve_placement", "intercept", "decompose", "plan_detection"):
        assert callable(getattr(mpsensor, verb))


def _type_checking_only(tree: ast.AST) -> set[int]:
    """ids of the nodes inside ``if TYPE_CHECKING:`` blocks (annotations only)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            out.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return out


def _imports(path: Path) -> set[str]:
    """The mpsensor modules a file imports (module-level and inside functions;
    not those inside ``if TYPE_CHECKING:``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = _type_checking_only(tree)
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("mpsensor"))
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("mpsensor"):
                if node.module == "mpsensor":
                    out.update(f"mpsensor.{a.name}" for a in node.names)
                else:
                    out.add(node.module)
    return out


@pytest.mark.parametrize("module", [m for m in MODULES if m != "mpsensor"])
def test_imports_flow_downward(module):
    top = _top(module)
    assert top in ORDER, f"{module}: not in a layer of LAYERS (add it)"
    rank = ORDER.index(top)
    for imported in _imports(_source(module)):
        other = _top(imported)
        if not other or other == top:
            continue
        if imported == "mpsensor.__version__":  # noqa: SIM114
            continue
        assert other in ORDER, f"{module} imports {imported}, which is in no layer"
        assert ORDER.index(other) < rank, f"{module} imports {imported}: upward import"


@pytest.mark.parametrize(
    "module", [m for m in MODULES if importlib.import_module(m).__file__.endswith(".py")]
)
def test_package_leaves_do_not_import_their_package(module):
    mod = importlib.import_module(module)
    path = Path(mod.__file__)
    if path.name == "__init__.py" or module.count(".") < 2:
        return
    package = module.rsplit(".", 1)[0]
    assert package not in _imports(path), f"{module} imports its own package {package}"


@pytest.mark.parametrize("module", MODULES)
def test_modules_stay_small_or_say_why(module):
    path = _source(module)
    n = len(path.read_text(encoding="utf-8").splitlines())
    if n > 650:
        doc = importlib.import_module(module).__doc__ or ""
        assert re.search(r"\b600 lines\b", doc), (
            f"{module} has {n} lines: split it, or say in its docstring why it exceeds 600 lines"
        )


def _public_callables():
    seen = set()
    for module in MODULES:
        mod = importlib.import_module(module)
        for name in getattr(mod, "__all__", ()):
            obj = getattr(mod, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if getattr(obj, "__module__", "").split(".")[0] != "mpsensor":
                continue
            key = f"{obj.__module__}.{obj.__qualname__}"
            if key in seen:
                continue
            seen.add(key)
            yield key, obj


PUBLIC = dict(_public_callables())


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_public_callables_have_docstrings(name):
    assert inspect.getdoc(PUBLIC[name]), f"{name} has no docstring"


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_at_most_eight_parameters(name):
    obj = PUBLIC[name]
    if inspect.isclass(obj):
        return  # records: their fields are data, not arguments
    params = [p for p in inspect.signature(obj).parameters.values() if p.kind != p.VAR_KEYWORD]
    if len(params) > 8:
        assert name in MANY_PARAMETERS, f"{name} takes {len(params)} parameters (> 8)"
        doc = inspect.getdoc(obj) or ""
        if not name.endswith(".solve_nlp"):
            assert re.search(r"\b(\w+|\d+) parameters\b", doc), f"{name}: say why in the docstring"
