"""Play the games of a sweep: :func:`play_game` and :func:`run_sweep`.

CasADi objects never cross process boundaries: a worker receives a
:class:`~mpsensor.sweep.GameParams`, builds and plays the game and returns
its record as a plain dict; the parent process is the only writer of the
output file (:func:`~mpsensor.sweep.files.append_record`).
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import logging
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from tqdm import tqdm

from mpsensor._progress import PlainProgress
from mpsensor._validation import check_bool, check_instance, check_int, fail
from mpsensor.bounds import (
    Speeds,
    detection_time_bound,
    ell_max,
    n_ell,
    n_min,
    t_ell,
    t_u,
    t_u_terms,
)
from mpsensor.io.files import open_append
from mpsensor.scenario.motion import motion_class
from mpsensor.sim import SimulationResult, simulate
from mpsensor.sweep.files import append_record, dumps_record, read_record_dicts, write_records
from mpsensor.sweep.games import layout_coverage, make_game
from mpsensor.sweep.params import GameParams
from mpsensor.sweep.pool import (
    interrupt_as_future,
    refuse_in_spawned_child,
    start_pool,
    stop_pool,
    submit,
)
from mpsensor.sweep.provenance import provenance, spec_hash
from mpsensor.sweep.records import RESULT_FIELDS, GameRecord, TargetRecord
from mpsensor.sweep.remote import connect_dask, dask_client, start_dask
from mpsensor.sweep.spec import SweepSpec

#: Seconds between two plain progress lines when stderr is not a terminal.
PROGRESS_INTERVAL = 30.0

_log = logging.getLogger("mpsensor")

__all__ = ["connect_dask", "play_game", "run_sweep", "target_records"]


def _speeds(params: GameParams) -> dict[str, float]:
    """The four speeds of the bounds, from the spec (:class:`GameRecord`).

    Convention: the mean pursuer speed of (4.2)-(4.3) and (C.4) is taken as
    ``v_pursuer_max`` (every sensor of a sweep game moves at its top speed
    between turns), which makes dT_o and T_u tighter than with a realised
    mean; the records' "T_u with realised speeds" checks the bound with the
    speeds the game actually had.
    """
    return {
        "v_target_min": params.v_target_min,
        "v_target_mean": 0.5 * (params.v_target_min + params.v_target_max),
        "v_pursuer_mean": params.v_pursuer_max,
        "v_pursuer_max": params.v_pursuer_max,
    }


def _bounds(params: GameParams) -> dict[str, Any]:
    """The bounds of a game's record: N_min (both), T_u (both), the phases, T_l."""
    side, radius, k = params.side, params.radius, params.k
    m, n = params.n_targets, params.n_sensors
    speeds = _speeds(params)
    corr = t_u_terms(side, radius, k, m, n, Speeds(**speeds))
    printed = t_u_terms(side, radius, k, m, n, Speeds(**speeds), as_printed=True)
    ell = None
    for candidate in range(1, ell_max(side, radius) + 1):
        if n >= n_ell(side, radius, k, m, candidate):
            ell = candidate
    return {
        "n_min": n_min(side, radius, k),
        "n_min_exception": n_min(side, radius, k, integer_exception=True),
        "t_u_printed": printed.total,
        "t_u_corrected": corr.total,
        "t_d_bound": corr.detect,
        "t_o_bound": corr.observe,
        "t_c_bound": corr.capture_first + corr.capture_rest,
        "t_d_bound_printed": printed.detect,
        "t_o_bound_printed": printed.observe,
        "t_c_bound_printed": printed.capture_first + printed.capture_rest,
        "ell": ell,
        "t_ell": None if ell is None else t_ell(side, radius, ell, Speeds(**speeds), k=k),
        "t_d_ell": (
            None if ell is None else detection_time_bound(side, radius, ell, speeds["v_target_min"])
        ),
    }


# --------------------------------------------------------------------------
# per-target outcomes


