r"""A game's event log compared row by row with a reference table (Table 5.1).

:func:`compare_events` pairs the events of a game with the rows of a
reference table (by default :data:`~mpsensor.sim.records.PAPER_TABLE_5_1`):
the game's events of the kinds the table has (detect, deploy, pursue,
capture), in the order they were logged, are paired with the rows in
order.  A row matches when the event, sensor and target agree, the times
differ by at most ``time_tol`` and, for the kinds in ``position_kinds``,
the positions by at most ``position_tol`` (a capture's position is the
pursuer's, :attr:`~mpsensor.sim.Event.sensor_position`, as in Table 5.1).
Events of those kinds logged before the last row's time (plus
``time_tol``) that no row pairs with are extra, and make the comparison
fail; later ones (after the table's game ended) are ignored.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from mpsensor._validation import check_choice, check_positive, fail
from mpsensor.sim.records import PAPER_TABLE_5_1, Event, EventKind, event_position, event_row

__all__ = ["RowComparison", "TableComparison", "compare_events"]


def _cells(e: Event | None) -> tuple[str, str, str, str, str]:
    return ("(none)", "", "", "", "") if e is None else event_row(e)


@dataclass(frozen=True)
class RowComparison:
    """One row of a reference table next to the game's event paired with it.

    Attributes
    ----------
    reference : Event
        The table's row.
    event : Event or None
        The game's event in that place (None: the game has fewer events).
    time_error : float
        ``event.time - reference.time``, s (NaN without an event).
    position_error : float
        Distance between the positions, m (NaN when either has none).
    position_checked : bool
        Whether the position counts for the match (its kind is in
        ``position_kinds``).
    problems : tuple of str
        Why the row does not match (empty when it does).
    """

    reference: Event
    event: Event | None
    time_error: float
    position_error: float
    position_checked: bool
    problems: tuple[str, ...]

    @property
    def matches(self) -> bool:
        """Event, sensor, target, time (and position, when checked) agree."""
        return not self.problems

    @property
    def same_event(self) -> bool:
        """The event, sensor and target agree (times and positions aside)."""
        e, r = self.event, self.reference
        if e is None:
            return False
        return (EventKind(e.kind), e.sensor, e.target) == (r.kind, r.sensor, r.target)


@dataclass(frozen=True)
class TableComparison:
    """A game's event log compared with a reference table (:func:`compare_events`).

    Attributes
    ----------
    rows : tuple of RowComparison
    extra : tuple of Event
        The game's events of the table's kinds that no row pairs with,
        logged before the table's last row (+ ``time_tol``).
    time_tol, position_tol : float
        s, m.
    position_kinds : tuple of EventKind
    """

    rows: tuple[RowComparison, ...]
    extra: tuple[Event, ...]
    time_tol: float
    position_tol: float
    position_kinds: tuple[EventKind, ...]

    @property
    def n_matching(self) -> int:
        """Rows that match."""
        return sum(r.matches for r in self.rows)

    @property
    def all_match(self) -> bool:
        """Every row matches and no event is extra."""
        return self.n_matching == len(self.rows) and not self.extra

    def verdict(self) -> str:
        """One line: how many rows match, within which tolerances."""
        kinds = " and ".join(k.value for k in self.position_kinds) or "no"
        text = (
            f"{self.n_matching}/{len(self.rows)} rows match (event, sensor, target; time within "
            f"{self.time_tol:g} s; {kinds} positions within {self.position_tol:g} m)"
        )
        if self.extra:
            text += f"; {len(self.extra)} extra event(s)"
        return text

    def format(self, left: str = "this run", right: str = "Table 5.1") -> str:
        """The two tables side by side, each row with its errors and verdict."""
        head = ("Event", "Time (s)", "Position (m)", "Sensor", "Target")
        body = []
        for r in self.rows:
            dt = "" if math.isnan(r.time_error) else f"{r.time_error:+.2f}"
            dp = "" if math.isnan(r.position_error) else f"{r.position_error:.3f}"
            if dp and not r.position_checked:
                dp = f"({dp})"
            verdict = "match" if r.matches else "NO: " + "; ".join(r.problems)
            body.append((*_cells(r.event), *_cells(r.reference), dt, dp, verdict))
        for e in self.extra:
            body.append((*_cells(e), "(none)", "", "", "", "", "", "", "NO: extra event"))
        header = (*head, *head, "dt (s)", "dp (m)", "")
        rows = [header, *body]
        widths = [max(len(row[c]) for row in rows) for c in range(len(header))]
        left_w = sum(widths[:5]) + 2 * 4
        right_w = sum(widths[5:10]) + 2 * 4

        def line(cells: Sequence[str]) -> str:
            a = "  ".join(c.ljust(w) for c, w in zip(cells[:5], widths[:5], strict=True))
            b = "  ".join(c.ljust(w) for c, w in zip(cells[5:10], widths[5:10], strict=True))
            c = "  ".join(x.ljust(w) for x, w in zip(cells[10:], widths[10:], strict=True))
            return f"{a} | {b} | {c}".rstrip()

        out = [f"{left:<{left_w}} | {right:<{right_w}} |".rstrip(), line(header)]
        out.append(line(["-" * w for w in widths]))
        out += [line(b) for b in body]
        out.append(self.verdict())
        if any(b[11].startswith("(") for b in body):
            out.append("dp in parentheses: a position that is shown, not compared")
        return "\n".join(out)


def _event_list(name: str, value: object) -> list[Event]:
    """The events of an iterable (an :class:`Event`, or a record with its fields)."""
    if isinstance(value, str | bytes) or not isinstance(value, Iterable):
        fail(name, "must be a sequence of Event records", value)
    out = list(value)
    for e in out:
        if not all(hasattr(e, f) for f in ("kind", "time", "position", "sensor", "target")):
            fail(name, "must be a sequence of Event records", e)
        check_choice(name, e.kind, EventKind)
    return out


def compare_events(
    events: Iterable[Event],
    reference: Sequence[Event] = PAPER_TABLE_5_1,
    *,
    time_tol: float = 0.1,
    position_tol: float = 0.05,
    position_kinds: Iterable[EventKind | str] = ("detect", "deploy"),
) -> TableComparison:
    """Compare a game's events with a reference table, row by row (module docstring).

    Parameters
    ----------
    events : iterable of Event
        The game's log (e.g. ``result.events``).
    reference : sequence of Event
        The table (default: the paper's Table 5.1).
    time_tol : float
        s (> 0; default 0.1).
    position_tol : float
        m (> 0; default 0.05).
    position_kinds : iterable of EventKind or str
        Kinds whose positions must agree (default: detect and deploy, the
        rows whose positions the issue of the reproduction asks for); the
        other rows' position errors are reported in brackets.

    Returns
    -------
    TableComparison

    Examples
    --------
    >>> from mpsensor.sim.records import PAPER_TABLE_5_1
    >>> compare_events(PAPER_TABLE_5_1).verdict().split(" (")[0]
    '12/12 rows match'
    """
    time_tol = check_positive("time_tol", time_tol)
    position_tol = check_positive("position_tol", position_tol)
    if isinstance(position_kinds, str | bytes) or not isinstance(position_kinds, Iterable):
        fail("position_kinds", "must be a sequence of event kinds", position_kinds)
    pos_kinds = tuple(check_choice("position_kinds", k, EventKind) for k in position_kinds)
    ref = _event_list("reference", reference)
    kinds = {e.kind for e in ref}
    ours = [e for e in _event_list("events", events) if EventKind(e.kind) in kinds]
    rows = []
    for a, r in enumerate(ref):
        e = ours[a] if a < len(ours) else None
        problems = []
        dt = dp = math.nan
        if e is None:
            problems.append("no event")
        else:
            if EventKind(e.kind) is not r.kind:
                problems.append(f"{EventKind(e.kind).value} instead of {r.kind.value}")
            for what, x, y in (("sensor", e.sensor, r.sensor), ("target", e.target, r.target)):
                if x != y:
                    got = "-" if x is None else x + 1
                    want = "-" if y is None else y + 1
                    problems.append(f"{what} {got} instead of {want}")
            dt = e.time - r.time
            if not abs(dt) <= time_tol:
                problems.append(f"time {dt:+.2f} s")
            pe, pr = event_position(e), event_position(r)
            if pe is not None and pr is not None:
                dp = math.hypot(pe[0] - pr[0], pe[1] - pr[1])
            checked = r.kind in pos_kinds
            if checked and pr is not None and not dp <= position_tol:
                problems.append("no position" if math.isnan(dp) else f"position {dp:.3f} m off")
        rows.append(
            RowComparison(r, e, dt, dp, r.kind in pos_kinds and e is not None, tuple(problems))
        )
    t_end = (ref[-1].time if ref else -math.inf) + time_tol
    extra = tuple(e for e in ours[len(ref) :] if e.time <= t_end)
    return TableComparison(tuple(rows), extra, time_tol, position_tol, pos_kinds)
