"""Records reproducible to the commit (issue 20): provenance fields, the
comparison of a replayed record with its archive, ``mpsensor replay``, and
the CI archive tests/data/replay_records.jsonl.gz replayed identically."""

from __future__ import annotations

import copy
import gzip
import json
import re
import subprocess

import pytest
from conftest import DATA, ROOT

import mpsensor
from mpsensor.cli import main
from mpsensor.sweep import SweepSpec, load_records, load_sweep_spec, play_game, run_sweep
from mpsensor.sweep import provenance as prov
from mpsensor.sweep.files import read_record_dicts
from mpsensor.sweep.replay import (
    IGNORED_FIELDS,
    compare_records,
    replay_record,
    sample_records,
)

ARCHIVE = DATA / "replay_records.jsonl.gz"
SPEC = DATA / "replay_spec.toml"
SEED30 = "L10-r2.5-k3-N9-M3-s30-reflect-8bf82206"


@pytest.fixture(scope="module")
def archive() -> list[dict]:
    return read_record_dicts(ARCHIVE)


def _write(path, records):
    path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    return str(path)


# --------------------------------------------------------------------------
# the CI archive


def test_archive_is_the_spec_and_big_enough(archive):
    spec = load_sweep_spec(SPEC)
    assert {r["game_id"] for r in archive} == {g.game_id for g in spec.games()}
    assert len(archive) >= 100
    assert sum(r["n_targets"] == 3 for r in archive) >= 40
    assert SEED30 in {r["game_id"] for r in archive}
    assert all(r["error"] is None for r in archive)
    # one sweep played them all (the hash is of the spec as it was then: the spec
    # schema has grown since, so today's hash of the same file differs)
    assert len({r["spec_hash"] for r in archive}) == 1
    assert all(re.fullmatch(r"[0-9a-f]{40}", r["commit"]) and r["dirty"] is False for r in archive)


def test_every_archived_game_replays_identically(archive):
    different = [res for res in map(replay_record, archive) if not res.identical]
    assert different == []


def test_seed_30_replays_identically_twice_in_one_process(archive):
    rec = next(r for r in archive if r["game_id"] == SEED30)
    assert replay_record(rec).identical and replay_record(rec).identical


# --------------------------------------------------------------------------
# the comparison


def test_one_changed_field_is_reported_with_both_values(archive):
    rec = next(r for r in archive if r["game_id"] == SEED30)
    changed = copy.deepcopy(rec)
    changed["t_f"] = rec["t_f"] + 1e-12
    res = compare_records(rec, changed)
    assert not res.identical
    assert (res.game_id, res.field, res.archived, res.replayed) == (
        SEED30,
        "t_f",
        rec["t_f"],
        changed["t_f"],
    )
    assert res.fields == ("t_f",)


def test_a_changed_target_field_is_named_by_index(archive):
    rec = next(r for r in archive if r["n_targets"] == 3 and r["targets"][1]["t_capture"])
    changed = copy.deepcopy(rec)
    changed["targets"][1]["t_capture"] = 0.5
    res = compare_records(rec, changed)
    assert res.field == "targets[1].t_capture" and res.replayed == 0.5
    fewer = copy.deepcopy(rec)
    fewer["targets"] = fewer["targets"][:2]
    assert compare_records(rec, fewer).field == "targets"


def test_wall_time_and_provenance_are_not_compared(archive):
    rec = archive[0]
    other = copy.deepcopy(rec)
    other.update(wall_time=99.0, commit="0" * 40, dirty=True, spec_hash="x", versions={})
    other["mpsensor_version"] = "9.9"
    assert compare_records(rec, other).identical
    assert set(IGNORED_FIELDS) == {"wall_time", *prov.PROVENANCE_FIELDS}


def test_a_field_the_archive_lacks_is_not_compared(archive):
    old = {k: v for k, v in archive[0].items() if k not in ("t_u_realised", "commit")}
    new = copy.deepcopy(archive[0])
    new["t_u_realised"] = -1.0
    assert compare_records(old, new).identical


def test_the_seed_30_record_of_the_default_study_is_reported_different():
    """The default study's archive (written before the decomposition fix):
    the game ended at 131.3 s there."""
    path = ROOT / "benchmarks" / "results" / "bounds_records.jsonl.gz"
    assert path.exists(), "the archived study is a repository file"
    with gzip.open(path, "rt", encoding="utf-8") as f:
        rec = next(json.loads(line) for line in f if SEED30 in line)
    res = replay_record(rec)
    assert not res.identical and "t_f" in res.fields
    assert rec["t_f"] == pytest.approx(131.328, abs=1e-3)


def test_sample_is_seeded_and_in_file_order(archive):
    a = sample_records(archive, 10, seed=3)
    assert a == sample_records(archive, 10, seed=3) != sample_records(archive, 10, seed=4)
    pos = [archive.index(r) for r in a]
    assert pos == sorted(pos) and len(set(pos)) == 10
    assert sample_records(archive, None) == archive == sample_records(archive, 10**6)


# --------------------------------------------------------------------------
# mpsensor replay: exit status 0, 1, 2


def test_replay_cli_exit_0_when_identical(archive, tmp_path, capsys):
    path = _write(tmp_path / "r.jsonl", archive[:3])
    assert main(["replay", path]) == 0
    out = capsys.readouterr().out
    assert out.count("identical  ") == 3
    assert "3 of 3 games: 3 identical, 0 different" in out


