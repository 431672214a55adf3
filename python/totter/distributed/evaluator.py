"""The Dask evaluator: batches of genomes evaluated on a Dask cluster, results in order.

The client splits a batch into chunks; each chunk is one Dask task that runs the native
``rollout`` on its worker (with that worker's own native threads) through an
:class:`~totter.evaluation.EngineEvaluator`. Results are gathered in submission order, so
the output list matches the input list, and since the engine gives the same bits on any
machine and thread count, the results do not depend on the cluster.

Failures:

- A genome whose evaluation raises is an ``"error"`` evaluation with ``WORST_FITNESS``
  and the exception text (caught on the worker, genome by genome).
- A worker that dies mid-chunk: the scheduler re-runs the chunk on another worker (Dask's
  ``allowed-failures``, 3 by default). If the chunk still cannot finish (``KilledWorker``)
  or raises for another reason, its genomes are resubmitted one per task and each one that
  still fails becomes an ``"error"`` evaluation naming the failure. Nothing is dropped.
- Workers that cannot import Totter, or run another game version than the client, raise
  :class:`DistributedEvaluationError` (a set-up problem, not a property of the genomes).
"""

from __future__ import annotations

import asyncio
import logging
import math
import uuid
from collections.abc import Sequence
from typing import Any

from totter.distributed.cluster import (
    DEFAULT_CONNECT_TIMEOUT,
    INSTALL_HINT,
    connect,
    require_distributed,
    worker_slots,
)
from totter.errors import InputError, TotterError
from totter.evaluation.base import Evaluation, Variants
from totter.evaluation.engine import EngineEvaluator
from totter.gaits.base import Genome, Representation
from totter.gaits.registry import REPRESENTATIONS
from totter.game import DEFAULT_MAX_UPDATES, GAME_VERSION

log = logging.getLogger(__name__)

#: Smallest chunk the automatic batching makes (genomes per task).
MIN_BATCH = 32
#: Largest chunk the automatic batching makes (genomes per task).
MAX_BATCH = 256
#: Chunks per worker thread the automatic batching aims for (for load balance).
CHUNKS_PER_SLOT = 4


class DistributedEvaluationError(TotterError, RuntimeError):
    """The cluster could not evaluate a batch (a set-up or connection problem)."""


class WorkerMismatchError(TotterError, RuntimeError):
    """A worker runs another game version than the client (results would differ)."""


def check_game_version(expected: str | None) -> None:
    """Raise :class:`WorkerMismatchError` unless this process's engine is ``expected``.

    Args:
        expected: The client's game version (``None`` skips the check).
    """
    if expected is not None and expected != GAME_VERSION:
        raise WorkerMismatchError(
            f"this Dask worker's engine is game version {GAME_VERSION}, the client's is "
            f"{expected}: install the same Totter on every machine"
        )


