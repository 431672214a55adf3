"""Connecting to Dask: the lazy import, scheduler addresses, clients and local clusters.

Dask is optional (the ``distributed`` extra). Everything here imports it only when
called, and a missing install is an :class:`DaskNotInstalledError` error that names the extra.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import re
from collections.abc import Iterator
from types import ModuleType
from typing import Any

from totter.errors import InputError, MissingDependencyError, TotterError

#: How to install the extra, as shown in errors.
INSTALL_HINT = (
    "pip install 'totter[distributed]' (from a checkout: pip install -e '.[distributed]')"
)
#: The only interface a local cluster listens on.
LOCAL_HOST = "127.0.0.1"
#: Dask settings for the local clusters Totter starts. Dask's housekeeping (a 20 ms
#: event-loop tick, the 10 ms stack profiler, system and memory monitors) kept ~0.11 of a
#: core busy on an idle 2-worker cluster; with these, ~0.03 (measured with
#: benchmarks/distributed.py's CPU accounting). They only make monitoring coarser.
QUIET_CONFIG: dict[str, object] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}
#: Seconds to wait for a scheduler before giving up.
DEFAULT_CONNECT_TIMEOUT = 10.0

_ADDRESS = re.compile(
    r"^(?:(?P<proto>tcp|tls)://)?(?P<host>\[[0-9a-fA-F:]+\]|[^\s:/\[\]]+):(?P<port>\d{1,5})$"
)


class DaskNotInstalledError(MissingDependencyError, ImportError):
    """Dask distributed is not installed (install the ``distributed`` extra)."""


class SchedulerUnreachableError(TotterError, ConnectionError):
    """No Dask scheduler answered at the given address within the timeout."""


def require_distributed() -> ModuleType:
    """Import and return ``distributed``.

    Raises:
        DaskNotInstalledError: If Dask distributed is not installed, naming the extra to install.
    """
    try:
        import distributed
    except ImportError as exc:
        raise DaskNotInstalledError(
            f"Dask distributed is not installed ({exc}); install Totter's 'distributed' "
            f"extra: {INSTALL_HINT}"
        ) from None
    return distributed


def check_address(address: str) -> str:
    """Normalise a scheduler address to ``PROTO://HOST:PORT``.

    Args:
        address: ``tcp://HOST:PORT``, ``tls://HOST:PORT`` or ``HOST:PORT`` (tcp assumed).

    Returns:
        The address with its protocol.

    Raises:
        ValueError: If it is not of that form or the port is out of range.
    """
    if not isinstance(address, str):
        raise InputError(f"a scheduler address must be a string, got {type(address).__name__}")
    m = _ADDRESS.match(address.strip())
    if m is None:
        raise InputError(
            f"bad scheduler address {address!r}: expected tcp://HOST:PORT (the address "
            "`dask scheduler` prints, e.g. tcp://127.0.0.1:8786)"
        )
    port = int(m["port"])
    if not 1 <= port <= 65535:
        raise InputError(f"bad scheduler address {address!r}: port {port} is not in 1..65535")
    return f"{m['proto'] or 'tcp'}://{m['host']}:{port}"


def connect(address: str, timeout: float = DEFAULT_CONNECT_TIMEOUT) -> Any:
    """A ``distributed.Client`` connected to the scheduler at ``address``.

    Args:
        address: The scheduler's address (see :func:`check_address`).
        timeout: Seconds to keep trying before giving up.

    Returns:
        The connected client (close it when done).

    Raises:
        DaskNotInstalledError: Without the ``distributed`` extra.
        ValueError: For a malformed address.
        SchedulerUnreachableError: If no scheduler answered within ``timeout`` seconds.
    """
    distributed = require_distributed()
    address = check_address(address)
    if not timeout > 0:
        raise InputError(f"timeout must be positive, got {timeout!r}")
    try:
        return distributed.Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise SchedulerUnreachableError(
            f"cannot reach a Dask scheduler at {address} within {timeout:g} s "
            f"({type(exc).__name__}: {exc}); start one with `dask scheduler` on that "
            "machine and check the address, the port and any firewall"
        ) from None


def start_local_cluster(
    n_workers: int, threads_per_worker: int = 1, *, memory_limit: str | int = "auto"
) -> tuple[Any, Any]:
    """Start a local Dask cluster of worker processes listening on 127.0.0.1 only.

    Args:
        n_workers: Worker processes.
        threads_per_worker: Task threads in each worker process.
        memory_limit: Per-worker memory limit, as Dask takes it.

    Returns:
        ``(cluster, client)``; close the client, then the cluster.

    Raises:
        DaskNotInstalledError: Without the ``distributed`` extra.
        ValueError: For a worker or thread count below 1.
    """
    distributed = require_distributed()
    for name, value in (("n_workers", n_workers), ("threads_per_worker", threads_per_worker)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise InputError(f"{name} must be a positive integer, got {value!r}")
    import dask

    with dask.config.set(QUIET_CONFIG):
        cluster = distributed.LocalCluster(
            n_workers=n_workers,
            threads_per_worker=threads_per_worker,
            processes=True,
            host=LOCAL_HOST,
            scheduler_port=0,
            dashboard_address=f"{LOCAL_HOST}:0",
            worker_dashboard_address=None,
            protocol="tcp://",
            memory_limit=memory_limit,
            silence_logs=logging.ERROR,
        )
    try:
        client = distributed.Client(cluster, set_as_default=False)
    except BaseException:
        cluster.close()
        raise
    return cluster, client


@contextlib.contextmanager
def dask_client(
    scheduler: str | None = None,
    workers: int | None = None,
    *,
    timeout: float = DEFAULT_CONNECT_TIMEOUT,
    threads_per_worker: int = 1,
) -> Iterator[Any]:
    """A client for a remote scheduler, or for a local cluster started (and stopped) here.

    Args:
        scheduler: A scheduler address, or ``None``/``"local"`` for a local cluster.
        workers: Worker processes of the local cluster (default 2); ignored for a
            remote scheduler, whose workers are started separately.
        timeout: Seconds to wait for a remote scheduler.
        threads_per_worker: Task threads per local worker process.

    Yields:
        A ``distributed.Client``.
    """
    if scheduler is not None and scheduler != "local":
        client = connect(scheduler, timeout=timeout)
        quiet_interrupted_gathers(client)
        try:
            yield client
        finally:
            client.close()
        return
    cluster, client = start_local_cluster(workers or 2, threads_per_worker)
    quiet_interrupted_gathers(client)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def quiet_interrupted_gathers(client: Any) -> None:
    """Keep asyncio from printing the tasks that an interrupted ``gather`` leaves behind.

    When Ctrl-C or SIGTERM stops ``client.gather`` while it waits, closing the client
    ends its waiting tasks with Dask's ``AllExit`` (or cancels them); asyncio then logs
    each as "Task exception was never retrieved" with a traceback, after which the
    command's own one-line message would come. Those are dropped here; anything else
    still goes to the loop's usual handler.
    """
    loop = getattr(getattr(client, "loop", None), "asyncio_loop", None)
    if loop is None:
        return
    try:
        from distributed.client import AllExit
    except ImportError:  # pragma: no cover - another distributed layout
        return
    previous = loop.get_exception_handler()

    def handler(loop: asyncio.AbstractEventLoop, context: dict[str, Any]) -> None:
        if isinstance(context.get("exception"), (AllExit, asyncio.CancelledError)):
            return
        if previous is not None:
            previous(loop, context)
        else:
            loop.default_exception_handler(context)

    loop.set_exception_handler(handler)


def worker_slots(client: Any) -> int:
    """Task threads over all the client's workers (at least 1)."""
    return max(1, sum(client.nthreads().values()))
