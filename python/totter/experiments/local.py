"""The local executor: create a stored run, and run its trials in processes here.

Trials run in worker processes (:mod:`~totter.experiments.workers`), or in this process
with ``workers=1``; each process runs several trials side by side and evaluates their
batches together (:mod:`~totter.experiments.interleave`), which changes no result. Every
evaluation goes to the store as it happens, so Ctrl-C, a crash or ``kill -9`` loses at
most the batches in flight and ``resume`` finishes the run.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import multiprocessing
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from totter.experiments.config import ConfigError, Study, TrialConfig
from totter.experiments.interleave import DEFAULT_SLOTS, TrialPool
from totter.experiments.progress import RunOutcome, RunProgress, expected_evaluations
from totter.experiments.recording import EvaluationCounter, TrialInterruptedError
from totter.experiments.store import Store, TrialRow, run_lock
from totter.experiments.trial import run_stored_trial
from totter.experiments.workers import (
    CoreShare,
    DealtQueues,
    queued_trials_task,
    single_threaded_libraries,
    worker_init,
)

if TYPE_CHECKING:
    from totter.game import LaneCounters


def create_run(study: Study, run_dir: str | Path) -> Path:
    """Create a run directory and its store with every trial pending.

    Raises:
        StoreError: If ``run_dir`` already holds a run.
        ConfigError: If an arm's evaluator kind cannot run on this machine (a browser
            without Chromium...).
    """
    from totter.game import GAME_VERSION

    # An arm that cannot run here fails before the run directory exists.
    _in_process_trials([_Pending(arm, cfg.to_dict()) for arm, _, cfg in study.trial_configs()])
    trials = [(arm, i, cfg.seed, cfg.to_json()) for arm, i, cfg in study.trial_configs()]
    Store.create(run_dir, GAME_VERSION, study.to_dict(), trials).close()
    return Path(run_dir)


@dataclass
class _Pending:
    """A trial not stored yet, as :func:`_in_process_trials` reads it."""

    arm: str
    config: dict[str, Any]


def _in_process_trials(pending: Sequence[Any]) -> str | None:
    """Where the pending trials that must run in this process play (None: there are none).

    Raises:
        ConfigError: For one whose evaluator kind cannot run here.
    """
    from totter.evaluation.registry import evaluator_kind, missing_requirement

    found = None
    for t in pending:
        cfg = TrialConfig.from_dict(t.config)
        if cfg.in_process:
            found = evaluator_kind(cfg.evaluator).where
            reason = missing_requirement(cfg.evaluator)
            if reason is not None:
                raise ConfigError(f"arm {t.arm!r} plays {found}, which cannot run here: {reason}")
    return found


def default_workers() -> int:
    """Worker processes by default: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def execute_run(
    run_dir: str | Path,
    *,
    workers: int | None = None,
    progress: bool = True,
    console: Any = None,
    check_integrity: bool = True,
    trials_at_once: int = DEFAULT_SLOTS,
) -> RunOutcome:
    """Run (or finish) every pending trial of a stored run.

    Args:
        run_dir: A run directory made by :func:`create_run`.
        workers: Worker processes (default: all usable CPUs). 1 runs in this process.
        progress: Show a Rich progress display (on stderr).
        console: A ``rich.console.Console`` to draw on (default: stderr).
        check_integrity: Check every page of the store before starting (a read of the
            whole file; skip it only when the caller just did).
        trials_at_once: Trials each process runs side by side, their batches evaluated
            together so that the engine's lanes fill (1: one after another). Results
            are the same for any value.

    Returns:
        A :class:`RunOutcome`; ``interrupted`` is True after Ctrl-C (the run can be resumed).

    Raises:
        StoreError: For a bad store, a game-version mismatch, or a run that another
            process is running.
    """
    from rich.console import Console

    from totter.game import GAME_VERSION, lane_counters

    run_dir = Path(run_dir)
    console = console or Console(stderr=True)
    workers = workers or default_workers()
    if isinstance(trials_at_once, bool) or not isinstance(trials_at_once, int):
        raise ConfigError(f"trials_at_once must be a positive integer, got {trials_at_once!r}")
    if trials_at_once < 1:
        raise ConfigError(f"trials_at_once must be at least 1, got {trials_at_once}")
    # A clear error for a missing or damaged store first, with the file left as it is.
    Store.open(run_dir, check_integrity=check_integrity).close()
    with run_lock(run_dir), Store.open(run_dir, game_version=GAME_VERSION) as reader:
        pending = [t for t in reader.trials() if t.status != "done"]
        if (where := _in_process_trials(pending)) is not None and workers != 1:
            console.print(
                f"[yellow]note:[/yellow] the study plays genomes {where}: "
                "its trials run one at a time"
            )
            workers = 1
            trials_at_once = 1  # one in-process evaluator at a time
        # Longest trials first: better load balance; the order never changes any result.
        pending.sort(key=lambda t: -expected_evaluations(t.config))
        tracker = RunProgress(run_dir, reader, console, enabled=progress)
        with tracker.display:
            if workers == 1:
                before = lane_counters()
                interrupted = _run_here(run_dir, pending, reader, tracker, trials_at_once)
                lanes = lane_counters() - before
            else:
                interrupted, lanes = _run_in_pool(
                    reader, pending, workers, tracker, console, trials_at_once
                )
            tracker.show_store(reader, force=True)
        return dataclasses.replace(tracker.outcome(reader, interrupted), lanes=lanes)


