"""A sphinx-gallery scraper for matplotlib figures made without pyplot.

:mod:`mpsensor.plotting` builds :class:`matplotlib.figure.Figure` objects
directly (no global pyplot state, safe in worker processes), which the
standard scraper cannot see. This one shows every such figure that an
example keeps in a variable, once, in the block that made it. It runs before
the standard matplotlib scraper and leaves pyplot's figures to it.
"""

from __future__ import annotations

import weakref
from typing import Any

_SEEN: weakref.WeakSet = weakref.WeakSet()


def figure_objects(block: Any, block_vars: dict[str, Any], gallery_conf: dict[str, Any]) -> str:
    """Save the new pyplot-less figures of the example's globals; their rST."""
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    for num in plt.get_fignums():  # pyplot's figures: the standard scraper's
        _SEEN.add(plt.figure(num))
    paths = []
    for value in list(block_vars["example_globals"].values()):
        if isinstance(value, Figure) and value not in _SEEN:
            _SEEN.add(value)
            path = next(block_vars["image_path_iterator"])
            value.savefig(path, dpi=100)
            paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])
