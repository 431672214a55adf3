"""The Dask executor: run a stored study's trials on a cluster; the store stays on the client.

The pending trials are dealt into one group per worker thread of the cluster (about
equal work each), and each group is one Dask task: the worker runs the group's trials side
by side (:class:`~totter.experiments.interleave.TrialPool`: their batches are evaluated
together, which changes no result), each trial's GA with
:func:`~totter.experiments.trial.run_trial` against a stand-in store
(:class:`_WorkerStore`) that holds the evaluations already stored for that trial (they
are replayed, exactly as a local resume replays them) and streams every new evaluation
back to the client as a Dask event. The client alone writes the SQLite store: rows as
they arrive, then the trial's history and summary when its task returns (its result
carries every new row again, so nothing depends on the event stream being complete).

Failures:

- A worker that dies: the scheduler re-runs its trial on another worker. The re-run
  recomputes the same evaluations (same seed, same engine bits); the client checks each
  against the row already stored and skips it, so the store ends as an undisturbed run's.
- A lost client: every row written so far stays; ``totter experiment resume`` (locally or
  on Dask) replays them and finishes the run.
- Large seeding pools (``pool >= seed_split``): the worker running the trial spreads
  the pool's evaluations over the cluster with a :class:`~totter.distributed.DaskEvaluator`.
"""

from __future__ import annotations

import contextlib
import inspect
import math
import queue
import time
import uuid
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from totter.errors import TotterError
from totter.evaluation.registry import EVALUATORS
from totter.experiments.config import TrialConfig
from totter.experiments.progress import RunOutcome, RunProgress, expected_evaluations
from totter.experiments.recording import ReplayMismatchError
from totter.experiments.records import row_from_tuple, row_to_tuple
from totter.experiments.store import EvaluationRow, MemoEntry, Store, run_lock
from totter.experiments.trial import run_trial

#: Seeding pools at least this large have their evaluations spread over the cluster
#: (smaller pools run inside the trial's task: ~3 ms per random gait on one core).
DEFAULT_SEED_SPLIT = 2000
#: A worker sends its new rows to the client after this many rows ...
FLUSH_ROWS = 256
#: ... or this many seconds, whichever comes first.
FLUSH_SECONDS = 0.5
#: At most this many rows per message (a large seeding pool arrives in several).
MESSAGE_ROWS = 2048


class DaskRunError(TotterError, RuntimeError):
    """A trial could not be run on the cluster."""


# --------------------------------------------------------------------------- worker side


class _WorkerStore:
    """The part of :class:`Store` that ``run_trial`` uses, for one trial on a worker.

    Args:
        trial_id: The trial's row id in the client's store.
        stored: Rows already stored for the trial (replayed by ``run_trial``).
        emit: Called with a list of row tuples to send to the client (``None``: keep).
    """

    def __init__(
        self,
        trial_id: int,
        stored: list[EvaluationRow],
        emit: Callable[[list[tuple]], None] | None,
    ) -> None:
        self.trial_id = trial_id
        self._rows = list(stored)
        self.new: list[EvaluationRow] = []
        self._emit = emit
        self._buffer: list[tuple] = []
        self._last = time.monotonic()

    def evaluations(self, trial_id: int, phase: str | None = None) -> list[EvaluationRow]:
        """Rows of one phase (or all), ordered by phase then index, as ``Store`` does."""
        rows = [r for r in self._rows if phase is None or r.phase == phase]
        return sorted(rows, key=lambda r: (r.phase, r.idx))

    def memo_lookup(self, keys: list[bytes]) -> dict[bytes, MemoEntry]:
        """Nothing: the memo lives in the client's store, out of a worker's reach."""
        return {}

    def add_evaluations(
        self, trial_id: int, rows: list[EvaluationRow], memo: Sequence[MemoEntry] = ()
    ) -> None:
        """Keep new rows and send them to the client in batches (``memo`` is dropped)."""
        self._rows.extend(rows)
        self.new.extend(rows)
        self._buffer.extend(row_to_tuple(r) for r in rows)
        if len(self._buffer) >= FLUSH_ROWS or time.monotonic() - self._last >= FLUSH_SECONDS:
            self.flush()

    def flush(self) -> None:
        """Send the buffered rows now."""
        if self._emit is not None:
            for i in range(0, len(self._buffer), MESSAGE_ROWS):
                self._emit(self._buffer[i : i + MESSAGE_ROWS])
        self._buffer = []
        self._last = time.monotonic()


