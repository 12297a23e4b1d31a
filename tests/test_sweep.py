"""Tests of mpsensor.sweep: specs, random games, resume, executors, failures, report."""

from __future__ import annotations

import concurrent.futures as cf
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mpsensor.bounds import boundary_configuration, total_coverage_count
from mpsensor.cli import main
from mpsensor.errors import InvalidArgumentError
from mpsensor.sweep import (
    GAME_RECORD_FIELDS,
    GameRecord,
    SweepReport,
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
    with pytest.raises(InvalidArgumentError, match="nonsense: unknown key") as info:
        load_sweep_spec(p)
    assert info.value.argument == "nonsense" and str(p) in info.value.__notes__[0]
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
    assert isinstance(res, SweepReport)
    a = res.answers.to_dict()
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
    rows = {(r.k, r.n_sensors): r for r in res.termination_by_k_n}
    assert rows[(3, 6)].rate == pytest.approx(1 / 3) and rows[(4, 6)].rate == 0.0
    assert {r.ell for r in res.t_ell} == {1}  # ell_max(10, 2.5) = 1
    for name in ("report.md", "report.json", "termination_rate.png", "tf_over_tu.png"):
        assert (tmp_path / "rep" / name).stat().st_size > 0
    assert sorted(Path(f).name for f in res.files) == sorted(
        ["report.md", "report.json", "termination_rate.png", "tf_over_tu.png"]
    )
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "0.75 (3/4)" in md and "ValueError: boom" in md
    on_disk = json.loads((tmp_path / "rep" / "report.json").read_text())
    assert on_disk["answers"] == a and on_disk == res.to_dict()
    # the report.json keys of earlier versions
    assert list(on_disk) == [
        "answers",
        "termination_by_k_n",
        "termination",
        "t_f_over_t_u",
        "t_ell",
        "errors",
        "files",
    ]
    assert "n_targets" not in on_disk["termination_by_k_n"][0]
    assert list(on_disk["termination"][0])[:3] == ["k", "n_targets", "n_sensors"]
    assert list(on_disk["t_f_over_t_u"][0]["corrected"]) == ["count", "median", "p90", "max"]
    assert on_disk["errors"] == [{"game_id": records[-1]["game_id"], "error": "ValueError: boom"}]
    # the record round trip (the ratios behind the box plot are not in report.json)
    back = SweepReport.from_dict(on_disk)
    assert back == res and back.to_dict() == on_disk
    assert res.t_f_over_t_u[0].corrected.values and not back.t_f_over_t_u[0].corrected.values


def test_report_without_games(tmp_path):
    res = report([_record(9, None, error="RuntimeError: worker died")], tmp_path / "rep")
    assert res.answers.games == 1 and res.answers.errors == 1
    assert res.answers.fraction_terminated_n_ge_n_min is None
    assert [Path(f).name for f in res.files] == ["report.md", "report.json"]


# --------------------------------------------------------------------------
# records


def test_game_record_round_trip(serial_records, tmp_path):
    full, path = serial_records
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

    for name in [*sweep.__all__, "_local_cluster"]:  # benchmarks/bounds.py imports the latter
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
                assert node.module != "mpsensor.sweep.run" or leaf.name == "run.py", leaf.name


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
        ("seeds", (-1,), "seeds", "must be >= 0"),
        ("seeds", (), "seeds", "must not be empty"),
        ("t_max_factor", None, "t_max_factor", "when t_max is empty"),
        ("t_max_factor", -2.0, "t_max_factor", "must be > 0"),
        ("target_interval", -1.0, "target_interval", "must be >= 0"),
        ("heading_spread", 2.0, "heading_spread", "(0, pi/2]"),
        ("capture_radius", 0.0, "capture_radius", "must be > 0"),
        ("capture_timeframe", -0.1, "capture_timeframe", "must be >= 0"),
        ("replan_interval", 0, "replan_interval", "must be > 0"),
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
    assert "1 games" in capsys.readouterr().out
    assert len(load_records(out)) == 1
    assert main(["report", str(out), "--out", str(tmp_path / "rep")]) == 0
    assert "report.md" in capsys.readouterr().out
    assert main(["sweep", str(tmp_path / "missing.toml"), "--out", str(out)]) == 2
    assert "missing.toml" in capsys.readouterr().err
