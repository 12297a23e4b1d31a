"""Track coverage P_S^k and the bounds of Theorem 4.1 on the paper's Scenario 2.

Run: python examples/coverage_and_bounds.py
"""

from pathlib import Path

import numpy as np

from mpsensor.bounds import boundary_configuration, n_min, t_u_terms, total_coverage_count
from mpsensor.coverage import coverage_gain, track_coverage, track_coverage_montecarlo
from mpsensor.io import load_scenario

ROOT = Path(__file__).resolve().parents[1]

# 1. Load the scenario (validated; a bad file lists every problem at once).
sc = load_scenario(ROOT / "problems" / "scenario2.toml")
L, pos, radii = sc.workspace.side, sc.positions, sc.radii

# 2. P_S^k for k = 1..3: exact for the boundary step, and the db -> 0 limit.
for k in (1, 2, 3):
    exact = track_coverage(pos, radii, L, k, boundary_step=0.05)
    limit = track_coverage(pos, radii, L, k, boundary_step=None)
    mc = track_coverage_montecarlo(pos, radii, L, k, n_tracks=200_000, rng=k)
    print(
        f"P_S^{k} = {exact:.5f} (db -> 0: {limit:.5f}; Monte Carlo {mc.estimate:.5f}"
        f" +- {mc.stderr:.5f})"
    )

# 3. Where should sensor 3 go to help P_S^2 most?  One call for a whole grid.
g = np.linspace(0, L, 51)
grid = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
gain = coverage_gain(pos, radii, L, 2, 2, grid, boundary_step=0.05)
print("best spot for sensor 3:", grid[gain.argmax()], f"(gain {gain.max():+.4f})")

# 4. Theorem 4.1 with the errata fixed, next to the printed formulas.
args = (L, 1.0, 3, 2, n_min(L, 1.0, 3), 0.3, 0.4, 0.8, 1.0)
print("N_min =", n_min(L, 1.0, 3))
print("T_u corrected:", t_u_terms(*args))
print("T_u printed:  ", t_u_terms(*args, as_printed=True))

# 5. Erratum B2: the paper's floor(2L/r)+1 perimeter sensors do not give P_S^2 = 1,
#    the provable 'sides' layout does.
paper = boundary_configuration(L, 1.0, n_min(L, 1.0, 3))
sides = boundary_configuration(L, 1.0, layout="sides")
print(
    f"P_S^2 with {len(paper)} perimeter sensors: "
    f"{track_coverage(paper, 1.0, L, 2, boundary_step=0.05):.4f}; with the "
    f"{total_coverage_count(L, 1.0)} of the 'sides' layout: "
    f"{track_coverage(sides, 1.0, L, 2, boundary_step=0.05):.4f}"
)
