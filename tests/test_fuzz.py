"""Fuzz tests of our own (issue 13): seeded mutations of the files in problems/
and tests/data/ (tests/fuzzing.py) through the loaders and the command line.

- ``load_scenario`` returns a Scenario or raises ScenarioError, one line per
  problem, within a time bound; ``load_sweep_spec`` returns a SweepSpec or
  raises InvalidArgumentError.
- ``mpsensor.cli.main`` on mutated files and hostile flags exits with status
  0 or 2, prints no traceback, within a time bound.  The audit's cases are
  listed one by one.

The default run uses a small budget; ``-m slow`` a larger one.
"""

from __future__ import annotations

import os
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
from fuzz_grammar import STRATEGIES, grammar_mutants
from fuzzing import ROOT, Hang, dumps, mutants, mutate_document, run_cli, time_bound, write

from mpsensor.errors import InvalidArgumentError, ScenarioError
from mpsensor.io import load_scenario
from mpsensor.scenario import Scenario
from mpsensor.sweep import SweepSpec, load_sweep_spec

LOAD_SECONDS = 5.0  # CPU seconds per file (fuzzing.time_bound)
CLI_SECONDS = 10.0  # CPU seconds per command
AUDIT_SECONDS = 3.0  # per command of the audit's list (each takes < 2 s when it works)


def _check_loads(n, seed, tmp_path):
    kinds = {"scenario": 0, "error": 0}
    for name, text in mutants(n, seed):
        path = write(tmp_path, name, text)
        try:
            with time_bound(LOAD_SECONDS):
                result = load_scenario(path)
        except ScenarioError as err:
            kinds["error"] += 1
            lines = str(err).splitlines()
            assert len(lines) == 1 + len(err.problems), name
            for line, p in zip(lines[1:], err.problems, strict=True):
                assert line == f"  {p}" and p.rule and "\n" not in str(p), name
        except Hang:
            pytest.fail(f"{name}: load_scenario ran past {LOAD_SECONDS} s")
        except Exception as exc:
            pytest.fail(f"{name}: load_scenario raised {type(exc).__name__}: {exc}")
        else:
            assert isinstance(result, Scenario), name
            kinds["scenario"] += 1
    return kinds


def test_fuzz_load_scenario(tmp_path):
    kinds = _check_loads(200, 0, tmp_path)
    assert kinds["scenario"] >= 3 and kinds["error"] >= 100  # both outcomes exercised


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(1, 6))
def test_fuzz_load_scenario_long(tmp_path, seed):
    _check_loads(2000, seed, tmp_path)


def _check_sweep_specs(n, seed, tmp_path):
    rng = np.random.default_rng(seed)
    specs = sorted(ROOT.glob("problems/sweeps/*.toml"))
    for i in range(n):
        doc = tomllib.loads(specs[int(rng.integers(len(specs)))].read_text())
        path = write(tmp_path, f"spec-{seed}-{i}", dumps(mutate_document(doc, rng)))
        try:
            with time_bound(LOAD_SECONDS):
                spec = load_sweep_spec(path)
            assert isinstance(spec, SweepSpec)
            with time_bound(LOAD_SECONDS):
                spec.games()  # the grid of a valid spec can be listed
        except InvalidArgumentError:
            pass
        except Hang:
            pytest.fail(f"spec {i}: ran past {LOAD_SECONDS} s")
        except Exception as exc:
            pytest.fail(f"spec {i} of seed {seed}: {type(exc).__name__}: {exc}")


def test_fuzz_sweep_specs(tmp_path):
    _check_sweep_specs(100, 0, tmp_path)


@pytest.mark.slow
def test_fuzz_sweep_specs_long(tmp_path):
    _check_sweep_specs(2000, 1, tmp_path)


# ---------------------------------------------------------------- the command line

FLAGS = ("0", "-1", "1e-9", "1e300", "nan", "inf", "-inf", "1e-300", "x", "", "2", "0.05", "3")


