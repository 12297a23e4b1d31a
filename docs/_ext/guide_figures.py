"""``.. example-figure:: placement``: a gallery example's figure inline in a guide page.

The gallery (sphinx-gallery) runs every script of ``examples/`` when the
build starts, before any page is read, and saves its figures as
``auto_examples/images/sphx_glr_<script>_<n>.png``. This directive shows the
``n``-th of them (option ``:number:``, default 1) as a figure whose caption
links to the example's page, so the guide shows the picture and the gallery
keeps the code. A build without the gallery (``-D plot_gallery=0``) has no
such image: the directive then writes a one-line pointer to the example
instead, and no warning.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective


class ExampleFigure(SphinxDirective):
    """The figure of one example of the gallery, with a caption linking to it."""

    required_arguments = 1  # the script's stem: examples/<stem>.py
    optional_arguments = 0
    has_content = True  # an optional caption, before the link
    option_spec = {"number": directives.positive_int, "alt": directives.unchanged}

    def run(self) -> list[nodes.Node]:
        stem = self.arguments[0]
        if not (Path(self.env.srcdir).parent / "examples" / f"{stem}.py").is_file():
            raise self.error(f"example-figure: no example examples/{stem}.py")
        gallery = Path(self.config.sphinx_gallery_conf["gallery_dirs"])
        image = gallery / "images" / f"sphx_glr_{stem}_{self.options.get('number', 1):03d}.png"
        rel = Path(os.path.relpath(gallery, self.env.srcdir)).as_posix()
        page = f":doc:`/{rel}/{stem}`"
        caption = " ".join(self.content).strip()
        if image.is_file():
            self.env.note_dependency(str(image))
            alt = self.options.get("alt", f"the figure of the example {stem}")
            lines = [
                f".. figure:: /{rel}/images/{image.name}",
                f"   :alt: {alt}",
                "   :width: 100%",
                "",
                f"   {caption + ' ' if caption else ''}From the example {page}.",
            ]
        else:  # a build without the gallery's figures
            lines = [f"*Figure:* see the example {page} (a build with the gallery shows it here)."]
        container = nodes.container(classes=["example-figure"])
        self.state.nested_parse(StringList(lines, source=self.get_source_info()[0]), 0, container)
        return [container]


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_directive("example-figure", ExampleFigure)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
