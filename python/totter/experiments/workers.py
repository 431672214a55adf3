"""Worker processes of the local executor: their environment, signals and trial task.

The parent handles Ctrl-C and SIGTERM and tells its workers to stop through an event; a
worker stops its trial at the next batch (every committed batch is stored) and dies with
its parent, even when the parent is killed with SIGKILL.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from totter.experiments.config import TrialConfig
from totter.experiments.interleave import Job, TrialPool
from totter.experiments.recording import TrialInterruptedError
from totter.experiments.store import Store
from totter.experiments.trial import run_stored_trial

if TYPE_CHECKING:
    from totter.game import LaneCounters

#: Thread-count variables of the numerical libraries numpy may load.
_LIBRARY_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


@contextlib.contextmanager
def single_threaded_libraries() -> Any:
    """Let processes started meanwhile load numpy's BLAS with one thread (unless set).

    Each worker already keeps one core busy; a BLAS thread pool per worker only spins on
    the cores the other workers need. Variables the user set are left alone, and the
    environment is restored afterwards (worker processes start when trials are submitted).
    """
    saved = {k: os.environ.get(k) for k in _LIBRARY_THREAD_VARIABLES}
    for k, v in saved.items():
        if v is None:
            os.environ[k] = "1"
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)


@dataclass(frozen=True)
class CoreShare:
    """The run's cores shared among its workers, for the engine's native threads.

    A worker whose queue is empty has finished its trials, and its core would idle while
    another still runs its last ones (trials of one length in evaluations can differ in
    time several-fold, so one worker may be left with the slowest). Each round of a
    worker's trials therefore runs on its share of the cores among the workers still
    running: one thread each while all run, all the cores for the last. No result depends
    on the thread count.

    Attributes:
        running: A shared ``multiprocessing.Value("i")``: workers still running trials.
        cores: The cores the run uses (one per worker).
    """

    running: Any
    cores: int

    def threads(self) -> int:
        """Native threads for this worker's next round."""
        return max(1, self.cores // max(1, int(self.running.value)))

    def leave(self) -> None:
        """This worker has run out of trials: its core goes to the others."""
        with self.running.get_lock():
            self.running.value -= 1


class DealtQueues:
    """The run's trials dealt in turn into one queue per worker, each taking its own first.

    The trials come longest first, so dealing them in turn gives every worker the same mix
    to start with; from one shared queue the worker that started first took the longest
    ones for its slots. A worker whose own queue is empty takes trials no one has begun
    from the others' queues, so none is left idle while trials wait.

    Args:
        ctx: The multiprocessing context the workers are started in.
        trial_ids: The trials, in the order they should run.
        workers: Worker processes (queues).
    """

    def __init__(self, ctx: Any, trial_ids: list[int], workers: int) -> None:
        # Shared arrays, not pipes: a trial put in a multiprocessing queue reaches it
        # through a feeder thread, so a worker asking at once could find it empty.
        self._n = max(1, workers)
        self._ids = ctx.Array("q", list(trial_ids) or [0], lock=False)
        self._count = len(trial_ids)
        # Queue k holds the trials at k, k + n, k + 2n...: the next one's position.
        self._next = ctx.Array("q", list(range(self._n)), lock=False)
        self._claimed = ctx.Value("i", 0, lock=False)
        self._lock = ctx.Lock()

    def claim(self) -> int:
        """A worker's own queue (called once per worker process)."""
        with self._lock:
            own = self._claimed.value % self._n
            self._claimed.value += 1
        return own

    def take(self, own: int) -> int | None:
        """The next trial for the worker whose queue is ``own``, None when none is left."""
        with self._lock:
            for k in range(self._n):
                q = (own + k) % self._n
                i = self._next[q]
                if i < self._count:
                    self._next[q] = i + self._n
                    return int(self._ids[i])
        return None


_STOP_EVENT: Any = None
_TRIALS: DealtQueues | None = None
_OWN_QUEUE = 0
_CORE_SHARE: CoreShare | None = None
_PARENT_PID: int | None = None
_TERMINATED = False
#: How often a worker checks that its parent is alive (where the OS cannot tell it).
PARENT_WATCH_SECONDS = 0.5
#: ``prctl`` option: the signal a process gets when its parent dies (Linux).
_PR_SET_PDEATHSIG = 1


def worker_init(
    stop_event: Any,
    parent_pid: int,
    trials: DealtQueues | None = None,
    core_share: CoreShare | None = None,
) -> None:
    """Pool initializer: the parent handles Ctrl-C and SIGTERM; die with the parent.

    SIGINT is ignored (Ctrl-C reaches the whole process group; the parent tells the
    workers through the stop event). SIGTERM stops this worker's trial at its next
    batch, as the stop event does. If the parent dies, even by SIGKILL, the worker is
    killed at once (Linux: ``prctl(PR_SET_PDEATHSIG)``) or within
    :data:`PARENT_WATCH_SECONDS` (a thread watching the parent's pid): an idle worker
    waits on the pool's pipe and would otherwise never notice. :func:`queued_trials_task`
    takes its trials from ``trials`` (this worker's queue first) and runs each round on
    its share of the cores (``core_share``, if any).
    """
    global _STOP_EVENT, _PARENT_PID, _TRIALS, _OWN_QUEUE, _CORE_SHARE
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_terminate)
    _STOP_EVENT = stop_event
    _TRIALS = trials
    _OWN_QUEUE = trials.claim() if trials is not None else 0
    _CORE_SHARE = core_share
    _PARENT_PID = parent_pid
    _die_with_parent(parent_pid)