def _cli_cases(n, seed, tmp):
    """``n`` commands on mutated files with hostile flags (cheap verbs, short games)."""
    rng = np.random.default_rng(seed)

    def flag():
        return FLAGS[int(rng.integers(len(FLAGS)))]

    out = []
    for i, (name, text) in enumerate(mutants(n, seed + 1000)):
        path = str(write(tmp, name, text))
        verb = ("coverage", "decompose", "run", "bounds")[int(rng.integers(4))]
        if verb == "coverage":
            argv = ["coverage", path]
            if rng.random() < 0.3:
                argv += ["--k", flag()]
            if rng.random() < 0.3:
                argv += ["--step", flag()]
            if rng.random() < 0.2:
                argv += ["--method", str(rng.choice(["sweep", "cone_union"]))]
            if rng.random() < 0.2:
                argv += ["--json", str(tmp / f"cov{i}.json")]
        elif verb == "decompose":
            argv = ["decompose", path, "--json", str(tmp / f"dec{i}.json")]
            if rng.random() < 0.5:
                argv += ["--sensor", flag()]
        elif verb == "run":
            t_max = str(rng.choice(["0.5", "1", "2"]))
            argv = ["run", path, "--t-max", t_max, "--no-figures", "--quiet"]
            argv += ["--out", str(tmp / f"run{i}")]
            if rng.random() < 0.2:
                argv += ["--seed", flag()]
        else:
            values = {"L": "10", "r": "2", "k": "3", "M": "2", "vt-min": "0.3"}
            values.update({"vt-mean": "0.4", "vp-mean": "0.8", "vp-max": "1"})
            for key in values:
                if rng.random() < 0.25:
                    values[key] = flag()
            argv = ["bounds", *(x for k, v in values.items() for x in (f"--{k}", v))]
        out.append((name, argv))
    return out


def _check_cli(cases):
    for name, argv in cases:
        code, err, seconds = run_cli(argv, CLI_SECONDS)
        assert code in (0, 2), f"{name}: {argv} -> {code}: {err[-500:]}"
        assert "Traceback" not in err, f"{name}: {argv}: {err[-500:]}"


