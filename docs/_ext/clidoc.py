"""``.. mpsensor-help:: COMMAND``: the ``--help`` text of a subcommand, from the parser.

The command-line reference is rendered from :func:`mpsensor.cli.build_parser`
itself, so the documented flags are exactly the flags that exist.
"""

from __future__ import annotations

import os

from docutils import nodes
from docutils.parsers.rst import Directive


def help_text(command: str | None) -> str:
    """``mpsensor [COMMAND] --help`` as text, 88 columns wide."""
    from mpsensor.cli import build_parser

    saved = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "88"
    try:
        parser = build_parser()
        if command:
            parser = parser._subparsers._group_actions[0].choices[command]
        return parser.format_help()
    finally:
        if saved is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = saved


class MpsensorHelp(Directive):
    optional_arguments = 1

    def run(self) -> list[nodes.Node]:
        command = self.arguments[0] if self.arguments else None
        text = help_text(command)
        block = nodes.literal_block(text, text)
        block["language"] = "text"
        return [block]


def setup(app):  # pragma: no cover - run by Sphinx
    app.add_directive("mpsensor-help", MpsensorHelp)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
