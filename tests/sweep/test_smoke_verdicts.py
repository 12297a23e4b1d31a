"""The smoke spec is a quick look that the report can judge (issue 24).

Before, every one of its 14 verdicts read "no games in scope": its targets
could leave S and its layout did not totally cover S.  With reflecting targets
and App. C's layout, the N = 9 >= N_min games are in scope, so the termination
claim of Theorem 4.1 gets a verdict from real games.
"""

from __future__ import annotations

from conftest import ROOT

from mpsensor.bounds import n_min
from mpsensor.sweep import load_sweep_spec, report, run_sweep

SMOKE = ROOT / "problems" / "sweeps" / "smoke.toml"


def test_the_smoke_report_judges_the_theorem(tmp_path):
    spec = load_sweep_spec(SMOKE)
    games = spec.games()
    assert any(g.n_sensors >= n_min(g.side, g.radius, g.k) for g in games)
    records = run_sweep(spec, executor="serial", out=tmp_path / "r.jsonl", progress=False)
    rep = report(records, tmp_path / "rep")
    judged = [v for v in rep.verdicts if v.holds is not None]
    assert rep.summary.premise_games > 0
    assert len(judged) >= len(rep.verdicts) // 2, [v.verdict for v in rep.verdicts]
    termination = next(v for v in rep.verdicts if v.claim.endswith("termination"))
    assert termination.holds is not None and termination.holds.trials > 0
