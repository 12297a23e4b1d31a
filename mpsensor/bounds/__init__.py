r"""Closed-form bounds of Theorem 4.1 (App. C), corrected and as printed.

Notation: :math:`L` side of the square, :math:`r` sensing radius (equal for
all sensors), :math:`k` required detections, :math:`M` targets,
:math:`N` sensors, :math:`V_{\tau,\min}` and :math:`\bar V_\tau` the minimum
and mean target speeds, :math:`\bar V_p` and :math:`V_{p,\max}` the mean and
maximum pursuer speeds.  SI units throughout.

Every function computes the **corrected** form by default and the paper's
printed form with ``as_printed=True``; the errata (docs/DESIGN.md sec. 4) are:

- **B1** (C.1) lacks an absolute value; (4.1) is
  :math:`N_{\min} = \max\{\lfloor 2L/r\rfloor + 1,\ k - 2\}`.
- **B2** "P_S^2 = 1 with :math:`\lfloor 2L/r\rfloor` boundary sensors" is
  false in general: see :func:`total_coverage_count` and
  :func:`boundary_configuration`.
- **B3** the third term of (4.3), :math:`r/(V_{p,\max}^2-\bar V_\tau^2)`, has
  wrong units; (C.6) derives :math:`r/(V_{p,\max}-\bar V_\tau)`.
- **B4** (C.7)'s second denominator is wrongly squared; (4.3)'s is right.
- **B5** the second line of (C.3) computes a min; the max is meant (the
  third line, and (4.5), are the max).
- **B6** with the printed (4.3), :math:`T_\ell \le T_u` fails for some
  parameters (whenever :math:`V_{p,\max}+\bar V_\tau > 1` in SI units, the
  printed capture term is too small).
- **B7** round counts :math:`\lfloor x\rfloor + 1` over-count when :math:`x`
  is an integer: :math:`\lceil x\rceil` rounds are needed (and 0 rounds of
  extra detections when :math:`k = 2`).
- **B8** (4.2) uses :math:`N` where (C.4), (C.7) use :math:`N_{\min}`: the
  number of sensors is an argument.

Beyond the errata, the corrected :math:`T_u` and :math:`T_\ell` clamp the
distance legs :math:`\sqrt2 L - 2r` and :math:`\sqrt2 L - r` at 0 (they
would be negative for very large radii), and the corrected
:math:`N_\ell` keeps (C.8)'s :math:`M` (needed for :math:`k = 2`).  Each
function's docstring derives its errata.
"""

from __future__ import annotations

from mpsensor.bounds.counts import ell_max, n_ell, n_min
from mpsensor.bounds.layouts import (
    MAX_LAYOUT_SENSORS,
    BoundaryLayout,
    boundary_configuration,
    concentric_configuration,
    total_coverage_count,
)
from mpsensor.bounds.rounding import MAX_SIDE_OVER_RADIUS
from mpsensor.bounds.speeds import SPEED_ARGUMENTS, Speeds, check_speeds
from mpsensor.bounds.times import (
    TimeBound,
    capture_time_anywhere,
    detection_time_bound,
    t_ell,
    t_u,
    t_u_terms,
    worst_case_capture_time,
)

__all__ = [
    "MAX_LAYOUT_SENSORS",
    "MAX_SIDE_OVER_RADIUS",
    "SPEED_ARGUMENTS",
    "BoundaryLayout",
    "Speeds",
    "TimeBound",
    "boundary_configuration",
    "capture_time_anywhere",
    "check_speeds",
    "concentric_configuration",
    "detection_time_bound",
    "ell_max",
    "n_ell",
    "n_min",
    "t_ell",
    "t_u",
    "t_u_terms",
    "total_coverage_count",
    "worst_case_capture_time",
]
