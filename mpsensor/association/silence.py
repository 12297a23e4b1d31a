r"""Missed detections as evidence: the seam a game injects (layer 2).

A hypothesis (a straight line fitted to its detections) implies the disk
entries (entry model) or the scans (scan model) in which its target would
have been detected.  The associator cannot know where the sensors were (the
layer above, :mod:`mpsensor.sim`, does), so the game gives it a
:class:`SilenceModel`: a callable that counts the *silent* ones, those in
which the sensor reported nothing.  With :math:`n` silent entries or scans
and detection probability :math:`p` the hypothesis has likelihood
:math:`(1 - p)^n` relative to one without them
(:func:`silence_likelihood`): with :math:`p = 1` a single one refutes it;
below ``min_silence_likelihood`` it is dropped.

The looks (``silence_hits``, the default): a hypothesis with more than two
detection times has been looked at more often than its silent entries say.
Its detections after the first two (the two that fix a line) are entries in
which the sensor did detect it, so a line with :math:`n` silent entries and
:math:`h` such detections has had :math:`L = n + h` looks, and a true line
has :math:`n` or more misses in :math:`L` looks with probability
:math:`P(N \ge n)`, :math:`N \sim \mathrm{Bin}(L, 1 - p)`
(:func:`silence_tail`): the test drops a true line with probability at most
``min_silence_likelihood`` whatever the number of looks (the network's own
re-detection sweeps make many).  With :math:`h = 0` it is
:math:`(1 - p)^n` exactly; with :math:`p = 1` it is 0 for :math:`n > 0`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from mpsensor.association.gates import Line

__all__ = ["SilenceModel", "silence_likelihood", "silence_tail", "silent_counts"]


@runtime_checkable
class SilenceModel(Protocol):
    """Counts the silent disk entries or scans a line implies (injected by a game)."""

    def __call__(self, line: Line, t0: float, t1: float) -> int:
        """Silent entries or scans of ``line`` in ``(t0, t1]`` (s).

        Parameters
        ----------
        line : Line
            The hypothesis' least-squares line (its ``n`` and ``s_tt`` size
            its uncertainty, with the problem's noise).
        t0, t1 : float
            From the hypothesis' first detection to now, s.

        Returns
        -------
        int
            Disk entries (or scans with the line inside a disk) deeper than
            the model's tolerance in which that sensor reported nothing.
        """
        ...


def silent_counts(model: SilenceModel, lines: Sequence[Line], t0: float, t1: float) -> np.ndarray:
    """The silent entries or scans of each of ``lines`` in ``(t0, t1]``, shape (L,) int.

    A model with a ``counts(lines, t0, t1)`` method (the game's
    :class:`~mpsensor.sim.trail.SensorTrail`: the same counts, batched) is
    asked once; any other is called line by line.
    """
    batch = getattr(model, "counts", None)
    if callable(batch):
        return np.asarray(batch(lines, t0, t1), dtype=int)
    return np.array([int(model(line, t0, t1)) for line in lines], dtype=int)


def silence_likelihood(n_silent: int, p_detect: float) -> float:
    """:math:`(1 - p)^n`: the likelihood of ``n_silent`` misses (0 if ``p = 1``, ``n > 0``).

    >>> silence_likelihood(0, 1.0), silence_likelihood(1, 1.0), silence_likelihood(2, 0.5)
    (1.0, 0.0, 0.25)
    """
    if n_silent <= 0:
        return 1.0
    return (1.0 - p_detect) ** n_silent


def silence_tail(n_silent: int, n_hits: int, p_detect: float) -> float:
    """:math:`P(N \\ge n)`, :math:`N \\sim \\mathrm{Bin}(n + h, 1 - p)`: ``n_silent``
    or more misses in ``n_silent + n_hits`` looks of a true line.

    ``n_hits`` (the detections beyond the two that fix the line) <= 0 gives
    :func:`silence_likelihood` exactly; ``p = 1`` gives 0 for ``n > 0``.

    >>> silence_tail(2, 0, 0.5), silence_tail(1, 1, 0.5), silence_tail(0, 3, 0.7)
    (0.25, 0.75, 1.0)
    >>> round(silence_tail(6, 1, 0.7), 6), silence_tail(1, 4, 1.0)
    (0.003791, 0.0)
    """
    if n_hits <= 0 or n_silent <= 0 or p_detect >= 1.0:
        return silence_likelihood(n_silent, p_detect)
    q, looks = 1.0 - p_detect, n_silent + n_hits
    tail = range(n_silent, looks + 1)
    return float(sum(math.comb(looks, j) * q**j * p_detect ** (looks - j) for j in tail))
