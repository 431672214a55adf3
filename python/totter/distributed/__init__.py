"""Scale out on Dask: an evaluator, cluster helpers, and the experiments' Dask executor.

Dask is optional: install the ``distributed`` extra (``pip install -e '.[distributed]'``).
Importing this package does not import Dask; the functions below do, with a
:class:`DaskNotInstalledError` error naming the extra if it is missing.

- :class:`DaskEvaluator`: the Evaluator protocol on a cluster.
- :func:`dask_client`: a client for ``tcp://HOST:PORT`` or for a local cluster.
- :func:`connect`, :func:`start_local_cluster`: the pieces of :func:`dask_client`.
- :mod:`totter.distributed.executor`: :func:`~totter.distributed.executor.execute_run_dask`
  runs a stored study's trials on a cluster (imported on use: it needs the experiments).
"""

from totter.distributed.cluster import (
    INSTALL_HINT,
    LOCAL_HOST,
    QUIET_CONFIG,
    DaskNotInstalledError,
    SchedulerUnreachableError,
    check_address,
    connect,
    dask_client,
    require_distributed,
    start_local_cluster,
)
from totter.distributed.evaluator import (
    DaskEvaluator,
    DistributedEvaluationError,
    WorkerMismatchError,
    auto_batch_size,
    auto_chunks,
    evaluate_chunk,
    split_evenly,
)

__all__ = [
    "INSTALL_HINT",
    "LOCAL_HOST",
    "QUIET_CONFIG",
    "DaskEvaluator",
    "DaskNotInstalledError",
    "DistributedEvaluationError",
    "SchedulerUnreachableError",
    "WorkerMismatchError",
    "auto_batch_size",
    "auto_chunks",
    "check_address",
    "connect",
    "dask_client",
    "evaluate_chunk",
    "require_distributed",
    "split_evenly",
    "start_local_cluster",
]
