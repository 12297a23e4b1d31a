r"""The coverage problem record: a network's radii, the square, ``k`` and the settings."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor._validation import (
    check_choice,
    check_instance,
    check_int,
    check_points,
    check_positive,
    check_radii,
    check_rng,
    fail,
)
from mpsensor.coverage.discrete import CoverageProfile, _profile, _value, _values
from mpsensor.coverage.gains import _gain
from mpsensor.coverage.gradient import CoverageGradient, _gradient
from mpsensor.coverage.intercepts import BoundaryIntercepts, boundary_intercepts
from mpsensor.coverage.limit import _coverage_limit
from mpsensor.coverage.measures import CoverageMethod
from mpsensor.coverage.montecarlo import MonteCarloEstimate, _montecarlo
from mpsensor.scenario import CoverageModel, CoverageSettings, TrackGeometry
from mpsensor.scenario.settings import LIMIT, BoundaryLimit, resolve_boundary_step

__all__ = ["CoverageProblem"]


def _checked_radii(value: Any) -> float | np.ndarray:
    """A radius (float) for every sensor, or radii of shape (N,), read-only."""
    if np.ndim(value) == 0:
        return float(check_radii("radii", value, 1)[0])
    r = np.asarray(value, dtype=float) if not isinstance(value, np.ndarray) else value
    if r.ndim != 1 or len(r) < 1:
        fail("radii", "must be a number or a non-empty 1-d array", f"array of shape {r.shape}")
    r = check_radii("radii", r, len(r)).copy()
    r.setflags(write=False)
    return r


@dataclass(frozen=True, eq=False)
class CoverageProblem:
    r"""The track coverage :math:`P_S^k` of disks in :math:`[0, L]^2`, checked once.

    Parameters
    ----------
    side : float
        Side :math:`L` of the square workspace, metres.
    radii : float or array_like, shape (N,)
        Sensing radii, metres: one for every sensor (then any number of
        positions may be evaluated) or one per sensor (heterogeneous radii).
        Stored as a float or a read-only array.
    k : int
        Required number of detections, ``k >= 1``; ``k > N`` gives 0.
    settings : CoverageSettings, optional
        Step, track model and geometry; default ``CoverageSettings()``.
        Stored with the step resolved (``None`` is ``side / 100``); a step
        must divide ``side``; :data:`~mpsensor.coverage.LIMIT` is the
        :math:`\delta b \to 0` limit.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        ``name: rule, got value`` for the first bad field.

    Examples
    --------
    >>> from mpsensor.coverage import LIMIT, CoverageProblem
    >>> from mpsensor.scenario import CoverageSettings
    >>> problem = CoverageProblem(10.0, 1.0, 1, CoverageSettings(LIMIT, "isotropic"))
    >>> round(problem.value([[5.0, 5.0]]), 6)   # Crofton: 2 pi r / 4 L
    0.15708
    """

    side: float
    radii: float | np.ndarray
    k: int
    settings: CoverageSettings | None = None

    def __post_init__(self) -> None:
        side = check_positive("side", self.side)
        object.__setattr__(self, "side", side)
        object.__setattr__(self, "radii", _checked_radii(self.radii))
        object.__setattr__(self, "k", check_int("k", self.k, minimum=1))
        settings = CoverageSettings() if self.settings is None else self.settings
        check_instance("settings", settings, CoverageSettings, "CoverageSettings or None")
        step = resolve_boundary_step(side, settings.boundary_step)
        if step is not LIMIT:
            step = check_positive("boundary_step", step)
        if step is not settings.boundary_step:
            settings = dataclasses.replace(settings, boundary_step=step)
        object.__setattr__(self, "settings", settings)
        if step is not LIMIT:
            _ = self.intercepts  # the step must divide the side (checked here, once)

    # ------------------------------------------------------------------
    # the settings

    @property
    def boundary_step(self) -> float | BoundaryLimit:
        """The resolved step :math:`\\delta b`, metres, or ``LIMIT``."""
        assert self.settings is not None
        return self.settings.boundary_step  # type: ignore[return-value]

    @property
    def is_limit(self) -> bool:
        """Whether the value is the :math:`\\delta b \\to 0` limit."""
        return self.boundary_step is LIMIT

    @property
    def model(self) -> CoverageModel:
        """The track model."""
        assert self.settings is not None
        return self.settings.model

    @property
    def geometry(self) -> TrackGeometry:
        """The track geometry."""
        assert self.settings is not None
        return self.settings.geometry

    @property
    def n_sensors(self) -> int | None:
        """Number of sensors N, or ``None`` for one radius for every sensor."""
        return None if isinstance(self.radii, float) else len(self.radii)

    @functools.cached_property
    def intercepts(self) -> BoundaryIntercepts:
        """The entry points of the step (not for ``LIMIT``)."""
        if self.is_limit:
            fail("boundary_step", "must be a step for the intercepts", str(LIMIT))
        return boundary_intercepts(self.side, float(self.boundary_step))

    # ------------------------------------------------------------------
    # checks of the per-call arguments

    def _radii_for(self, n: int) -> np.ndarray:
        if isinstance(self.radii, float):
            return np.full(n, self.radii)
        if len(self.radii) != n:
            fail("positions", f"must have {len(self.radii)} rows (one per radius)", n)
        return self.radii

    def _checked(self, positions: Any) -> tuple[np.ndarray, np.ndarray]:
        positions = check_points("positions", positions)
        return positions, self._radii_for(positions.shape[0])

    def _need_step(self, what: str) -> None:
        if self.is_limit:
            fail("boundary_step", f"must be a step (a number) for {what}", str(LIMIT))

    # ------------------------------------------------------------------
    # the answers

    def value(
        self, positions: Any, *, method: CoverageMethod | str = CoverageMethod.SWEEP
    ) -> float:
        r""":math:`P_S^k` of ``positions``.

        Parameters
        ----------
        positions : array_like, shape (N, 2)
            Sensor positions (disk centres), metres.
        method : CoverageMethod or str
            The k-coverage measure (:class:`CoverageMethod`); all give the
            same value up to rounding.

        Returns
        -------
        float
            :math:`P_S^k \in [0, 1]`: exact for the discretisation of the
            step, or the limit by adaptive quadrature (error ~1e-10).
        """
        positions, radii = self._checked(positions)
        method = check_choice("method", method, CoverageMethod)
        if self.is_limit:
            return _coverage_limit(self, positions, radii, method)[0]
        return _value(self, positions, radii, method)

    def values(
        self, configurations: Any, *, method: CoverageMethod | str = CoverageMethod.SWEEP
    ) -> np.ndarray:
        """:math:`P_S^k` of many configurations, vectorised.

        The array is checked once (shape and finiteness), not configuration
        by configuration; each value is bit-identical to :meth:`value`.

        Parameters
        ----------
        configurations : array_like, shape (M, N, 2)
            M placements of the N sensors, metres.
        method : CoverageMethod or str

        Returns
        -------
        ndarray, shape (M,)
        """
        conf = np.asarray(configurations, dtype=float)
        if conf.ndim != 3 or conf.shape[2] != 2:
            fail("configurations", "must have shape (M, N, 2)", f"array of shape {conf.shape}")
        if not np.isfinite(conf).all():
            fail("configurations", "must be finite", "an array with NaN or inf")
        radii = self._radii_for(conf.shape[1])
        method = check_choice("method", method, CoverageMethod)
        if self.is_limit:
            return np.array([_coverage_limit(self, c, radii, method)[0] for c in conf])
        return _values(self, conf, radii, method)

    def profile(
        self, positions: Any, *, method: CoverageMethod | str = CoverageMethod.SWEEP
    ) -> CoverageProfile:
        """The k-coverage of every intercept of the step (not ``LIMIT``).

        Parameters
        ----------
        positions : array_like, shape (N, 2)
            Metres.
        method : CoverageMethod or str

        Returns
        -------
        CoverageProfile
        """
        positions, radii = self._checked(positions)
        method = check_choice("method", method, CoverageMethod)
        self._need_step("the profile")
        return _profile(self, positions, radii, method)

    def gradient(self, positions: Any) -> CoverageGradient:
        """:math:`P_S^k` and its analytic gradient (:mod:`mpsensor.coverage.gradient`).

        Parameters
        ----------
        positions : array_like, shape (N, 2)
            Metres.

        Returns
        -------
        CoverageGradient
            ``(value, gradient)``, gradient of shape (N, 2) in 1/m.
        """
        positions, radii = self._checked(positions)
        self._need_step("the gradient")
        return _gradient(self, positions, radii)

    def gain(self, positions: Any, sensor: int, candidates: Any) -> np.ndarray:
        """Change of :math:`P_S^k` if ``sensor`` moved to each candidate (3.11).

        Parameters
        ----------
        positions : array_like, shape (N, 2)
            Current positions, metres.
        sensor : int
            The sensor that moves, ``0 <= sensor < N`` (it keeps its radius).
        candidates : array_like, shape (M, 2)
            Metres.

        Returns
        -------
        ndarray, shape (M,)
            ``value(moved) - value(positions)`` per candidate, to rounding.
        """
        positions, radii = self._checked(positions)
        n = positions.shape[0]
        sensor = check_int("sensor", sensor, minimum=0)
        if sensor >= n:
            fail("sensor", f"must be < the number of sensors ({n})", sensor)
        candidates = check_points("candidates", candidates)
        self._need_step("the gain")
        return _gain(self, positions, radii, sensor, candidates)

    def montecarlo(
        self, positions: Any, n: int, rng: Any = None, *, chunk: int = 200_000
    ) -> MonteCarloEstimate:
        """Estimate :math:`P_S^k` from ``n`` sampled tracks (:mod:`mpsensor.coverage.montecarlo`).

        Parameters
        ----------
        positions : array_like, shape (N, 2)
            Metres.
        n : int
            Number of sampled tracks.
        rng : numpy.random.Generator, int or None
            Random source (seed); ``None`` draws a fresh seed.
        chunk : int
            Tracks per vectorised block.

        Returns
        -------
        MonteCarloEstimate
            ``(estimate, stderr)``.
        """
        positions, radii = self._checked(positions)
        n = check_int("n_tracks", n, minimum=1)
        chunk = check_int("chunk", chunk, minimum=1)
        rng = check_rng("rng", rng)
        return _montecarlo(self, positions, radii, n, rng, chunk)
