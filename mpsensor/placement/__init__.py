r"""Optimal initial placement, eq. (3.2): a smoothed CasADi NLP and baselines (layer 3).

Problem (3.2): choose the sensor positions :math:`\mathcal X` that maximize
the track coverage :math:`P_S^k(\mathcal X)` (sec. 3.1) with every sensor in
the square (its platform inside S, clear of the obstacles, optionally a
minimum separation).  The NLP maximizes a smoothed surrogate and every
result is re-scored exactly with :func:`mpsensor.coverage.track_coverage`.
"""

from mpsensor.placement.baselines import BASELINES, Layout
from mpsensor.placement.multistart import CONSTRUCTIVE_STARTS
from mpsensor.placement.nlp import NLP_METHODS, SMOOTHING_SCHEDULE, NLPSettings, smoothed_coverage
from mpsensor.placement.nlp import _sample_tracks as _sample_tracks  # imported by the tests
from mpsensor.placement.nlp import _Surrogate as _Surrogate  # imported by the tests
from mpsensor.placement.problem import (
    COINCIDENT_FRACTION,
    FEASIBILITY_TOL,
    PlacementProblem,
    PlacementResult,
    feasibility,
    stacked_pairs,
)
from mpsensor.placement.refine import Refinement, refine_exact
from mpsensor.placement.solve import (
    METHODS,
    PlacedScenario,
    default_starts,
    place_scenario,
    solve_placement,
)
from mpsensor.scenario import PlacementMethod

__all__ = [
    "BASELINES",
    "COINCIDENT_FRACTION",
    "CONSTRUCTIVE_STARTS",
    "FEASIBILITY_TOL",
    "METHODS",
    "NLP_METHODS",
    "NLPSettings",
    "SMOOTHING_SCHEDULE",
    "Layout",
    "PlacedScenario",
    "PlacementMethod",
    "PlacementProblem",
    "PlacementResult",
    "Refinement",
    "default_starts",
    "feasibility",
    "place_scenario",
    "refine_exact",
    "smoothed_coverage",
    "solve_placement",
    "stacked_pairs",
]