def _run_here(
    run_dir: Path, pending: list[TrialRow], reader: Store, tracker: RunProgress, slots: int
) -> bool:
    """Run the trials in this process, ``slots`` at a time; whether Ctrl-C stopped them."""
    counter = EvaluationCounter()
    interrupted = False

    def tick() -> bool:
        tracker.show_store(reader)
        return False

    def job_for(t: TrialRow) -> Any:
        def job(hook: Any, pool_stopped: Any) -> None:
            with Store.open(run_dir) as store:
                cfg = TrialConfig.from_dict(t.config)
                run_stored_trial(
                    store,
                    t.id,
                    cfg,
                    counter=counter,
                    threads=None,
                    stop=pool_stopped,
                    evaluator_hook=hook,
                )

        return job

    def on_done(index: int, result: Any, error: BaseException | None) -> None:
        nonlocal interrupted
        if error is None:
            tracker.done += 1
            tracker.show_store(reader, force=True)
        elif isinstance(error, TrialInterruptedError):
            interrupted = True

    try:
        TrialPool(slots=slots, stop=tick).run([job_for(t) for t in pending], on_done=on_done)
    except KeyboardInterrupt:
        return True
    return interrupted


def _run_in_pool(
    reader: Store,
    pending: list[TrialRow],
    workers: int,
    tracker: RunProgress,
    console: Any,
    slots: int,
) -> tuple[bool, LaneCounters]:
    """Run the trials in worker processes; (whether they were stopped, lane counters).

    Stopped means by Ctrl-C or SIGTERM; the lane counters are the workers' engines'. The
    trial ids are dealt in turn into one queue per worker (longest first,
    :class:`DealtQueues`), each running up to ``slots`` trials side by side.

    Raises:
        Exception: The first error of a trial, once the other workers have stopped.
    """
    interrupted = False
    ctx = multiprocessing.get_context("spawn")
    stop_event = ctx.Event()
    # Spread the trials over the workers: no worker takes more than its share at first.
    n_workers = min(workers, max(1, len(pending)))
    trials = DealtQueues(ctx, [t.id for t in pending], n_workers)
    slots = max(1, min(slots, -(-len(pending) // n_workers)))
    # A worker out of trials gives its core to those still running (CoreShare).
    core_share = CoreShare(ctx.Value("i", n_workers), n_workers)
    pool = cf.ProcessPoolExecutor(
        max_workers=n_workers,
        mp_context=ctx,
        initializer=worker_init,
        initargs=(stop_event, os.getpid(), trials, core_share),
    )
    with single_threaded_libraries():
        futures = {
            pool.submit(queued_trials_task, str(reader.path), 1, slots) for _ in range(n_workers)
        }
    from totter.game import LaneCounters

    error: BaseException | None = None
    done0 = tracker.done
    lanes = LaneCounters()
    try:
        while futures:
            finished, futures = cf.wait(futures, timeout=0.5, return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                exc = fut.exception()
                if exc is not None:
                    error = exc
                    break
                statuses, counters = fut.result()
                lanes = lanes + counters
                if any(status != "done" for _, status in statuses):
                    interrupted = True  # a worker was stopped (SIGTERM): resume finishes it
            if error is not None:
                stop_event.set()
                for f in futures:
                    f.cancel()
                cf.wait(futures)
                break
            tracker.done = done0 + _done_since(reader, pending)
            tracker.show_store(reader, force=True)
    except KeyboardInterrupt:
        interrupted = True
        stop_event.set()
        for f in futures:
            f.cancel()
        console.print("[yellow]stopping: finishing the evaluations in flight...")
        with contextlib.suppress(KeyboardInterrupt):
            cf.wait(futures)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    if error is not None:
        raise error
    return interrupted, lanes


def _done_since(reader: Store, pending: list[TrialRow]) -> int:
    """How many of the ``pending`` trials the store now says are done."""
    ids = {t.id for t in pending}
    return sum(1 for t in reader.trials() if t.id in ids and t.status == "done")
