"""The Dask side of a sweep: a bounded connection to a scheduler and a local cluster.

:func:`~mpsensor.sweep.connect_dask` first shakes hands with the peer itself, under one
deadline (``distributed.Client`` waits for the peer's handshake without
one: a TCP server that accepts and stays silent would hang it), then
connects; every failure of a peer that is not a Dask scheduler (silence,
an HTTP answer, garbage, a closed connection) is one line naming
``scheduler``.
"""

from __future__ import annotations

import asyncio
import concurrent.futures as cf
import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from mpsensor._validation import check_positive, fail
from mpsensor.errors import require_extra

__all__ = ["MAX_CONNECT_TIMEOUT", "connect_dask"]

#: The longest wait for a scheduler (s): ``timeout`` above it is refused.
MAX_CONNECT_TIMEOUT = 300.0


@contextmanager
def _quiet() -> Iterator[None]:
    """distributed's loggers silenced (the one-line error says it all)."""
    quiet = [logging.getLogger(n) for n in ("distributed", "distributed.client", "asyncio")]
    levels = [log.level for log in quiet]
    for log in quiet:
        log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for log, level in zip(quiet, levels, strict=True):
            log.setLevel(level)


def _require_dask() -> Any:
    """``distributed``, or one line naming the extra that installs it."""
    require_extra("dask", "dask", "a Dask cluster (executor='dask', --scheduler)")
    return require_extra("distributed", "dask", "a Dask cluster (executor='dask', --scheduler)")


def _reason(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text[:160]}" if text else type(exc).__name__


async def _shake_hands(address: str, timeout: float) -> None:
    from distributed.comm import connect

    async def shake() -> None:
        comm = await connect(address, timeout=timeout)
        await comm.close()

    await asyncio.wait_for(shake(), timeout)


def _handshake(address: str, timeout: float) -> None:
    """Connect and complete Dask's handshake within ``timeout`` (in a thread of
    its own, so that a running event loop of the caller does not matter)."""
    with cf.ThreadPoolExecutor(1) as ex:
        ex.submit(asyncio.run, _shake_hands(address, timeout)).result()


def connect_dask(address: str, *, timeout: float = 3.0) -> Any:
    """A :class:`distributed.Client` of the Dask scheduler at ``address``.

    Parameters
    ----------
    address : str
        E.g. ``"tcp://10.0.0.5:8786"`` (``dask scheduler`` prints it).
    timeout : float
        Seconds to wait for the scheduler, in (0, :data:`MAX_CONNECT_TIMEOUT`]
        (the handshake and the connection each get at most this long).

    Returns
    -------
    distributed.Client

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming ``timeout`` for a value out of range; naming ``scheduler``
        when no scheduler answers at ``address`` within ``timeout``, the
        peer is not a Dask scheduler (any failure of the handshake) or the
        address does not parse (one line, not the connection's traceback).
    """
    timeout = check_positive("timeout", timeout)
    if timeout > MAX_CONNECT_TIMEOUT:
        fail("timeout", f"must be <= {MAX_CONNECT_TIMEOUT:g} (seconds)", timeout)
    if not isinstance(address, str) or not address.strip():
        fail("scheduler", "must be a Dask scheduler address such as tcp://host:8786", address)
    distributed = _require_dask()

    with _quiet():
        try:
            _handshake(address, timeout)
        except TimeoutError:
            fail("scheduler", f"no Dask scheduler answered within {timeout:g} s", address)
        except (ValueError, TypeError) as exc:
            if "://" not in address or isinstance(exc, TypeError):
                fail("scheduler", f"is not a Dask scheduler address ({_reason(exc)})", address)
            fail("scheduler", f"is not a Dask scheduler ({_reason(exc)})", address)
        except OSError as exc:
            fail("scheduler", f"no Dask scheduler answered ({_reason(exc)})", address)
        except Exception as exc:  # MemoryError on a garbage frame length, ...
            fail("scheduler", f"is not a Dask scheduler ({_reason(exc)})", address)
        try:
            return distributed.Client(address, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            fail(
                "scheduler",
                f"no Dask scheduler answered within {timeout:g} s ({_reason(exc)})",
                address,
            )
        except Exception as exc:
            fail("scheduler", f"is not a Dask scheduler ({_reason(exc)})", address)


def dask_client(executor: Any, workers: int | None) -> tuple[Any, Any]:
    """(client, owned cluster or None) for ``executor="dask"`` or a Client."""
    import distributed

    if executor != "dask":
        return executor, None
    try:
        return distributed.get_client(), None
    except ValueError:
        return local_cluster(workers or os.cpu_count() or 1)


def local_cluster(workers: int) -> tuple[Any, Any]:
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


def start_dask(workers: int | None) -> tuple[Any, Any]:
    """(client, owned cluster or None) of ``executor="dask"``, started before a
    records file is touched.

    Raises
    ------
    RuntimeError
        One line when the LocalCluster does not start (its first cause, and
        the main-guard hint: its workers are spawned processes too).
    """
    _require_dask()  # a missing extra is one line, not a cluster that "did not start"
    try:
        return dask_client("dask", workers)
    except Exception as exc:
        cause = exc.__cause__ or exc
        raise RuntimeError(
            f"the Dask LocalCluster did not start ({_reason(cause)}); when run_sweep is"
            ' called from a script, the call must be under `if __name__ == "__main__":`'
            " (the workers re-import the script); the records file was not touched"
        ) from None