def test_fuzz_cli(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _check_cli(_cli_cases(40, 0, tmp_path))


@pytest.mark.slow
def test_fuzz_cli_long(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _check_cli(_cli_cases(1500, 1, tmp_path))


S2 = str(ROOT / "problems" / "scenario2.toml")
BOUNDS = ["--k", "3", "--M", "1", "--vt-min", "0.3", "--vt-mean", "0.4", "--vp-mean", "0.8"]
BOUNDS += ["--vp-max", "1"]


def _game_file(tmp, **game):
    text = Path(S2).read_text() + "\n[game]\n" + "".join(f"{k} = {v!r}\n" for k, v in game.items())
    return str(write(tmp, "game", text))


AUDIT = [
    # (id, argv builder, expected exit status)
    ("bounds-r-1e-9", lambda t: ["bounds", "--L", "10", "--r", "1e-9", *BOUNDS], 2),
    ("coverage-step-1e-9", lambda t: ["coverage", S2, "--step", "1e-9"], 2),
    (
        "coverage-step-0",
        lambda t: ["coverage", S2, "--step", "0"],
        2,
    ),
    (
        "coverage-json-dir",
        lambda t: ["coverage", S2, "--json", str(t)],
        2,
    ),
    (
        "run-out-file",
        lambda t: ["run", S2, "--out", write(t, "f", "").as_posix(), "--t-max", "1", "--quiet"],
        2,
    ),
    (
        "place-plot-unwritable",
        lambda t: ["place", S2, "--method", "greedy", "--plot", "/nonexistent-dir/x/y.png"],
        2,
    ),
    (
        "report-missing",
        lambda t: ["report", str(t / "missing.jsonl"), "--out", str(t / "r")],
        2,
    ),
    ("decompose-sensor-0", lambda t: ["decompose", S2, "--sensor", "0"], 2),
    ("coverage-k-0", lambda t: ["coverage", S2, "--k", "0"], 2),
    (
        "run-dt-1e-7",
        lambda t: [
            "run",
            S2,
            "--dt",
            "1e-7",
            "--t-max",
            "1",
            "--no-figures",
            "--quiet",
            "--out",
            str(t / "o"),
        ],
        2,  # a clear error: at most MAX_GAME_STEPS steps per game
    ),
    (
        "run-false-alarms-1e4",
        lambda t: [
            "run",
            _game_file(t, false_alarm_rate=1e4, t_max=1.0),
            "--no-figures",
            "--quiet",
            "--out",
            str(t / "o"),
        ],
        2,
    ),
    (
        "run-ok",
        lambda t: ["run", S2, "--t-max", "1", "--no-figures", "--quiet", "--out", str(t / "o")],
        0,
    ),
]


#: Cases whose command takes longer than AUDIT_SECONDS when it works.
SLOW_CASES = {"place-plot-unwritable": 30.0}


def _case(entry):
    ident, build, expected = entry
    seconds = SLOW_CASES.get(ident, AUDIT_SECONDS)
    return pytest.param(build, expected, seconds, id=ident)


@pytest.mark.parametrize("build, expected, seconds", [_case(e) for e in AUDIT])
def test_cli_audit_case(tmp_path, monkeypatch, build, expected, seconds):
    monkeypatch.chdir(tmp_path)
    code, err, seconds = run_cli(build(tmp_path), seconds)
    assert code == expected, err[-500:]
    assert "Traceback" not in err


def test_cli_run_writes_nothing_outside_the_working_directory(tmp_path, monkeypatch):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    text = Path(S2).read_text().replace('name = "scenario2"', 'name = "../../escaped"', 1)
    path = write(work, "s", text)
    before = set(os.listdir(tmp_path)) | set(os.listdir(tmp_path / "a"))
    code, err, _ = run_cli(
        ["run", str(path), "--t-max", "0.5", "--no-figures", "--quiet"], CLI_SECONDS
    )
    after = set(os.listdir(tmp_path)) | set(os.listdir(tmp_path / "a"))
    assert code in (0, 2) and after == before


def test_time_bound_interrupts_a_hang():
    t0 = time.process_time()
    with pytest.raises(Hang, match="CPU time"), time_bound(0.2):
        while True:
            pass
    assert time.process_time() - t0 < 1.0


def test_time_bound_interrupts_a_blocked_call():
    # a call that sleeps uses no CPU: the wall-clock backstop stops it
    t0 = time.perf_counter()
    with pytest.raises(Hang, match="wall time"), time_bound(0.05):
        time.sleep(30)
    assert time.perf_counter() - t0 < 10.0


# -------------------------------------------------------- grammar-aware strategies (issue 25)


def _check_grammar(n, seed, tmp_path):
    """Each strategy of tests/fuzz_grammar.py through ``load_scenario``: a Scenario
    or a ScenarioError (one line per problem), within the time bound."""
    kinds: dict[str, set[str]] = {}
    for name, strategy, text in grammar_mutants(n, seed):
        path = tmp_path / f"{name[:80]}.toml"
        path.write_bytes(text.encode("utf-8", errors="surrogatepass"))
        try:
            with time_bound(LOAD_SECONDS):
                load_scenario(path)
            outcome = "scenario"
        except ScenarioError as err:
            assert len(str(err).splitlines()) == 1 + len(err.problems), name
            outcome = "error"
        except Hang:
            pytest.fail(f"{name}: load_scenario ran past {LOAD_SECONDS} s")
        kinds.setdefault(strategy, set()).add(outcome)
    return kinds


def test_fuzz_grammar_strategies(tmp_path):
    kinds = _check_grammar(len(STRATEGIES) * 4, 25, tmp_path)
    assert set(kinds) == set(STRATEGIES)
    assert any("scenario" in k for k in kinds.values())  # not everything is refused


@pytest.mark.slow
def test_fuzz_grammar_strategies_long(tmp_path):
    _check_grammar(1300, 26, tmp_path)


def test_fuzz_grammar_cli(tmp_path, monkeypatch):
    """A few grammar-aware files through coverage and decompose (cheap verbs)."""
    monkeypatch.chdir(tmp_path)
    for i, (name, _, text) in enumerate(grammar_mutants(26, 27)):
        path = tmp_path / f"g{i}.toml"
        path.write_bytes(text.encode("utf-8", errors="surrogatepass"))
        verb = ("coverage", "decompose")[i % 2]
        code, err, _ = run_cli([verb, str(path), "--json", str(tmp_path / f"o{i}.json")], 20.0)
        assert code in (0, 2) and "Traceback" not in err, f"{name}: {verb} -> {code}: {err[-400:]}"
