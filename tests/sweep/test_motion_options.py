"""The sweep's motion-parameter axis (``motion_options``, issue 22) and the motion study."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from mpsensor.errors import InvalidArgumentError
from mpsensor.sweep import GameParams, SweepSpec, load_sweep_spec, make_game, report
from mpsensor.sweep.motion_options import (
    normalise_options,
    options_label,
    options_problems,
    target_params,
)
from mpsensor.sweep.provenance import spec_hash
from mpsensor.sweep.records import GameRecord
from mpsensor.sweep.run import play_game

ROOT = Path(__file__).resolve().parents[2]


def _manoeuvre(**kw):
    return SweepSpec(target_motion="manoeuvre", n_targets=(2,), seeds=(3, 4), **kw)


# --------------------------------------------------------------------------
# validation


def _message(**kw) -> str:
    with pytest.raises(InvalidArgumentError) as err:
        SweepSpec(**kw)
    return str(err.value)


def test_an_unknown_key_names_the_field_and_lists_the_valid_ones():
    text = _message(target_motion="manoeuvre", motion_options=[{"rat": 0.1}])
    assert text.startswith("motion_options[0].rat: unknown parameter of motion 'manoeuvre'")
    for name in ("rate", "turn_sd", "max_turn_rate", "arc_step", "min_changes"):
        assert name in text
    assert "seed," not in text and "seed)" not in text


def test_seed_is_not_settable():
    text = _message(target_motion="manoeuvre", motion_options=[{"rate": 0.1}, {"seed": 5}])
    assert text.startswith("motion_options[1].seed: is not settable")


def test_values_are_checked_by_the_models_params():
    text = _message(target_motion="manoeuvre", motion_options=[{"rate": -1.0}])
    assert text == "motion_options[0].rate: must be >= 0, got -1.0"
    text = _message(target_motion="manoeuvre", motion_options=[{"rate": [1]}])
    assert text.startswith("motion_options[0].rate: must be a number")


def test_a_model_without_parameters_takes_none():
    text = _message(target_motion=["manoeuvre", "cross"], motion_options=[{"rate": 0.1}])
    assert 'motion "cross" takes no parameters' in text
    assert SweepSpec(target_motion="cross", motion_options=[{}]).n_games == 1


def test_the_axis_shape_is_checked():
    assert "non-empty list" in _message(target_motion="manoeuvre", motion_options=[])
    assert "must not repeat" in _message(target_motion="manoeuvre", motion_options=[{}, {}])
    assert "unknown key" in _message(
        blocks=[{"motion_option": [{"rate": 0.1}]}], target_motion="manoeuvre"
    )


def test_an_unregistered_motion_is_refused_by_name():
    assert _message(target_motion="nope").startswith("target_motion: must be one of ")


def test_normal_form():
    assert normalise_options({"turn_sd": 0.5, "rate": 0.05}) == (
        ("rate", 0.05),
        ("turn_sd", 0.5),
    )
    assert normalise_options(None) == normalise_options({}) == ()
    assert options_label((("rate", 0.05), ("turn_sd", 0.5))) == "rate0.05-turn_sd0.5"
    assert options_problems("manoeuvre", (("rate", 0.05),), "x") == []
    spec = SweepSpec(target_motion="manoeuvre", motion_options={"rate": 0.05})
    assert spec.motion_options == ((("rate", 0.05),),)


# --------------------------------------------------------------------------
# ids and games unchanged without the axis, different with it


def test_ids_and_spec_hashes_unchanged_without_the_axis():
    # ids of the docstring of game_id and hashes of the code before the key existed
    params = SweepSpec(n_targets=(3,), seeds=(7,), target_prior="restricted").games()[0]
    assert params.game_id == "L10-r2.5-k3-N9-M3-s7-612a0123"
    assert spec_hash(SweepSpec()) == "92290215b52f52fd"
    assert spec_hash(SweepSpec(n_sensors=(6, 9), seeds=(0, 1))) == "11eeb3740f728ebb"
    assert spec_hash(SweepSpec(motion_options=[{}])) == "92290215b52f52fd"
    plain = [g.game_id for g in _manoeuvre().games()]
    assert plain == [g.game_id for g in _manoeuvre(motion_options=[{}]).games()]
    assert plain[0].endswith("-manoeuvre-" + plain[0].rsplit("-", 1)[1])


def test_ids_differ_with_the_axis_and_say_the_options():
    spec = _manoeuvre(motion_options=[{}, {"rate": 0.05}, {"rate": 0.2, "turn_sd": 1.0}])
    ids = [g.game_id for g in spec.games()]
    assert len(set(ids)) == len(ids) == 6
    assert "-manoeuvre-rate0.05-" in ids[2] and "-manoeuvre-rate0.2-turn_sd1-" in ids[4]
    assert spec_hash(spec) != spec_hash(_manoeuvre())


def test_games_without_options_are_todays_games():
    # the path seed of target j is SeedSequence([seed, 3, j]) as before the axis
    (g,) = SweepSpec(target_motion="manoeuvre", n_targets=(2,), seeds=(11,)).games()
    for j, t in enumerate(make_game(g).targets):
        (expected,) = np.random.SeedSequence([11, 3, j]).generate_state(1)
        assert t.motion_params.seed == int(expected)
        assert t.motion_params.rate == 0.1  # ManoeuvreParams' default


def test_cells_with_one_seed_are_paired():
    spec = _manoeuvre(motion_options=[{"rate": 0.0}, {"rate": 0.2}])
    by_seed: dict[int, list] = {}
    for g in spec.games():
        by_seed.setdefault(g.seed, []).append(make_game(g))
    for a, b in by_seed.values():
        for ta, tb in zip(a.targets, b.targets, strict=True):
            assert ta.entry_point == tb.entry_point and ta.heading == tb.heading
            assert ta.speed == tb.speed and ta.t0 == tb.t0
            assert ta.motion_params.seed == tb.motion_params.seed
            assert (ta.motion_params.rate, tb.motion_params.rate) == (0.0, 0.2)
        # rate 0: no course change; rate 0.2: the same start, turns later
        ta, tb = a.targets[0], b.targets[0]
        assert len(ta.course_changes(0.0, 200.0, 10.0)) == 0
        first = tb.course_changes(0.0, 200.0, 10.0)
        assert len(first) > 0
        t = np.array([ta.t0, 0.5 * (ta.t0 + first[0])])
        assert np.allclose(ta.position(t), tb.position(t))


def test_target_params_of_a_model_without_a_seed_field():
    assert target_params("reflect", (), 1, 0) is None
    with pytest.raises(InvalidArgumentError):
        target_params("cross", (("rate", 1.0),), 1, 0)


# --------------------------------------------------------------------------
# records, files and the report


def test_records_round_trip():
    (g,) = _manoeuvre(motion_options=[{"rate": 0.05}]).subset(seeds=(3,), n_targets=(1,)).games()
    rec = play_game(g)
    assert rec["motion_options"] == {"rate": 0.05} and rec["error"] is None
    line = json.loads(json.dumps(rec))
    assert GameRecord.from_dict(line).to_dict() == line
    assert GameParams.from_dict(line) == g
    assert GameParams.from_dict(line).game_id == g.game_id
    old = {k: v for k, v in line.items() if k != "motion_options"}
    assert GameRecord.from_dict(old).motion_options is None
    with pytest.raises(InvalidArgumentError, match="record.motion_options"):
        GameRecord.from_dict({**line, "motion_options": 3})


def test_spec_file(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text(
        'target_motion = "manoeuvre"\nmotion_options = [{ rate = 0.05 }, { rate = 0.1 }]\n'
        "seeds = { count = 2 }\n"
    )
    spec = load_sweep_spec(path)
    assert spec.n_games == 4
    assert [dict(g.motion_options) for g in spec.games()][::2] == [{"rate": 0.05}, {"rate": 0.1}]
    path.write_text('target_motion = "manoeuvre"\nmotion_options = [{ ratee = 0.05 }]\n')
    with pytest.raises(InvalidArgumentError, match=r"motion_options\[0\]\.ratee: unknown"):
        load_sweep_spec(path)
    study = load_sweep_spec(ROOT / "problems" / "sweeps" / "motion_study.toml")
    assert study.n_games == 7500 and len(study.seeds) == 300


def test_report_forms_one_cell_per_option(tmp_path):
    spec = SweepSpec(
        target_motion="manoeuvre",
        motion_options=[{"rate": 0.0}, {"rate": 0.2}],
        n_sensors=(9,),
        seeds=(0, 1),
        dt=(0.5,),
    )
    records = [play_game(g) for g in spec.games()]
    rep = report(records, tmp_path / "rep")
    groups = sorted({c.group for c in rep.cells})
    assert len(groups) == 2
    assert any("rate=0.2" in g for g in groups) and any("rate=0 " in g + " " for g in groups)
    assert all(c.games == 2 for c in rep.cells)


# --------------------------------------------------------------------------
# the study, end to end


def _study():
    path = ROOT / "benchmarks" / "motion_study.py"
    spec = importlib.util.spec_from_file_location("motion_study", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_study_analysis_on_played_records():
    study = _study()
    spec = SweepSpec(
        target_motion="manoeuvre",
        motion_options=[{"rate": 0.0}, {"rate": 0.2}],
        n_sensors=(9, 10),
        seeds=(0, 1, 2),
        dt=(0.5,),
        target_prior="full",
        layout="theorem",
    )
    records = [play_game(g) for g in spec.games()]
    cells, answers = study.analyse(records, 9)
    assert [(c["label"], c["n_sensors"]) for c in cells] == [
        ("manoeuvre rate=0", 9),
        ("manoeuvre rate=0", 10),
        ("manoeuvre rate=0.2", 9),
        ("manoeuvre rate=0.2", 10),
    ]
    for c in cells:
        assert c["games"] == c["ess"] == 3
        assert c["ended"] + c["censored"] == 3
        exceed = sum(
            not (r["terminated"] and r["t_f"] <= r["t_u_corrected"])
            for r in records
            if r["n_sensors"] == c["n_sensors"] and r["motion_options"] == c["options"]
        )
        assert c["exceed_t_u"]["successes"] == exceed
    assert cells[0]["paired"] is None and cells[2]["paired"]["pairs"] == 3
    assert [a["label"] for a in answers] == ["manoeuvre rate=0", "manoeuvre rate=0.2"]
    for a in answers:
        assert a["holds_from"] is None or 9 <= a["holds_from"] <= 10
        assert a["not_worse_from"] is None or 9 <= a["not_worse_from"] <= 10
    assert answers[0]["not_worse_from"] == 9  # the baseline is not worse than itself
    assert cells[1]["vs_baseline_at_n_min"]["pairs"] == 3


@pytest.mark.slow
def test_study_runs_end_to_end(tmp_path):
    study = _study()
    args = ["--seeds", "2", "--values", "0,0.2", "--extra", "1", "--workers", "1"]
    assert study.main([*args, "--out", str(tmp_path)]) == 0
    out = json.loads((tmp_path / "motion_study_seeds2.json").read_text())
    assert out["games"] == 8 and out["failed"] == 0 and len(out["cells"]) == 4
    command = out["provenance"]["command"]  # _bench.provenance: interpreter, script, arguments
    assert "benchmarks/motion_study.py --seeds 2 --values 0,0.2" in command
    assert (tmp_path / "motion_study_seeds2.png").stat().st_size > 0
    lines = (tmp_path / "motion_study_records_seeds2.jsonl").read_text().splitlines()
    assert len(lines) == 8 and math.isfinite(json.loads(lines[0])["t_u_corrected"])
    assert dataclasses.is_dataclass(GameRecord.from_dict(json.loads(lines[0])))


# --------------------------------------------------------------------------
# a model registered later (as "evade" and "avoid" will be) works unchanged


@dataclasses.dataclass(frozen=True)
class _EvadeLikeParams:
    sensing_radius: float = 1.0
    turn: float = 0.5

    def __post_init__(self):
        if not self.sensing_radius > 0:
            from mpsensor.errors import Problem, ScenarioError

            raise ScenarioError([Problem("sensing_radius", self.sensing_radius, "must be > 0")])


@pytest.fixture
def evade_like():
    from mpsensor.scenario.motion import MOTIONS, Straight, register_motion

    class EvadeLike(Straight):
        Params = _EvadeLikeParams

    register_motion("test_evade_like", EvadeLike)
    try:
        yield "test_evade_like"
    finally:
        MOTIONS.pop("test_evade_like")


def test_a_later_model_with_params_works_unchanged(evade_like):
    spec = SweepSpec(
        target_motion=evade_like,
        motion_options=[{"sensing_radius": 2.0}, {"sensing_radius": 4.0}],
        seeds=(5,),
    )
    games = spec.games()
    assert [g.game_id.split("-")[6:8] for g in games] == [
        ["test_evade_like", "sensing_radius2"],
        ["test_evade_like", "sensing_radius4"],
    ]
    a, b = (make_game(g).targets[0] for g in games)
    assert (a.motion_params.sensing_radius, b.motion_params.sensing_radius) == (2.0, 4.0)
    assert a.entry_point == b.entry_point and a.heading == b.heading  # paired by seed
    (plain,) = SweepSpec(target_motion=evade_like).games()
    assert make_game(plain).targets[0].motion_params == _EvadeLikeParams()  # its defaults
    text = _message(target_motion=evade_like, motion_options=[{"radius": 2.0}])
    assert "(valid: sensing_radius, turn)" in text
    text = _message(target_motion=evade_like, motion_options=[{"sensing_radius": -1.0}])
    assert text == "motion_options[0].sensing_radius: must be > 0, got -1.0"
