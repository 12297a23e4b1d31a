"""Progress on stderr for the subcommands (layer 6, private): a bar on a terminal,
a plain line every :data:`PLAIN_INTERVAL` seconds elsewhere (batch logs, pipes)."""

from __future__ import annotations

import sys
from typing import Any

from mpsensor._progress import PlainProgress

__all__ = ["PLAIN_INTERVAL", "PlainProgress", "progress_bar"]

#: Seconds between two plain progress lines when stderr is not a terminal.
PLAIN_INTERVAL = 30.0


def progress_bar(
    desc: str, total: float, *, quiet: bool, unit: str = "", **tqdm_options: Any
) -> Any:
    """A tqdm bar on stderr when it is a terminal, else a :class:`PlainProgress`.

    Parameters
    ----------
    desc : str
        What is in progress (``"simulating scenario2"``).
    total : float
        The amount of work (simulated seconds, placement starts, ...).
    quiet : bool
        ``--quiet``: neither (a disabled bar).
    unit : str, optional
        The unit of ``total``.
    **tqdm_options
        Passed to :class:`tqdm.tqdm` (``bar_format``, ``delay``, ``leave``).

    Returns
    -------
    tqdm.tqdm or PlainProgress
    """
    from tqdm import tqdm

    # no monitor thread (it only tunes ``miniters`` of bars updated in a loop; these are
    # set and refreshed by hand): a running thread rules out the placement's forked
    # helper (mpsensor.placement.parallel), so with it every CLI placement was serial
    tqdm.monitor_interval = 0
    if quiet or sys.stderr.isatty():
        return tqdm(
            total=total, desc=desc, unit=unit or "it", file=sys.stderr, disable=quiet,
            **tqdm_options,
        )  # fmt: skip
    return PlainProgress(desc, total, unit=unit, interval=PLAIN_INTERVAL)
