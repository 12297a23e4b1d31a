"""Progress on stderr for the subcommands (layer 6, private): a bar on a terminal,
a plain line every :data:`PLAIN_INTERVAL` seconds elsewhere (batch logs, pipes)."""

from __future__ import annotations

import sys
import time
from typing import Any

from mpsensor.cli._common import log

__all__ = ["PLAIN_INTERVAL", "PlainProgress", "progress_bar"]

#: Seconds between two plain progress lines when stderr is not a terminal.
PLAIN_INTERVAL = 30.0


class PlainProgress:
    """The part of :class:`tqdm.tqdm` the commands use, as a line per interval.

    ``update``/``n``/``total``/``refresh``/``close`` as tqdm; a line
    ``<desc>: 40% (4.00/10 s) after 30 s`` goes to the ``mpsensor`` logger
    (info) at most every ``interval`` seconds, and a last one at
    :meth:`close` when an earlier one was shown.
    """

    def __init__(self, desc: str, total: float, *, unit: str = "", interval: float) -> None:
        self.desc, self.total, self.unit, self.interval = desc, total, unit, interval
        self.n: float = 0
        self.shown = 0
        self.t0 = self.last = time.monotonic()

    def __enter__(self) -> PlainProgress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _line(self, now: float) -> None:
        share = f"{100 * self.n / self.total:.0f}% " if self.total else ""
        unit = f" {self.unit}" if self.unit else ""
        n = f"{self.n:.2f}" if self.unit == "s" else f"{self.n:g}"
        amount = f"{n}/{self.total:g}{unit}"
        log.info("%s: %s(%s) after %.0f s", self.desc, share, amount, now - self.t0)
        self.last, self.shown = now, self.shown + 1

    def refresh(self) -> None:
        now = time.monotonic()
        if now - self.last >= self.interval:
            self._line(now)

    def update(self, step: float = 1) -> None:
        self.n += step
        self.refresh()

    def close(self) -> None:
        if self.shown:
            self._line(time.monotonic())
            self.shown = 0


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
