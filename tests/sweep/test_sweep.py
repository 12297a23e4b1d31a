"""Tests of mpsensor.sweep: specs, games, the in-scope flag, per-target outcomes,
resume (after a real kill), executors, failures and the command line."""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import ROOT

from mpsensor.bounds import (
    Speeds,
    boundary_configuration,
    concentric_configuration,
    ell_max,
    n_ell,
    n_min,
    t_u,
    t_u_terms,
    total_coverage_count,
)
from mpsensor.cli import main
from mpsensor.errors import InvalidArgumentError
from mpsensor.scenario import (
    GameConfig,
    PolicyName,
    Scenario,
    Sensor,
    Target,
    TargetMotion,
    Workspace,
)
from mpsensor.sim import simulate
from mpsensor.sim.outcomes import TargetOutcome
from mpsensor.sweep import (
    GAME_RECORD_FIELDS,
    PARAM_KEYS,
    GameParams,
    GameRecord,
    SweepSpec,
    TargetFate,
    TargetRecord,
    TargetStage,
    game_id,
    layout_coverage,
    load_sweep_spec,
    make_game,
    play_game,
    read_record_dicts,
    run_sweep,
    target_records,
    theorem_n_range,
)

SMOKE = ROOT / "problems" / "sweeps" / "smoke.toml"
DEFAULT = ROOT / "problems" / "sweeps" / "default.toml"


def _strip(records):
    """Records without wall time and spec hash, sorted by game id (a resumed
    record keeps the spec hash of the sweep that played it)."""
    return sorted(
        ({k: v for k, v in r.items() if k not in ("wall_time", "spec_hash")} for r in records),
        key=lambda r: r["game_id"],
    )


@pytest.fixture(scope="module")
def smoke():
    return load_sweep_spec(SMOKE)