def target_records(result: SimulationResult) -> tuple[TargetRecord, ...]:
    """What happened to each target of a game: the sweep's form
    (:class:`~mpsensor.sweep.records.TargetRecord`) of
    :attr:`mpsensor.sim.GameSummary.outcomes`.

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    tuple of mpsensor.sweep.records.TargetRecord
        One per target, in order.
    """
    outcomes = result.summary.outcomes
    targets = result.scenario.targets
    if len(outcomes) != len(targets):
        fail("result", f"must have one outcome per target ({len(targets)})", len(outcomes))
    return tuple(
        TargetRecord.of_simulation(o, t.speed) for o, t in zip(outcomes, targets, strict=True)
    )


def _realised(result: SimulationResult, params: GameParams) -> dict[str, Any]:
    """The sensors' realised mean speed and T_u with the game's realised speeds."""
    sc = result.scenario
    moving = sum(max(0.0, p.end_time - p.time) for p in result.paths)
    dist = float(sum(result.summary.distance_travelled))
    v_p = float(params.v_pursuer_max)
    v_real = dist / moving if moving > 0 and dist > 0 else None
    speeds = [t.speed for t in sc.targets]
    t_u_real = None
    if speeds:
        t_u_real = t_u(
            params.side,
            params.radius,
            params.k,
            params.n_targets,
            params.n_sensors,
            Speeds(
                v_target_min=min(speeds),
                v_target_mean=max(min(speeds), sum(speeds) / len(speeds)),
                v_pursuer_mean=min(v_p, v_real) if v_real else v_p,
                v_pursuer_max=v_p,
            ),
        )
    return {"v_pursuer_realised": v_real, "t_u_realised": t_u_real}


def _outcome(result: SimulationResult, params: GameParams) -> dict[str, Any]:
    """The outcome fields of a game's record."""
    summary = result.summary
    entries = [t.t0 for t in result.scenario.targets]
    t_last = max(entries) if entries else None
    t_f = float(result.end_time) if result.terminated else None
    return {
        "terminated": bool(result.terminated),
        "end_time": float(result.end_time),
        "t_f": t_f,
        "t_last_entry": t_last,
        "t_f_from_last_entry": None if t_f is None or t_last is None else t_f - t_last,
        "captures": summary.captures,
        "detections": summary.detections,
        "escapes": summary.escapes,
        "targets": [o.to_dict() for o in target_records(result)],
        **_realised(result, params),
        **_mot(result),
    }


def _mot(result: SimulationResult) -> dict[str, Any]:
    """The tracking metrics of a game's record (:attr:`AssociationSummary.mot`)."""
    mot = result.summary.association.mot if result.summary.association else None
    if mot is None:
        return {}
    return {
        "ospa": mot.ospa,
        "gospa": mot.gospa,
        "gospa_localisation": mot.gospa_localisation,
        "gospa_missed": mot.gospa_missed,
        "gospa_false": mot.gospa_false,
        "track_purity": mot.purity,
        "track_completeness": mot.completeness,
        "id_switches": mot.id_switches,
        "fragmentations": mot.fragmentations,
    }


