"""Sphinx configuration of the mpsensor documentation.

Build (warnings are errors)::

    python -m pip install '.[docs]'
    python -m sphinx -W -b html docs docs/_build/html

Without running the gallery's examples (fast; the figures are then missing)::

    python -m sphinx -W -b html -D plot_gallery=0 docs docs/_build/html
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import matplotlib
import matplotlib.animation as _animation

import mpsensor

matplotlib.use("Agg")

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

project = "mpsensor"
author = "The mpsensor developers"
copyright = "2026, The mpsensor developers"
version = release = mpsensor.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
    "apigen",
    "clidoc",
    "offline_math",
    "guide_figures",
    "schemadoc",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "**/README.md", "auto_examples/*.ipynb", "auto_examples/*.py"]
templates_path = ["_templates"]

# the API reference: one page per public module (_ext/apigen.py), a page per name
autosummary_generate = True
autosummary_imported_members = True
autosummary_ignore_module_all = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = False  # attributes are link targets

# every cross-reference must resolve (the aliases of re-exported names are
# resolved by _ext/apigen.py), except to other projects (no intersphinx: the
# build needs no network) and to private names
nitpicky = True
_OTHER_PROJECTS = (
    "numpy", "scipy", "shapely", "networkx", "casadi", "cvxpy", "matplotlib", "tqdm", "dask",
    "distributed", "enum", "logging", "os", "dataclasses", "tomllib", "pathlib", "typing",
    "collections", "concurrent", "pettingzoo", "gymnasium", "abc",
)  # fmt: skip
nitpick_ignore_regex = [
    (r"py:.*", rf"({'|'.join(_OTHER_PROJECTS)})(\..*)?"),
    (r"py:.*", r"(str|int|float|bool|dict|list|tuple|object|None|ValueError|Exception)"),
    (r"py:.*", r"(.*\.)?_\w+(\..*)?"),  # private names
]

# the docstrings' math and the guide's equations: MathJax from the site itself
# (_ext/offline_math.py copies it into _static/mathjax/), no CDN
mathjax_path = "mathjax/tex-chtml.js"
mathjax3_config = {"tex": {"macros": {"S": r"\mathcal{S}"}}}

myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3

# the gallery's animations (matplotlib's jshtml) link Font Awesome 4 from a CDN for
# their buttons; the theme's own Font Awesome (local, same class names) draws them
_animation.JS_INCLUDE = re.sub(r"<link[^>]*font-awesome[^>]*>\s*", "", _animation.JS_INCLUDE)

# the gallery: every script of examples/ runs and its figures are shown
sphinx_gallery_conf = {
    "examples_dirs": str(DOCS.parent / "examples"),
    "gallery_dirs": str(DOCS / "auto_examples"),
    "filename_pattern": r"\.py$",
    "ignore_pattern": r"__init__\.py",
    "download_all_examples": False,
    "matplotlib_animations": (True, "jshtml"),
    "within_subsection_order": "FileNameSortKey",
    "remove_config_comments": True,
    "show_memory": False,
    # the timing pages load jQuery and DataTables from CDNs: not written (offline site)
    "write_computation_times": False,
    "min_reported_time": 1,
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "reset_modules": ("matplotlib",),
    # "Examples using this" on every class and function page (_templates/autosummary/)
    # (under docs/api/, which git ignores and apigen writes at every build)
    "backreferences_dir": "api/backreferences",
    "doc_module": ("mpsensor",),
    "image_scrapers": ("gallery_scraper.figure_objects", "matplotlib"),
    "capture_repr": ("_repr_html_", "__repr__"),
}

html_theme = "pydata_sphinx_theme"
html_title = f"mpsensor {release}"
html_static_path = ["_static"]
html_css_files = ["mpsensor.css"]
html_show_sourcelink = False
html_theme_options = {
    "navbar_align": "left",
    "show_toc_level": 2,
    "navigation_with_keys": False,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_sidebars = {page: [] for page in ("index", "getting_started", "cli", "DESIGN", "changelog")}
html_context = {"default_mode": "light"}

# a build is reproducible: no clock in the pages, no network
os.environ.setdefault("MPLBACKEND", "Agg")