def auto_chunks(n: int, slots: int) -> int:
    """How many tasks to split a batch of ``n`` genomes into, on ``slots`` worker threads.

    About :data:`CHUNKS_PER_SLOT` chunks per worker thread, so that a slow chunk or a
    lost worker does not leave the others idle; but at least :data:`MIN_BATCH` genomes
    per chunk (unless the batch is smaller): a random gait takes about 3 ms on one core,
    so a 32-genome task carries ~0.1 s of work against a few ms of Dask round trip; and
    at most :data:`MAX_BATCH`. When there are more chunks than worker threads, their
    number is made a multiple of the threads where the bounds allow (the chunks are split
    evenly), so that the last wave of tasks keeps every thread busy.

    Args:
        n: Genomes in the batch.
        slots: Worker threads in the cluster.
    """
    if n <= 0:
        return 1
    slots = max(1, slots)
    fewest = math.ceil(n / MAX_BATCH)
    most = max(1, n // MIN_BATCH)
    chunks = min(most, max(fewest, CHUNKS_PER_SLOT * slots))
    if chunks > slots and chunks % slots:
        up = slots * math.ceil(chunks / slots)
        down = slots * (chunks // slots)
        chunks = up if up <= most else down if down >= fewest else chunks
    return chunks


def auto_batch_size(n: int, slots: int) -> int:
    """The largest chunk :func:`auto_chunks` makes (chunks differ by at most one genome)."""
    return math.ceil(max(n, 1) / auto_chunks(n, slots))


def split_evenly(items: Sequence[Any], k: int) -> list[list[Any]]:
    """``items`` in ``k`` consecutive parts whose sizes differ by at most one."""
    base, extra = divmod(len(items), k)
    out, start = [], 0
    for i in range(k):
        end = start + base + (1 if i < extra else 0)
        out.append(list(items[start:end]))
        start = end
    return [part for part in out if part]


def _representation_spec(rep: Representation) -> str | Representation:
    """The registry name if ``rep`` is a default registered representation, else itself."""
    cls = REPRESENTATIONS.get(rep.name)
    if cls is not None and type(rep) is cls and repr(rep) == repr(cls()):
        return rep.name
    return rep


def _describe(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def evaluate_chunk(
    representation: str | Representation,
    fitness: str,
    max_updates: int,
    threads: int | None,
    genomes: Sequence[Genome],
    game_version: str | None = None,
) -> list[Evaluation]:
    """Evaluate a chunk on this machine (the task each Dask worker runs).

    A genome whose evaluation raises becomes an ``"error"`` evaluation; the others are
    unaffected.

    Args:
        representation: Registry name or instance.
        fitness: Fitness name.
        max_updates: Time limit in updates.
        threads: Native threads for ``rollout`` (``None``: all of this machine's cores).
        genomes: The chunk.
        game_version: If given, this worker's engine must be this game version.

    Returns:
        One evaluation per genome, in order.

    Raises:
        WorkerMismatchError: If this worker runs another game version.
    """
    check_game_version(game_version)
    ev = EngineEvaluator(representation, fitness=fitness, max_updates=max_updates, threads=threads)
    genomes = list(genomes)
    try:
        return ev.evaluate(genomes)
    except Exception:  # isolate the genome(s) that raise
        pass
    out = []
    for i, genome in enumerate(genomes):
        try:
            out.extend(ev.evaluate([genome]))
        except Exception as exc:  # failure is data
            log.warning("genome %d of a chunk raised: %s", i, _describe(exc))
            out.append(Evaluation.failure(f"evaluation raised {_describe(exc)}"))
    return out


def _result(fut: Any) -> tuple[bool, Any]:
    """Wait for a task: ``(True, result)``, or ``(False, exception)`` if the task erred.

    Raises:
        DistributedEvaluationError: If the task was cancelled or lost (not a task error).
    """
    try:
        return True, fut.result()
    except (Exception, asyncio.CancelledError) as exc:
        if fut.status == "error":
            return False, fut.exception()
        raise DistributedEvaluationError(
            f"a Dask task ended {fut.status!r} ({_describe(exc)}); the scheduler or the "
            "connection to it was lost"
        ) from exc


class DaskEvaluator(Variants):
    """Evaluate genomes on a Dask cluster, in chunks, results in input order.

    Args:
        representation: A representation name (see ``REPRESENTATIONS``) or instance.
        fitness: A fitness name (see ``FITNESS``).
        max_updates: Time limit per run in updates (1350 = 45 game seconds).
        client: A ``distributed.Client`` to use (not closed by this evaluator).
        scheduler: Instead of ``client``: a scheduler address to connect to (the
            evaluator then owns the client; close it with :meth:`close`). With neither,
            the current Dask client is used (``distributed.get_client()``, which also
            works inside a Dask task).
        batch_size: Genomes per task; ``None`` splits each batch evenly into
            :func:`auto_chunks` tasks.
        threads: Native threads per ``rollout`` on a worker (``None``: all its cores; use
            1 when each worker process has one task thread per core). Results do not
            depend on it.
        retries: Extra attempts of a task that raises (worker deaths are retried by the
            scheduler regardless, up to its ``allowed-failures``).
        timeout: Seconds to wait when connecting to ``scheduler``.

    Example:
        >>> from totter.distributed import DaskEvaluator, dask_client
        >>> with dask_client(workers=2) as client:  # doctest: +SKIP
        ...     ev = DaskEvaluator("bitmask", client=client)
        ...     results = ev.evaluate(genomes)
    """

    #: A variant uses the same client (never its owner) with the same batches, threads
    #: and retries.
    kept_settings = ("client", "batch_size", "threads", "retries")

    def __init__(
        self,
        representation: str | Representation,
        fitness: str = "paper",
        max_updates: int = DEFAULT_MAX_UPDATES,
        *,
        client: Any = None,
        scheduler: str | None = None,
        batch_size: int | None = None,
        threads: int | None = None,
        retries: int = 2,
        timeout: float = DEFAULT_CONNECT_TIMEOUT,
    ) -> None:
        # The engine evaluator validates every argument exactly as the local path does.
        local = EngineEvaluator(
            representation, fitness=fitness, max_updates=max_updates, threads=threads
        )
        self.representation = local.representation
        self.fitness = local.fitness
        self.max_updates = local.max_updates
        self.threads = local.threads
        if batch_size is not None and (
            isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1
        ):
            raise InputError(f"batch_size must be a positive integer or None, got {batch_size!r}")
        self.batch_size = batch_size
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise InputError(f"retries must be a non-negative integer, got {retries!r}")
        self.retries = retries
        self._distributed = require_distributed()
        self._owns_client = False
        if client is None and scheduler is not None:
            client = connect(scheduler, timeout=timeout)
            self._owns_client = True
        elif client is None:
            try:
                client = self._distributed.get_client()
            except ValueError:
                raise DistributedEvaluationError(
                    "DaskEvaluator needs a Dask client: pass client=, or scheduler='tcp://HOST:"
                    "PORT', or create a distributed.Client first"
                ) from None
        self.client = client
        #: Genomes evaluated so far by this evaluator.
        self.count = 0
        #: Tasks submitted so far (chunks, including resubmitted single genomes).
        self.tasks = 0

    # ----------------------------------------------------------------- protocol

    def evaluate(self, genomes: Sequence[Genome]) -> list[Evaluation]:
        """Evaluate every genome on the cluster; the result list is in the same order.

        Raises:
            DistributedEvaluationError: If the workers cannot run Totter or the
                scheduler lost the tasks (e.g. the connection dropped).
        """
        genomes = list(genomes)
        if not genomes:
            return []
        if self.batch_size is None:
            chunks = split_evenly(genomes, auto_chunks(len(genomes), worker_slots(self.client)))
        else:
            size = self.batch_size
            chunks = [genomes[i : i + size] for i in range(0, len(genomes), size)]
        futures = self._submit(chunks)
        out: list[Evaluation] = []
        try:
            for chunk, fut in zip(chunks, futures, strict=True):
                done, value = _result(fut)
                out.extend(value if done else self._isolate(chunk, value))
        finally:
            for fut in futures:
                fut.release()
        if len(out) != len(genomes):  # pragma: no cover - defensive
            raise DistributedEvaluationError(
                f"got {len(out)} evaluations back for {len(genomes)} genomes"
            )
        self.count += len(genomes)
        return out

    def close(self) -> None:
        """Close the client if this evaluator opened it."""
        if self._owns_client:
            self.client.close()
            self._owns_client = False

    def __enter__(self) -> DaskEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"DaskEvaluator({self.representation.name!r}, fitness={self.fitness!r}, "
            f"max_updates={self.max_updates}, batch_size={self.batch_size}, "
            f"threads={self.threads})"
        )

    # ----------------------------------------------------------------- internals

    def _submit(self, chunks: list[list[Genome]]) -> list[Any]:
        spec = _representation_spec(self.representation)
        token = uuid.uuid4().hex
        futures = [
            self.client.submit(
                evaluate_chunk,
                spec,
                self.fitness,
                self.max_updates,
                self.threads,
                chunk,
                GAME_VERSION,
                key=f"totter-evaluate-{token}-{k}",
                pure=False,
                retries=self.retries,
            )
            for k, chunk in enumerate(chunks)
        ]
        self.tasks += len(futures)
        return futures

    def _isolate(self, chunk: list[Genome], exc: BaseException | None) -> list[Evaluation]:
        """Re-run a failed chunk one genome per task; record those that still fail."""
        self._check_setup(exc)
        log.warning(
            "a chunk of %d genomes failed (%s); retrying them one by one",
            len(chunk),
            _describe(exc) if exc else "?",
        )
        if len(chunk) == 1:
            return [Evaluation.failure(f"evaluation failed on the cluster: {_describe(exc)}")]
        futures = self._submit([[g] for g in chunk])
        out = []
        try:
            for fut in futures:
                done, value = _result(fut)
                if done:
                    out.extend(value)
                else:
                    self._check_setup(value)
                    out.append(
                        Evaluation.failure(f"evaluation failed on the cluster: {_describe(value)}")
                    )
        finally:
            for fut in futures:
                fut.release()
        return out

    @staticmethod
    def _check_setup(exc: BaseException | None) -> None:
        if isinstance(exc, WorkerMismatchError):
            raise DistributedEvaluationError(str(exc)) from exc
        if isinstance(exc, ImportError):
            raise DistributedEvaluationError(
                f"a Dask worker cannot import Totter ({_describe(exc)}); install it on every "
                f"worker machine: {INSTALL_HINT}"
            ) from exc