def play_game(params: GameParams, targets: Sequence[Any] | None = None) -> dict[str, Any]:
    """Play one game and return its record (never raises for a game error).

    This is the function the workers run (a top-level function of an
    importable module, so it pickles by reference).

    Parameters
    ----------
    params : GameParams
        One element of :meth:`mpsensor.sweep.SweepSpec.games`.
    targets : sequence of mpsensor.sweep.games.TargetSpec, optional
        The targets (default: the game's seeded random targets).

    Returns
    -------
    dict
        :meth:`GameRecord.to_dict <mpsensor.sweep.records.GameRecord.to_dict>`:
        the parameters, the bounds, whether the game is in scope
        (``premise``: the targets stay in S and :math:`P_S^2` of the layout
        is 1), the outcome with one
        :class:`~mpsensor.sweep.records.TargetRecord` per target,
        ``wall_time``, ``error`` (``None`` or ``"ExceptionType: message"``)
        and the provenance (:func:`mpsensor.sweep.provenance.provenance`:
        ``versions``, ``mpsensor_version``, ``commit``, ``dirty``;
        ``spec_hash`` None, :func:`run_sweep` sets it).
    """
    check_instance("params", params, GameParams)  # an argument error, not a game's
    t0 = time.perf_counter()
    record: dict[str, Any] = params.to_dict()
    record.update({key: None for key in RESULT_FIELDS})
    record["error"] = None
    try:
        scenario = make_game(params, targets)
        record.update(_bounds(params))
        coverage = layout_coverage(params)
        record["p_s2"], record["total_coverage"] = coverage.p_s2, coverage.total
        motion = motion_class(params.target_motion, "target_motion")
        record["premise"] = bool(motion.stays_inside and coverage.total)
        t_max = params.t_max
        if t_max is None:
            t_max = float(params.t_max_factor) * record["t_u_corrected"]
        result = simulate(scenario, params.game_config(t_max))
        record["t_max_used"] = float(t_max)
        record.update(_outcome(result, params))
    except Exception as exc:  # a failed game is a record, not a crash
        record["error"] = f"{type(exc).__name__}: {exc}"
    record["wall_time"] = time.perf_counter() - t0
    record.update(provenance())
    return GameRecord.from_dict(record).to_dict()


# --------------------------------------------------------------------------
# executors


def _iter_results(
    games: Sequence[GameParams], executor: Any, workers: int | None
) -> Iterable[tuple[GameParams, dict[str, Any] | BaseException]]:
    """Yield ``(params, record or exception)`` as games finish (``executor``:
    "serial", an Executor, ``"dask"`` or a Dask client; never None)."""
    fn: Callable[[GameParams], dict[str, Any]] = play_game
    if not games:
        return
    if executor == "serial":
        for g in games:
            yield g, fn(g)
        return
    if isinstance(executor, cf.Executor):
        # a Ctrl-C completes ``interrupt`` and is raised here, between waits, never
        # inside a future's lock (:func:`mpsensor.sweep.pool.interrupt_as_future`)
        with interrupt_as_future() as interrupt:
            futures = {}
            for g in games:
                futures[submit(executor, fn, g)] = g
                if interrupt.done():
                    raise KeyboardInterrupt
            left = len(futures)
            for fut in cf.as_completed([*futures, interrupt]):
                if fut is interrupt or interrupt.done():
                    raise KeyboardInterrupt
                exc = fut.exception()
                yield futures[fut], fut.result() if exc is None else exc
                left -= 1
                if not left:  # (the interrupt future is never waited for alone)
                    break
        return
    import distributed

    client, cluster = dask_client(executor, workers)
    try:
        futures = [client.submit(fn, g, pure=False) for g in games]
        by_key = {f.key: g for f, g in zip(futures, games, strict=True)}
        for fut in distributed.as_completed(futures):
            try:
                yield by_key[fut.key], fut.result()
            except Exception as exc:
                yield by_key[fut.key], exc
    finally:
        if cluster is not None:
            client.close()
            cluster.close()


def _cost(params: GameParams) -> float:
    """Rough relative cost of a game (targets x sensors x steps), for scheduling."""
    t_max = params.t_max or params.t_max_factor or 1.0
    return params.n_targets * params.n_sensors * float(t_max) / float(params.dt)


def _check_executor(executor: Any) -> None:
    if isinstance(executor, str):
        if executor not in ("serial", "dask"):
            fail("executor", "must be None, 'serial', 'dask' or an executor", executor)
    elif executor is not None and not hasattr(executor, "submit"):
        fail("executor", "must have a submit method", executor)


