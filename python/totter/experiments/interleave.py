"""Several trials at once in one process, their batches evaluated together.

A steady-state trial asks for two children at a time: alone, its batches leave most of
the engine's lock-step lanes empty. :class:`TrialPool` runs up to ``slots`` trials side
by side and interleaves their ask/tell steps: every trial runs until it asks for a batch,
then all the batches asked for go to the engine together
(:func:`~totter.evaluation.batches.evaluate_batches`: one ``rollout`` holds the children
of many trials), and each trial gets its own results back. Every batch is evaluated in
the pool's thread (the caller's): an evaluator that cannot share a call (the Dask
executor's, which spreads a pool over the cluster from the task's thread) runs there too.
With one slot the trials run one after another in the caller's thread, with no thread of
their own, so an evaluator bound to the thread that made it (a browser driven through
Playwright) works as it does alone.

Each trial runs in a thread of its own, but only one at a time holds the turn: a trial
runs its Python code (GA, store writes) until it asks for a batch or ends, then hands the
turn back. So nothing a trial does overlaps another's, and the order of events is the same
every time. A trial sees only its own genomes, generator, evaluators and results: its
stored rows are the same bits as when it runs alone, whatever else runs beside it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from totter.errors import InputError
from totter.evaluation.batches import evaluate_batches
from totter.experiments.recording import TrialInterruptedError

#: Trials a worker runs side by side by default. Enough for the children of a round to
#: fill the engine's lanes several times over; more would only lengthen a round.
DEFAULT_SLOTS = 32

#: ``job(hook, stop)``: runs one trial with ``evaluator_hook=hook`` and ``stop=stop``.
Job = Callable[[Callable[[Any, str], Any], Callable[[], bool]], Any]


@dataclass
class PoolStats:
    """What a pool did, for benchmarks.

    Attributes:
        rounds: Engine rounds (one :func:`evaluate_batches` call each).
        requests: Batches asked for (by all trials).
        genomes: Genomes in those batches.
    """

    rounds: int = 0
    requests: int = 0
    genomes: int = 0

    @property
    def batches_per_round(self) -> float:
        """Mean batches evaluated together per round."""
        return self.requests / self.rounds if self.rounds else 0.0


@dataclass
class _Turn:
    """One trial's thread and what it asked for."""

    index: int
    wake: threading.Semaphore = field(default_factory=lambda: threading.Semaphore(0))
    request: tuple[Any, list[Any]] | None = None
    answer: list[Any] | None = None
    error: BaseException | None = None
    finished: bool = False
    result: Any = None
    thread: threading.Thread | None = None


class _TurnEvaluator:
    """The evaluator a trial sees: its batches go to the pool, everything else to ``inner``."""

    def __init__(self, inner: Any, pool: TrialPool, turn: _Turn) -> None:
        self.inner = inner
        self.representation = inner.representation
        self.max_updates = inner.max_updates
        self._pool = pool
        self._turn = turn

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def evaluate(self, genomes: Sequence[Any]) -> list[Any]:
        """Hand the batch to the pool; returns this trial's results when they are in."""
        return self._pool._ask(self._turn, self.inner, list(genomes))