def _on_terminate(signum: int, frame: Any) -> None:
    """SIGTERM in a worker: stop the trial at its next batch (stored work is kept)."""
    global _TERMINATED
    _TERMINATED = True


def _die_with_parent(parent_pid: int) -> None:
    """Make this process end when the process ``parent_pid`` (its parent) ends."""
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the thread remains
            pass
    if os.getppid() != parent_pid:  # the parent died before the death signal was set
        os._exit(1)
    threading.Thread(
        target=_watch_parent, args=(parent_pid,), name="totter-parent-watch", daemon=True
    ).start()


def _watch_parent(parent_pid: int) -> None:
    """End this process once its parent is gone (it is then re-parented)."""
    while os.getppid() == parent_pid:
        time.sleep(PARENT_WATCH_SECONDS)
    # Whatever the worker was doing is lost as by SIGKILL: the store keeps every
    # committed batch, and a resume redoes the rest.
    os._exit(1)


def stopped() -> bool:
    """Whether to stop: asked by the parent or by SIGTERM, or the parent died."""
    if _TERMINATED:
        return True
    if _PARENT_PID is not None and os.getppid() != _PARENT_PID:
        return True
    return _STOP_EVENT is not None and _STOP_EVENT.is_set()


def trial_job(store_path: str, trial_id: int, threads: int | None) -> Job:
    """A :class:`TrialPool` job: run one stored trial to the end.

    The job returns ``"done"`` or ``"interrupted"`` (stopped by the pool, the parent or
    SIGTERM; everything so far is stored).
    """

    def job(hook: Any, pool_stopped: Any) -> str:
        with Store.open(store_path) as store:
            row = store.trial(trial_id)
            if row.status == "done":
                return "done"
            try:
                run_stored_trial(
                    store,
                    trial_id,
                    TrialConfig.from_dict(row.config),
                    stop=lambda: pool_stopped() or stopped(),
                    threads=threads,
                    evaluator_hook=hook,
                )
            except TrialInterruptedError:
                return "interrupted"
        return "done"

    return job


def _queued_ids() -> Any:
    """The trial ids left for this worker (its queue first), taken one at a time as asked."""
    while _TRIALS is not None and not stopped():
        trial_id = _TRIALS.take(_OWN_QUEUE)
        if trial_id is None:
            return
        yield trial_id


def queued_trials_task(
    store_path: str, threads: int | None, slots: int
) -> tuple[list[tuple[int, str]], LaneCounters]:
    """Run trials from the worker's queue, ``slots`` side by side, until it is empty.

    The trials' batches are evaluated together (:class:`TrialPool`), on this worker's
    share of the run's cores (:class:`CoreShare`) when the pool gave one.

    Returns:
        (trial id, "done" or "interrupted") per trial taken, in the order they were
        taken, and the engine's lane counters over the task.

    Raises:
        Exception: A trial's error, once the worker's other trials have stopped.
    """
    from totter.game import lane_counters

    taken: list[int] = []

    def jobs() -> Any:
        for trial_id in _queued_ids():
            taken.append(trial_id)
            yield trial_job(store_path, trial_id, threads)

    share = _CORE_SHARE
    before = lane_counters()
    try:
        pool = TrialPool(slots=slots, stop=stopped, threads=share.threads if share else None)
        statuses = pool.run(jobs())
    finally:
        if share is not None:
            share.leave()
    return list(zip(taken, statuses, strict=True)), lane_counters() - before
