"""A plain progress line for logs and pipes (layer 1, private): the part of
:class:`tqdm.tqdm` the commands and :func:`mpsensor.sweep.run_sweep` use,
written to the ``mpsensor`` logger when stderr is not a terminal."""

from __future__ import annotations

import logging
import time
from typing import Any

__all__ = ["PlainProgress"]

log = logging.getLogger("mpsensor")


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
