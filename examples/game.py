"""The detection-pursuit game (sec. 5, Algorithm 1) on the paper's Scenario 2.

Run: python examples/game.py
"""

from pathlib import Path

from mpsensor.io import load_scenario
from mpsensor.sim import GameConfig, simulate

ROOT = Path(__file__).resolve().parents[1]
sc = load_scenario(ROOT / "problems" / "scenario2.toml")

# 1. Settings come from the scenario's [game] table (defaults otherwise).
config = GameConfig.from_scenario(sc)

# 2. Play: detections, track hypotheses, deployments, pursuits, captures.
result = simulate(sc, config)
print(result.event_table())
print(f"terminated: {result.terminated} at t = {result.end_time:.2f} s")

# 3. The same seed gives the same game; false alarms go through the robust fit.
noisy = simulate(sc, GameConfig.from_scenario(sc, false_alarm_rate=0.005, seed=1))
print(
    f"with false alarms: {noisy.summary['false_alarms']} false alarms, "
    f"{noisy.summary['captures']} captures, terminated {noisy.terminated}"
)
