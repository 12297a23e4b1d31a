r"""Many games in parallel: benchmarking Theorem 4.1 (layer 6).

A :class:`SweepSpec` is a parameter grid (side :math:`L`, radius :math:`r`,
:math:`k`, :math:`N`, :math:`M`, target speed range, pursuer
``v_max``/``omega_max``, game ``dt``/``t_max``, seeds); every point of the
grid is one game with a deterministic :func:`game_id`.  :func:`run_sweep`
plays the games on a local process pool (default) or a Dask cluster and
writes one JSON Lines record per game; :func:`report` turns records into
tables, figures and the numbers that answer "does :math:`N \ge N_{\min}`
end the game, within :math:`T_u`?".

Random games (:func:`make_game`)
    Common random numbers: the targets of a game depend only on its
    ``seed`` (and ``M``, ``L``, speeds), not on ``N``, so games that differ
    only in ``N`` face the same targets.

    - **Sensors** (stream ``default_rng([seed, 2])``): with ``N`` smaller
      than :func:`mpsensor.bounds.total_coverage_count` the ``"paper"``
      boundary ring of :func:`mpsensor.bounds.boundary_configuration`
      (``N`` centres equally spaced along the perimeter, deterministic);
      otherwise the provable ``"sides"`` ring (total 2-coverage, erratum B2)
      plus ``N - total_coverage_count`` sensors uniform in S.  Every sensor
      is a mobile point robot with ``v_max = v_pursuer_max``, ``omega_max``,
      heading towards the centre of S.
    - **Targets** (stream ``default_rng([seed, 1])``): target ``j`` enters at
      ``t0 = j * target_interval`` at a uniform point of a uniform side
      (within ``[0.05 L, 0.95 L]`` along it, away from the corners), heading
      the inward normal plus a uniform offset in
      ``(-heading_spread, heading_spread)``, speed uniform in
      ``[v_target_min, v_target_max]``.

Bounds in the records
    ``t_u_printed`` and ``t_u_corrected`` are :func:`mpsensor.bounds.t_u`
    with ``v_target_min`` and ``v_target_mean = (v_target_min +
    v_target_max) / 2`` of the spec (not of the drawn speeds) and
    ``v_pursuer_mean = v_pursuer_max`` (sensors drive their references at
    full speed); ``n_min`` is :func:`mpsensor.bounds.n_min`.

Execution
    CasADi objects never cross process boundaries: a worker receives the
    parameters (a plain dict), builds the scenario and plays it.  The
    parent process is the only writer of the output file; each record is
    one ``write`` of its full line, then ``flush`` and ``os.fsync``.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import sys
import tempfile
import time
import tomllib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "GRID_KEYS",
    "SweepSpec",
    "game_id",
    "load_records",
    "load_sweep_spec",
    "make_game",
    "play_game",
    "report",
    "run_sweep",
]

#: Keys of a spec that are lists (the grid axes), in the order of the game id.
GRID_KEYS: tuple[str, ...] = (
    "side",
    "radius",
    "k",
    "n_sensors",
    "n_targets",
    "v_target",
    "v_pursuer_max",
    "omega_max",
    "dt",
    "t_max",
    "seeds",
)

_SCALAR_KEYS: tuple[str, ...] = (
    "name",
    "t_max_factor",
    "target_interval",
    "heading_spread",
    "capture_radius",
    "capture_timeframe",
    "replan_interval",
)

_DIST_VERSIONS = ("mpsensor", "casadi", "shapely", "numpy")


def _tuple(name: str, value: Any, kind: type) -> tuple:
    items = value if isinstance(value, (list, tuple)) else [value]
    out = []
    for x in items:
        if kind is int:
            if isinstance(x, bool) or not isinstance(x, (int, np.integer)):
                raise ValueError(f"{name}: must be a list of integers, got {value!r}")
            out.append(int(x))
        else:
            if isinstance(x, bool) or not isinstance(x, (int, float, np.number)):
                raise ValueError(f"{name}: must be a list of numbers, got {value!r}")
            out.append(float(x))
    if not out:
        raise ValueError(f"{name}: must not be empty")
    return tuple(out)


@dataclass(frozen=True)
class SweepSpec:
    r"""A parameter grid of games (see the module docstring for the games).

    Every grid axis is a tuple; the games are the Cartesian product of the
    axes, in the order of :data:`GRID_KEYS`, ``seeds`` varying fastest.

    Parameters
    ----------
    side, radius : tuple of float
        :math:`L` and :math:`r`, m.
    k : tuple of int
        Required detections (>= 2).
    n_sensors, n_targets : tuple of int
        :math:`N` and :math:`M` (>= 1).
    v_target : tuple of (float, float)
        Target speed ranges ``(v_target_min, v_target_max)``, m/s.
    v_pursuer_max, omega_max : tuple of float
        Sensor limits, m/s and rad/s (``v_pursuer_max`` must exceed the
        target maximum speed: a game that breaks it records the error).
    dt : tuple of float
        Game time step, s.
    t_max : tuple of float
        Time limit, s.  Empty: ``t_max_factor`` times the corrected
        :math:`T_u` of the game.
    seeds : tuple of int
        Game seeds (>= 0), the seed of :class:`mpsensor.sim.GameConfig` too.
    t_max_factor : float or None
        Used when ``t_max`` is empty.
    target_interval : float
        ``t0`` of target ``j`` is ``j * target_interval``, s.
    heading_spread : float
        Half-width of the heading offset about the inward normal, rad
        (``0 < spread <= pi/2``).
    capture_radius : float or None
        m; ``None``: the simulator's default ``0.02 L``.
    capture_timeframe, replan_interval : float
        s, passed to :class:`mpsensor.sim.GameConfig`.
    name : str
    """

    side: tuple[float, ...] = (10.0,)
    radius: tuple[float, ...] = (2.5,)
    k: tuple[int, ...] = (3,)
    n_sensors: tuple[int, ...] = (9,)
    n_targets: tuple[int, ...] = (1,)
    v_target: tuple[tuple[float, float], ...] = ((0.1, 0.2),)
    v_pursuer_max: tuple[float, ...] = (1.0,)
    omega_max: tuple[float, ...] = (2.0,)
    dt: tuple[float, ...] = (0.25,)
    t_max: tuple[float, ...] = ()
    seeds: tuple[int, ...] = (0,)
    t_max_factor: float | None = 2.0
    target_interval: float = 5.0
    heading_spread: float = math.pi / 3
    capture_radius: float | None = None
    capture_timeframe: float = 0.1
    replan_interval: float = 1.0
    name: str = ""

    def __post_init__(self) -> None:
        ints = {"k", "n_sensors", "n_targets", "seeds"}
        for key in GRID_KEYS:
            value = getattr(self, key)
            if key == "v_target":
                pairs = value
                if (
                    isinstance(pairs, (list, tuple))
                    and len(pairs) == 2
                    and all(isinstance(x, (int, float)) for x in pairs)
                ):
                    pairs = [pairs]
                out = []
                for p in pairs:
                    lo, hi = _tuple("v_target", p, float)
                    if not 0 < lo <= hi:
                        raise ValueError(f"v_target: need 0 < min <= max, got {p!r}")
                    out.append((lo, hi))
                if not out:
                    raise ValueError("v_target: must not be empty")
                object.__setattr__(self, key, tuple(out))
            elif key == "t_max" and (value == () or value == []):
                object.__setattr__(self, key, ())
            else:
                object.__setattr__(self, key, _tuple(key, value, int if key in ints else float))
        for key in ("side", "radius", "v_pursuer_max", "omega_max", "dt", "t_max"):
            if any(x <= 0 for x in getattr(self, key)):
                raise ValueError(f"{key}: must be > 0, got {getattr(self, key)!r}")
        for key, low in (("k", 2), ("n_sensors", 1), ("n_targets", 1), ("seeds", 0)):
            if any(x < low for x in getattr(self, key)):
                raise ValueError(f"{key}: must be >= {low}, got {getattr(self, key)!r}")
        if not self.t_max:
            if self.t_max_factor is None or not self.t_max_factor > 0:
                raise ValueError(
                    f"t_max_factor: must be > 0 when t_max is empty, got {self.t_max_factor!r}"
                )
        if not self.target_interval >= 0:
            raise ValueError(f"target_interval: must be >= 0, got {self.target_interval!r}")
        if not 0 < self.heading_spread <= math.pi / 2:
            raise ValueError(f"heading_spread: must be in (0, pi/2], got {self.heading_spread!r}")

    @property
    def n_games(self) -> int:
        """Number of games of the grid."""
        axes = [getattr(self, key) or (None,) for key in GRID_KEYS]
        return math.prod(len(a) for a in axes)

    def games(self) -> list[dict[str, Any]]:
        """The parameters of every game, in grid order (plain dicts; each has
        ``"game_id"``)."""
        axes = [getattr(self, key) or (None,) for key in GRID_KEYS]
        out = []
        for combo in itertools.product(*axes):
            g = dict(zip(GRID_KEYS, combo, strict=True))
            v_lo, v_hi = g.pop("v_target")
            seed = g.pop("seeds")
            params = {
                "side": g["side"],
                "radius": g["radius"],
                "k": g["k"],
                "n_sensors": g["n_sensors"],
                "n_targets": g["n_targets"],
                "v_target_min": v_lo,
                "v_target_max": v_hi,
                "v_pursuer_max": g["v_pursuer_max"],
                "omega_max": g["omega_max"],
                "dt": g["dt"],
                "t_max": g["t_max"],
                "t_max_factor": None if g["t_max"] is not None else self.t_max_factor,
                "target_interval": self.target_interval,
                "heading_spread": self.heading_spread,
                "capture_radius": self.capture_radius,
                "capture_timeframe": self.capture_timeframe,
                "replan_interval": self.replan_interval,
                "seed": seed,
            }
            params["game_id"] = game_id(params)
            out.append(params)
        return out

    def subset(self, **axes: Any) -> SweepSpec:
        """A copy with some grid axes replaced (e.g. ``seeds=(0, 1)``)."""
        return dataclasses.replace(self, **axes)


def game_id(params: Mapping[str, Any]) -> str:
    """Deterministic id of a game: a readable prefix plus 8 hex digits of the
    SHA-1 of every parameter (so games differing in a fixed key differ too).

    Example: ``"L10-r2.5-k3-N9-M3-s7-1a2b3c4d"``.
    """
    body = {k: v for k, v in params.items() if k != "game_id"}
    digest = hashlib.sha1(json.dumps(body, sort_keys=True).encode()).hexdigest()[:8]
    p = params
    return (
        f"L{p['side']:g}-r{p['radius']:g}-k{p['k']}-N{p['n_sensors']}-M{p['n_targets']}"
        f"-s{p['seed']}-{digest}"
    )


def load_sweep_spec(path: str | os.PathLike[str]) -> SweepSpec:
    """Read a sweep spec from TOML (keys: ``problems/README.md``, "Sweep spec files").

    Every key is optional (defaults of :class:`SweepSpec`); a grid key may be
    a scalar or a list; ``seeds`` may also be ``{ count = n, start = s }``.
    Unknown keys, an unreadable file and invalid TOML raise ``ValueError``.
    """
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the sweep spec ({exc.strerror})") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML ({exc})") from exc
    data.pop("schema_version", None)
    data.pop("description", None)
    unknown = set(data) - set(GRID_KEYS) - set(_SCALAR_KEYS)
    if unknown:
        raise ValueError(f"{path}: unknown keys {sorted(unknown)}")
    seeds = data.get("seeds")
    if isinstance(seeds, dict):
        start = int(seeds.get("start", 0))
        data["seeds"] = tuple(range(start, start + int(seeds["count"])))
    return SweepSpec(**data)


# --------------------------------------------------------------------------
# one game

_INWARD = (math.pi / 2, math.pi, -math.pi / 2, 0.0)  # bottom, right, top, left


def make_game(params: Mapping[str, Any]):
    """Build the random game of one parameter set (module docstring).

    Parameters
    ----------
    params : mapping
        One element of :meth:`SweepSpec.games`.

    Returns
    -------
    mpsensor.scenario.Scenario

    Raises
    ------
    ValueError or mpsensor.errors.ScenarioError
        For impossible parameters (e.g. ``v_pursuer_max <= v_target_max``).
    """
    from mpsensor.bounds import boundary_configuration, total_coverage_count
    from mpsensor.scenario import Scenario, Sensor, Target, Workspace

    side, radius = float(params["side"]), float(params["radius"])
    n, m, seed = int(params["n_sensors"]), int(params["n_targets"]), int(params["seed"])
    v_lo, v_hi = float(params["v_target_min"]), float(params["v_target_max"])
    v_p = float(params["v_pursuer_max"])
    if not v_p > v_hi:
        raise ValueError(
            f"v_pursuer_max: must be > v_target_max ({v_hi!r}) (V_p,max > V_tau,max), got {v_p!r}"
        )
    t_rng = np.random.default_rng([seed, 1])
    s_rng = np.random.default_rng([seed, 2])
    tcc = total_coverage_count(side, radius)
    if n < tcc:
        pos = boundary_configuration(side, radius, n, layout="paper")
    else:
        ring = boundary_configuration(side, radius, layout="sides")
        pos = np.vstack([ring, s_rng.uniform(0.0, side, size=(n - tcc, 2))])
    centre = np.array([side / 2, side / 2])
    sensors = [
        Sensor(
            position=(float(p[0]), float(p[1])),
            radius=radius,
            heading=float(math.atan2(centre[1] - p[1], centre[0] - p[0])),
            v_max=v_p,
            omega_max=float(params["omega_max"]),
        )
        for p in pos
    ]
    sides = t_rng.integers(0, 4, size=m)
    along = t_rng.uniform(0.05 * side, 0.95 * side, size=m)
    offsets = t_rng.uniform(-1.0, 1.0, size=m) * float(params["heading_spread"])
    speeds = t_rng.uniform(v_lo, v_hi, size=m)
    targets = []
    for j in range(m):
        q, a = int(sides[j]), float(along[j])
        entry = [(a, 0.0), (side, a), (side - a, side), (0.0, side - a)][q]
        targets.append(
            Target(
                entry_point=entry,
                heading=_INWARD[q] + float(offsets[j]),
                speed=float(speeds[j]),
                t0=j * float(params["target_interval"]),
            )
        )
    return Scenario(
        workspace=Workspace(side),
        sensors=tuple(sensors),
        targets=tuple(targets),
        k=int(params["k"]),
        name=str(params.get("game_id", "")),
    )


def _bounds(params: Mapping[str, Any]) -> dict[str, Any]:
    from mpsensor.bounds import n_min, t_u

    args = (
        params["side"],
        params["radius"],
        params["k"],
        params["n_targets"],
        params["n_sensors"],
        params["v_target_min"],
        0.5 * (params["v_target_min"] + params["v_target_max"]),
        params["v_pursuer_max"],
        params["v_pursuer_max"],
    )
    return {
        "n_min": n_min(params["side"], params["radius"], params["k"]),
        "t_u_printed": t_u(*args, as_printed=True),
        "t_u_corrected": t_u(*args),
    }


def _versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {}
    for dist in _DIST_VERSIONS:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


_RESULT_KEYS = (
    "terminated",
    "t_f",
    "end_time",
    "captures",
    "detections",
    "escapes",
    "n_min",
    "t_u_printed",
    "t_u_corrected",
)


def play_game(params: Mapping[str, Any]) -> dict[str, Any]:
    """Play one game and return its record (never raises for a game error).

    This is the function the workers run (a top-level function of an
    importable module, so it pickles by reference).  Record keys: the
    parameters, ``game_id``, ``terminated``, ``t_f`` (the end time of a
    terminated game, else ``None``), ``end_time``, ``captures``,
    ``detections``, ``escapes``, ``n_min``, ``t_u_printed``,
    ``t_u_corrected``, ``wall_time`` (s), ``error`` (``None`` or
    ``"ExceptionType: message"``) and ``versions``.
    """
    from mpsensor.sim import GameConfig, simulate

    t0 = time.perf_counter()
    record: dict[str, Any] = dict(params)
    record.update({key: None for key in _RESULT_KEYS})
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
    return record


# --------------------------------------------------------------------------
# the output file


def _dumps(record: Mapping[str, Any]) -> str:
    from mpsensor.io import to_jsonable

    return json.dumps(to_jsonable(record), sort_keys=True, allow_nan=False)


def load_records(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The records of a JSON Lines file; lines that do not parse (a
    truncated last line after a crash) are skipped, duplicates of a
    ``game_id`` keep the first."""
    out, seen = [], set()
    p = Path(path)
    if not p.exists():
        return out
    for line in p.read_text(encoding="utf-8").splitlines():
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue
        if not isinstance(rec, dict) or "game_id" not in rec or rec["game_id"] in seen:
            continue
        seen.add(rec["game_id"])
        out.append(rec)
    return out


