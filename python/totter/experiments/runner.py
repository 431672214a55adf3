"""Run trials and studies: local processes, a Rich progress display, stored results.

Every trial is independent and fully determined by its :class:`TrialConfig` (which holds
its seed), so a study gives the same store whatever the number of workers or the order in
which trials run.

Resume works by replay: a trial that was interrupted is run again from its seed, and
every evaluation whose index is already in the store is answered from the store instead of
the engine (the genome asked for must match the stored one, which checks determinism).
Because the GA's ``ask()`` sequence depends only on its config, seed and the evaluation
results (see docs/interfaces.md), the resumed trial continues exactly where the killed one
stopped and ends with exactly what an uninterrupted run would have stored.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import json
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from totter.experiments.config import Study, TrialConfig
from totter.experiments.store import (
    EvaluationRow,
    MemoEntry,
    Store,
    StoreError,
    memo_key,
    run_lock,
)


class TrialInterruptedError(Exception):
    """Raised inside a trial when the user asked to stop (Ctrl-C)."""


class ReplayMismatchError(RuntimeError):
    """A resumed trial asked for a genome other than the stored one (non-determinism)."""


def genome_json(representation: Any, genome: Any) -> str:
    """Compact canonical JSON of a genome, as stored.

    A genome the representation rejects (it will be an ``error`` evaluation) is stored
    as its plain JSON form, so a bad genome never stops a trial.
    """
    try:
        obj = representation.to_json(genome)
    except (ValueError, TypeError, KeyError, IndexError):
        obj = [list(g) if isinstance(g, tuple) else g for g in genome]
    return json.dumps(obj, separators=(",", ":"), default=str)


@dataclass
class _Counter:
    """Evaluations done in this process (for progress in the in-process path)."""

    evaluations: int = 0
    best: float = -math.inf


def _memoisable(ev: Any) -> bool:
    """Whether an evaluation may be shared through the store's memo.

    Errors may be passing (a lost worker, ...), so they are never shared; nor is a
    negative zero, which SQLite stores as 0.0 (a memo hit must give the very same floats).
    """
    if ev.status == "error" or ev.error is not None:
        return False
    values = (ev.distance, ev.game_seconds, ev.fitness)
    return not any(x == 0.0 and math.copysign(1.0, x) < 0 for x in values)


class RecordingEvaluator:
    """Wrap an evaluator: store every evaluation, and answer stored ones on resume.

    Genomes are answered, in this order, from the trial's stored evaluations (resume),
    from this evaluator's own cache (a genome asked for again), from the store's memo
    (shared by every trial and worker of the run, for an ``inner`` whose ``memo_key()``
    says what decides its results) and last from ``inner``.

    Args:
        inner: The evaluator that really runs the engine.
        phase: ``"budget"`` or ``"seed"``: the stored phase of these evaluations.
        trial_id: The trial's row id (with ``store``).
        store: Where to write; ``None`` keeps nothing (``totter evolve`` without a run).
        stored: Evaluations of this phase already in the store, in index order.
        stop: Called before each batch; returns True to stop the trial.
        counter: Progress counter updated after each batch.
        log: If given, every (index, genome, Evaluation) is appended (for in-memory runs).
    """

    def __init__(
        self,
        inner: Any,
        phase: str,
        trial_id: int | None = None,
        store: Store | None = None,
        stored: Sequence[EvaluationRow] = (),
        stop: Callable[[], bool] | None = None,
        counter: _Counter | None = None,
        log: list | None = None,
    ) -> None:
        self.inner = inner
        self.representation = inner.representation
        self.max_updates = inner.max_updates
        self.phase = phase
        self.trial_id = trial_id
        self.store = store
        self.stored = list(stored)
        self.stop = stop
        self.counter = counter if counter is not None else _Counter()
        self.log = log
        self.next_index = 0
        self.replayed = 0
        self.engine_runs = 0
        self.memo_hits = 0
        self.cache: dict[str, Any] = {}
        identity = getattr(inner, "memo_key", None)
        #: The inner evaluator's result identity (``None``: the memo is not used).
        self.memo_identity: str | None = (
            identity() if callable(identity) and store is not None else None
        )

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def _memo_text(self, genome: Any, text: str) -> str:
        """What the memo key hashes besides the evaluator's identity.

        The inner evaluator's ``memo_text(genome)`` (what the genome plays, when it can
        say), else the genome's own text.
        """
        played = getattr(self.inner, "memo_text", None)
        got = played(genome) if callable(played) else None
        return got if got is not None else text

    def _recall(self, fresh: dict[str, int], genomes: Sequence[Any]) -> dict[str, bytes]:
        """Answer what the store's memo knows of ``fresh`` (removed from it, cached).

        Args:
            fresh: Genome text -> batch position, for genomes not answered yet.
            genomes: The batch.

        Returns:
            Genome text -> memo key of the genomes still to evaluate (empty without a memo).
        """
        from totter.evaluation import Evaluation

        if self.memo_identity is None or not fresh:
            return {}
        keys = {
            text: memo_key(self.memo_identity, self._memo_text(genomes[k], text))
            for text, k in fresh.items()
        }
        hits = self.store.memo_lookup(list(keys.values()))  # type: ignore[union-attr]
        for text, key in keys.items():
            hit = hits.get(key)
            if hit is not None:
                self.cache[text] = Evaluation(
                    fitness=hit.fitness,
                    distance=hit.distance,
                    game_seconds=hit.game_seconds,
                    status=hit.status,
                    updates=hit.updates,
                )
                del fresh[text]
                self.memo_hits += 1
        return {text: keys[text] for text in fresh}

    def evaluate(self, genomes: Sequence[Any]) -> list[Any]:
        """Evaluate a batch (same order), from the store where possible."""
        from totter.evaluation import Evaluation

        if self.stop is not None and self.stop():
            raise TrialInterruptedError
        genomes = list(genomes)
        texts = [genome_json(self.representation, g) for g in genomes]
        out: list[Any] = [None] * len(genomes)
        todo: list[int] = []
        for k, text in enumerate(texts):
            i = self.next_index + k
            if i < len(self.stored):
                row = self.stored[i]
                if row.genome != text:
                    raise ReplayMismatchError(
                        f"resume of trial {self.trial_id} diverged at {self.phase} evaluation "
                        f"{i}: the GA asked for another genome than the stored one (was the "
                        "code changed since the run started?)"
                    )
                out[k] = Evaluation(
                    fitness=row.fitness,
                    distance=row.distance,
                    game_seconds=row.game_seconds,
                    status=row.status,
                    updates=row.updates,
                    error=row.error,
                )
                self.replayed += 1
            else:
                todo.append(k)
        if todo:
            # Identical genomes give identical runs (the engine is deterministic), so a
            # genome already evaluated in this phase is answered from memory; it still
            # counts as an evaluation and is stored like any other.
            fresh: dict[str, int] = {}
            for k in todo:
                if texts[k] not in self.cache and texts[k] not in fresh:
                    fresh[texts[k]] = k
            keys = self._recall(fresh, genomes)
            memo: list[MemoEntry] = []
            if fresh:
                results = self.inner.evaluate([genomes[k] for k in fresh.values()])
                for text, ev in zip(fresh, results, strict=True):
                    self.cache[text] = ev
                    if text in keys and _memoisable(ev):
                        memo.append(
                            MemoEntry(
                                keys[text],
                                ev.status,
                                int(ev.updates),
                                float(ev.distance),
                                float(ev.game_seconds),
                                float(ev.fitness),
                            )
                        )
                self.engine_runs += len(fresh)
            rows = []
            for k in todo:
                ev = self.cache[texts[k]]
                out[k] = ev
                rows.append(
                    EvaluationRow(
                        phase=self.phase,
                        idx=self.next_index + k,
                        genome=texts[k],
                        status=ev.status,
                        updates=int(ev.updates),
                        distance=float(ev.distance),
                        game_seconds=float(ev.game_seconds),
                        fitness=float(ev.fitness),
                        error=ev.error,
                    )
                )
            if self.store is not None:
                self.store.add_evaluations(self.trial_id, rows, memo=memo)
        for text, ev in zip(texts, out, strict=True):
            self.cache.setdefault(text, ev)
        if self.log is not None:
            for k, ev in enumerate(out):
                self.log.append((self.phase, self.next_index + k, texts[k], ev))
        self.next_index += len(genomes)
        self.counter.evaluations += len(genomes)
        if self.phase == "budget":
            for ev in out:
                if ev.fitness > self.counter.best:
                    self.counter.best = float(ev.fitness)
        return out


@dataclass
class TrialResult:
    """What a finished trial produced (also stored as the trial's summary).

    Attributes:
        best_fitness: Best fitness at the end of the budget.
        mean_fitness: Population mean fitness at the end of the budget.
        initial_best_fitness: Best fitness of the initial population.
        best_genome: The best genome's JSON text.
        best_status: Outcome of the best genome's evaluation.
        best_distance: Its distance (m).
        best_game_seconds: Its game seconds.
        evaluations: Budget evaluations used.
        seed_evaluations: Seeding evaluations used.
        best_curve: Best fitness after each budget evaluation.
        mean_curve: Population mean fitness after each budget evaluation.
        extra: Other GA statistics (seeding stats, ...).
        engine_runs: Genomes this run of the trial sent to the engine (both phases).
        memo_hits: Genomes answered from the store's memo instead (both phases).

    ``engine_runs`` and ``memo_hits`` depend on what other trials stored before and on
    resumes, so they are not part of the stored summary.
    """

    best_fitness: float
    mean_fitness: float
    initial_best_fitness: float
    best_genome: str
    best_status: str
    best_distance: float
    best_game_seconds: float
    evaluations: int
    seed_evaluations: int
    best_curve: list[float] = field(repr=False, default_factory=list)
    mean_curve: list[float] = field(repr=False, default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    engine_runs: int = 0
    memo_hits: int = 0

    def summary(self) -> dict[str, Any]:
        """The JSON-ready summary (without the curves)."""
        return {
            "best_fitness": self.best_fitness,
            "mean_fitness": self.mean_fitness,
            "initial_best_fitness": self.initial_best_fitness,
            "best_genome": self.best_genome,
            "best_status": self.best_status,
            "best_distance": self.best_distance,
            "best_game_seconds": self.best_game_seconds,
            "evaluations": self.evaluations,
            "seed_evaluations": self.seed_evaluations,
            "extra": self.extra,
        }


def run_trial(
    cfg: TrialConfig,
    *,
    store: Store | None = None,
    trial_id: int | None = None,
    stop: Callable[[], bool] | None = None,
    counter: _Counter | None = None,
    threads: int | None = 1,
    log: list | None = None,
    evaluator_hook: Callable[[Any, str], Any] | None = None,
) -> TrialResult:
    """Run one trial (in this process), storing evaluations if a store is given.

    Args:
        cfg: The trial's configuration, seed included.
        store: Store to write to; evaluations already stored for ``trial_id`` are replayed.
        trial_id: The trial's row id in ``store``.
        stop: Polled before each batch; True stops the trial with TrialInterruptedError.
        counter: Progress counter.
        threads: Native threads per rollout (1 when trials run in parallel processes).
        log: Optional list receiving (phase, index, genome JSON, Evaluation) per evaluation.
        evaluator_hook: ``hook(evaluator, phase)`` may replace the engine evaluator of a
            phase before it is wrapped (the Dask runner spreads large seeding pools).

    Returns:
        The trial's result.
    """
    from totter.experiments import gaadapter

    counter = counter if counter is not None else _Counter()
    stored_budget: list[EvaluationRow] = []
    stored_seed: list[EvaluationRow] = []
    if store is not None and trial_id is not None:
        stored_budget = store.evaluations(trial_id, "budget")
        stored_seed = store.evaluations(trial_id, "seed")

    def wrap(inner: Any, phase: str) -> RecordingEvaluator:
        if evaluator_hook is not None:
            inner = evaluator_hook(inner, phase)
        return RecordingEvaluator(
            inner,
            phase,
            trial_id=trial_id,
            store=store,
            stored=stored_seed if phase == "seed" else stored_budget,
            stop=stop,
            counter=counter,
            log=log,
        )

    out = gaadapter.run_ga(cfg, wrap, threads=threads)
    budget_eval, seed_eval = out.budget_evaluator, out.seed_evaluator
    evaluators = [e for e in (budget_eval, seed_eval) if e is not None]
    history = out.history
    rep = budget_eval.representation
    best_curve = [float(x) for x in history.best_fitness]
    mean_curve = [float(x) for x in history.mean_fitness]
    best_genome = history.best_genome[-1] if len(history.best_genome) else None
    best_text = genome_json(rep, best_genome) if best_genome is not None else ""
    best_ev = budget_eval.cache.get(best_text)
    if best_ev is None and seed_eval is not None:
        best_ev = seed_eval.cache.get(best_text)
    best_row = (
        (best_ev.status, float(best_ev.distance), float(best_ev.game_seconds)) if best_ev else None
    )
    return TrialResult(
        best_fitness=best_curve[-1] if best_curve else math.nan,
        mean_fitness=mean_curve[-1] if mean_curve else math.nan,
        initial_best_fitness=float(history.initial_best_fitness),
        best_genome=best_text,
        best_status=best_row[0] if best_row else "unknown",
        best_distance=best_row[1] if best_row else math.nan,
        best_game_seconds=best_row[2] if best_row else math.nan,
        evaluations=budget_eval.next_index,
        seed_evaluations=seed_eval.next_index if seed_eval is not None else 0,
        best_curve=best_curve,
        mean_curve=mean_curve,
        extra={
            **out.extra,
            # Distinct genomes (the engine runs needed without the store's memo); the same
            # however often resumed.
            "distinct_genomes": len(budget_eval.cache),
            "distinct_seed_genomes": len(seed_eval.cache) if seed_eval is not None else 0,
        },
        engine_runs=sum(e.engine_runs for e in evaluators),
        memo_hits=sum(e.memo_hits for e in evaluators),
    )


# --------------------------------------------------------------------------- workers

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


_STOP_EVENT: Any = None
_PARENT_PID: int | None = None
_TERMINATED = False
#: How often a worker checks that its parent is alive (where the OS cannot tell it).
PARENT_WATCH_SECONDS = 0.5
#: ``prctl`` option: the signal a process gets when its parent dies (Linux).
_PR_SET_PDEATHSIG = 1


def _worker_init(stop_event: Any, parent_pid: int) -> None:
    """Pool initializer: the parent handles Ctrl-C and SIGTERM; die with the parent.

    SIGINT is ignored (Ctrl-C reaches the whole process group; the parent tells the
    workers through the stop event). SIGTERM stops this worker's trial at its next
    batch, as the stop event does. If the parent dies, even by SIGKILL, the worker is
    killed at once (Linux: ``prctl(PR_SET_PDEATHSIG)``) or within
    :data:`PARENT_WATCH_SECONDS` (a thread watching the parent's pid): an idle worker
    waits on the pool's pipe and would otherwise never notice.
    """
    global _STOP_EVENT, _PARENT_PID
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_terminate)
    _STOP_EVENT = stop_event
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


def _stopped() -> bool:
    """Whether to stop: asked by the parent or by SIGTERM, or the parent died."""
    if _TERMINATED:
        return True
    if _PARENT_PID is not None and os.getppid() != _PARENT_PID:
        return True
    return _STOP_EVENT is not None and _STOP_EVENT.is_set()


def _trial_worker(store_path: str, trial_id: int, threads: int | None) -> tuple[int, str]:
    """Run one stored trial to the end; returns (trial id, "done" or "interrupted")."""
    start = time.perf_counter()
    with Store.open(store_path) as store:
        row = store.trial(trial_id)
        if row.status == "done":
            return trial_id, "done"
        cfg = TrialConfig.from_dict(row.config)
        try:
            result = run_trial(cfg, store=store, trial_id=trial_id, stop=_stopped, threads=threads)
        except TrialInterruptedError:
            return trial_id, "interrupted"
        store.finish_trial(
            trial_id,
            result.best_curve,
            result.mean_curve,
            result.summary(),
            time.perf_counter() - start,
        )
    return trial_id, "done"


# --------------------------------------------------------------------------- studies


@dataclass
class RunOutcome:
    """How a study run ended.

    Attributes:
        run_dir: The run directory.
        done: Trials finished (in total, including earlier runs).
        total: Trials in the study.
        interrupted: Whether the user stopped it.
        wall_seconds: Wall time of this invocation.
        evaluations: Evaluations (both phases) computed or replayed in this invocation.
    """

    run_dir: Path
    done: int
    total: int
    interrupted: bool
    wall_seconds: float
    evaluations: int


def create_run(study: Study, run_dir: str | Path) -> Path:
    """Create a run directory and its store with every trial pending.

    Raises:
        StoreError: If ``run_dir`` already holds a run.
        ConfigError: If an arm plays in a browser and this machine cannot (no Chromium...).
    """
    from totter.game import GAME_VERSION

    # A browser arm that cannot run here fails before the run directory exists.
    _check_browser_trials([_Pending(arm, cfg.to_dict()) for arm, _, cfg in study.trial_configs()])
    store = Store.create(run_dir, GAME_VERSION, study.to_dict())
    with store:
        store.add_trials(
            [(arm, i, cfg.seed, cfg.to_json()) for arm, i, cfg in study.trial_configs()],
            GAME_VERSION,
        )
    return Path(run_dir)


@dataclass
class _Pending:
    """A trial not stored yet, as :func:`_check_browser_trials` reads it."""

    arm: str
    config: dict[str, Any]


def _check_browser_trials(pending: Sequence[Any]) -> bool:
    """Whether any pending trial plays in a browser; ConfigError if it cannot run here."""
    from totter.experiments.config import ConfigError
    from totter.experiments.gaadapter import browser_requirement

    found = False
    for t in pending:
        cfg = TrialConfig.from_dict(t.config)
        if cfg.uses_browser:
            found = True
            reason = browser_requirement(cfg)
            if reason is not None:
                raise ConfigError(
                    f"arm {t.arm!r} plays in a browser, which cannot run here: {reason}"
                )
    return found


def default_workers() -> int:
    """Worker processes by default: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def _expected_evaluations(cfg: dict[str, Any]) -> int:
    seed = cfg["pool"] if cfg["init"] == "seeded" else 0
    return int(cfg["evaluations"]) + int(seed)


def execute_run(
    run_dir: str | Path,
    *,
    workers: int | None = None,
    progress: bool = True,
    console: Any = None,
    check_integrity: bool = True,
) -> RunOutcome:
    """Run (or finish) every pending trial of a stored run.

    Args:
        run_dir: A run directory made by :func:`create_run`.
        workers: Worker processes (default: all usable CPUs). 1 runs in this process.
        progress: Show a Rich progress display (on stderr).
        console: A ``rich.console.Console`` to draw on (default: stderr).
        check_integrity: Check every page of the store before starting (a read of the
            whole file; skip it only when the caller just did).

    Returns:
        A :class:`RunOutcome`; ``interrupted`` is True after Ctrl-C (the run can be resumed).

    Raises:
        StoreError: For a bad store, a game-version mismatch, or a run that another
            process is running.
    """
    # A clear error for a missing or damaged store first, with the file left as it is.
    Store.open(run_dir, check_integrity=check_integrity).close()
    with run_lock(run_dir):
        return _execute(Path(run_dir), workers=workers, progress=progress, console=console)


def _execute(
    run_dir: Path,
    *,
    workers: int | None,
    progress: bool,
    console: Any,
) -> RunOutcome:
    """The body of :func:`execute_run` (under the run lock)."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from totter.game import GAME_VERSION

    run_dir = Path(run_dir)
    console = console or Console(stderr=True)
    workers = workers or default_workers()
    start = time.perf_counter()
    with Store.open(run_dir, game_version=GAME_VERSION) as store:
        trials = store.trials()
        pending = [t for t in trials if t.status != "done"]
        base = store.progress()
    if _check_browser_trials(pending) and workers != 1:
        console.print(
            "[yellow]note:[/yellow] the study plays genomes in a browser, in real time: "
            "its trials run one at a time"
        )
        workers = 1
    total_evals = sum(_expected_evaluations(t.config) for t in trials)
    done_evals0 = sum(n for n, _ in base.values())
    total = len(trials)
    done = total - len(pending)
    # Longest trials first: better load balance; the order never changes any result.
    pending.sort(key=lambda t: -_expected_evaluations(t.config))
    interrupted = False

    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
    )
    prog = Progress(*columns, console=console, disable=not progress, transient=False)
    t_trials = prog.add_task("trials", total=total, completed=done, info="")
    t_evals = prog.add_task("evaluations", total=total_evals, completed=done_evals0, info="")
    last_evals = done_evals0

    last_refresh = [0.0]

    def refresh(store: Store, force: bool = False) -> None:
        nonlocal last_evals
        now = time.perf_counter()
        if not force and now - last_refresh[0] < 0.25:
            return
        last_refresh[0] = now
        snap = store.progress()
        n = sum(v[0] for v in snap.values())
        bests = [b for _, b in snap.values() if b is not None]
        elapsed = max(time.perf_counter() - start, 1e-9)
        rate = (n - done_evals0) / elapsed
        best = max(bests) if bests else float("nan")
        prog.update(t_evals, completed=n, info=f"{rate:,.0f} eval/s  best so far {best:.2f}")
        prog.update(t_trials, completed=done)
        last_evals = n

    with prog, Store.open(run_dir) as reader:
        if workers == 1:
            counter = _Counter()
            try:
                for t in pending:
                    cfg = TrialConfig.from_dict(t.config)
                    with Store.open(run_dir) as store:
                        t0 = time.perf_counter()

                        def tick(store: Store = reader) -> bool:
                            refresh(store)
                            return False

                        result = run_trial(
                            cfg,
                            store=store,
                            trial_id=t.id,
                            counter=counter,
                            threads=None,
                            stop=tick,
                        )
                        store.finish_trial(
                            t.id,
                            result.best_curve,
                            result.mean_curve,
                            result.summary(),
                            time.perf_counter() - t0,
                        )
                    done += 1
                    refresh(reader, force=True)
            except KeyboardInterrupt:
                interrupted = True
        else:
            ctx = multiprocessing.get_context("spawn")
            stop_event = ctx.Event()
            pool = cf.ProcessPoolExecutor(
                max_workers=min(workers, max(1, len(pending))),
                mp_context=ctx,
                initializer=_worker_init,
                initargs=(stop_event, os.getpid()),
            )
            with single_threaded_libraries():
                futures = {pool.submit(_trial_worker, str(reader.path), t.id, 1) for t in pending}
            error: BaseException | None = None
            try:
                while futures:
                    finished, futures = cf.wait(
                        futures, timeout=0.5, return_when=cf.FIRST_COMPLETED
                    )
                    for fut in finished:
                        exc = fut.exception()
                        if exc is not None:
                            error = exc
                            break
                        if fut.result()[1] == "done":
                            done += 1
                        else:  # a worker was stopped (SIGTERM): resume finishes it
                            interrupted = True
                    if error is not None:
                        stop_event.set()
                        for f in futures:
                            f.cancel()
                        cf.wait(futures)
                        break
                    refresh(reader, force=True)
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
        refresh(reader, force=True)
    del last_evals
    with Store.open(run_dir) as store:
        now_done = sum(1 for t in store.trials() if t.status == "done")
        n_evals = sum(n for n, _ in store.progress().values())
    return RunOutcome(
        run_dir=run_dir,
        done=now_done,
        total=total,
        interrupted=interrupted,
        wall_seconds=time.perf_counter() - start,
        evaluations=n_evals - done_evals0,
    )


__all__ = [
    "RecordingEvaluator",
    "ReplayMismatchError",
    "RunOutcome",
    "StoreError",
    "TrialInterruptedError",
    "TrialResult",
    "create_run",
    "default_workers",
    "execute_run",
    "run_trial",
]