class _SpreadEvaluator:
    """Wrap an engine evaluator so that its batches run as Dask tasks across the cluster.

    Used from inside a trial's task: it secedes from the worker's thread pool while the
    pool's chunks run (``distributed.worker_client``), so it cannot deadlock the worker.
    """

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.representation = inner.representation
        self.max_updates = inner.max_updates

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def evaluate(self, genomes: list[Any]) -> list[Any]:
        """Evaluate on the cluster, in order."""
        import distributed
        from totter.distributed import DaskEvaluator

        with distributed.worker_client() as client:
            ev = DaskEvaluator(
                self.inner.representation,
                fitness=self.inner.fitness,
                max_updates=self.inner.max_updates,
                client=client,
                threads=self.inner.threads,
            )
            return ev.evaluate(genomes)


def _supports_hook() -> bool:
    return "evaluator_hook" in inspect.signature(run_trial).parameters


def _dask_trials(
    group: list[tuple[int, dict[str, Any], list[tuple]]],
    topic: str | None,
    seed_split: int,
    threads: int | None,
    game_version: str | None = None,
) -> list[dict[str, Any]]:
    """The task: run a group of trials side by side on this worker.

    The trials' batches are evaluated together (:class:`TrialPool`), which changes none of
    their results; new rows go to ``topic`` as they come. Returns one result per trial.
    """
    from totter.distributed.evaluator import check_game_version
    from totter.experiments.interleave import TrialPool

    check_game_version(game_version)
    emit_for = None
    if topic is not None:
        import distributed

        worker = distributed.get_worker()

        def emit_for(trial_id: int) -> Callable[[list[tuple]], None]:
            def emit(rows: list[tuple]) -> None:
                worker.log_event(topic, {"trial": trial_id, "rows": rows})

            return emit

    def job_for(trial_id: int, config: dict[str, Any], stored: list[tuple]) -> Any:
        def job(pool_hook: Any, pool_stopped: Any) -> dict[str, Any]:
            emit = emit_for(trial_id) if emit_for is not None else None
            return _run_dask_trial(
                trial_id, config, stored, emit, seed_split, threads, pool_hook, pool_stopped
            )

        return job

    return TrialPool(slots=max(1, len(group))).run([job_for(*member) for member in group])


def _run_dask_trial(
    trial_id: int,
    config: dict[str, Any],
    stored: list[tuple],
    emit: Callable[[list[tuple]], None] | None,
    seed_split: int,
    threads: int | None,
    pool_hook: Any,
    pool_stopped: Any,
) -> dict[str, Any]:
    """Run one trial of a group on this worker; its rows and summary."""
    cfg = TrialConfig.from_dict(config)
    proxy = _WorkerStore(trial_id, [row_from_tuple(r) for r in stored], emit)
    spread = cfg.init == "seeded" and cfg.pool >= seed_split and _supports_hook()

    def hook(inner: Any, phase: str) -> Any:
        from totter.evaluation import EngineEvaluator

        # Only the plain engine evaluator is spread (controllers etc. run in the task).
        if spread and phase == "seed" and type(inner) is EngineEvaluator:
            inner = _SpreadEvaluator(inner)
        return pool_hook(inner, phase)

    start = time.perf_counter()
    result = run_trial(
        cfg,
        store=proxy,  # type: ignore[arg-type]
        trial_id=trial_id,
        threads=threads,
        evaluator_hook=hook,
        stop=pool_stopped,
    )
    proxy.flush()
    return {
        "trial_id": trial_id,
        "rows": [row_to_tuple(r) for r in proxy.new],
        "best_curve": result.best_curve,
        "mean_curve": result.mean_curve,
        "summary": result.summary(),
        "wall_seconds": time.perf_counter() - start,
    }


def _groups(pending: Sequence[Any], n: int) -> list[list[Any]]:
    """``pending`` (longest first) dealt into at most ``n`` groups of about equal work."""
    groups: list[list[Any]] = [[] for _ in range(max(1, min(n, len(pending))))]
    work = [0] * len(groups)
    for t in pending:
        k = work.index(min(work))
        groups[k].append(t)
        work[k] += expected_evaluations(t.config)
    return [g for g in groups if g]


def _task_slots(client: Any) -> int:
    """Tasks the cluster runs at once (its worker threads; at least 1)."""
    try:
        return max(1, sum(client.nthreads().values()))
    except Exception:  # an old or unusual client: one group per trial is still correct
        return 1