def _rewrite(path: Path, records: Sequence[Mapping[str, Any]]) -> None:
    """Replace ``path`` atomically by exactly these records (keeping its mode)."""
    mode = path.stat().st_mode & 0o777 if path.exists() else 0o644
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write("".join(_dumps(r) + "\n" for r in records))
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _append(f, record: Mapping[str, Any]) -> None:
    f.write(_dumps(record) + "\n")  # the full line in one write
    f.flush()
    os.fsync(f.fileno())


# --------------------------------------------------------------------------
# executors


def _dask_client(executor: Any, workers: int | None):
    """(client, owned cluster or None) for ``executor="dask"`` or a Client."""
    import distributed

    if executor != "dask":
        return executor, None
    try:
        return distributed.get_client(), None
    except ValueError:
        return _local_cluster(workers or os.cpu_count() or 1)


def _local_cluster(workers: int):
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
        The records of every game of the spec, in grid order (those found
        in ``out`` included).  Identical on every executor except for
        ``wall_time``.  An executor-level failure (e.g. a killed worker) is
        recorded like a game error.
    """
    from tqdm import tqdm

    if isinstance(executor, str) and executor not in ("serial", "dask"):
        raise ValueError(
            f"executor: must be None, 'serial', 'dask' or an executor, got {executor!r}"
        )
    if executor is not None and not isinstance(executor, str) and not hasattr(executor, "submit"):
        raise ValueError(f"executor: must have a submit method, got {executor!r}")
    if not isinstance(spec, SweepSpec):
        raise ValueError(f"spec: must be a SweepSpec, got {spec!r}")
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    games = spec.games()
    ids = [g["game_id"] for g in games]
    done: dict[str, dict[str, Any]] = {}
    if resume and path.exists():
        kept = load_records(path)
        raw = path.read_text(encoding="utf-8")
        if raw and (not raw.endswith("\n") or len(kept) != len(raw.splitlines())):
            _rewrite(path, kept)
        done = {r["game_id"]: r for r in kept}
    elif path.exists():
        _rewrite(path, [])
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
                    rec = dict(params)
                    rec.update({key: None for key in _RESULT_KEYS})
                    rec.update(
                        error=f"{type(res).__name__}: {res}", wall_time=None, versions=_versions()
                    )
                    res = rec
                _append(f, res)
                done[res["game_id"]] = json.loads(_dumps(res))
                bar.update(1)
    finally:
        bar.close()
    return [done[i] for i in ids if i in done]


# --------------------------------------------------------------------------
# report


def report(
    records_or_path: Iterable[Mapping[str, Any]] | str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
) -> dict[str, Any]:
    """Tables and figures of a sweep: ``report.md``, PNG figures, ``report.json``.

    Records with an ``error`` are listed but left out of every statistic.

    Parameters
    ----------
    records_or_path : iterable of dict or path
        Records of :func:`run_sweep`, or its JSON Lines file.
    out_dir : path
        Created if needed.

    Returns
    -------
    dict
        ``answers``: ``fraction_terminated_n_ge_n_min``,
        ``fraction_not_terminated_n_lt_n_min`` (with their counts),
        ``max_t_f_over_t_u_corrected`` / ``_printed`` (over all terminated
        games and over ``N >= N_min``), the number of ``N >= N_min`` games
        with ``t_f > T_u``; ``termination_by_k_n`` and ``termination`` (per
        ``(k, M, N)``) rows; ``t_f_over_t_u`` per N (count, median, p90,
        max, corrected and printed); ``t_ell`` (for each ``(k, M)``,
        ``ell = 1..ell_max``: ``N_l``, ``T_l`` corrected and printed, and the
        observed ``t_f`` per N); ``errors``; ``files`` written
        (``termination_rate.png``, ``tf_over_tu.png``, ``report.md``,
        ``report.json``).
    """
    from mpsensor._sweep_report import report as _report

    return _report(records_or_path, out_dir)