def _done(path: Path, resume: bool) -> dict[str, dict[str, Any]]:
    """The records already in ``path`` by game id (none when ``resume`` is
    False); reads only."""
    if not resume or not path.exists():
        return {}
    return {r["game_id"]: r for r in read_record_dicts(path)}


def _check_same_spec(
    out: Any, done: dict[str, dict[str, Any]], games: Sequence[GameParams], spec: SweepSpec
) -> None:
    """Refuse to resume into a records file that holds games of another spec
    (game ids not in this grid, another ``spec_hash``): ``report`` would pool
    both. Records of a part of this grid (``spec.subset(...)``) are resumed."""
    digest = spec_hash(spec)
    ids = {g.game_id for g in games}
    other = {r.get("spec_hash") for r in done.values() if r["game_id"] not in ids}
    other -= {digest, None}  # a record without a hash (older files) cannot tell
    if other:
        shown = ", ".join(sorted(other))
        name = f"spec {spec.name!r}" if spec.name else "this spec"
        fail(
            "out",
            f"holds records of another sweep spec (spec_hash {shown}; {name} has {digest}):"
            " use another --out or --no-resume",
            os.fspath(out),
        )


def _prepare(path: Path, resume: bool, done: dict[str, dict[str, Any]]) -> None:
    """Before the first record is appended (and only in the parent, after the
    pool started): ``resume=False`` empties the file; a resumed file whose
    text is not exactly its records (a torn last line) is rewritten."""
    if not path.exists():
        return
    if not resume:
        write_records(path, [])
        return
    raw = path.read_text(encoding="utf-8")
    if raw and (not raw.endswith("\n") or len(done) != len(raw.splitlines())):
        write_records(path, list(done.values()))


def _say_failures(new: Sequence[dict[str, Any]]) -> None:
    """One warning with the number of games of this run that failed."""
    failed = [r for r in new if r.get("error") is not None]
    if failed:
        warnings.warn(
            f"{len(failed)} of {len(new)} games failed (their records hold the error;"
            f" first: {failed[0]['error'].splitlines()[0][:200]})",
            RuntimeWarning,
            stacklevel=3,
        )


