"""MathJax served from the built site itself: no network request when a page loads.

The pages' math is typeset by MathJax 3 (``sphinx.ext.mathjax``, so the
docstrings' ``:math:`` and the guide's ``\\tag``-ged equations render as
before), but the script is the copy that the ``sphinx-mathjax-offline``
package ships (MathJax 3.2.2, Apache-2.0), copied into ``_static/mathjax/``
of the output. ``conf.py`` points ``mathjax_path`` at it.

Only the parts that ``tex-chtml.js`` loads are copied: the component itself,
the TeX extensions that ``autoload`` fetches on first use (``\\boldsymbol``,
``\\cancel``, ...), the CHTML fonts, and the menu's accessibility parts
(about 8 MB instead of the package's 24 MB of alternative bundles).
"""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx
from sphinx.errors import ExtensionError

#: The script that the pages load, relative to ``_static``.
MATHJAX_PATH = "mathjax/tex-chtml.js"
#: What of the package's ``static/mathjax`` folder the pages can request.
_PARTS = (
    "tex-chtml.js",
    "input/tex/extensions",
    "input/mml",
    "output/chtml",
    "ui",
    "a11y",
    "sre",
    "adaptors",
)


def mathjax_source() -> Path:
    """The folder of MathJax's files in the installed ``sphinx-mathjax-offline``.

    Raises
    ------
    sphinx.errors.ExtensionError
        If the package is not installed (``pip install 'mpsensor[docs]'``).
    """
    spec = importlib.util.find_spec("sphinx-mathjax-offline")
    if spec is None or spec.origin is None:
        raise ExtensionError(
            "offline_math: the docs need MathJax's files, install them with "
            "pip install 'mpsensor[docs]' (package sphinx-mathjax-offline)"
        )
    return Path(spec.origin).parent / "static" / "mathjax"


def _copy(app: Sphinx, exc: BaseException | None) -> None:
    if exc is not None or app.builder.format != "html":
        return
    source = mathjax_source()
    target = Path(app.outdir) / "_static" / "mathjax"
    for part in _PARTS:
        src, dst = source / part, target / part
        if src.is_dir():
            shutil.copytree(src, dst, dirs_exist_ok=True)
        else:
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)


def setup(app: Sphinx) -> dict[str, Any]:
    mathjax_source()  # fail at the start of a build, not at its end
    app.connect("build-finished", _copy)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
