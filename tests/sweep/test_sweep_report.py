"""Tests of the sweep report (mpsensor.sweep.report): the verdict on each claim
of Theorem 4.1, the step and the McNemar tests, the per-phase checks with
censoring, the escape breakdown, the DataFrame / Parquet records and the
worst-case search.

The report tests use hand-built records whose every count is worked out in
the comments, so the expected verdicts are independent of the simulator.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest
from conftest import ROOT

from mpsensor.cli import main
from mpsensor.errors import InvalidArgumentError
from mpsensor.stats import clustered_proportion, mcnemar_exact, proportion
from mpsensor.sweep import (
    GAME_RECORD_FIELDS,
    SweepReport,
    SweepSpec,
    TargetStage,
    WorstCaseResult,
    load_records,
    play_game,
    report,
    run_sweep,
    target_table,
    worst_case_search,
)
from mpsensor.sweep.files import write_records
from mpsensor.sweep.worst import targets_of

SEEDS = range(10)


def _target(t_f, *, terminated=True, end=200.0):
    if not terminated:  # seen once, still in S at the end
        return {
            "target": 0,
            "fate": "inside",
            "stage": "seen",
            "speed": 0.1,
            "t_entry": 0.0,
            "t_detect_1": 1.0,
            "t_end": end,
            "n_detection_times": 1,
        }
    return {
        "target": 0,
        "fate": "captured",
        "stage": "pursued",
        "speed": 0.1,
        "t_entry": 0.0,
        "t_detect_1": 1.0,
        "t_detect_2": 10.0,
        "t_detect_k": t_f - 10.0,
        "t_fully_observed": t_f - 10.0,
        "t_pursuit": t_f - 10.0,
        "t_capture": t_f,
        "t_end": t_f,
        "n_detection_times": 3,
    }


def _rec(n, seed, t_f, *, premise=True, motion="reflect", error=None):
    terminated = t_f is not None
    return {
        "game_id": f"g-N{n}-s{seed}-{motion}",
        "side": 10.0,
        "radius": 2.5,
        "k": 3,
        "n_sensors": n,
        "n_targets": 1,
        "v_target_min": 0.1,
        "v_target_max": 0.2,
        "v_pursuer_max": 1.0,
        "target_motion": motion,
        "layout": "theorem",
        "seed": seed,
        "n_min": 9,
        "n_min_exception": 8,
        "t_u_corrected": 100.0,
        "t_u_printed": 90.0,
        "t_u_realised": 100.0,
        "t_d_bound": 50.0,
        "t_o_bound": 30.0,
        "t_c_bound": 20.0,
        "t_d_bound_printed": 50.0,
        "t_o_bound_printed": 30.0,
        "t_c_bound_printed": 8.0,
        "ell": 1 if n >= 8 else None,
        "t_ell": 100.0 if n >= 8 else None,
        "p_s2": 1.0 if premise else 0.79,
        "total_coverage": premise,
        "premise": premise,
        "t_max_used": 200.0,
        "terminated": None if error else terminated,
        "t_f": t_f,
        "t_last_entry": 0.0,
        "t_f_from_last_entry": t_f,
        "end_time": t_f if terminated else 200.0,
        "escapes": 0,
        "targets": None if error else [_target(t_f, terminated=terminated)],
        "error": error,
    }


def _study():
    """N = 7: no game ends (layout not totally covering: not in scope);
    N = 8: all end at 45 s; N = 9: all at 45 s but seed 0 at 120 s (> T_u);
    N = 10: all at 45 s but seed 1 at 95 s (> printed T_u = 90 s)."""
    out = []
    for s in SEEDS:
        out.append(_rec(7, s, None, premise=False))
        out.append(_rec(8, s, 45.0))
        out.append(_rec(9, s, 120.0 if s == 0 else 45.0))
        out.append(_rec(10, s, 95.0 if s == 1 else 45.0))
    out.append(_rec(9, 99, None, error="ValueError: boom"))
    return out


def _draws(hits, sizes):
    """The clustered rate of draws with these (hits, games), as the report's."""
    return clustered_proportion(hits, sizes, method="clopper_pearson")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    return report(_study(), out / "rep"), out / "rep"