# --------------------------------------------------------------------------- client side


def _same(a: EvaluationRow, b: EvaluationRow) -> bool:
    """Whether two rows hold the same evaluation (NaN equal to NaN)."""

    def norm(r: EvaluationRow) -> tuple:
        return tuple(repr(v) if isinstance(v, float) else v for v in row_to_tuple(r))

    return norm(a) == norm(b)


def _prefix(rows: list[EvaluationRow]) -> list[EvaluationRow]:
    """Per phase, the stored rows 0, 1, ... up to the first gap (what replay can use)."""
    out: list[EvaluationRow] = []
    for phase in sorted({r.phase for r in rows}):
        ordered = sorted((r for r in rows if r.phase == phase), key=lambda r: r.idx)
        for expected, r in enumerate(ordered):
            if r.idx != expected:
                break
            out.append(r)
    return out


class _Writer:
    """Writes arriving rows to the store once each, checking repeats against the first."""

    def __init__(self, store: Store, trial_ids: list[int]) -> None:
        self.store = store
        self.known: dict[int, dict[tuple[str, int], EvaluationRow]] = {}
        for tid in trial_ids:
            self.known[tid] = {(r.phase, r.idx): r for r in store.evaluations(tid)}
        self.written = 0
        self.best = -math.inf

    def stored(self, trial_id: int) -> list[EvaluationRow]:
        return list(self.known[trial_id].values())

    def write(self, trial_id: int, rows: list[EvaluationRow]) -> None:
        known = self.known.setdefault(trial_id, {})
        fresh: list[EvaluationRow] = []
        for row in rows:
            key = (row.phase, row.idx)
            old = known.get(key)
            if old is not None:
                if not _same(old, row):
                    raise ReplayMismatchError(
                        f"trial {trial_id}: a re-run gave another {row.phase} evaluation "
                        f"{row.idx} than the stored one (non-deterministic workers? check "
                        "that every worker runs the same Totter and game version)"
                    )
                continue
            known[key] = row
            fresh.append(row)
        if fresh:
            self.store.add_evaluations(trial_id, fresh)
            self.written += len(fresh)
            for r in fresh:
                if r.phase == "budget" and r.fitness > self.best:
                    self.best = r.fitness


def run_trials_on_dask(
    store: Store,
    client: Any,
    *,
    seed_split: int = DEFAULT_SEED_SPLIT,
    threads: int | None = 1,
    on_progress: Callable[[int, int, int, float], None] | None = None,
    poll: float = 0.2,
) -> tuple[int, int]:
    """Run every pending trial of an open store on the client's cluster.

    Args:
        store: The run's open store (written only from this thread).
        client: A ``distributed.Client``.
        seed_split: Spread seeding pools at least this large over the cluster.
        threads: Native threads per rollout inside a trial task (1: one core per task).
        on_progress: Called as ``(trials done, trials total, rows written, best)``.
        poll: Seconds between checks for arrived rows and finished trials.

    Returns:
        ``(trials finished now, rows written now)``.

    Raises:
        DaskRunError: If a trial's task failed (its error is chained).
        ReplayMismatchError: If a re-run disagreed with a stored evaluation.
    """
    trials = store.trials()
    pending = [t for t in trials if t.status != "done"]
    total = len(trials)
    done = total - len(pending)
    writer = _Writer(store, [t.id for t in pending])
    if not pending:
        return 0, 0
    pending.sort(key=lambda t: -expected_evaluations(t.config))
    events: queue.SimpleQueue[Any] = queue.SimpleQueue()
    token = uuid.uuid4().hex
    topic = f"totter-rows-{token}"
    client.subscribe_topic(topic, lambda event: events.put(event[1]))
    futures: dict[Any, list[int]] = {}
    finished = 0

    def drain() -> None:
        while True:
            try:
                msg = events.get_nowait()
            except queue.Empty:
                return
            writer.write(int(msg["trial"]), [row_from_tuple(r) for r in msg["rows"]])

    try:
        for group in _groups(pending, _task_slots(client)):
            members = [
                (t.id, t.config, [row_to_tuple(r) for r in _prefix(writer.stored(t.id))])
                for t in group
            ]
            fut = client.submit(
                _dask_trials,
                members,
                topic,
                seed_split,
                threads,
                store.game_version,
                key=f"totter-trial-{token}-{group[0].id}",
                pure=False,
            )
            futures[fut] = [t.id for t in group]
        while futures:
            drain()
            for fut in [f for f in futures if f.done()]:
                tids = futures.pop(fut)
                if fut.status != "finished":
                    exc = fut.exception() if fut.status == "error" else None
                    raise DaskRunError(
                        f"trial {tids[0] if len(tids) == 1 else tids} failed on the cluster: "
                        f"{type(exc).__name__ + ': ' + str(exc) if exc else fut.status}"
                    ) from exc
                outs = fut.result()
                drain()
                for out in outs:
                    tid = int(out["trial_id"])
                    writer.write(tid, [row_from_tuple(r) for r in out["rows"]])
                    store.finish_trial(
                        tid,
                        out["best_curve"],
                        out["mean_curve"],
                        out["summary"],
                        out["wall_seconds"],
                    )
                    done += 1
                    finished += 1
                fut.release()
            if on_progress is not None:
                on_progress(done, total, writer.written, writer.best)
            if futures:
                time.sleep(poll)
        drain()
    finally:
        for fut in futures:
            fut.cancel()
        with contextlib.suppress(Exception):  # the client may already be gone
            client.unsubscribe_topic(topic)
    return finished, writer.written


