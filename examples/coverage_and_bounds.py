"""
Track coverage and the bounds of Theorem 4.1
============================================

Track coverage :math:`P_S^k` (sec. 3.1, Theorem 3.6) of the paper's Scenario 2:
exact for the boundary step, its :math:`\\delta b \\to 0` limit and a Monte
Carlo check; the best new place for one sensor from one vectorised call; the
bounds of Theorem 4.1 corrected and as printed; and erratum B2 (the paper's
perimeter layout does not give :math:`P_S^2 = 1`).

Run: ``python examples/coverage_and_bounds.py``
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle

from mpsensor.bounds import (
    Speeds,
    boundary_configuration,
    n_min,
    t_u_terms,
    total_coverage_count,
)
from mpsensor.coverage import (
    LIMIT,
    CoverageSettings,
    coverage_gain,
    coverage_profile,
    track_coverage,
    track_coverage_montecarlo,
)
from mpsensor.io import load_scenario

# the repository (sphinx-gallery runs the examples from examples/, without __file__)
ROOT = Path(__file__).resolve().parents[1] if "__file__" in globals() else Path.cwd().parent

# %%
# Load the scenario (validated; a bad file lists every problem at once), then
# :math:`P_S^k` for k = 1..3.
sc = load_scenario(ROOT / "problems" / "scenario2.toml")
L, pos, radii = sc.workspace.side, sc.positions, sc.radii
step, limit_step = CoverageSettings(boundary_step=0.05), CoverageSettings(boundary_step=LIMIT)

for k in (1, 2, 3):
    exact = track_coverage(pos, radii, L, k, coverage=step)
    limit = track_coverage(pos, radii, L, k, coverage=limit_step)
    mc = track_coverage_montecarlo(pos, radii, L, k, n_tracks=200_000, rng=k, coverage=limit_step)
    print(
        f"P_S^{k} = {exact:.5f} (db -> 0: {limit:.5f}; Monte Carlo {mc.estimate:.5f}"
        f" +- {mc.stderr:.5f})"
    )

# %%
# Where should sensor 3 go to help :math:`P_S^2` most? One call for a whole
# grid of candidate positions (the gains of eq. 3.11).
g = np.linspace(0, L, 51)
grid = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
gain = coverage_gain(pos, radii, L, 2, 2, grid, coverage=step)
print("best spot for sensor 3:", grid[gain.argmax()], f"(gain {gain.max():+.4f})")

# %%
# The sensors, the gain map of sensor 3 and the 2-coverage of every entry
# point on the perimeter (the fraction of inward headings detected twice).
profile = coverage_profile(pos, radii, L, 2, coverage=step)
fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
im = ax0.imshow(
    gain.reshape(g.size, g.size), origin="lower", extent=(0, L, 0, L), cmap="RdBu_r",
    vmin=-abs(gain).max(), vmax=abs(gain).max(),
)  # fmt: skip
for i, (p, r) in enumerate(zip(pos, radii, strict=True)):
    ax0.add_patch(Circle(p, r, fill=False, lw=1.5, color="k" if i != 2 else "tab:green"))
    ax0.annotate(str(i + 1), p, ha="center", va="center")
ax0.plot(*grid[gain.argmax()], "*", color="tab:green", ms=14)
ax0.set(title="gain in $P_S^2$ of moving sensor 3", xlabel="x (m)", ylabel="y (m)")
ax0.set_aspect("equal")
fig.colorbar(im, ax=ax0, shrink=0.8)
s = np.arange(profile.fraction.size) * 0.05
ax1.plot(s, profile.fraction, lw=1)
for corner in (L, 2 * L, 3 * L):
    ax1.axvline(corner, color="0.7", lw=0.8)
ax1.set(
    title=f"2-coverage along the perimeter ($P_S^2$ = {profile.value:.4f})",
    xlabel="intercept (m along the perimeter, by side)",
    ylabel="fraction of headings",
)

# %%
# Theorem 4.1 with the errata fixed, next to the printed formulas.
args = (L, 1.0, 3, 2, n_min(L, 1.0, 3), Speeds(0.3, 0.4, 0.8, 1.0))
print("N_min =", n_min(L, 1.0, 3))
print("T_u corrected:", t_u_terms(*args))
print("T_u printed:  ", t_u_terms(*args, as_printed=True))

# %%
# Erratum B2: the paper's :math:`\lfloor 2L/r\rfloor + 1` perimeter sensors
# do not give :math:`P_S^2 = 1`; the provable ``"sides"`` layout does.
paper = boundary_configuration(L, 1.0, n_min(L, 1.0, 3))
sides = boundary_configuration(L, 1.0, layout="sides")
print(
    f"P_S^2 with {len(paper)} perimeter sensors: "
    f"{track_coverage(paper, 1.0, L, 2, coverage=step):.4f}; with the "
    f"{total_coverage_count(L, 1.0)} of the 'sides' layout: "
    f"{track_coverage(sides, 1.0, L, 2, coverage=step):.4f}"
)
plt.show()
