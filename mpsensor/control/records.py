"""The records and vocabularies of the tracking MPC: weights, a step, a closed loop.

A plain string of a vocabulary member's value is accepted wherever a member is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from mpsensor._validation import check_positive
from mpsensor.status import SolverResult, Status

__all__ = [
    "FEASIBILITY_TOL",
    "MPCFallback",
    "MPCSolver",
    "MPCStep",
    "MPCWeights",
    "TrackingResult",
]

#: Largest accepted constraint violation of a solution the solver calls
#: optimal (dynamics residual and corridor excess, metres or radians).
FEASIBILITY_TOL = 1e-5


class MPCSolver(StrEnum):
    """NLP solvers of :class:`~mpsensor.control.mpc.UnicycleMPC` (module docstring of
    :mod:`mpsensor.control.mpc`: why SQP is the default)."""

    SQP = "sqp"
    """CasADi's ``sqpmethod`` with the exact Hessian and the active-set QP ``qrqp``."""
    IPOPT = "ipopt"
    """IPOPT with the exact Hessian (warm-started when multipliers are available)."""
    GN = "gn"
    """Condensed Gauss-Newton with a box active set (:mod:`mpsensor.control.condensed`);
    ``SQP`` solves the steps it does not converge on or whose plan leaves the corridor."""


class MPCFallback(StrEnum):
    """What :meth:`~mpsensor.control.mpc.UnicycleMPC.step` applied."""

    NONE = "none"
    """The solver's plan (no fallback)."""
    SHIFTED_PLAN = "shifted_plan"
    """The next control of the last successful plan."""
    STOP = "stop"
    """The plan is exhausted: ``v = omega = 0``."""


@dataclass(frozen=True)
class MPCWeights:
    r"""Weights of the tracking cost of :class:`~mpsensor.control.mpc.UnicycleMPC`.

    The cost over the horizon is

    .. math::
        \sum_{k=1}^{N} c_k\big(q_p \lVert p_k - p^r_k\rVert^2
            + q_\theta\, 2(1 - \cos(\theta_k - \theta^r_k))\big)
        + \sum_{k=0}^{N-1} \big(r_v (v_k - v^r_k)^2 + r_\omega(\omega_k - \omega^r_k)^2
            + s_v (v_k - v_{k-1})^2 + s_\omega(\omega_k - \omega_{k-1})^2\big)

    with :math:`c_k = 1` and :math:`c_N =` ``terminal``; :math:`u^r_k` are the
    feed-forward controls that move the unicycle exactly along the reference
    window (control effort is measured from them, so that tracking a moving
    reference costs no effort) and :math:`u_{-1}` is the control applied at the
    previous step (smoothness).  The heading term is :math:`\approx e_\theta^2`
    and blind to :math:`2\pi` wraps.

    Attributes
    ----------
    position : float
        :math:`q_p`, 1/m^2.
    heading : float
        :math:`q_\theta`, 1/rad^2.
    v, omega : float
        :math:`r_v` (s^2/m^2) and :math:`r_\omega` (s^2/rad^2), effort.
    dv, domega : float
        :math:`s_v`, :math:`s_\omega`, smoothness (same units).
    terminal : float
        Factor of the state terms at the last predicted step.
    """

    position: float = 20.0
    heading: float = 1.0
    v: float = 0.05
    omega: float = 0.02
    dv: float = 0.5
    domega: float = 0.05
    terminal: float = 5.0

    def __post_init__(self) -> None:
        for name in ("position", "heading", "v", "omega", "dv", "domega", "terminal"):
            check_positive(f"weights.{name}", getattr(self, name), allow_zero=True)


@dataclass(frozen=True)
class MPCStep(SolverResult):
    """Outcome of one :meth:`~mpsensor.control.mpc.UnicycleMPC.step`, a ``SolverResult``.

    Attributes
    ----------
    control : ndarray, shape (2,)
        ``[v, omega]`` to apply now (m/s, rad/s), always within the limits.
    predicted : ndarray, shape (N + 1, 3)
        The plan's predicted states from the current state, metres/radians
        (the solver's, or the fallback plan rolled out exactly).
    solve_time : float
        Wall time of the solver call, seconds (0 when it was skipped).
    consecutive_failures : int
        Failed steps in a row up to and including this one (0 on success).
    iterations : int
        Solver iterations.
    fallback : MPCFallback
        What was applied (:class:`MPCFallback`).
    planned_controls : ndarray, shape (N, 2)
        The plan's controls; row 0 is ``control`` (a fallback plan is the
        rest of the last successful one, padded with zeros).
    status : Status
        The solver's status; not ``ok`` means a fallback control was used.
    message : str
        Solver's return status text and notes.
    stats : SolverStats
        Solver name, iterations and ``solve_time``.
    """

    control: np.ndarray
    predicted: np.ndarray
    solve_time: float
    consecutive_failures: int
    iterations: int = 0
    fallback: MPCFallback = MPCFallback.NONE
    planned_controls: np.ndarray | None = field(default=None, repr=False)


@dataclass(frozen=True)
class TrackingResult(SolverResult):
    """Outcome of :func:`~mpsensor.control.mpc.simulate_tracking` (K steps), a ``SolverResult``.

    Attributes
    ----------
    times : ndarray, shape (K + 1,)
        Seconds.
    states : ndarray, shape (K + 1, 3)
        Closed-loop states (exact unicycle), metres/radians.
    controls : ndarray, shape (K, 2)
        Applied controls.
    statuses : tuple of Status, length K
    rms_position_error, max_position_error : float
        Over all K + 1 states, metres.
    failures : int
        Steps whose status was not ``ok``.
    reference_states : ndarray, shape (K + 1, 3)
        The reference at ``times``.
    position_errors : ndarray, shape (K + 1,)
        ``|p(t) - p_ref(t)|``, metres.
    solve_times : ndarray, shape (K,)
        Seconds.
    iterations : ndarray, shape (K,)
    status : Status
        ``OPTIMAL`` when every step was solved, else the status of the first
        step that fell back.
    message : str
        How many steps fell back.
    stats : SolverStats
        The MPC's solver, total iterations and total solve time.
    """

    times: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    statuses: tuple[Status, ...]
    rms_position_error: float
    max_position_error: float
    failures: int
    reference_states: np.ndarray = field(repr=False)
    position_errors: np.ndarray = field(repr=False)
    solve_times: np.ndarray = field(repr=False)
    iterations: np.ndarray = field(repr=False)

    def rms_after(self, t: float) -> float:
        """RMS position error over the states at times >= ``t``, metres."""
        e = self.position_errors[self.times >= t]
        return float(np.sqrt(np.mean(e**2))) if len(e) else math.nan