def test_verdicts_on_the_in_scope_games(study):
    rep, _ = study
    assert rep.summary.games == 41 and rep.summary.errors == 1
    assert rep.summary.premise_games == 30 and rep.summary.min_games_per_cell == 10
    # the games at N = 9 and 10 (and 8) of one seed met one target draw: the
    # intervals are clustered by the 10 draws (2 or 3 games each), not by game
    v = rep.verdict("termination")  # in scope, N >= 9: 20 games, all end
    assert v.holds == _draws([2] * 10, [2] * 10) and v.holds.clusters == 10
    assert v.verdict == "holds in every game (" + v.holds.interval_text() + (
        " by 10 draws (20/20 games))"
    )
    assert rep.verdict("termination (App. C N_min)").holds == _draws([3] * 10, [3] * 10)
    v = rep.verdict("t_f <= T_u")  # seed 0 at N = 9 took 120 s > 100 s
    assert v.holds == _draws([1] + [2] * 9, [2] * 10) and v.counterexamples == ("g-N9-s0-reflect",)
    assert "(holds: " + v.holds.interval_text() + " by 10 draws (19/20 games))" in v.verdict
    assert v.verdict.startswith("fails in 1 of 20 games: 0 not ended by 2 T_u, 1 ended late")
    assert v.k == 3 and v.effective_n == 10  # 20 games at N = 9, 10 hold 10 target draws
    # and 95 > 90: seeds 0 (N = 9) and 1 (N = 10) fail
    assert rep.verdict("t_f <= T_u printed").holds == _draws([1, 1] + [2] * 8, [2] * 10)
    assert rep.verdict("t_f <= T_u after last entry").holds == _draws([1] + [2] * 9, [2] * 10)
    assert rep.verdict("t_f <= T_l").holds == _draws([1] + [2] * 9, [2] * 10)
    # per target: detection 10 s <= 50; observation t_f - 20 <= 30 except 120 and 95 s;
    # capture 10 s <= 20 (corrected) but > 8 (printed)
    # (one target a game: 10 drawn targets, 2 games each)
    assert rep.verdict("detect <= dT_d").holds == _draws([2] * 10, [2] * 10)
    v = rep.verdict("observe <= dT_o")
    assert v.holds == _draws([1, 1] + [2] * 8, [2] * 10)
    assert v.verdict.endswith(" by 10 drawn targets (18/20 targets))")
    assert rep.verdict("capture <= dT_c").holds == _draws([2] * 10, [2] * 10)
    assert rep.verdict("capture <= dT_c printed").holds == _draws([0] * 10, [2] * 10)
    v = rep.verdict("N < N_min not guaranteed")  # in scope, N = 8: every game ended
    assert v.holds == proportion(0, 10) and v.verdict.startswith("not shown")  # 1 game a draw
    assert "App. C exception" in rep.verdict("step").verdict
    with pytest.raises(InvalidArgumentError):
        rep.verdict("nonsense")


def test_one_game_a_draw_keeps_the_wilson_interval_bit_for_bit(tmp_path):
    # without N = 10 every in-scope scope holds one game of each draw (N = 9; N = 8
    # below N_min): the intervals and texts are those of proportion(), as before
    rep = report([r for r in _study() if r["n_sensors"] != 10], tmp_path / "rep")
    v = rep.verdict("termination")
    assert v.holds == proportion(10, 10) and v.holds.clusters is None
    assert v.verdict == f"holds in every game ({proportion(10, 10).text()})"
    v = rep.verdict("t_f <= T_u")
    assert v.holds == proportion(9, 10)
    assert v.verdict == (
        "fails in 1 of 10 games: 0 not ended by 2 T_u, 1 ended late "
        f"(holds: {proportion(9, 10).text()})"
    )
    assert rep.verdict("observe <= dT_o").holds == proportion(9, 10)
    assert rep.verdict("N < N_min not guaranteed").holds == proportion(0, 10)
    assert rep.to_dict()["verdicts"][0]["holds"] == proportion(10, 10).to_dict()


def test_verdicts_on_every_game(study):
    rep, _ = study
    by = {v.claim: v for v in rep.all_games_verdicts}
    v = by["all: N < N_min not guaranteed"]  # N = 7 and 8: the 10 games at N = 7 never end
    assert v.holds == _draws([1] * 10, [2] * 10) and v.verdict.startswith("shown: 10 of 20")
    assert v.verdict.endswith(" by 10 draws (10/20 games))")
    # N = 7's targets were seen once and never again in 200 s: beyond dT_d = 50 s
    assert by["all: detect <= dT_d"].holds == _draws([2] * 10, [2] * 10)  # N >= 9 only
    phases = {(p.n_sensors, p.phase): p for p in rep.phases}
    assert phases[(7, "detect")].within == proportion(0, 10)
    assert phases[(9, "observe")].within == proportion(9, 10)
    assert phases[(10, "capture")].within_printed == proportion(0, 10)
    assert phases[(8, "detect")].ratio_max == pytest.approx(10.0 / 50.0)


