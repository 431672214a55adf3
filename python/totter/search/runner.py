"""Running a search to its end or its budget, with checkpoints in the run directory.

The directory holds ``checkpoint.npz`` (the search's whole state, its settings and its
counters, replaced atomically after a step at most every few seconds) and, at the end,
``run.json``, the best run as a whole-run gait file. One search at a time runs in a
directory: it holds a lock on ``.lock`` there. A search killed at any moment (even
``kill -9``) resumes from its last checkpoint and replays the same steps, so it ends with
the same run as an uninterrupted one: every step is a function of the saved state alone.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from totter.atomic import atomic_path
from totter.errors import InputError
from totter.game import UPDATES_PER_SECOND
from totter.locking import exclusive
from totter.outputs import Output, check_outputs
from totter.search.base import Run, Search
from totter.search.config import SearchConfig, method_class
from totter.search.engine import LocalEngine, SearchEngine
from totter.search.memory import check_memory
from totter.search.npzfile import ArchiveError, read_arrays
from totter.signals import Terminated, stop_at_step_boundaries

#: File names in the run directory.
CHECKPOINT = "checkpoint.npz"
RUN_FILE = "run.json"
LOCK_FILE = ".lock"
#: Tag of the checkpoint format.
CHECKPOINT_FORMAT = "totter-search-checkpoint-1"
#: Checkpoint at most this often (seconds of wall time).
CHECKPOINT_SECONDS = 5.0


class CheckpointError(InputError):
    """A run directory whose checkpoint cannot be resumed, with the reason."""


#: SIGTERM arrived: the search stopped at a step boundary after a checkpoint.
SearchTerminated = Terminated


@dataclass(frozen=True)
class SearchResult:
    """How a search ended.

    Attributes:
        run: The best run found (finished, or the furthest partial one).
        out: The run file written for it (None while the run is empty: nothing got past
            spawn).
        steps: Search steps taken (over all resumes).
        engine_updates: Engine updates the search played (over all resumes).
        wall_seconds: Wall time spent (over all resumes).
        complete: True when the search ended by itself (a finish, or nothing left to
            try), False when a budget stopped it.
        resumed: True when it started from a checkpoint.
        improvements: Each faster finished run as it was found: its ``finish_seconds``
            and ``updates``, and the ``wall_seconds``, ``engine_updates`` and ``steps``
            at which it was found (over all resumes).
        given: The run the search was given to improve on (a polish's), if any; ``out``
            is None when nothing better was found.
    """

    run: Run
    out: Path | None
    steps: int
    engine_updates: int
    wall_seconds: float
    complete: bool
    resumed: bool
    improvements: tuple[dict, ...] = ()
    given: Run | None = None

    def to_dict(self) -> dict:
        """The JSON line of ``totter sprint --json``."""
        return {
            "finished": self.run.finished,
            "finish_seconds": self.run.finish_seconds,
            "distance": self.run.distance,
            "updates": self.run.updates,
            "wall_seconds": round(self.wall_seconds, 3),
            "engine_updates": self.engine_updates,
            "steps": self.steps,
            "complete": self.complete,
            "resumed": self.resumed,
            "out": None if self.out is None else str(self.out),
            "improvements": [dict(i) for i in self.improvements],
        }


def make_search(config: SearchConfig) -> Search:
    """A fresh search of ``config.method`` seeded from ``config.seed``.

    A method that stops at its first finish goes on (wider beams, then a polish of the
    best run: :class:`~totter.search.anytime.AnytimeSearch`) unless ``config.first``.
    """
    from totter.search.anytime import AnytimeSearch

    rng = np.random.default_rng(config.seed)
    cls = method_class(config.method)
    if cls.first_finish and not config.first:
        return AnytimeSearch(config, rng)
    return cls(config, rng)


@dataclass
class _Counters:
    engine_updates: int = 0
    wall_seconds: float = 0.0
    improvements: list[dict] = field(default_factory=list)

    def to_json(self) -> str:
        return json.dumps(
            {
                "engine_updates": self.engine_updates,
                "wall_seconds": self.wall_seconds,
                "improvements": self.improvements,
            }
        )

    @staticmethod
    def from_json(text: str) -> _Counters:
        """The counters a checkpoint stored (ValueError, KeyError or TypeError if bad)."""
        counts = json.loads(text)
        improvements = []
        for item in counts.get("improvements", []):
            improvements.append(
                {
                    "finish_seconds": float(item["finish_seconds"]),
                    "updates": int(item["updates"]),
                    "wall_seconds": float(item["wall_seconds"]),
                    "engine_updates": int(item["engine_updates"]),
                    "steps": int(item["steps"]),
                }
            )
        return _Counters(int(counts["engine_updates"]), float(counts["wall_seconds"]), improvements)


def _save(run_dir: Path, config: SearchConfig, search: Search, counters: _Counters) -> None:
    arrays = search.state_arrays()
    arrays["format"] = np.array(CHECKPOINT_FORMAT)
    arrays["settings"] = np.array(json.dumps(config.identity(), sort_keys=True))
    arrays["counters"] = np.array(counters.to_json())
    with atomic_path(run_dir / CHECKPOINT) as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays)
        f.flush()
        os.fsync(f.fileno())


def _load(run_dir: Path, config: SearchConfig) -> tuple[Search, _Counters] | None:
    path = run_dir / CHECKPOINT
    if not path.exists():
        return None
    try:
        arrays = read_arrays(path)
    except ArchiveError as exc:
        raise CheckpointError(
            f"{path} is corrupt or not a Totter search checkpoint ({exc}); "
            "move it away to start afresh"
        ) from None
    if _text_of(arrays.get("format")) != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path} is not a Totter search checkpoint")
    saved = _json_field(path, arrays, "settings")
    counters = _counters(path, _json_field(path, arrays, "counters"))
    want = config.identity()
    if saved != want:
        diff = _differences(saved, want) if isinstance(saved, dict) else "not a table"
        raise CheckpointError(
            f"{run_dir} holds a checkpoint of other settings ({diff}); "
            "resume it with those settings or use another directory"
        )
    search = make_search(config)
    try:
        search.load_state_arrays(arrays)
    except ValueError as exc:
        raise CheckpointError(f"{path} is corrupt: {exc}") from None
    return search, counters


def _text_of(array: np.ndarray | None) -> str | None:
    """The text a checkpoint stores as a 0-d string array (None for anything else)."""
    if array is None or array.shape != () or array.dtype.kind != "U":
        return None
    return str(array)


def _json_field(path: Path, arrays: dict[str, np.ndarray], name: str) -> object:
    """A checkpoint field stored as JSON text (NaN and Infinity are not JSON)."""
    text = _text_of(arrays.get(name))
    if text is None:
        raise CheckpointError(f"{path} is corrupt: its {name} are missing")

    def refuse(constant: str) -> None:
        raise InputError(f"{constant} is not a number")

    try:
        return json.loads(text, parse_constant=refuse)
    except (ValueError, RecursionError) as exc:
        raise CheckpointError(f"{path} is corrupt: its {name} are not JSON ({exc})") from None


def _counters(path: Path, counts: object) -> _Counters:
    """The search's counters, each checked: a whole number of updates, finite seconds."""
    required = {"engine_updates", "wall_seconds"}
    if not isinstance(counts, dict) or not required <= set(counts) <= {*required, "improvements"}:
        raise CheckpointError(
            f"{path} is corrupt: its counters must be engine_updates, wall_seconds and improvements"
        )
    updates, wall = counts["engine_updates"], counts["wall_seconds"]
    if type(updates) is not int or not 0 <= updates < 2**63:
        raise CheckpointError(
            f"{path} is corrupt: counter engine_updates must be a whole number >= 0, "
            f"got {str(updates)[:40]}"
        )
    if type(wall) not in (int, float) or not (math.isfinite(wall) and wall >= 0):
        raise CheckpointError(
            f"{path} is corrupt: counter wall_seconds must be a finite number >= 0, "
            f"got {str(wall)[:40]}"
        )
    return _Counters(updates, float(wall), _improvements(path, counts.get("improvements", [])))


#: The fields of one improvement in a checkpoint's counters, and whether each is whole.
_IMPROVEMENT_FIELDS = {
    "finish_seconds": False,
    "updates": True,
    "wall_seconds": False,
    "engine_updates": True,
    "steps": True,
}


def _improvements(path: Path, items: object) -> list[dict]:
    """The faster runs a checkpoint lists, each field checked (finite, at least 0)."""
    if not isinstance(items, list) or len(items) > 100_000:
        raise CheckpointError(f"{path} is corrupt: its improvements must be a list")
    out = []
    for item in items:
        if not isinstance(item, dict) or set(item) != set(_IMPROVEMENT_FIELDS):
            raise CheckpointError(
                f"{path} is corrupt: an improvement must have {', '.join(_IMPROVEMENT_FIELDS)}"
            )
        for name, whole in _IMPROVEMENT_FIELDS.items():
            v = item[name]
            ok = type(v) is int if whole else type(v) in (int, float)
            if not ok or not (math.isfinite(v) and 0 <= v < 2**63):
                raise CheckpointError(
                    f"{path} is corrupt: improvement {name} must be a "
                    f"{'whole' if whole else 'finite'} number >= 0, got {str(v)[:40]}"
                )
        out.append({k: (int(v) if _IMPROVEMENT_FIELDS[k] else float(v)) for k, v in item.items()})
    return out


def _differences(saved: dict, want: dict, prefix: str = "") -> str:
    out = []
    for key in sorted(set(saved) | set(want)):
        a, b = saved.get(key), want.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            inner = _differences(a, b, f"{prefix}{key}.")
            if inner:
                out.append(inner)
        elif a != b:
            out.append(f"{prefix}{key} {a!r} there, {b!r} here")
    return "; ".join(out)


ProgressCallback = Callable[[Search, int, float], None]


def check_run_dir_outputs(
    run_dir: str | os.PathLike[str],
    inputs: Iterable[tuple[str, str | os.PathLike[str] | None]] = (),
    *,
    force: bool = False,
) -> None:
    """The rule for outputs (:mod:`totter.outputs`) applied to a run directory.

    ``run.json`` is the search's own only beside its checkpoint (a search resumed);
    otherwise one that is there (put by hand, or left by a search whose checkpoint was
    removed) is replaced only with ``force``. An input that is one of the directory's
    files is refused whatever ``force`` says.

    Raises:
        OutputError: Naming the file and the way out.
    """
    root = Path(run_dir)
    resumed = (root / CHECKPOINT).is_file()
    check_outputs(
        [
            Output("--dir", root / RUN_FILE, own=resumed),
            Output("--dir", root / CHECKPOINT, own=True),
        ],
        inputs,
        force=force,
    )


def run_search(
    config: SearchConfig,
    run_dir: str | os.PathLike[str],
    *,
    engine: SearchEngine | None = None,
    on_step: ProgressCallback | None = None,
    checkpoint_seconds: float = CHECKPOINT_SECONDS,
    force: bool = False,
) -> SearchResult:
    """Runs (or resumes) a search in ``run_dir`` until it ends or a budget runs out.

    Args:
        config: The settings; a checkpoint in ``run_dir`` must have the same
            :meth:`~SearchConfig.identity` to be resumed.
        run_dir: The run directory (created if missing).
        engine: Where continuations run (default: native threads of this process).
        on_step: Called after each step with (search, engine updates, wall seconds).
        checkpoint_seconds: Wall seconds between checkpoints (they never change the run).
        force: Replace a ``run.json`` that is not the search's own (no checkpoint beside
            it: see :func:`check_run_dir_outputs`).

    Returns:
        The :class:`SearchResult`; the run is also written to ``run_dir/run.json``.

    Raises:
        CheckpointError: For a checkpoint of other settings or a damaged one (nothing in
            the directory is changed then), or one another process is searching.
        KeyboardInterrupt: On Ctrl-C, after the step in flight and a checkpoint
            (:class:`SearchTerminated`, a subclass, on SIGTERM); on a second one, at
            once, keeping the last checkpoint.
        OSError: When the directory cannot take a checkpoint (checked before any work).
        OutputError: For a ``run.json`` that is not the search's own, without ``force``.
        SearchConfigError: For a search estimated to need more memory than
            :data:`~totter.search.memory.MAX_SEARCH_BYTES` (before any work).
    """
    root = Path(run_dir)
    if root.exists() and not root.is_dir():
        raise CheckpointError(f"{root} exists and is not a directory")
    check_run_dir_outputs(root, force=force)
    check_memory(config)
    created = make_run_dir(root)
    refused = False

    def busy() -> CheckpointError:
        nonlocal refused
        refused = True
        return _busy(root)

    try:
        with exclusive(root / LOCK_FILE, busy):
            return _run_locked(config, root, engine, on_step, checkpoint_seconds)
    except BaseException:
        # Leave nothing behind of a search that could not start; but a search refused
        # because another holds the lock touches nothing, even where it made the folder
        # (the other may have come between its mkdir and its lock, and be writing there).
        if created and not refused:
            with contextlib.suppress(OSError):
                if not (root / CHECKPOINT).exists():
                    (root / LOCK_FILE).unlink(missing_ok=True)
                    root.rmdir()
        raise


def make_run_dir(root: Path) -> bool:
    """Make the run folder (and its parents); whether this call made it."""
    try:
        root.mkdir(parents=True)
    except FileExistsError:
        return False
    return True


def _busy(root: Path) -> CheckpointError:
    return CheckpointError(
        f"{root} is being searched by another process; wait for it or stop it first"
    )


def _run_locked(
    config: SearchConfig,
    root: Path,
    engine: SearchEngine | None,
    on_step: ProgressCallback | None,
    checkpoint_seconds: float,
) -> SearchResult:
    """:func:`run_search` once the directory is locked."""
    loaded = _load(root, config)
    search, counters = loaded if loaded is not None else (make_search(config), _Counters())
    if loaded is None:
        # The first checkpoint before any work: a folder that cannot take one (full,
        # read-only) fails now, naming the file, instead of after the first steps.
        _save(root, config, search, counters)
    engine = engine if engine is not None else LocalEngine(config.threads)
    base_updates = counters.engine_updates - engine.played
    start, last_save = time.monotonic(), time.monotonic()
    base_wall = counters.wall_seconds
    budget_seconds = config.minutes * 60.0

    def account() -> None:
        counters.engine_updates = base_updates + engine.played
        counters.wall_seconds = base_wall + (time.monotonic() - start)

    complete = search.done
    with stop_at_step_boundaries() as stop:
        try:
            while not search.done:
                stop.check()
                account()
                # A fresh search always takes a step, so that it has a run to write.
                if search.steps > 0 and counters.wall_seconds >= budget_seconds:
                    break
                if (
                    search.steps > 0
                    and config.max_engine_updates is not None
                    and counters.engine_updates >= config.max_engine_updates
                ):
                    break
                search.step(engine)
                account()
                _write_if_faster(root, config, search, counters)
                if on_step is not None:
                    on_step(search, counters.engine_updates, counters.wall_seconds)
                # (The final state is saved once, after the loop.)
                if time.monotonic() - last_save >= checkpoint_seconds:
                    _save(root, config, search, counters)
                    last_save = time.monotonic()
            complete = search.done
        except KeyboardInterrupt:
            if not stop.torn:
                account()
                _save(root, config, search, counters)
            raise
    account()
    _save(root, config, search, counters)
    best = search.best
    if best is None:  # no step was taken: the spawn state is the run so far
        best = Run(np.zeros(0, np.uint8), "running", 0, 0.0, config.pre_click_updates)
    out = None
    if best.updates > 0 and best.better_than(search.given):
        out = _write_run(root, config, search, counters, best)
    return SearchResult(
        run=best,
        out=out,
        steps=search.steps,
        engine_updates=counters.engine_updates,
        wall_seconds=counters.wall_seconds,
        complete=complete,
        resumed=loaded is not None,
        improvements=tuple(counters.improvements),
        given=search.given,
    )


def _write_if_faster(root: Path, config: SearchConfig, search: Search, counters: _Counters) -> None:
    """Writes the search's best run if it finishes sooner than any before (an improvement).

    The first finish is one; for a search given a run (a polish), only a run faster than
    that one is.
    """
    best = search.best
    if best is None or not best.finished:
        return
    bar = counters.improvements[-1]["updates"] if counters.improvements else None
    if bar is None and search.given is not None and search.given.finished:
        bar = search.given.updates
    if bar is not None and best.updates >= bar:
        return
    counters.improvements.append(
        {
            "finish_seconds": best.updates / UPDATES_PER_SECOND,
            "updates": best.updates,
            "wall_seconds": round(counters.wall_seconds, 3),
            "engine_updates": counters.engine_updates,
            "steps": search.steps,
        }
    )
    _write_run(root, config, search, counters, best)


def _write_run(
    root: Path, config: SearchConfig, search: Search, counters: _Counters, run: Run
) -> Path:
    """``run`` as the directory's run file, once a replay from spawn has confirmed it.

    Raises:
        RuntimeError: If the replay disagrees (the engine is exact: a bug, never written).
    """
    from totter.gaits.files import save_run

    again = run.verify()
    if (again.status, again.updates) != (run.status, run.updates):
        raise RuntimeError(
            f"the run found ({run.status} at update {run.updates}) replays as "
            f"{again.status} at update {again.updates}; not written"
        )
    return save_run(
        root / RUN_FILE,
        run.keys,
        method=config.method,
        seed=config.seed,
        settings=config.identity(),
        finished=run.finished,
        finish_seconds=run.finish_seconds,
        distance=run.distance,
        search_steps=search.steps,
        engine_updates=counters.engine_updates,
        improvements=counters.improvements,
        pre_click_updates=run.pre_click_updates,
    )