@pytest.fixture(scope="module")
def serial_records(smoke, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "full.jsonl"
    return run_sweep(smoke, executor="serial", out=out, progress=False), out


# --------------------------------------------------------------------------
# specs


def test_spec_files_load():
    smoke = load_sweep_spec(SMOKE)
    assert smoke.n_games == len(smoke.games()) == 8
    default = load_sweep_spec(DEFAULT)
    games = default.games()
    assert default.n_games == len(games)
    cells: dict[tuple, int] = {}
    for g in games:
        key = (g.side, g.radius, g.k, g.n_targets, g.target_motion, g.n_sensors)
        cells[key] = cells.get(key, 0) + 1
    assert min(cells.values()) >= 300  # the referee's games per cell
    pairs = {(g.side, g.radius) for g in games}
    assert len(pairs) >= 3
    assert any(not float(2 * s / r).is_integer() for s, r in pairs)  # 2L/r not an integer
    assert any(s / r >= 8 and ell_max(s, r) >= 2 for s, r in pairs)  # ell >= 2 is tested
    # k large enough that N_min is the k - 2 branch somewhere
    assert any(g.k - 2 > math.floor(2 * g.side / g.radius) + 1 for g in games)
    # every N from floor(2L/r) - 2 to N_ell + 2 in each (L, r, k, M)
    for side, radius, k, m, motion, _n in cells:
        ns = {
            n
            for (s, r, kk, mm, mo, n) in cells
            if (s, r, kk, mm, mo) == (side, radius, k, m, motion)
        }
        assert set(theorem_n_range(side, radius, k, m)) <= ns


def test_theorem_n_range_is_every_n_around_the_bound():
    for side, radius, k, m in (
        (10.0, 2.5, 3, 1),
        (10.0, 1.25, 3, 3),
        (10.0, 5.0, 8, 1),
        (10.0, 3.0, 4, 5),
    ):
        lo = max(1, math.floor(2 * side / radius) - 2)
        top = n_min(side, radius, k)
        if ell_max(side, radius) >= 1:
            top = max(top, n_ell(side, radius, k, m, ell_max(side, radius)))
        assert theorem_n_range(side, radius, k, m) == tuple(range(lo, top + 3))
    # N_2 = 24 for L = 10, r = 1.25: the ell = 2 rings are in the grid
    assert 24 in theorem_n_range(10.0, 1.25, 3, 1) and 26 in theorem_n_range(10.0, 1.25, 3, 1)


def test_spec_toml_forms_and_errors(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("k = 4\nseeds = { count = 3, start = 5 }\nv_target = [0.1, 0.2]\n")
    spec = load_sweep_spec(p)
    assert spec.seeds == (5, 6, 7) and spec.k == (4,) and spec.v_target == ((0.1, 0.2),)
    assert spec.target_motion == ("cross",) and spec.layout == ("ring",)  # the old defaults
    p.write_text("nonsense = 1\n")
    with pytest.raises(InvalidArgumentError, match="nonsense: unknown key") as info:
        load_sweep_spec(p)
    assert info.value.argument == "nonsense" and str(p) in info.value.__notes__[0]
    assert "did you mean" not in str(info.value)  # nothing is close to "nonsense"
    # a near miss names the key it resembles, at the top level, in a block and in seeds
    p.write_text("n_sensor = 3\nseeds = { count = 3, strat = 1 }\nblocks = [{ n_targts = 2 }]\n")
    with pytest.raises(InvalidArgumentError) as info:
        load_sweep_spec(p)
    text = str(info.value)
    assert "n_sensor: unknown key (allowed: side, radius" in text
    assert "(did you mean 'n_sensors'?), got 3" in text
    assert "seeds.strat: unknown key (allowed: count, start) (did you mean 'start'?), got 1" in text
    assert "blocks[0].n_targts: unknown key" in text and "(did you mean 'n_targets'?)" in text
    with pytest.raises(ValueError, match="k: must be >= 2"):
        SweepSpec(k=(1,))
    with pytest.raises(ValueError, match="t_max_factor"):
        SweepSpec(t_max_factor=None)


def test_spec_blocks_and_the_theorem_range(tmp_path):
    p = tmp_path / "b.toml"
    p.write_text(
        'n_sensors = "theorem"\nlayout = "theorem"\nseeds = { count = 2 }\n'
        "[[blocks]]\nradius = 2.5\nn_targets = [1, 3]\n"
        "[[blocks]]\nradius = 5.0\nk = 8\nseeds = { count = 1, start = 7 }\n"
    )
    spec = load_sweep_spec(p)
    games = spec.games()
    a = [g for g in games if g.radius == 2.5]
    b = [g for g in games if g.radius == 5.0]
    assert {g.n_sensors for g in a} == set(theorem_n_range(10.0, 2.5, 3, 1)) | set(
        theorem_n_range(10.0, 2.5, 3, 3)
    )
    assert len(a) == 2 * (
        len(theorem_n_range(10.0, 2.5, 3, 1)) + len(theorem_n_range(10.0, 2.5, 3, 3))
    )
    assert {g.seed for g in b} == {7} and {g.k for g in b} == {8}
    assert {g.n_sensors for g in b} == set(theorem_n_range(10.0, 5.0, 8, 1))
    assert spec.n_games == len(games) == len({g.game_id for g in games})
    assert all(g.layout == "theorem" for g in games)
    # seeds vary fastest within an N (the pairs of the McNemar test are adjacent)
    assert [g.seed for g in a[:4]] == [0, 1, 0, 1]
    # a game two blocks share is listed once
    twice = SweepSpec(blocks=({"k": 3}, {"k": (3, 4)}))
    assert twice.n_games == 2
    for text, argument in (
        ("[[blocks]]\nbogus = 1\n", "blocks[0].bogus"),
        ("[[blocks]]\nradius = -1.0\n", "blocks[0].radius"),
        ("[[blocks]]\nname = 'x'\n", "blocks[0].name"),
        ('target_motion = "teleport"\n', "target_motion"),
        ('layout = ["ring", "grid"]\n', "layout"),
        ('n_sensors = "some"\n', "n_sensors"),
        ("[[blocks]]\nseeds = { start = 1 }\n", "blocks[0].seeds.count"),
    ):
        p.write_text(text)
        with pytest.raises(InvalidArgumentError) as info:
            load_sweep_spec(p)
        assert info.value.argument == argument, text


def test_game_ids_deterministic_distinct_and_stable_for_old_specs():
    a, b = SweepSpec(seeds=(0, 1, 2)).games(), SweepSpec(seeds=(0, 1, 2)).games()
    assert [g.game_id for g in a] == [g.game_id for g in b]
    assert len({g.game_id for g in a}) == 3
    other = SweepSpec(seeds=(0,), target_interval=7.0).games()[0]
    assert other.game_id != a[0].game_id  # a fixed key changes the hash
    assert game_id(a[0]) == a[0].game_id
    # the id of a game of a spec written before target_motion / layout existed
    drop = ("target_motion", "layout", "game_id")
    old = GameParams.from_dict({k: v for k, v in a[0].to_dict().items() if k not in drop})
    assert game_id(old) == a[0].game_id == "L10-r2.5-k3-N9-M1-s0-" + a[0].game_id[-8:]
    assert old == a[0] and GameParams.from_dict(a[0].to_dict()) == a[0]
    reflect = dataclasses.replace(a[0], target_motion="reflect", game_id="")
    assert game_id(reflect) != a[0].game_id and "-reflect-" in game_id(reflect)
    theorem = SweepSpec(seeds=(0,), layout="theorem").games()[0]
    assert theorem.game_id != a[0].game_id


def test_issue_13_spec_audit_is_rejected_at_load(tmp_path, capsys):
    """dt = nan, radius = inf, seeds = {start = 0}: a one-line error, exit 2."""
    for text, argument in (
        ("dt = nan\n", "dt"),
        ("radius = inf\n", "radius"),
        ("seeds = { start = 0 }\n", "seeds.count"),
        ("seeds = { count = 10000000000 }\n", "seeds.count"),
    ):
        p = tmp_path / "audit.toml"
        p.write_text(text)
        with pytest.raises(InvalidArgumentError) as info:
            load_sweep_spec(p)
        assert info.value.argument == argument
        assert main(["sweep", str(p), "--out", str(tmp_path / "a.jsonl"), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and argument in err and "Traceback" not in err
        assert not (tmp_path / "a.jsonl").exists()


def test_spec_size_is_checked_before_the_grid_is_built():
    with pytest.raises(InvalidArgumentError, match="more than"):
        SweepSpec(seeds=tuple(range(1000)), n_sensors=tuple(range(1, 1001)), k=(3, 4))
    with pytest.raises(InvalidArgumentError, match="more than") as info:
        SweepSpec(n_sensors="theorem", k=(10**18,))  # N_min = k - 2: an endless range of N
    assert info.value.argument == "n_sensors"
    with pytest.raises(InvalidArgumentError, match="repeat") as info:
        SweepSpec(k=(3, 3))  # the same games twice
    assert info.value.argument == "k"


# --------------------------------------------------------------------------
# games and layouts


def test_make_game_layout_and_targets():
    side, radius = 10.0, 2.5
    tcc = total_coverage_count(side, radius)
    games = {
        g.n_sensors: g
        for g in SweepSpec(n_sensors=(6, tcc, 12), n_targets=(3,), seeds=(4,)).games()
    }
    small = make_game(games[6])
    np.testing.assert_allclose(
        small.positions, boundary_configuration(side, radius, 6, layout="paper")
    )
    big = make_game(games[12])
    ring = boundary_configuration(side, radius, layout="sides")
    np.testing.assert_allclose(big.positions[:tcc], ring)
    inner = big.positions[tcc:]
    assert inner.shape == (12 - tcc, 2) and np.all((inner >= 0) & (inner <= side))
    # common random numbers: the same targets for every N of a seed
    assert small.targets == big.targets == make_game(games[tcc]).targets
    for j, t in enumerate(big.targets):
        assert 0.1 <= t.speed <= 0.2 and math.isclose(t.t0, 5.0 * j)
    assert all(s.v_max == 1.0 and s.v_max > 0.2 for s in big.sensors)
    with pytest.raises(ValueError, match="v_pursuer_max"):
        make_game(SweepSpec(v_pursuer_max=(0.15,)).games()[0])


def test_theorem_layout_is_the_concentric_packing():
    g = SweepSpec(radius=(1.25,), n_sensors=(24,), layout="theorem").games()[0]
    np.testing.assert_allclose(make_game(g).positions, concentric_configuration(10.0, 1.25, 24))
    g = SweepSpec(radius=(1.25,), n_sensors=(14,), layout="theorem").games()[0]
    np.testing.assert_allclose(
        make_game(g).positions, boundary_configuration(10.0, 1.25, 14, layout="paper")
    )


def _mc_p_s2(positions, radius, side, n=20000, seed=3):
    """P_S^2 by direct Monte Carlo on chords (an implementation independent
    of mpsensor.coverage): entry uniform on the perimeter, heading uniform in
    the inward half-circle (the paper's model), the chord to the exit point,
    the number of disks the chord meets."""
    rng = np.random.default_rng(seed)
    s = rng.uniform(0, 4 * side, n)
    q = np.minimum((s // side).astype(int), 3)
    t = s - q * side
    entry = np.stack(
        [
            np.choose(q, [t, np.full(n, side), side - t, np.zeros(n)]),
            np.choose(q, [np.zeros(n), t, np.full(n, side), side - t]),
        ],
        axis=1,
    )
    normal = np.choose(q, [np.pi / 2, np.pi, -np.pi / 2, 0.0])
    th = normal + rng.uniform(-np.pi / 2, np.pi / 2, n)
    d = np.stack([np.cos(th), np.sin(th)], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(
            d[:, 0] > 0,
            (side - entry[:, 0]) / d[:, 0],
            np.where(d[:, 0] < 0, -entry[:, 0] / d[:, 0], np.inf),
        )
        ty = np.where(
            d[:, 1] > 0,
            (side - entry[:, 1]) / d[:, 1],
            np.where(d[:, 1] < 0, -entry[:, 1] / d[:, 1], np.inf),
        )
    length = np.minimum(tx, ty)
    hits = np.zeros(n, dtype=int)
    for p in np.asarray(positions):
        w = p - entry
        u = np.clip(np.sum(w * d, axis=1), 0, length)
        closest = entry + u[:, None] * d
        hits += np.linalg.norm(closest - p, axis=1) <= radius
    return float(np.mean(hits >= 2)), float(np.std(hits >= 2) / math.sqrt(n))


@pytest.mark.parametrize(("radius", "n"), [(2.5, 7), (3.0, 7), (2.5, 8), (3.0, 8)])
def test_layout_coverage_against_an_independent_monte_carlo(radius, n):
    g = SweepSpec(radius=(radius,), n_sensors=(n,), layout="theorem").games()[0]
    cov = layout_coverage(g)
    pos = make_game(g).positions
    mc, se = _mc_p_s2(pos, radius, 10.0)
    assert abs(cov.p_s2 - mc) < 4 * se + 1e-3
    assert cov.total == (n == 8)  # total_coverage_count(10, r) = 8 for both radii
    if cov.total:
        assert cov.p_s2 == 1.0 and mc == 1.0


def test_target_motion_reaches_the_target_record():
    params = SweepSpec(target_motion="reflect", n_targets=(2,)).games()[0]
    game = make_game(params)
    assert [t.motion for t in game.targets] == [TargetMotion.REFLECT] * 2
    cross = make_game(SweepSpec(n_targets=(2,)).games()[0])
    assert [t.motion for t in cross.targets] == [TargetMotion.CROSS] * 2
    assert [t.entry_point for t in cross.targets] == [t.entry_point for t in game.targets]


# --------------------------------------------------------------------------
# per-target outcomes


def test_target_records_are_the_simulators_outcomes():
    sc = Scenario(
        Workspace(10.0),
        (Sensor((1.0, 5.0), 1.0, v_max=1.0, omega_max=2.0),),
        (Target((0.0, 5.0), 0.0, 0.5), Target((0.0, 2.0), 0.0, 0.5, t0=1.0)),
        k=3,
    )
    outcomes = (
        TargetOutcome(0, "captured", "pursued", 0.0, 9.0, (0.5, 2.5, 4.0), 4.0, 4.0, 9.0, 0, 0, 3),
        TargetOutcome(1, "escaped", "seen", 1.0, 21.0, (1.5,), k=3),
    )
    fake = SimpleNamespace(scenario=sc, summary=SimpleNamespace(outcomes=outcomes))
    a, b = target_records(fake)
    assert (a.fate, a.stage) == (TargetFate.CAPTURED, TargetStage.PURSUED)
    assert (a.t_detect_1, a.t_detect_2, a.t_detect_k, a.t_fully_observed) == (0.5, 2.5, 4.0, 4.0)
    assert (a.detect_duration, a.observe_duration, a.capture_duration) == (2.5, 1.5, 5.0)
    assert (b.fate, b.stage, b.t_detect_2, b.t_capture, b.t_end) == (
        TargetFate.ESCAPED,
        TargetStage.SEEN,
        None,  # NaN in the simulator's record
        None,
        21.0,
    )
    assert b.speed == 0.5 and b.n_detection_times == 1
    with pytest.raises(InvalidArgumentError):
        target_records(SimpleNamespace(scenario=sc, summary=SimpleNamespace(outcomes=outcomes[:1])))


def test_simultaneous_detections_count_once():
    """An entry point inside two disks: two detections at one instant are one
    distinct detection time (sec. 2); the target leaves S seen once."""
    sensors = (
        Sensor((0.5, 4.4), 1.0, v_max=1.0, omega_max=2.0),
        Sensor((0.5, 5.6), 1.0, v_max=1.0, omega_max=2.0),
    )
    sc = Scenario(Workspace(10.0), sensors, (Target((0.0, 5.0), 0.0, 0.5),), k=3)
    res = simulate(sc, GameConfig(dt=0.25, t_max=30.0))
    assert len(res.events_of("detect")) == 2  # both sensors at t = 0
    (o,) = target_records(res)
    assert o.n_detection_times == 1 and o.t_detect_1 == 0.0 and o.t_detect_2 is None
    assert (o.fate, o.stage) == (TargetFate.ESCAPED, TargetStage.SEEN)
    assert o.t_end == pytest.approx(20.0)


def test_reflecting_targets_never_escape():
    spec = SweepSpec(
        n_sensors=(6, 9), n_targets=(3,), seeds=(0, 1), target_motion="reflect", layout="theorem"
    )
    for r in spec.games():
        rec = play_game(r)
        assert rec["error"] is None and rec["escapes"] == 0
        assert {t["fate"] for t in rec["targets"]} <= {"captured", "inside"}
        # in scope: targets stay in S and the layout covers (N = 9 >= 8, not N = 6)
        assert rec["premise"] == (r.n_sensors == 9) == rec["total_coverage"]
        if not rec["terminated"]:
            assert {t["fate"] for t in rec["targets"]} >= {"inside"}


def test_target_records_of_earlier_files_read_with_the_new_names():
    """Records written before the vocabulary was unified: the stage
    "never_detected" reads as "unobserved", the old duration keys are dropped
    (derived, recomputed as ``*_duration``)."""
    old = {
        "target": 0,
        "fate": "escaped",
        "stage": "never_detected",
        "speed": 0.1,
        "t_entry": 0.0,
        "t_end": 20.0,
        "detect_time": None,
        "observe_time": None,
        "capture_time": None,
    }
    rec = TargetRecord.from_dict(old)
    assert rec.stage is TargetStage.UNOBSERVED and rec.fate is TargetFate.ESCAPED
    new = rec.to_dict()
    assert new["stage"] == "unobserved" and "capture_time" not in new
    assert new["capture_duration"] is None and TargetRecord.from_dict(new) == rec
    with pytest.raises(InvalidArgumentError, match="target.stage"):
        TargetRecord.from_dict({**old, "stage": "lost"})


def test_target_records_of_a_real_game():
    """The simulator's doctest game: three detections along the track."""
    sensors = tuple(Sensor((x, 5.0), 1.0, v_max=1.0, omega_max=2.0) for x in (2.0, 4.0, 6.0))
    sc = Scenario(Workspace(10.0), sensors, (Target((0.0, 5.5), 0.0, 0.5),), k=3)
    res = simulate(sc, GameConfig(dt=0.1, t_max=20.0))
    (o,) = target_records(res)
    detections = sorted({e.time for e in res.events_of("detect")})
    assert o.fate is TargetFate.CAPTURED and o.stage is TargetStage.PURSUED
    assert [o.t_detect_1, o.t_detect_2, o.t_detect_k] == detections[:3]
    assert o.t_fully_observed == detections[2]
    assert o.t_capture == pytest.approx(res.end_time)
    assert o.t_pursuit == res.events_of("pursue")[0].time


def test_play_game_record_bounds_and_outcome():
    g = SweepSpec(n_sensors=(9,), n_targets=(3,), seeds=(1,), layout="theorem").games()[0]
    r = play_game(g)
    assert r["error"] is None and set(r) == set(GAME_RECORD_FIELDS)
    speeds = dict(v_target_min=0.1, v_target_mean=0.15, v_pursuer_mean=1.0, v_pursuer_max=1.0)
    terms = t_u_terms(10.0, 2.5, 3, 3, 9, Speeds(**speeds))
    printed = t_u_terms(10.0, 2.5, 3, 3, 9, Speeds(**speeds), as_printed=True)
    assert (r["n_min"], r["n_min_exception"]) == (9, 8)
    assert r["t_u_corrected"] == terms.total and r["t_u_printed"] == printed.total
    assert r["t_d_bound"] == terms.detect and r["t_o_bound"] == terms.observe
    assert r["t_c_bound"] == terms.capture_first + terms.capture_rest
    assert r["t_c_bound_printed"] == printed.capture_first + printed.capture_rest
    assert (r["p_s2"], r["total_coverage"], r["premise"]) == (1.0, True, False)  # cross
    assert r["t_last_entry"] == 10.0 and len(r["targets"]) == 3
    speeds_drawn = [t.speed for t in make_game(g).targets]
    assert [t["speed"] for t in r["targets"]] == speeds_drawn
    if r["terminated"]:
        assert r["t_f_from_last_entry"] == pytest.approx(r["t_f"] - 10.0)
    real = t_u(
        10.0,
        2.5,
        3,
        3,
        9,
        Speeds(
            min(speeds_drawn),
            float(np.mean(speeds_drawn)),
            min(1.0, r["v_pursuer_realised"]),
            1.0,
        ),
    )
    assert r["t_u_realised"] == pytest.approx(real)
    assert 0 < r["v_pursuer_realised"] <= 1.0 + 1e-9
    for t in r["targets"]:
        if t["t_detect_2"] is not None:
            assert t["detect_duration"] == pytest.approx(t["t_detect_2"] - t["t_entry"])
    assert GameRecord.from_dict(r).to_dict() == r


# --------------------------------------------------------------------------
# resume


def test_resume_after_crash_mid_line(serial_records, tmp_path):
    full, full_path = serial_records
    lines = full_path.read_text().splitlines(keepends=True)
    assert len(lines) == 8
    crashed = tmp_path / "crashed.jsonl"
    # killed while writing the 4th record: 3 full lines and half a line
    crashed.write_text("".join(lines[:3]) + lines[3][: len(lines[3]) // 2])
    assert len(read_record_dicts(crashed)) == 3
    resumed = run_sweep(load_sweep_spec(SMOKE), executor="serial", out=crashed, progress=False)
    assert _strip(resumed) == _strip(full)
    on_disk = [json.loads(x) for x in crashed.read_text().splitlines()]
    ids = [r["game_id"] for r in on_disk]
    assert len(ids) == len(set(ids)) == 8
    assert _strip(on_disk) == _strip(full)
    # the 3 records written before the crash were kept, not replayed
    assert [json.loads(x)["wall_time"] for x in lines[:3]] == [r["wall_time"] for r in on_disk[:3]]


def test_resume_after_a_real_kill_loses_nothing(tmp_path):
    """SIGKILL a running `mpsensor sweep` mid-run, then resume: the same
    records as an uninterrupted run, the ones written before the kill kept."""
    spec_path = tmp_path / "kill.toml"
    spec_path.write_text(SMOKE.read_text().replace("seeds = [0, 1]", "seeds = { count = 6 }"))
    spec = load_sweep_spec(spec_path)
    assert spec.n_games == 24
    full = run_sweep(spec, executor="serial", out=tmp_path / "full.jsonl", progress=False)
    out = tmp_path / "killed.jsonl"
    cmd = [sys.executable, "-m", "mpsensor.cli", "sweep", str(spec_path), "--out", str(out)]
    proc = subprocess.Popen([*cmd, "--workers", "1", "--quiet"], cwd=ROOT, start_new_session=True)
    deadline = time.monotonic() + 900  # a backstop only: the loop ends at the 2nd record
    while time.monotonic() < deadline:
        if out.exists() and len(out.read_text().splitlines()) >= 2:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its pool worker
    proc.wait()
    before = read_record_dicts(out)
    assert 2 <= len(before) < 24  # killed mid-run
    assert subprocess.run([*cmd, "--workers", "1", "--quiet"], cwd=ROOT).returncode == 0
    after = read_record_dicts(out)
    assert _strip(after) == _strip(full)
    kept = {r["game_id"]: r["wall_time"] for r in before}
    assert all(r["wall_time"] == kept[r["game_id"]] for r in after if r["game_id"] in kept)


def test_resume_after_partial_spec_then_rerun_is_noop(smoke, serial_records, tmp_path):
    full, _ = serial_records
    out = tmp_path / "part.jsonl"
    part = run_sweep(smoke.subset(seeds=(0,)), executor="serial", out=out, progress=False)
    assert len(part) == 4
    resumed = run_sweep(smoke, executor="serial", out=out, progress=False)
    assert _strip(resumed) == _strip(full)
    before = out.read_text()
    again = run_sweep(smoke, executor="serial", out=out, progress=False)
    assert out.read_text() == before and _strip(again) == _strip(full)
    # resume=False starts over
    fresh = run_sweep(smoke.subset(seeds=(1,)), executor="serial", out=out, resume=False)
    assert len(fresh) == 4 and len(out.read_text().splitlines()) == 4


# --------------------------------------------------------------------------
# executors


def test_local_pool_and_dask_match_serial(smoke, serial_records, tmp_path):
    distributed = pytest.importorskip("distributed")
    full, _ = serial_records
    local = run_sweep(smoke, out=tmp_path / "local.jsonl", workers=2, progress=False)
    assert _strip(local) == _strip(full)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            via_client = run_sweep(smoke, executor=client, out=tmp_path / "d1.jsonl")
            # executor="dask" picks up the running client (distributed.get_client)
            via_name = run_sweep(smoke, executor="dask", out=tmp_path / "d2.jsonl")
    assert _strip(via_client) == _strip(local) == _strip(via_name)
    assert all(r["versions"]["casadi"] and r["versions"]["mpsensor"] for r in local)


def test_wrong_scheduler_is_one_line_exit_2_within_seconds(tmp_path, capsys):
    argv = ["sweep", str(SMOKE), "--out", str(tmp_path / "x.jsonl"), "--quiet"]
    argv += ["--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1"]
    # the first call imports distributed and the sweep's modules: 0.6 s of CPU,
    # 14 s of wall time at load 13; the second times the connection alone (1 s
    # allowed; distributed's own default is 30 s)
    assert main(argv) == 2
    assert capsys.readouterr().err.count("\n") == 1
    t0 = time.perf_counter()
    code = main(argv)
    assert code == 2 and time.perf_counter() - t0 < 10
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--scheduler" in err and "Traceback" not in err
    assert (
        main(["sweep", str(SMOKE), "--out", str(tmp_path / "x.jsonl"), "--scheduler", "a::b"]) == 2
    )
    assert "--scheduler" in capsys.readouterr().err


# --------------------------------------------------------------------------
# failures


def test_failing_game_is_recorded(tmp_path):
    spec = SweepSpec(n_sensors=(9,), v_target=((0.1, 0.2),), v_pursuer_max=(0.15, 1.0), seeds=(0,))
    with pytest.warns(RuntimeWarning, match="1 of 2 games failed"):
        recs = run_sweep(spec, executor="serial", out=tmp_path / "f.jsonl", progress=False)
    assert len(recs) == 2 and len(read_record_dicts(tmp_path / "f.jsonl")) == 2
    bad = [r for r in recs if r["v_pursuer_max"] == 0.15][0]
    good = [r for r in recs if r["v_pursuer_max"] == 1.0][0]
    assert bad["error"].startswith("InvalidArgumentError: v_pursuer_max: must be > v_target_max")
    assert bad["terminated"] is None
    assert good["error"] is None and isinstance(good["terminated"], bool)


class _BrokenExecutor(cf.Executor):
    """An executor whose every task fails before the game runs (e.g. a killed worker)."""

    def submit(self, fn, /, *args, **kwargs):
        fut: cf.Future = cf.Future()
        fut.set_exception(RuntimeError("worker died"))
        return fut


def test_executor_failure_is_recorded(tmp_path):
    spec = SweepSpec(seeds=(0, 1))
    with pytest.warns(RuntimeWarning, match="2 of 2 games failed"):
        recs = run_sweep(spec, executor=_BrokenExecutor(), out=tmp_path / "b.jsonl", progress=False)
    assert [r["error"] for r in recs] == ["RuntimeError: worker died"] * 2


def test_sweep_out_a_directory_is_an_argument_error(tmp_path, capsys):
    with pytest.raises(InvalidArgumentError) as info:
        run_sweep(SweepSpec(), out=tmp_path, executor="serial", progress=False)
    assert info.value.argument == "out"
    assert main(["sweep", str(SMOKE), "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--out: must be a file, not a folder" in err and err.count("\n") == 1


# --------------------------------------------------------------------------
# records


def test_game_record_round_trip_and_types(serial_records):
    full, _ = serial_records
    for rec in full:
        assert set(rec) == set(GAME_RECORD_FIELDS)
        assert GameRecord.from_dict(rec).to_dict() == rec
    params = load_sweep_spec(SMOKE).games()[0]
    failed = GameRecord.failed(params, RuntimeError("worker died")).to_dict()
    # a game that did not run has every field but t_max_used (as on disk before)
    assert set(failed) == set(GAME_RECORD_FIELDS) - {"t_max_used"}
    assert failed["error"] == "RuntimeError: worker died" and failed["terminated"] is None
    assert GameRecord.from_dict(failed).to_dict() == failed
    assert GameRecord.from_dict({"game_id": "g"}).terminated is None
    with pytest.raises(InvalidArgumentError) as info:
        GameRecord.from_dict({**full[0], "bogus": 1})
    assert info.value.argument == "record.bogus"
    with pytest.raises(InvalidArgumentError) as info:
        GameRecord.from_dict({**full[0], "n_sensors": "a"})
    assert info.value.argument == "record.n_sensors"


def test_report_does_not_import_the_runner():
    """No sweep <-> report cycle: the report, the spec and the records load alone."""
    code = (
        "import sys\n"
        "import mpsensor.sweep.reporting, mpsensor.sweep.spec, mpsensor.sweep.records\n"
        "bad = [m for m in ('mpsensor.sweep.run', 'mpsensor.sim.engine') if m in sys.modules]\n"
        "assert not bad, bad\n"
        "from mpsensor.sweep import report, SweepSpec\n"
        "assert 'mpsensor.sweep.run' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_every_public_name_resolves():
    import mpsensor.sweep as sweep

    for name in sweep.__all__:
        assert getattr(sweep, name) is not None
    assert set(sweep.__all__) <= set(dir(sweep))
    with pytest.raises(AttributeError, match="nope"):
        sweep.nope  # noqa: B018


def test_leaves_do_not_import_their_package():
    import ast

    for leaf in (ROOT / "mpsensor" / "sweep").glob("*.py"):
        if leaf.name == "__init__.py":
            continue
        tree = ast.parse(leaf.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                assert node.module != "mpsensor.sweep", leaf.name
                allowed = ("run.py", "worst.py", "replay.py")
                assert node.module != "mpsensor.sweep.run" or leaf.name in allowed, leaf.name


# --------------------------------------------------------------------------
# argument errors


@pytest.mark.parametrize(
    ("field", "value", "argument", "rule"),
    [
        ("side", (-1.0,), "side", "must be > 0"),
        ("radius", ("a",), "radius", "must be a list of numbers"),
        ("k", (1,), "k", "must be >= 2"),
        ("n_sensors", (0,), "n_sensors", "must be >= 1"),
        ("n_targets", (1.5,), "n_targets", "must be a list of integers"),
        ("v_target", ((0.2, 0.1),), "v_target[0]", "0 < min <= max"),
        ("v_target", ((0.1, 0.2), (0.1, 0.2, 0.3)), "v_target[1]", "pair"),
        ("v_target", (), "v_target", "must not be empty"),
        ("v_target", 0.1, "v_target", "list of [min, max] pairs"),
        ("v_pursuer_max", (0.0,), "v_pursuer_max", "must be > 0"),
        ("omega_max", (float("nan"),), "omega_max", "finite"),
        ("dt", (-0.25,), "dt", "must be > 0"),
        ("t_max", (0.0,), "t_max", "must be > 0"),
        ("target_motion", ("cross", "warp"), "target_motion", "must be one of"),
        ("layout", (), "layout", "must not be empty"),
        ("seeds", (-1,), "seeds", "must be >= 0"),
        ("seeds", (), "seeds", "must not be empty"),
        ("t_max_factor", None, "t_max_factor", "when t_max is empty"),
        ("t_max_factor", -2.0, "t_max_factor", "must be > 0"),
        ("target_interval", -1.0, "target_interval", "must be >= 0"),
        ("heading_spread", 2.0, "heading_spread", "(0, pi/2]"),
        ("capture_radius", 0.0, "capture_radius", "must be > 0"),
        ("capture_timeframe", -0.1, "capture_timeframe", "must be >= 0"),
        ("replan_interval", 0, "replan_interval", "must be > 0"),
        ("blocks", ({},), "blocks[0]", "non-empty table"),
        ("blocks", 3, "blocks", "list of tables"),
        ("name", 3, "name", "must be a string"),
    ],
)
def test_bad_spec_field_names_it(field, value, argument, rule):
    with pytest.raises(InvalidArgumentError) as info:
        SweepSpec(**{field: value})
    assert info.value.argument == argument and rule in info.value.problems[0].rule


def test_spec_lists_every_bad_field_and_file_errors(tmp_path):
    with pytest.raises(InvalidArgumentError) as info:
        SweepSpec(k=(1,), dt=(-1.0,), heading_spread=0.0)
    assert [p.path for p in info.value.problems] == ["k", "dt", "heading_spread"]
    p = tmp_path / "s.toml"
    for text, argument in (
        ("seeds = { count = 0 }\n", "seeds.count"),
        ("seeds = { start = 2 }\n", "seeds.count"),
        ("seeds = { count = 2, step = 3 }\n", "seeds.step"),
        ("k = [1]\nbogus = 2\n", "bogus"),
        ("k = [\n", "path"),
    ):
        p.write_text(text)
        with pytest.raises(InvalidArgumentError) as info:
            load_sweep_spec(p)
        assert info.value.argument == argument, text
    with pytest.raises(InvalidArgumentError, match="missing.toml") as info:
        load_sweep_spec(tmp_path / "missing.toml")
    assert info.value.argument == "path"


def test_bad_run_arguments_name_them(tmp_path):
    out = tmp_path / "r.jsonl"
    for kwargs, argument in (
        ({"spec": "smoke.toml"}, "spec"),
        ({"spec": SweepSpec(), "executor": "threads"}, "executor"),
        ({"spec": SweepSpec(), "executor": object()}, "executor"),
        ({"spec": SweepSpec(), "workers": 0}, "workers"),
    ):
        with pytest.raises(InvalidArgumentError) as info:
            run_sweep(out=out, progress=False, **kwargs)
        assert info.value.argument == argument
    assert not out.exists()
    with pytest.raises(InvalidArgumentError) as info:
        make_game(SweepSpec(v_pursuer_max=(0.15,)).games()[0])
    assert info.value.argument == "v_pursuer_max"


# --------------------------------------------------------------------------
# command line


def test_cli_sweep_and_report(tmp_path, capsys):
    spec = tmp_path / "tiny.toml"
    spec.write_text("name = 'tiny'\nn_sensors = [9]\nn_targets = [1]\nseeds = [0]\n")
    out = tmp_path / "r.jsonl"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "1 games" in text and "in scope (targets stay in S, layout totally covers)" in text
    assert "premise" not in text  # the archive key, not a word of the summary
    assert len(read_record_dicts(out)) == 1
    assert main(["report", str(out), "--out", str(tmp_path / "rep"), "--parquet"]) == 0
    text = capsys.readouterr().out
    assert "report.md" in text and "games.parquet" in text and "termination" in text
    assert "in scope: targets stay in S, layout totally covers" in text and "premise" not in text
    assert main(["sweep", str(tmp_path / "missing.toml"), "--out", str(out)]) == 2
    assert "missing.toml" in capsys.readouterr().err


def test_cli_report_audit_cases(tmp_path, capsys):
    """Issue 13: report on a missing file, or on malformed records: exit 2, one line."""
    cases = {
        "missing.jsonl": None,
        "bad_type.jsonl": '{"game_id": "x", "n_sensors": "a"}\n',
        "no_fields.jsonl": '{"game_id": "x"}\n',
        "not_json.jsonl": 'garbage\n{"game_id": "x"}\n',
        "no_id.jsonl": '{"n_sensors": 3}\n',
    }
    for name, text in cases.items():
        path = tmp_path / name
        if text is not None:
            path.write_text(text)
        assert main(["report", str(path), "--out", str(tmp_path / "rep")]) == 2, name
        err = capsys.readouterr().err
        assert err.startswith("mpsensor report: error:") and err.count("\n") == 1, err
        assert "Traceback" not in err
    good = tmp_path / "good.jsonl"
    good.write_text('{"game_id": "x", "error": "RuntimeError: worker died"}\n')
    assert (
        main(["report", str(good), "--out", str(tmp_path / "rep"), "--worst-case", "nope.json"])
        == 2
    )
    assert "--worst-case" in capsys.readouterr().err


def test_game_params_record_builds_the_game_config():
    """One game's parameters: a frozen record whose dict is the first keys of its
    record, which builds the game's GameConfig."""
    p = SweepSpec(n_sensors=(9,), dt=(0.5,), t_max=(40.0,), capture_radius=0.3).games()[0]
    assert isinstance(p, GameParams) and list(p.to_dict()) == [*PARAM_KEYS, "game_id"]
    cfg = p.game_config()
    assert (cfg.dt, cfg.t_max, cfg.capture_radius, cfg.seed) == (0.5, 40.0, 0.3, 0)
    assert cfg.policy is PolicyName.REWARD and p.game_config(12.0).t_max == 12.0
    # the record's fields start with the parameters, in order
    assert GAME_RECORD_FIELDS[1 : 1 + len(PARAM_KEYS)] == PARAM_KEYS
    assert GameParams.from_dict(play_game(p)) == p
    q = SweepSpec(n_sensors=(9,)).games()[0]  # t_max = t_max_factor * T_u
    with pytest.raises(InvalidArgumentError, match="t_max"):
        q.game_config()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.seed = 1  # type: ignore[misc]