def test_step_and_mcnemar(study):
    rep, _ = study
    (step,) = rep.steps
    assert (step.n_min, step.n_min_exception) == (9, 8)
    assert step.all_terminate_from == 8 and step.plateau_from == 8
    assert step.supported == "App. C exception"
    # N_min - 1 = 8 -> 9: no discordant pair; 7 -> 8: the 10 seeds all one way
    assert step.at_n_min.p_value == 1.0 and step.at_n_min.pairs == 10
    assert step.at_n_min_exception.b_only == 10
    expected = mcnemar_exact([False] * 10, [True] * 10).p_value
    assert step.at_n_min_exception.p_value == pytest.approx(expected) == pytest.approx(2 * 0.5**10)


def test_cells_escapes_and_files(study):
    rep, out = study
    cells = {c.n_sensors: c for c in rep.cells}
    assert cells[7].terminated == proportion(0, 10) and not cells[7].premise
    assert cells[7].t_f.estimate == math.inf  # a game that did not end counts as inf
    assert cells[8].t_f.estimate == 45.0 and (cells[8].t_f.low, cells[8].t_f.high) == (45.0, 45.0)
    assert cells[9].ratio_max == pytest.approx(1.2)
    assert cells[10].within_t_u_printed == proportion(9, 10)
    esc = {e.n_sensors: e for e in rep.escapes}
    assert esc[7].in_game == 10 and esc[7].in_game_by_stage["seen"] == 10
    assert esc[8].escaped == 0 and esc[8].in_game == 0
    names = sorted(Path(f).name for f in rep.files)
    assert names == sorted(
        [
            "escapes.png",
            "phase_ratios.png",
            "report.json",
            "report.md",
            "t_f_vs_n.png",
            "termination_rate.png",
            "tf_over_tu.png",
        ]
    )
    for name in names:
        assert (out / name).stat().st_size > 0
    md = (out / "report.md").read_text()
    assert "fails in 1 of 20 games" in md and "App. C exception" in md and "ValueError: boom" in md
    # reflection is named a stand-in, never the theorem's premise
    assert "30 in-scope games (targets stay in S, layout totally covers)" in md
    assert "## Verdicts on the in-scope games" in md and "'premise'" not in md
    assert "approximated, not the theorem's premise" in md
    scopes = {v.scope.split(",")[0] for v in rep.verdicts if v.scope}
    assert scopes == {"in-scope games", "targets of in-scope games"}
    on_disk = json.loads((out / "report.json").read_text())
    assert on_disk == rep.to_dict()
    back = SweepReport.from_dict(on_disk)
    assert back.to_dict() == on_disk and back.verdicts == rep.verdicts
    assert list(on_disk)[:3] == ["summary", "verdicts", "all_games_verdicts"]


def test_report_without_games(tmp_path):
    res = report([_rec(9, 0, None, error="RuntimeError: worker died")], tmp_path / "rep")
    assert res.summary.games == 1 and res.summary.errors == 1
    assert res.verdict("termination").verdict == "no games in scope"
    assert [Path(f).name for f in res.files] == ["report.md", "report.json"]


def test_report_arguments(tmp_path):
    for kwargs, argument in (
        ({"records_or_path": 3}, "records_or_path"),
        ({"records_or_path": [3]}, "records_or_path[0]"),
        ({"records_or_path": tmp_path / "none.jsonl"}, "records_or_path"),
        ({"records_or_path": [], "out_dir": 3}, "out_dir"),
        ({"records_or_path": [], "worst_cases": "x"}, "worst_cases"),
        ({"records_or_path": [{"game_id": "g"}]}, "record g.side"),
    ):
        kwargs.setdefault("out_dir", tmp_path / "rep")
        with pytest.raises(InvalidArgumentError) as info:
            report(**kwargs)
        assert info.value.argument == argument
    (tmp_path / "file").write_text("x")
    with pytest.raises(InvalidArgumentError) as info:
        report([], tmp_path / "file")
    assert info.value.argument == "out_dir"


# --------------------------------------------------------------------------
# DataFrame and Parquet