class TrialPool:
    """Run trials side by side in this process, their batches evaluated together.

    Args:
        slots: Trials run at once (at least 1).
        stop: Polled before each round; True stops every trial (each raises
            :class:`~totter.experiments.recording.TrialInterruptedError` at its next batch).
        threads: Asked before each round: the native threads of that round's shared
            engine calls (None, or a call returning None: the evaluators' own). A worker
            process gives its share of the cores the run's other workers have freed; no
            result depends on it.

    Example:
        >>> pool = TrialPool(slots=4)
        >>> results = pool.run(jobs)  # doctest: +SKIP
    """

    def __init__(
        self,
        slots: int = DEFAULT_SLOTS,
        stop: Callable[[], bool] | None = None,
        threads: Callable[[], int | None] | None = None,
    ) -> None:
        if isinstance(slots, bool) or not isinstance(slots, int) or slots < 1:
            raise InputError(f"slots must be a positive integer, got {slots!r}")
        if threads is not None and not callable(threads):
            raise InputError(f"threads must be a callable or None, got {threads!r}")
        self.slots = slots
        self._outer_stop = stop
        self._threads = threads
        self._stopping = False
        self._yielded = threading.Semaphore(0)
        #: The trial holding the turn, while the pool's thread waits for it.
        self._running: _Turn | None = None
        self.stats = PoolStats()

    # ----------------------------------------------------------- trial side
    def _ask(self, turn: _Turn, inner: Any, genomes: list[Any]) -> list[Any]:
        """Called in a trial's thread: give the turn back until the batch is evaluated."""
        if self._stopping:
            raise TrialInterruptedError
        turn.request = (inner, genomes)
        self._yielded.release()
        turn.wake.acquire()
        if self._stopping:
            raise TrialInterruptedError
        answer, turn.answer = turn.answer, None
        if isinstance(answer, BaseException):
            raise answer
        return answer  # type: ignore[return-value]

    def stopped(self) -> bool:
        """Whether the pool is stopping its trials (a trial's ``stop``)."""
        return self._stopping

    def _body(self, turn: _Turn, job: Job) -> None:
        turn.wake.acquire()

        def hook(inner: Any, phase: str) -> Any:
            return _TurnEvaluator(inner, self, turn)

        try:
            turn.result = job(hook, self.stopped)
        except BaseException as exc:  # handed to the pool's thread, which re-raises it
            turn.error = exc
        finally:
            turn.finished = True
            self._yielded.release()

    # ------------------------------------------------------------ pool side
    def _resume(self, turn: _Turn) -> None:
        """Let ``turn``'s trial run until it asks for a batch or ends."""
        self._running = turn
        turn.wake.release()
        self._yielded.acquire()
        self._running = None

    def run(
        self,
        jobs: Sequence[Job] | Iterator[Job],
        on_done: Callable[[int, Any, BaseException | None], None] | None = None,
    ) -> list[Any]:
        """Run every job; returns their results in the order of ``jobs``.

        Args:
            jobs: The trials to run (taken one by one as slots free up).
            on_done: Called as ``(job index, result, error)`` as each trial ends (in
                the pool's thread); an error here is a trial's own exception.

        Raises:
            BaseException: The first trial's error (a stop's TrialInterruptedError
                excepted), once every other trial has stopped at its next batch.
        """
        if self.slots == 1:
            return self._run_here(jobs, on_done)
        source = iter(jobs)
        results: dict[int, Any] = {}
        active: list[_Turn] = []
        error: BaseException | None = None
        taken = 0
        drained = False
        try:
            while True:
                if self._outer_stop is not None and not self._stopping and self._outer_stop():
                    self._stopping = True
                while not drained and not self._stopping and len(active) < self.slots:
                    job = next(source, None)
                    if job is None:
                        drained = True
                        break
                    turn = _Turn(taken)
                    taken += 1
                    turn.thread = threading.Thread(
                        target=self._body, args=(turn, job), name="totter-trial", daemon=True
                    )
                    active.append(turn)
                    turn.thread.start()
                    self._resume(turn)
                still: list[_Turn] = []
                for turn in active:
                    if turn.finished:
                        err = self._finish(turn, results, on_done)
                        if err is not None and error is None:
                            error = err
                            self._stopping = True
                    else:
                        still.append(turn)
                active = still
                if not active:
                    if drained or self._stopping:
                        break
                    continue  # free slots: take the next trials
                if self._stopping:
                    for turn in active:  # each raises TrialInterruptedError and ends
                        self._resume(turn)
                    continue
                self._round(active)
        except BaseException:
            self._stopping = True
            self._wind_down(active)
            raise
        if error is not None:
            raise error
        return [results[i] for i in range(taken)]

    def _stopped_here(self) -> bool:
        """A trial's ``stop`` when trials run in the caller's thread."""
        if not self._stopping and self._outer_stop is not None and self._outer_stop():
            self._stopping = True
        return self._stopping

    def _run_here(
        self,
        jobs: Sequence[Job] | Iterator[Job],
        on_done: Callable[[int, Any, BaseException | None], None] | None,
    ) -> list[Any]:
        """One slot: every job in turn in this thread, its evaluators as they are."""
        results: list[Any] = []
        for index, job in enumerate(jobs):
            if self._stopped_here():
                break
            try:
                result = job(_unchanged, self._stopped_here)
            except TrialInterruptedError as exc:
                self._stopping = True
                results.append(exc)
                if on_done is not None:
                    on_done(index, None, exc)
                continue
            except Exception as exc:
                if on_done is not None:
                    on_done(index, None, exc)
                raise
            results.append(result)
            if on_done is not None:
                on_done(index, result, None)
        return results

    def _finish(
        self,
        turn: _Turn,
        results: dict[int, Any],
        on_done: Callable[[int, Any, BaseException | None], None] | None,
    ) -> BaseException | None:
        """Record an ended trial; its error unless it is a stop's interruption."""
        if turn.thread is not None:
            turn.thread.join()
        results[turn.index] = turn.error if turn.error is not None else turn.result
        if on_done is not None:
            on_done(turn.index, turn.result, turn.error)
        if turn.error is None or isinstance(turn.error, TrialInterruptedError):
            return None
        return turn.error

    def _round(self, active: list[_Turn]) -> None:
        """Evaluate every active trial's batch together, then let each trial go on."""
        asking = [t for t in active if t.request is not None]
        requests = [t.request for t in asking]
        for t in asking:
            t.request = None
        threads = self._threads() if self._threads is not None else None
        answers = _evaluate(requests, threads)  # type: ignore[arg-type]
        self.stats.rounds += 1
        self.stats.requests += len(requests)
        self.stats.genomes += sum(len(g) for _, g in requests)  # type: ignore[misc]
        for t, answer in zip(asking, answers, strict=True):
            t.answer = answer
            self._resume(t)

    def _wind_down(self, active: list[_Turn]) -> None:
        """After an error in the pool's thread: let every trial stop (each at its batch)."""
        if self._running is not None:  # it holds the turn: wait until it gives it back
            self._yielded.acquire()
            self._running = None
        for turn in active:
            if not turn.finished:
                self._resume(turn)  # it raises TrialInterruptedError and ends
            if turn.thread is not None:
                turn.thread.join()


def _unchanged(inner: Any, phase: str) -> Any:
    """The hook of a trial run in the caller's thread: its evaluator as it is."""
    return inner


def _evaluate(requests: list[tuple[Any, list[Any]]], threads: int | None) -> list[Any]:
    """One result list (or the exception it raised) per request.

    The batches go to the engine together (on ``threads`` native threads, None: the
    evaluators' own); if that fails, each is evaluated alone, so that an error reaches
    the trial that asked for it.
    """
    try:
        return evaluate_batches(requests, threads)
    except Exception:
        answers: list[Any] = []
        for inner, genomes in requests:
            try:
                answers.append(list(inner.evaluate(genomes)))
            except Exception as exc:
                answers.append(exc)
        return answers