def execute_run_dask(
    run_dir: str | Path,
    *,
    client: Any = None,
    scheduler: str | None = None,
    workers: int | None = None,
    timeout: float = 10.0,
    seed_split: int = DEFAULT_SEED_SPLIT,
    threads: int | None = 1,
    progress: bool = True,
    console: Any = None,
) -> RunOutcome:
    """Run (or finish) every pending trial of a stored run on Dask.

    Args:
        run_dir: A run directory made by ``create_run``.
        client: A ``distributed.Client`` to use; otherwise one is made from ``scheduler``.
        scheduler: ``tcp://HOST:PORT`` of a running scheduler, or ``None``/``"local"`` for
            a local cluster of ``workers`` processes on 127.0.0.1 (started and stopped here).
        workers: Worker processes of the local cluster (default: usable CPUs).
        timeout: Seconds to wait for a remote scheduler.
        seed_split: Spread seeding pools at least this large over the cluster.
        threads: Native threads per rollout inside a trial's task.
        progress: Show a Rich progress display (on stderr).
        console: A ``rich.console.Console`` (default: stderr).

    Returns:
        A :class:`~totter.experiments.progress.RunOutcome` (``interrupted`` after Ctrl-C;
        the run can then be resumed).

    Raises:
        StoreError: For a bad store or a game-version mismatch.
        SchedulerUnreachableError: If the scheduler does not answer within ``timeout``.
        DaskNotInstalledError: Without the ``distributed`` extra.
        DaskRunError: If a trial failed on the cluster.
    """
    from rich.console import Console

    from totter.distributed import dask_client
    from totter.experiments.local import default_workers
    from totter.game import GAME_VERSION

    run_dir = Path(run_dir)
    console = console or Console(stderr=True)
    interrupted = False
    # A clear error for a missing or damaged store first, with the file left as it is.
    Store.open(run_dir, check_integrity=True).close()
    with run_lock(run_dir), Store.open(run_dir, game_version=GAME_VERSION) as store:
        for t in store.trials():
            kind = EVALUATORS.get(t.config.get("evaluator"))
            if t.status != "done" and kind is not None and kind.in_process:
                raise DaskRunError(
                    f"arm {t.arm!r} plays its genomes {kind.where}, one run at a time: run "
                    "this study without --scheduler"
                )
        tracker = RunProgress(run_dir, store, console, enabled=progress, note="on Dask")

        def show(done: int, total: int, written: int, best: float) -> None:
            tracker.done = done
            tracker.show(tracker.evaluations0 + written, best)

        if client is not None:
            ctx: Any = contextlib.nullcontext(client)
        else:
            local = scheduler is None or scheduler == "local"
            n = workers or (default_workers() if local else None)
            ctx = dask_client(scheduler, n, timeout=timeout)
        # Connect (or start the cluster) before drawing progress.
        with ctx as c, tracker.display:
            tracker.restart_clock()
            try:
                run_trials_on_dask(
                    store, c, seed_split=seed_split, threads=threads, on_progress=show
                )
            except KeyboardInterrupt:
                interrupted = True
                console.print("[yellow]stopped: every evaluation received is stored; resume later")
        return tracker.outcome(store, interrupted)


__all__ = [
    "DEFAULT_SEED_SPLIT",
    "DaskRunError",
    "execute_run_dask",
    "run_trials_on_dask",
]