def test_load_records_is_a_dataframe_one_row_per_game(tmp_path):
    path = tmp_path / "study.jsonl"
    write_records(path, _study())
    df = load_records(path)
    assert isinstance(df, pd.DataFrame) and len(df) == 41
    assert list(df.columns) == list(GAME_RECORD_FIELDS)
    assert str(df["n_sensors"].dtype) == "Int64" and str(df["terminated"].dtype) == "boolean"
    assert str(df["t_f"].dtype) == "Float64" and df["t_f"].isna().sum() == 11
    assert df.groupby("n_sensors")["terminated"].mean().to_dict()[8] == 1.0
    # Parquet round trip (pyarrow)
    df.to_parquet(tmp_path / "games.parquet")
    back = pd.read_parquet(tmp_path / "games.parquet")
    pd.testing.assert_frame_equal(back.drop(columns="targets"), df.drop(columns="targets"))
    assert [list(t) for t in back["targets"]][1][0]["t_capture"] == 45.0
    # one row per target; the report takes the frame too
    tt = target_table(df)
    assert len(tt) == 40 and set(tt["fate"]) == {"captured", "inside"}
    assert tt.loc[tt["n_sensors"] == 9, "capture_duration"].max() == 10.0
    tt.to_parquet(tmp_path / "targets.parquet")
    assert report(df, tmp_path / "rep").verdict("t_f <= T_u").holds == _draws(
        [1] + [2] * 9, [2] * 10
    )


def test_gzip_records_load_like_the_plain_file(tmp_path):
    """A study's records archived as ``.jsonl.gz`` load to the same frame; a
    corrupt archive is an argument error naming the path."""
    import gzip

    path = tmp_path / "study.jsonl"
    write_records(path, _study())
    gz = tmp_path / "study.jsonl.gz"
    gz.write_bytes(gzip.compress(path.read_bytes()))
    pd.testing.assert_frame_equal(load_records(gz), load_records(path))
    bad = tmp_path / "bad.jsonl.gz"
    bad.write_bytes(b"not gzip at all")
    with pytest.raises(InvalidArgumentError) as info:
        load_records(bad)
    assert info.value.argument == "path" and "cannot be read" in str(info.value)


def test_load_records_of_a_real_sweep_and_parquet_files(tmp_path):
    spec = SweepSpec(n_sensors=(8, 9), n_targets=(2,), seeds=(0,), layout="theorem")
    recs = run_sweep(spec, executor="serial", out=tmp_path / "r.jsonl", progress=False)
    df = load_records(tmp_path / "r.jsonl")
    assert sorted(df["game_id"]) == sorted(r["game_id"] for r in recs)  # file: completion order
    assert json.loads(df.loc[0, "versions"])["mpsensor"]
    rep = report(tmp_path / "r.jsonl", tmp_path / "rep", parquet=True)
    assert {"games.parquet", "targets.parquet"} <= {Path(f).name for f in rep.files}
    games = pd.read_parquet(tmp_path / "rep" / "games.parquet")
    targets = pd.read_parquet(tmp_path / "rep" / "targets.parquet")
    assert len(games) == 2 and len(targets) == 4
    assert set(targets["stage"]) <= {
        "unobserved",
        "seen",
        "partially_observed",
        "fully_observed",
        "pursued",
    }


# --------------------------------------------------------------------------
# the worst-case search


def test_targets_of_a_decision_vector():
    params = SweepSpec(v_target=((0.1, 0.1),)).games()[0]  # one speed: no speed variable
    assert (params.side, params.v_target_min) == (10.0, 0.1)
    t = targets_of([2.5, 0.0, 12.5, 0.3, 27.5, -0.2, 39.0, 0.0], params)
    assert [x.entry_point for x in t] == [(2.5, 0.0), (10.0, 2.5), (2.5, 10.0), (0.0, 1.0)]
    assert [round(x.heading, 6) for x in t] == [
        round(math.pi / 2, 6),
        round(math.pi + 0.3, 6),
        round(-math.pi / 2 - 0.2, 6),
        0.0,
    ]
    assert {x.speed for x in t} == {0.1} and [x.t0 for x in t] == [0.0, 5.0, 10.0, 15.0]
    free = SweepSpec(v_target=((0.1, 0.2),)).games()[0]  # (s, offset, speed) per target
    assert [x.speed for x in targets_of([2.5, 0.0, 0.15, 12.5, 0.3, 0.2], free)] == [0.15, 0.2]


