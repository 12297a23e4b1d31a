"""Play the games of a sweep: :func:`play_game` and :func:`run_sweep`.

Execution: CasADi objects never cross process boundaries.  A worker
receives the parameters of a game (a plain dict, an element of
:meth:`~mpsensor.sweep.SweepSpec.games`), builds the scenario
(:func:`~mpsensor.sweep.make_game`), plays it and returns its record (a
plain dict, :meth:`GameRecord.to_dict <mpsensor.sweep.records.GameRecord>`).
The parent process is the only writer of the output file; each record is
one ``write`` of its full line, then ``flush`` and ``os.fsync``
(:func:`~mpsensor.sweep.records.append_record`).
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from tqdm import tqdm

from mpsensor._validation import check_instance, check_int, fail
from mpsensor.bounds import n_min, t_u
from mpsensor.scenario import GameConfig
from mpsensor.sim import simulate
from mpsensor.sweep.games import make_game
from mpsensor.sweep.records import (
    RESULT_FIELDS,
    GameRecord,
    append_record,
    dumps_record,
    load_records,
    write_records,
)
from mpsensor.sweep.spec import SweepSpec

__all__ = ["play_game", "run_sweep"]

_DIST_VERSIONS = ("mpsensor", "casadi", "shapely", "numpy")


def _bounds(params: Mapping[str, Any]) -> dict[str, Any]:
    """``n_min`` and the printed and corrected ``t_u`` of a game (:class:`GameRecord`)."""
    args = {
        "side": params["side"],
        "radius": params["radius"],
        "k": params["k"],
        "n_targets": params["n_targets"],
        "n_sensors": params["n_sensors"],
        "v_target_min": params["v_target_min"],
        "v_target_mean": 0.5 * (params["v_target_min"] + params["v_target_max"]),
        "v_pursuer_mean": params["v_pursuer_max"],
        "v_pursuer_max": params["v_pursuer_max"],
    }
    return {
        "n_min": n_min(params["side"], params["radius"], params["k"]),
        "t_u_printed": t_u(**args, as_printed=True),
        "t_u_corrected": t_u(**args),
    }


def _versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {}
    for dist in _DIST_VERSIONS:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


def play_game(params: Mapping[str, Any]) -> dict[str, Any]:
    """Play one game and return its record (never raises for a game error).

    This is the function the workers run (a top-level function of an
    importable module, so it pickles by reference).

    Parameters
    ----------
    params : mapping
        One element of :meth:`mpsensor.sweep.SweepSpec.games`.

    Returns
    -------
    dict
        :meth:`GameRecord.to_dict <mpsensor.sweep.records.GameRecord.to_dict>`:
        the parameters, the bounds, the outcome, ``wall_time``, ``error``
        (``None`` or ``"ExceptionType: message"``) and ``versions``.
    """
    t0 = time.perf_counter()
    record: dict[str, Any] = dict(params)
    record.update({key: None for key in RESULT_FIELDS})
    record["error"] = None
    try:
        scenario = make_game(params)
        record.update(_bounds(params))
        t_max = params["t_max"]
        if t_max is None:
            t_max = float(params["t_max_factor"]) * record["t_u_corrected"]
        config = GameConfig(
            dt=float(params["dt"]),
            t_max=float(t_max),
            capture_radius=params["capture_radius"],
            capture_timeframe=float(params["capture_timeframe"]),
            replan_interval=float(params["replan_interval"]),
            seed=int(params["seed"]),
        )
        result = simulate(scenario, config)
        record["t_max_used"] = float(t_max)
        record["terminated"] = bool(result.terminated)
        record["end_time"] = float(result.end_time)
        record["t_f"] = float(result.end_time) if result.terminated else None
        summary = result.summary
        record["captures"] = summary.captures
        record["detections"] = summary.detections
        record["escapes"] = summary.escapes
    except Exception as exc:  # a failed game is a record, not a crash
        record["error"] = f"{type(exc).__name__}: {exc}"
    record["wall_time"] = time.perf_counter() - t0
    record["versions"] = _versions()
    return GameRecord.from_dict(record).to_dict()


# --------------------------------------------------------------------------
# executors


def _dask_client(executor: Any, workers: int | None) -> tuple[Any, Any]:
    """(client, owned cluster or None) for ``executor="dask"`` or a Client."""
    import distributed

    if executor != "dask":
        return executor, None
    try:
        return distributed.get_client(), None
    except ValueError:
        return _local_cluster(workers or os.cpu_count() or 1)


def _local_cluster(workers: int) -> tuple[Any, Any]:
    """(client, cluster): a Dask LocalCluster of ``workers`` processes, one
    thread each, with the workers' statistical profiler off (it samples the
    task thread every 10 ms, a measurable cost for CPU-bound Python games)."""
    import dask.config
    import distributed

    with dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
    return distributed.Client(cluster), cluster


def _iter_results(
    games: Sequence[dict[str, Any]], executor: Any, workers: int | None
) -> Iterable[tuple[dict[str, Any], dict[str, Any] | BaseException]]:
    """Yield ``(params, record or exception)`` as games finish."""
    fn: Callable[[Mapping[str, Any]], dict[str, Any]] = play_game
    if not games:
        return
    if executor == "serial":
        for g in games:
            yield g, fn(g)
        return
    if executor is None or isinstance(executor, cf.Executor):
        pool = executor
        if pool is None:
            ctx = multiprocessing.get_context("spawn")
            pool = cf.ProcessPoolExecutor(
                max_workers=workers or os.cpu_count() or 1, mp_context=ctx
            )
        try:
            futures = {pool.submit(fn, g): g for g in games}
            for fut in cf.as_completed(futures):
                exc = fut.exception()
                yield futures[fut], fut.result() if exc is None else exc
        finally:
            if executor is None:
                pool.shutdown(cancel_futures=True)
        return
    import distributed

    client, cluster = _dask_client(executor, workers)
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


def _cost(params: Mapping[str, Any]) -> float:
    """Rough relative cost of a game (targets x sensors x steps), for scheduling."""
    t_max = params["t_max"] or params["t_max_factor"] or 1.0
    return params["n_targets"] * params["n_sensors"] * float(t_max) / float(params["dt"])


def _check_executor(executor: Any) -> None:
    if isinstance(executor, str):
        if executor not in ("serial", "dask"):
            fail("executor", "must be None, 'serial', 'dask' or an executor", executor)
    elif executor is not None and not hasattr(executor, "submit"):
        fail("executor", "must have a submit method", executor)


def _resume(path: Path, resume: bool) -> dict[str, dict[str, Any]]:
    """The records already in ``path`` by game id (a truncated last line is
    dropped and the file rewritten); ``resume=False`` empties the file."""
    if not path.exists():
        return {}
    if not resume:
        write_records(path, [])
        return {}
    kept = load_records(path)
    raw = path.read_text(encoding="utf-8")
    if raw and (not raw.endswith("\n") or len(kept) != len(raw.splitlines())):
        write_records(path, kept)
    return {r["game_id"]: r for r in kept}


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
        A tqdm bar with the ETA on stderr (only when stderr is a TTY).

    Returns
    -------
    list of dict
        The records (:class:`~mpsensor.sweep.records.GameRecord` dicts) of
        every game of the spec, in grid order (those found in ``out``
        included).  Identical on every executor except for ``wall_time``.
        An executor-level failure (e.g. a killed worker) is recorded like a
        game error.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For a bad ``spec``, ``executor`` or ``workers``.
    """
    _check_executor(executor)
    check_instance("spec", spec, SweepSpec)
    if workers is not None:
        check_int("workers", workers, minimum=1)
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    games = spec.games()
    ids = [g["game_id"] for g in games]
    done = _resume(path, resume)
    pending = [g for g in games if g["game_id"] not in done]
    pending.sort(key=_cost, reverse=True)  # longest first: a short tail on the pool
    bar = tqdm(
        total=len(pending),
        unit="game",
        desc=spec.name or "sweep",
        disable=not progress or not sys.stderr.isatty(),
    )
    try:
        with path.open("a", encoding="utf-8") as f:
            for params, res in _iter_results(pending, executor, workers):
                if isinstance(res, BaseException):
                    res = GameRecord.failed(params, res, versions=_versions()).to_dict()
                append_record(f, res)
                done[res["game_id"]] = json.loads(dumps_record(res))
                bar.update(1)
    finally:
        bar.close()
    return [done[i] for i in ids if i in done]
