"""Resuming a records file is refused when it holds games of another spec
(issue 24/25): one file, one spec; ``report`` warns on a pooled file."""

from __future__ import annotations

import json

import pytest
from conftest import ROOT

from mpsensor.errors import InvalidArgumentError
from mpsensor.sweep import load_sweep_spec, report, run_sweep
from mpsensor.sweep.provenance import spec_hash

SMOKE = ROOT / "problems" / "sweeps" / "smoke.toml"


class _NoGames:
    """An executor that fails the test if a game is submitted."""

    def submit(self, *args, **kwargs):
        raise AssertionError("a game was submitted")


@pytest.fixture(scope="module")
def part(tmp_path_factory):
    """Records of smoke's seed 0 (4 games, played once, serially)."""
    spec = load_sweep_spec(SMOKE).subset(seeds=(0,))
    out = tmp_path_factory.mktemp("resume") / "part.jsonl"
    run_sweep(spec, executor="serial", out=out, progress=False)
    return spec, out


def test_resuming_into_a_file_of_another_spec_is_refused_before_any_game(part, tmp_path):
    spec, src = part
    out = tmp_path / "games.jsonl"
    out.write_bytes(src.read_bytes())
    other = load_sweep_spec(SMOKE).subset(seeds=(1,))  # none of the file's games
    with pytest.raises(InvalidArgumentError) as info:
        run_sweep(other, executor=_NoGames(), out=out, progress=False)
    text = str(info.value)
    assert text.startswith("out: holds records of another sweep spec")
    assert spec_hash(spec) in text and spec_hash(other) in text
    assert "use another --out or --no-resume" in text and "\n" not in text
    assert out.read_bytes() == src.read_bytes()  # untouched
    # the same spec is a no-op; a file holding a part of the grid is resumed (not refused)
    whole = load_sweep_spec(SMOKE)
    assert run_sweep(spec, executor=_NoGames(), out=out, progress=False)  # same spec: no-op
    with pytest.raises(AssertionError, match="submitted"):
        run_sweep(whole, executor=_NoGames(), out=out, progress=False)  # gets to the games


def test_foreign_records_without_a_hash_are_not_refused(part, tmp_path):
    """Records of older files carry no ``spec_hash``: nothing tells their spec."""
    _, src = part
    out = tmp_path / "old.jsonl"
    lines = [json.loads(x) for x in src.read_text().splitlines()]
    out.write_text("".join(json.dumps({**r, "spec_hash": None}) + "\n" for r in lines))
    other = load_sweep_spec(SMOKE).subset(seeds=(1,))
    with pytest.raises(AssertionError, match="submitted"):  # gets to the games
        run_sweep(other, executor=_NoGames(), out=out, progress=False)


def test_report_warns_once_on_records_of_several_specs(part, tmp_path):
    _, src = part
    records = [json.loads(x) for x in src.read_text().splitlines()]
    mixed = records[:2] + [{**r, "spec_hash": "0123456789abcdef"} for r in records[2:]]
    with pytest.warns(RuntimeWarning, match=r"2 sweep specs \(spec_hash 0123456789abcdef, ") as w:
        rep = report(mixed, tmp_path / "mixed")
    assert len([x for x in w if "sweep specs" in str(x.message)]) == 1
    md = (tmp_path / "mixed" / "report.md").read_text().splitlines()
    assert md[2].startswith("**Warning:** the records come from 2 sweep specs")
    assert rep.summary.games == 4
    with pytest.warns() as none:  # one spec: no such warning, no such line
        import warnings

        warnings.warn("sentinel", UserWarning, stacklevel=1)
        report(records, tmp_path / "one")
    assert not [x for x in none if "sweep specs" in str(x.message)]
    assert "**Warning:**" not in (tmp_path / "one" / "report.md").read_text()
