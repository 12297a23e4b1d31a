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
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from mpsensor.association.gates import Line

__all__ = ["SilenceModel", "silence_likelihood"]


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


def silence_likelihood(n_silent: int, p_detect: float) -> float:
    """:math:`(1 - p)^n`: the likelihood of ``n_silent`` misses (0 if ``p = 1``, ``n > 0``).

    >>> silence_likelihood(0, 1.0), silence_likelihood(1, 1.0), silence_likelihood(2, 0.5)
    (1.0, 0.0, 0.25)
    """
    if n_silent <= 0:
        return 1.0
    return (1.0 - p_detect) ** n_silent