def test_worst_case_search_is_seeded_and_keeps_its_budget(tmp_path):
    params = SweepSpec(n_sensors=(9,), dt=(0.5,), layout="theorem").games()[0]
    a = worst_case_search(params, maxiter=1, popsize=2, seeds=(3,))
    b = worst_case_search(params, maxiter=1, popsize=2, seeds=(3,))
    assert isinstance(a, WorstCaseResult)
    assert a.to_dict() == b.to_dict()  # deterministic
    assert a.budget == max(5, 2 * 3) * (1 + 1) and a.evaluations == a.budget
    assert a.status.value == "limit_reached"  # the whole budget was used
    assert a.ratio == pytest.approx(a.best["ratio"]) and a.ratio >= 0
    assert list(a.history) == sorted(a.history)  # the best so far never decreases
    # the reported game is the one it found: replaying its targets gives its ratio
    rec = play_game(a.params, targets_of(a.best["x"], a.params))
    if rec["terminated"]:
        assert rec["t_f"] / rec["t_u_corrected"] == pytest.approx(a.ratio)
    assert a.params.target_interval == params.target_interval  # the cell's timing
    verdicts = report([], tmp_path / "rep", worst_cases=[a.to_dict()])
    assert any(v.claim.startswith("worst case") for v in verdicts.verdicts)
    # the command line takes the search's JSON, a list of them, or benchmarks' bounds.json
    records = tmp_path / "r.jsonl"
    write_records(records, [play_game(a.params)])
    for i, data in enumerate((a.to_dict(), [a.to_dict()], {"worst_cases": [a.to_dict()]})):
        path = tmp_path / f"worst{i}.json"
        path.write_text(json.dumps(data))
        out = tmp_path / f"rep{i}"
        assert main(["report", str(records), "--out", str(out), "--worst-case", str(path)]) == 0
        assert "worst case" in (out / "report.md").read_text()
    (tmp_path / "bad.json").write_text("[1, 2]")
    assert (
        main(
            ["report", str(records), "--out", str(out), "--worst-case", str(tmp_path / "bad.json")]
        )
        == 2
    )


def test_worst_case_search_arguments():
    params = SweepSpec().games()[0]
    for kwargs, argument in (
        ({"maxiter": -1}, "maxiter"),
        ({"popsize": 1}, "popsize"),
        ({"seeds": (-1,)}, "seeds"),
        ({"seeds": 3}, "seeds"),
        ({"starts": 0}, "starts"),
        ({"workers": 0}, "workers"),
    ):
        with pytest.raises(InvalidArgumentError) as info:
            worst_case_search(params, **kwargs)
        assert info.value.argument == argument
    with pytest.raises(InvalidArgumentError) as info:
        worst_case_search({"side": 10.0})
    assert info.value.argument == "params"


def test_the_committed_archive_of_earlier_records_still_loads():
    """benchmarks/results holds records written with the stage "never_detected"
    and the durations ``*_time``: they load with the current names."""
    path = ROOT / "benchmarks" / "results"
    text = (path / "bounds_records_seeds30.jsonl").read_text()
    assert '"never_detected"' in text and '"capture_time"' in text  # the old format
    tt = target_table(load_records(path / "bounds_records_seeds30.jsonl"))
    assert set(tt["stage"]) <= {s.value for s in TargetStage} and "unobserved" in set(tt["stage"])
    assert "capture_duration" in tt.columns and "capture_time" not in tt.columns
    assert tt["capture_duration"].max() > 0


def test_a_rate_from_fewer_than_five_draws_is_flagged():
    """Two draws of four games, all holding: Korn & Graubard's t factor (z / t_1)^2 =
    0.024 leaves an effective sample of 0.048 and a lower bound near 0; the text
    says the draws bound it hardly at all (new-user review); five draws are not flagged."""
    from scipy import stats

    from mpsensor.stats import clustered_proportion
    from mpsensor.sweep.claims import FEW_CLUSTERS, rate_text

    two = clustered_proportion([4, 4], [4, 4], method="clopper_pearson")
    assert two.effective_trials == pytest.approx(2 * (1.959964 / stats.t.ppf(0.975, 1)) ** 2)
    assert two.low < 1e-30 and two.high == 1.0
    assert rate_text(two).endswith("; 2 draws bound it hardly at all")
    five = clustered_proportion([4] * FEW_CLUSTERS, [4] * FEW_CLUSTERS, method="clopper_pearson")
    assert "hardly" not in rate_text(five)


def test_t_f_vs_n_names_each_t_u_line_and_ticks_whole_sensors(study):
    """One legend entry per line with its M and motion (not "T_u corr." twice), and
    integer N ticks (new-user review)."""
    import matplotlib.pyplot as plt

    from mpsensor.sweep.figures import t_f_vs_n_figure

    rep, _ = study
    fig = t_f_vs_n_figure(rep.cells)
    try:
        for ax in fig.axes:
            labels = [t.get_text() for t in ax.get_legend().get_texts()]
            assert len(labels) == len(set(labels))
            assert any(x.startswith("T_u corr., M=") for x in labels)
            ticks = ax.get_xticks()
            assert all(float(t).is_integer() for t in ticks)
    finally:
        plt.close(fig)
