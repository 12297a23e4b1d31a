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
    ("errors", "_interrupt", "status", "_validation", "_casadi", "_lazy", "stats", "_progress"),
    ("geometry", "footprint", "scenario", "io", "examples", "budget"),
    ("bounds", "coverage", "tracks", "association", "interception"),
    ("decomposition", "placement", "control"),
    ("channel",),
    ("sim",),
    ("plotting", "sweep", "envs", "cli", "_console", "__main__"),
)
ORDER = [name for layer in LAYERS for name in layer]

#: Public callables allowed more than 8 parameters (issue 19: none; records
#: group what used to be loose keywords).
MANY_PARAMETERS: dict[str, str] = {}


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


#: Module sizes (docstrings count): at most this many modules over
#: ``SOFT_LINES`` lines, and none over ``HARD_LINES`` (issue 19).
SOFT_LINES, HARD_LINES, MAX_OVER_SOFT = 600, 800, 3
#: Functions longer than this many code lines (blank lines, comments and the
#: docstring not counted) must be split; the command line's parser builders
#: (one ``add_argument`` per flag) are the one exception.
MAX_FUNCTION_LINES = 80


def _module_lines() -> dict[str, int]:
    out = {}
    for module in MODULES:
        out[module] = len(_source(module).read_text(encoding="utf-8").splitlines())
    return out


def test_modules_stay_small():
    lines = _module_lines()
    over = {m: n for m, n in lines.items() if n > SOFT_LINES}
    too_big = {m: n for m, n in over.items() if n > HARD_LINES}
    assert not too_big, f"modules over {HARD_LINES} lines: {too_big}"
    assert len(over) <= MAX_OVER_SOFT, (
        f"{len(over)} modules over {SOFT_LINES} lines (at most {MAX_OVER_SOFT}): {over}"
    )


def function_code_lines(source: str) -> dict[str, int]:
    """``{"qualified.name:line": code lines}`` of every function in ``source``.

    A code line is a line of the function that is not blank, not only a
    comment, and not part of its docstring.
    """
    lines = source.splitlines()
    out: dict[str, int] = {}

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                name = f"{prefix}{child.name}"
                doc: set[int] = set()
                first = child.body[0] if child.body else None
                if (
                    isinstance(first, ast.Expr)
                    and isinstance(first.value, ast.Constant)
                    and isinstance(first.value.value, str)
                ):
                    doc = set(range(first.lineno, first.end_lineno + 1))
                n = 0
                for i in range(child.lineno, child.end_lineno + 1):
                    text = lines[i - 1].strip()
                    if i not in doc and text and not text.startswith("#"):
                        n += 1
                out[f"{name}:{child.lineno}"] = n
                visit(child, f"{name}.")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")
            else:
                visit(child, prefix)

    visit(ast.parse(source), "")
    return out


def test_function_code_lines_counts_code_only():
    src = (
        'def f(x):\n    """Doc.\n\n    More.\n    """\n    # a comment\n\n    y = x\n    return y\n'
    )
    assert function_code_lines(src) == {"f:1": 3}


def _is_parser_builder(module: str, name: str) -> bool:
    return module.startswith("mpsensor.cli") and "parser" in name.split(":")[0].split(".")[-1]


@pytest.mark.parametrize("module", MODULES)
def test_functions_stay_short(module):
    counts = function_code_lines(_source(module).read_text(encoding="utf-8"))
    long = {
        name: n
        for name, n in counts.items()
        if n > MAX_FUNCTION_LINES and not _is_parser_builder(module, name)
    }
    assert not long, f"{module}: functions over {MAX_FUNCTION_LINES} code lines: {long}"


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


@pytest.mark.parametrize(
    "package", ["mpsensor", "mpsensor.sweep", "mpsensor.sim", "mpsensor.coverage"]
)
def test_dir_shows_the_exports_and_submodules_not_the_packages_own_imports(package):
    """``dir(mpsensor)`` (tab completion) lists the exports, not ``annotations`` or
    ``lazy_namespace`` (new-user review)."""
    import importlib
    import types

    module = importlib.import_module(package)
    shown = dir(module)
    assert set(module.__all__) <= set(shown)
    assert "annotations" not in shown and "lazy_namespace" not in shown
    public = [n for n in shown if not n.startswith("_")]
    assert all(
        n in module.__all__ or isinstance(getattr(module, n), types.ModuleType) for n in public
    )
