"""Tests of mpsensor.sweep: specs, random games, resume, executors, failures, report."""

from __future__ import annotations

import concurrent.futures as cf
import json
import math
from pathlib import Path

import numpy as np
import pytest

from mpsensor.bounds import boundary_configuration, total_coverage_count
from mpsensor.cli import main
from mpsensor.sweep import (
    SweepSpec,
    game_id,
    load_records,
    load_sweep_spec,
    make_game,
    report,
    run_sweep,
)

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "problems" / "sweeps" / "smoke.toml"


def _strip(records):
    """Records without wall time, sorted by game id."""
    return sorted(
        ({k: v for k, v in r.items() if k != "wall_time"} for r in records),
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
# specs and games


def test_spec_files_load():
    smoke = load_sweep_spec(SMOKE)
    assert smoke.n_games == len(smoke.games()) == 8
    default = load_sweep_spec(ROOT / "problems" / "sweeps" / "default.toml")
    assert default.k == (3, 4) and default.n_targets == (1, 3, 5)
    assert len(default.seeds) >= 20
    assert min(default.n_sensors) < 9 < max(default.n_sensors)  # around N_min = 9


def test_spec_toml_forms_and_errors(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("k = 4\nseeds = { count = 3, start = 5 }\nv_target = [0.1, 0.2]\n")
    spec = load_sweep_spec(p)
    assert spec.seeds == (5, 6, 7) and spec.k == (4,) and spec.v_target == ((0.1, 0.2),)
    p.write_text("nonsense = 1\n")
    with pytest.raises(ValueError, match="unknown keys"):
        load_sweep_spec(p)
    with pytest.raises(ValueError, match="k: must be >= 2"):
        SweepSpec(k=(1,))
    with pytest.raises(ValueError, match="t_max_factor"):
        SweepSpec(t_max_factor=None)


def test_game_ids_deterministic_and_distinct():
    a, b = SweepSpec(seeds=(0, 1, 2)).games(), SweepSpec(seeds=(0, 1, 2)).games()
    assert [g["game_id"] for g in a] == [g["game_id"] for g in b]
    assert len({g["game_id"] for g in a}) == 3
    other = SweepSpec(seeds=(0,), target_interval=7.0).games()[0]
    assert other["game_id"] != a[0]["game_id"]  # a fixed key changes the hash
    assert game_id(a[0]) == a[0]["game_id"]


def test_make_game_layout_and_targets():
    side, radius = 10.0, 2.5
    tcc = total_coverage_count(side, radius)
    games = {
        g["n_sensors"]: g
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


# --------------------------------------------------------------------------
# resume


def test_resume_after_crash_mid_line(serial_records, tmp_path):
    full, full_path = serial_records
    lines = full_path.read_text().splitlines(keepends=True)
    assert len(lines) == 8
    crashed = tmp_path / "crashed.jsonl"
    # killed while writing the 4th record: 3 full lines and half a line
    crashed.write_text("".join(lines[:3]) + lines[3][: len(lines[3]) // 2])
    assert len(load_records(crashed)) == 3
    resumed = run_sweep(load_sweep_spec(SMOKE), executor="serial", out=crashed, progress=False)
    assert _strip(resumed) == _strip(full)
    on_disk = [json.loads(x) for x in crashed.read_text().splitlines()]
    ids = [r["game_id"] for r in on_disk]
    assert len(ids) == len(set(ids)) == 8
    assert _strip(on_disk) == _strip(full)
    # the 3 records written before the crash were kept, not replayed
    assert [json.loads(x)["wall_time"] for x in lines[:3]] == [r["wall_time"] for r in on_disk[:3]]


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


# --------------------------------------------------------------------------
# failures


def test_failing_game_is_recorded(tmp_path):
    spec = SweepSpec(n_sensors=(9,), v_target=((0.1, 0.2),), v_pursuer_max=(0.15, 1.0), seeds=(0,))
    recs = run_sweep(spec, executor="serial", out=tmp_path / "f.jsonl", progress=False)
    assert len(recs) == 2 and len(load_records(tmp_path / "f.jsonl")) == 2
    bad = [r for r in recs if r["v_pursuer_max"] == 0.15][0]
    good = [r for r in recs if r["v_pursuer_max"] == 1.0][0]
    assert bad["error"].startswith("ValueError: v_pursuer_max") and bad["terminated"] is None
    assert good["error"] is None and isinstance(good["terminated"], bool)


class _BrokenExecutor(cf.Executor):
    """An executor whose every task fails before the game runs (e.g. a killed worker)."""

    def submit(self, fn, /, *args, **kwargs):
        fut: cf.Future = cf.Future()
        fut.set_exception(RuntimeError("worker died"))
        return fut


def test_executor_failure_is_recorded(tmp_path):
    spec = SweepSpec(seeds=(0, 1))
    recs = run_sweep(spec, executor=_BrokenExecutor(), out=tmp_path / "b.jsonl", progress=False)
    assert [r["error"] for r in recs] == ["RuntimeError: worker died"] * 2


# --------------------------------------------------------------------------
# report


def _record(n, terminated, t_f=None, *, k=3, m=1, error=None):
    return {
        "game_id": f"g{n}-{terminated}-{t_f}-{k}-{m}-{error}",
        "side": 10.0,
        "radius": 2.5,
        "k": k,
        "n_sensors": n,
        "n_targets": m,
        "v_target_min": 0.1,
        "v_target_max": 0.2,
        "v_pursuer_max": 1.0,
        "n_min": 9,
        "terminated": None if error else terminated,
        "t_f": t_f if terminated else None,
        "t_u_corrected": 100.0,
        "t_u_printed": 50.0,
        "error": error,
    }


def test_report_fractions_and_files(tmp_path):
    records = [
        _record(9, True, 20.0),
        _record(9, True, 40.0),
        _record(9, False),
        _record(12, True, 60.0),
        _record(6, False),
        _record(6, False),
        _record(6, True, 80.0),
        _record(6, False, k=4),
        _record(9, None, error="ValueError: boom"),
    ]
    res = report(records, tmp_path / "rep")
    a = res["answers"]
    assert a["games"] == 9 and a["errors"] == 1
    assert a["games_n_ge_n_min"] == 4 and a["terminated_n_ge_n_min"] == 3
    assert a["fraction_terminated_n_ge_n_min"] == pytest.approx(0.75)
    assert a["games_n_lt_n_min"] == 4 and a["not_terminated_n_lt_n_min"] == 3
    assert a["fraction_not_terminated_n_lt_n_min"] == pytest.approx(0.75)
    assert a["max_t_f_over_t_u_corrected"] == pytest.approx(0.8)
    assert a["max_t_f_over_t_u_printed"] == pytest.approx(1.6)
    assert a["max_t_f_over_t_u_corrected_n_ge_n_min"] == pytest.approx(0.6)
    assert a["t_f_above_t_u_printed_n_ge_n_min"] == 1  # 60 > 50
    assert a["t_f_above_t_u_corrected_n_ge_n_min"] == 0
    rows = {(r["k"], r["n_sensors"]): r for r in res["termination_by_k_n"]}
    assert rows[(3, 6)]["rate"] == pytest.approx(1 / 3) and rows[(4, 6)]["rate"] == 0.0
    assert {r["ell"] for r in res["t_ell"]} == {1}  # ell_max(10, 2.5) = 1
    for name in ("report.md", "report.json", "termination_rate.png", "tf_over_tu.png"):
        assert (tmp_path / "rep" / name).stat().st_size > 0
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "0.75 (3/4)" in md and "ValueError: boom" in md
    assert json.loads((tmp_path / "rep" / "report.json").read_text())["answers"] == a


# --------------------------------------------------------------------------
# command line


def test_cli_sweep_and_report(tmp_path, capsys):
    spec = tmp_path / "tiny.toml"
    spec.write_text("name = 'tiny'\nn_sensors = [9]\nn_targets = [1]\nseeds = [0]\n")
    out = tmp_path / "r.jsonl"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    assert "1 games" in capsys.readouterr().out
    assert len(load_records(out)) == 1
    assert main(["report", str(out), "--out", str(tmp_path / "rep")]) == 0
    assert "report.md" in capsys.readouterr().out
    assert main(["sweep", str(tmp_path / "missing.toml"), "--out", str(out)]) == 2
    assert "missing.toml" in capsys.readouterr().err