def run_sweep(
    spec: SweepSpec,
    *,
    executor: Any = None,
    out: str | os.PathLike[str],
    resume: bool = True,
    workers: int | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Play every game of a spec and write one JSON Lines record per game.

    The default executor spawns worker processes, and a spawned worker
    re-imports the script that started it: call ``run_sweep`` from a script
    under the main guard (or pass ``executor="serial"``)::

        if __name__ == "__main__":
            run_sweep(spec, out="runs/study.jsonl", workers=2)

    Without the guard the workers stop at once and ``run_sweep`` raises
    :class:`~mpsensor.sweep.MainGuardError` (one line) before ``out``
    is touched.  The records file is opened, emptied (``resume=False``) or
    rewritten only by this process, after the pool started.  Workers ignore
    ``SIGINT`` and die with this process (a killed sweep leaves no worker);
    a ``KeyboardInterrupt`` ends them without waiting for their games.

    Parameters
    ----------
    spec : SweepSpec
    executor : None, "serial", "dask", concurrent.futures.Executor or dask Client
        ``None``: a local :class:`concurrent.futures.ProcessPoolExecutor`
        (spawn context) with ``workers`` processes; ``"serial"``: in this
        process; ``"dask"``: the current :func:`distributed.get_client` if
        there is one, else a ``LocalCluster`` of ``workers`` processes with
        one thread each and the workers' profiler off (closed at the end); an Executor or
        ``distributed.Client`` object: used as is (not closed).
    out : path
        JSON Lines output, one record (:func:`play_game`) per line, written
        in completion order (games are submitted most expensive first:
        ``M * N * t_max / dt``), each line with one write + flush + fsync.
    resume : bool
        Skip the game ids already in ``out`` (a truncated last line is
        dropped and the file rewritten first); ``False`` starts a new file.
    workers : int, optional
        Default ``os.cpu_count()``.
    progress : bool
        A tqdm bar with the ETA on stderr when it is a terminal, else a line
        ``<name>: 40% (400/1000 games) after 120 s`` to the ``mpsensor``
        logger every ``mpsensor.sweep.run.PROGRESS_INTERVAL`` (30) seconds (shown by
        ``mpsensor sweep``; in Python, by a handler for that logger).

    Returns
    -------
    list of dict
        The records (:class:`~mpsensor.sweep.records.GameRecord` dicts) of
        every game of the spec, in grid order (those found in ``out``
        included).  Identical on every executor except for ``wall_time``;
        each carries the spec's ``spec_hash`` and the provenance of the
        process that played it (``commit``, ...).
        An executor-level failure (e.g. a killed worker) is recorded like a
        game error; when games of this run failed, one ``RuntimeWarning``
        says how many.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For a bad ``spec``, ``executor`` or ``workers``, a records file
        ``out`` that does not read (:func:`~mpsensor.sweep.read_record_dicts`),
        or (resuming) one that holds games of another spec (game ids not in
        this grid, another ``spec_hash``; before any game is played).
    mpsensor.sweep.MainGuardError
        The default pool was started from a script without the main guard.
    """
    refuse_in_spawned_child()  # an unguarded script re-run by a worker: exit now
    _check_executor(executor)
    check_instance("spec", spec, SweepSpec)
    if workers is not None:
        check_int("workers", workers, minimum=1)
    if not isinstance(out, (str, os.PathLike)):
        fail("out", "must be a path", out)
    if not isinstance(resume, bool):
        fail("resume", "must be a bool", resume)
    check_bool("progress", progress)
    path = Path(out)
    if path.is_dir():
        fail("out", "is a directory; give the path of a JSON Lines file", os.fspath(out))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail("out", f"its directory cannot be created ({exc.strerror})", os.fspath(out))
    games = spec.games()
    digest = spec_hash(spec)
    ids = [g.game_id for g in games]
    done = _done(path, resume)
    _check_same_spec(out, done, games, spec)
    pending = [g for g in games if g.game_id not in done]
    pending.sort(key=_cost, reverse=True)  # longest first: a short tail on the pool
    own = cluster = None  # a pool or a Dask cluster of this call: started before
    if executor is None and pending:  # the file is touched
        own = start_pool(workers or os.cpu_count() or 1)
    elif executor == "dask" and pending:
        executor, cluster = start_dask(workers)
    desc = spec.name or "sweep"
    if progress and not sys.stderr.isatty():  # a log or a pipe: a line every 30 s
        bar: Any = PlainProgress(desc, len(pending), unit="games", interval=PROGRESS_INTERVAL)
    else:
        bar = tqdm(total=len(pending), unit="game", desc=desc, disable=not progress)
    new: list[dict[str, Any]] = []
    try:
        _prepare(path, resume, done)
        if isinstance(bar, PlainProgress):  # said at once: a large grid takes long
            kept = (
                f", {len(ids) - len(pending)} already recorded" if len(pending) < len(ids) else ""
            )
            _log.info("%s: %d games to play%s", desc, len(pending), kept)
        with open_append(path) as f:  # O_NOFOLLOW: never through a planted symlink
            for params, res in _iter_results(pending, own or executor, workers):
                if isinstance(res, BaseException):
                    res = GameRecord.failed(params, res, provenance=provenance()).to_dict()
                res["spec_hash"] = digest
                append_record(f, res)
                done[res["game_id"]] = json.loads(dumps_record(res))
                new.append(res)
                bar.update(1)
    except BaseException:
        if own is not None:
            stop_pool(own)
        raise
    finally:
        bar.close()
        if cluster is not None:
            executor.close()
            cluster.close()
    if own is not None:
        own.shutdown(cancel_futures=True)
    _say_failures(new)
    return [done[i] for i in ids if i in done]