def test_replay_cli_exit_3_names_the_game_and_field(archive, tmp_path, capsys):
    bad = copy.deepcopy(archive[1])
    bad["end_time"] = 1.25
    path = _write(tmp_path / "r.jsonl", [archive[0], bad])
    assert main(["replay", path]) == 3  # a negative result (EXIT_NEGATIVE)
    captured = capsys.readouterr()
    line = next(x for x in captured.out.splitlines() if x.startswith("different"))
    assert bad["game_id"] in line and "end_time: archived 1.25, replayed" in line
    assert f"(first: {bad['game_id']}, field end_time)" in captured.err


def test_replay_cli_sample(archive, tmp_path, capsys):
    path = _write(tmp_path / "r.jsonl", archive[:6])
    assert main(["replay", path, "--sample", "2", "--seed", "5"]) == 0
    assert "2 of 6 games" in capsys.readouterr().out


@pytest.mark.parametrize(
    "case, message",
    [
        ("missing", "records: must be an existing file"),
        ("not-json", "records: line 1 is not a JSON record"),
        ("not-a-record", "records: line 1 is not a game record (no game_id)"),
        ("sample", "--sample: must be >= 1, got 0"),
        ("seed", "--seed: must be >= 0, got -1"),
        ("bad-params", "params: must be the parameters of one game"),
    ],
)
def test_replay_cli_exit_2_on_bad_input(case, message, archive, tmp_path, capsys):
    path = tmp_path / "r.jsonl"
    extra = []
    if case == "not-json":
        path.write_text("{nope\n{}\n")
    elif case == "not-a-record":
        path.write_text('{"x": 1}\n')
    elif case in ("sample", "seed"):
        _write(path, archive[:1])
        extra = ["--sample", "0"] if case == "sample" else ["--seed", "-1"]
    elif case == "bad-params":
        _write(path, [{"game_id": "g", "n_sensors": 9}])
    assert main(["replay", str(path), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("mpsensor replay: error: ") and message in err
    assert len(err.splitlines()) == 1


# --------------------------------------------------------------------------
# provenance


def _git(*args):
    try:
        return subprocess.run(
            ["git", "-C", str(ROOT), *args], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None


def test_a_record_carries_its_provenance():
    params = SweepSpec(n_sensors=(4,), seeds=(0,), t_max=(5.0,)).games()[0]
    rec = play_game(params)
    assert rec["mpsensor_version"] == mpsensor.__version__
    assert set(rec["versions"]) == {"mpsensor", "numpy", "scipy", "casadi", "shapely"}
    assert rec["spec_hash"] is None  # set by run_sweep
    head = _git("rev-parse", "HEAD")
    if head is None or _git("rev-parse", "--show-toplevel") != str(ROOT):
        assert rec["commit"] is None and rec["dirty"] is None
    else:
        assert rec["commit"] == head and isinstance(rec["dirty"], bool)


def test_git_state_outside_a_checkout_is_none(monkeypatch):
    prov.git_state.cache_clear()
    monkeypatch.setattr(prov, "git_output", lambda root, *args: None)
    try:
        assert prov.git_state() == (None, None)
        assert prov.provenance()["commit"] is None
    finally:
        prov.git_state.cache_clear()


def test_git_state_is_looked_up_once(monkeypatch):
    calls = []
    prov.git_state.cache_clear()
    real = prov.git_output
    monkeypatch.setattr(prov, "git_output", lambda root, *a: calls.append(a) or real(root, *a))
    try:
        prov.git_state()
        n = len(calls)
        prov.git_state()
        assert len(calls) == n <= 3
    finally:
        prov.git_state.cache_clear()


def test_spec_hash_is_stable_and_tells_specs_apart():
    a = SweepSpec(n_sensors=(6, 9), seeds=(0, 1))
    assert prov.spec_hash(a) == prov.spec_hash(SweepSpec(n_sensors=[6, 9], seeds=[0, 1]))
    assert prov.spec_hash(a) != prov.spec_hash(SweepSpec(n_sensors=(6, 9), seeds=(0, 2)))
    assert re.fullmatch(r"[0-9a-f]{16}", prov.spec_hash(a))


def test_run_sweep_stamps_the_spec_hash_and_load_records_has_the_columns(tmp_path):
    spec = SweepSpec(n_sensors=(4,), seeds=(0, 1), t_max=(5.0,))
    out = tmp_path / "r.jsonl"
    records = run_sweep(spec, executor="serial", out=out, progress=False)
    assert {r["spec_hash"] for r in records} == {prov.spec_hash(spec)}
    df = load_records(out)
    assert {"commit", "mpsensor_version", "dirty", "spec_hash"} <= set(df.columns)
    assert (df["mpsensor_version"] == mpsensor.__version__).all()


def test_old_records_without_provenance_load_with_missing_values(tmp_path):
    path = tmp_path / "old.jsonl"
    path.write_text('{"game_id": "g1", "n_sensors": 9, "terminated": true}\n')
    df = load_records(path)
    assert df["commit"].isna().all() and df["mpsensor_version"].isna().all()


def test_seed_30_does_not_hang_on_the_last_bits_of_a_target_speed(archive):
    """Before the decomposition fix, 2 ulp more on target 2's speed turned the
    29.3 s game into the archived 131.3 s one; now every perturbation ends alike."""
    import math

    import numpy as np

    from mpsensor.sweep import GameParams
    from mpsensor.sweep.games import random_targets

    params = GameParams.from_dict(next(r for r in archive if r["game_id"] == SEED30))
    base = random_targets(params)
    ends = set()
    for ulps in (-2, -1, 1, 2):
        targets = list(base)
        v = targets[1].speed
        for _ in range(abs(ulps)):
            v = np.nextafter(v, math.inf if ulps > 0 else -math.inf)
        targets[1] = targets[1]._replace(speed=float(v))
        rec = play_game(params, targets)
        ends.add((round(rec["t_f"], 9), rec["detections"], rec["captures"]))
    assert len(ends) == 1
