"""Gait files: a genome, its representation and its key schedule as JSON.

Layout (one JSON object)::

    {"format": "totter-gait", "representation": "bitmask", "genome": ["B", "D", ...],
     "game_version": "QWOP-v1", "schedule": [14, 14, ...], "schedule_intro": [],
     "schedule_passes": 1, ...extras (e.g. "fitness", "distance", "seed")}

``schedule`` is one loop of masks (one int per update, Q=8, W=4, O=2, P=1);
``schedule_intro`` (only non-empty for Keyup-Keydown) is played once before it.

A *run* file (what a search writes: a whole, non-looping key schedule from spawn to the
finish) has ``"loop": false`` and ``schedule`` = every update's mask, played once with
no keys held after it. Its genome is the same run as a Bitmask-Duration genome (one
gene per held key state), so the GA can start from it; see :func:`run_genome`.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from totter.atomic import write_text
from totter.errors import InputError
from totter.gaits.base import Genome, KeySchedule
from totter.gaits.registry import get_representation

#: The keys a gait or run file gives a meaning to; every other key is an extra.
FILE_KEYS: frozenset[str] = frozenset(
    (
        "format",
        "representation",
        "genome",
        "game_version",
        "schedule",
        "schedule_intro",
        "schedule_passes",
        "loop",
        "pre_click_updates",
    )
)


class ScheduledGait:
    """The base of the classes that hold a gait or run with its key schedule (``schedule``).

    What the schedule alone tells of the gait is answered here, once, for each of them
    (:class:`GaitFile`, the gaits of the watch page).
    """

    schedule: KeySchedule

    @property
    def loop(self) -> bool:
        """False for a run: ``schedule.masks`` is then the whole run, played once from spawn."""
        return self.schedule.loop


@dataclass(frozen=True)
class GaitFile(ScheduledGait):
    """A loaded gait file.

    Attributes:
        representation: The representation's registry name.
        genome: The validated genome.
        schedule: Its key schedule (checked against a fresh decode).
        game_version: The game version the file was written for.
        extra: Every other key of the file (e.g. ``fitness``, ``distance``, ``seed``).
        pre_click_updates: Updates the game ran before its first click (the file's
            ``pre_click_updates``, 0 when it does not say): the same keys make another
            run when the click comes later (``totter.game.Game``).
    """

    representation: str
    genome: Genome
    schedule: KeySchedule
    game_version: str
    extra: dict[str, Any] = field(default_factory=dict)
    pre_click_updates: int = 0

    def masks_for(self, max_updates: int) -> np.ndarray:
        """The masks to give ``rollout(..., loop=self.loop)`` for ``max_updates``."""
        if not self.loop:
            return self.schedule.masks
        return self.schedule.for_rollout(max_updates)


#: Longest play of a gait or run file, in updates (one game hour): the bound of a file's
#: ``max_updates``, of a run's length when it is played whole, and of every player's own
#: option (``replay --seconds``, ``play-in-browser --max-updates``), and the longest time
#: limit a trial may have.
MAX_FILE_UPDATES = 108_000


def stored_max_updates(obj: dict[str, Any]) -> int | None:
    """A parsed file's ``max_updates`` (None when absent), checked.

    Raises:
        ValueError: Naming the field, unless it is a whole number in
            1..:data:`MAX_FILE_UPDATES`.
    """
    value = obj.get("max_updates")
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_FILE_UPDATES:
        shown = repr(value) if len(repr(value)) <= 40 else f"{repr(value)[:40]}..."
        raise InputError(
            f"field max_updates must be a whole number of updates in 1..{MAX_FILE_UPDATES} "
            f"(one game hour), got {shown}"
        )
    return value


def play_updates(
    path: str | os.PathLike[str],
    schedule: KeySchedule,
    extra: dict[str, Any],
    requested: int | None = None,
    *,
    option: str,
) -> int:
    """How many updates a player plays a file for, within :data:`MAX_FILE_UPDATES`.

    ``requested`` (the player's own option, checked against the same bound by the
    caller) wins; else :func:`replay_updates`.

    Raises:
        ValueError: Naming the file and the field when the file's own length is over
            the bound (a run of more updates than a player plays), and ``option``.
    """
    if requested is not None:
        return requested
    n = replay_updates(schedule, extra)
    if n > MAX_FILE_UPDATES:
        field_name = "max_updates" if "max_updates" in extra else "schedule"
        raise InputError(
            f"{path}: field {field_name} makes a play of {n} updates, over the "
            f"{MAX_FILE_UPDATES} (one game hour) a player plays; give {option} to play less"
        )
    return n


def replay_updates(schedule: KeySchedule, extra: dict[str, Any]) -> int:
    """How many updates a gait or run file plays when no limit is given.

    The one rule of every player (``totter replay``, ``play-in-browser``, the watch
    page): the file's stored ``max_updates`` (a whole number above 0), else a run's
    whole length (it plays once), else the paper's 45 s.

    Args:
        schedule: The file's key schedule.
        extra: The file's other fields.
    """
    stored = extra.get("max_updates")
    if isinstance(stored, int) and not isinstance(stored, bool) and stored > 0:
        return stored
    if not schedule.loop:
        return len(schedule)
    from totter.game import DEFAULT_MAX_UPDATES  # gaits stays importable without the engine

    return DEFAULT_MAX_UPDATES


def save_gait(
    path: str | os.PathLike[str], representation_name: str, genome: Genome, **extra: Any
) -> Path:
    """Write a gait file.

    Args:
        path: Where to write (parent directories must exist); written atomically (a
            complete file or the old one, never half of one).
        representation_name: A key of ``REPRESENTATIONS``.
        genome: A valid genome of that representation.
        **extra: JSON-serialisable values stored alongside (names must not clash with
            the file's own keys).

    Returns:
        The path written.

    Raises:
        ValueError: For an unknown representation, an invalid genome or a clashing extra.
    """
    from totter.game import GAME_VERSION  # gaits stays importable without the engine

    rep = get_representation(representation_name)
    clash = sorted(set(extra) & FILE_KEYS)
    if clash:
        raise InputError(f"extra key {clash[0]!r} is reserved in a gait file")
    schedule = rep.decode(genome)
    obj: dict[str, Any] = {
        "format": "totter-gait",
        "representation": rep.name,
        "genome": rep.to_json(genome),
        "game_version": GAME_VERSION,
        "schedule": [int(m) for m in schedule.masks],
        "schedule_intro": [int(m) for m in schedule.intro],
        "schedule_passes": int(schedule.passes),
    }
    obj.update(extra)
    text = json.dumps(obj, indent=1) + "\n"  # fails before the file is touched
    return write_text(path, text)


def run_genome(masks: np.ndarray) -> list[tuple[str, int]]:
    """A whole run as a Bitmask-Duration genome whose decode starts with the run.

    Each stretch of one held mask becomes one (letter, ms) gene, with the boundary
    before update k at floor(k * 100 / 3) ms (update k, at k * 100 / 3 ms, is then the
    first the next gene covers). The last gene is stretched so the genome lasts a whole
    number of 100 ms (its loop is then the run, padded to a multiple of 3 updates).

    Raises:
        ValueError: For an empty run, masks outside 0-15, or a key state held for a
            single update inside the run (shorter than a gene's 50 ms minimum).
    """
    from totter.gaits.bitmask import BITMASK_TABLE
    from totter.gaits.bitmask_duration import MAX_DURATION_MS, MIN_DURATION_MS

    run = np.asarray(masks)
    if run.ndim != 1 or run.size == 0:
        raise InputError("a run must be a non-empty 1-D sequence of masks")
    if not np.issubdtype(run.dtype, np.integer) or run.min() < 0 or run.max() > 15:
        raise InputError("a run's masks must be integers in 0-15")
    letter = {m: c for c, m in BITMASK_TABLE.items()}
    changes = np.flatnonzero(np.diff(run)) + 1
    starts = np.concatenate([[0], changes])
    ends = np.concatenate([changes, [run.size]])
    genes: list[tuple[str, int]] = []
    for i, (a, b) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
        t0 = int(a * 100 // 3)
        last = i == len(starts) - 1
        t1 = int(b * 100 // 3) if not last else -(-max(int(b * 100 // 3), t0 + 50) // 100) * 100
        ms = t1 - t0
        if ms < MIN_DURATION_MS:
            raise InputError(
                f"the run holds mask {int(run[a])} for {b - a} update(s) at update {a}: "
                f"a Bitmask-Duration gene lasts at least {MIN_DURATION_MS} ms (2 updates)"
            )
        while ms > MAX_DURATION_MS:  # split a very long hold
            genes.append((letter[int(run[a])], MAX_DURATION_MS - MAX_DURATION_MS % 100))
            ms -= MAX_DURATION_MS - MAX_DURATION_MS % 100
        genes.append((letter[int(run[a])], ms))
    return genes


def save_run(
    path: str | os.PathLike[str], masks: np.ndarray, *, pre_click_updates: int = 0, **extra: Any
) -> Path:
    """Write a run file: a whole, non-looping schedule and its Bitmask-Duration genome.

    Written atomically (a temporary file renamed into place). ``pre_click_updates``
    (written only when above 0) is the game's start the run was made for.

    Raises:
        ValueError: As :func:`run_genome`, or for a clashing extra key.
    """
    obj = run_object(masks, pre_click_updates=pre_click_updates, **extra)
    return write_text(path, json.dumps(obj) + "\n")


def run_object(masks: np.ndarray, *, pre_click_updates: int = 0, **extra: Any) -> dict[str, Any]:
    """The JSON object of a run file (what :func:`save_run` writes).

    Raises:
        ValueError: As :func:`run_genome`, or for a clashing extra key.
    """
    from totter.game import GAME_VERSION, check_pre_click_updates

    clash = sorted(set(extra) & FILE_KEYS)
    if clash:
        raise InputError(f"extra key {clash[0]!r} is reserved in a gait file")
    run = np.asarray(masks)
    genome = run_genome(run)
    obj: dict[str, Any] = {
        "format": "totter-gait",
        "representation": "bitmask-duration",
        "genome": [[c, ms] for c, ms in genome],
        "game_version": GAME_VERSION,
        "loop": False,
        "schedule": [int(m) for m in run],
    }
    if check_pre_click_updates(pre_click_updates):
        obj["pre_click_updates"] = int(pre_click_updates)
    obj.update(extra)
    return obj


def file_extras(obj: dict[str, Any]) -> dict[str, Any]:
    """The extras of a parsed gait or run file: every key but :data:`FILE_KEYS`."""
    return {k: v for k, v in obj.items() if k not in FILE_KEYS}


def _mask_list(raw: object, key: str, *, empty_ok: bool, max_length: int | None) -> np.ndarray:
    if not isinstance(raw, list) or (not raw and not empty_ok):
        raise InputError(f"'{key}' must be a non-empty list of key masks (integers 0-15)")
    if max_length is not None and len(raw) > max_length:
        raise InputError(f"'{key}' is longer than {max_length} updates")
    for i, m in enumerate(raw):
        if isinstance(m, bool) or not isinstance(m, int) or not 0 <= m <= 15:
            raise InputError(f"{key}[{i}] = {m!r} is not a key mask (an integer 0-15)")
    return np.asarray(raw, dtype=np.uint8)


def stored_schedule(
    obj: dict[str, Any], *, default_passes: int = 1, max_length: int | None = None
) -> KeySchedule:
    """The key schedule a parsed gait or run file stores, whatever its genome says.

    Reads ``schedule``, ``schedule_intro``, ``schedule_passes`` and ``loop`` (a run file's
    ``false`` makes a non-looping schedule). :func:`load_gait` checks it against the
    genome; a file with only a ``schedule`` (what the watch page accepts) has no genome.

    Args:
        obj: The parsed JSON object.
        default_passes: ``passes`` when the file does not say.
        max_length: Refuse a ``schedule`` or intro longer than this (None: no limit).

    Raises:
        ValueError: Naming the field at fault.
    """
    if "schedule" not in obj:
        raise InputError("the gait has no 'schedule' (a list of per-update key masks)")
    masks = _mask_list(obj["schedule"], "schedule", empty_ok=False, max_length=max_length)
    intro = _mask_list(
        obj.get("schedule_intro", []), "schedule_intro", empty_ok=True, max_length=max_length
    )
    passes = obj.get("schedule_passes", default_passes)
    if isinstance(passes, bool) or not isinstance(passes, int) or passes < 1:
        raise InputError(f"'schedule_passes' must be a positive integer, got {passes!r}")
    loop = obj.get("loop", True)
    if not isinstance(loop, bool):
        raise InputError("'loop' must be true or false")
    return KeySchedule(masks, intro, passes, loop)


#: Longest integer a gait file may hold (Python's own limit for turning digits into an int).
MAX_INT_DIGITS = 4300


def _json_int(text: str) -> int:
    """A JSON integer, refused with our own reason when it has too many digits."""
    digits = len(text.lstrip("-"))
    if digits > MAX_INT_DIGITS:
        raise InputError(f"it holds an integer of {digits} digits")
    return int(text)


def load_gait(path: str | os.PathLike[str]) -> GaitFile:
    """Read and check a gait file written by :func:`save_gait` (or a run file).

    Raises:
        FileNotFoundError: If the file does not exist.
        ValueError: For bad JSON, a missing key, an unknown representation, an invalid
            genome, or a stored schedule that does not match the genome's decode.
    """
    return gait_from_object(read_gait_json(path), path)


def read_gait_json(path: str | os.PathLike[str]) -> object:
    """The parsed JSON of a gait or run file, not yet checked (:func:`gait_from_object`).

    Raises:
        FileNotFoundError: If the file does not exist.
        ValueError: For a file that is not JSON (or holds an integer of too many digits).
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no gait file at {p}")
    try:
        return json.loads(p.read_text(encoding="utf-8"), parse_int=_json_int)
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise InputError(f"{p} is not valid JSON: {exc}") from None


def gait_from_object(obj: object, where: str | os.PathLike[str]) -> GaitFile:
    """Check a parsed gait or run file (as :func:`load_gait` does); ``where`` names it.

    Raises:
        ValueError: As :func:`load_gait`.
    """
    p = where
    if not isinstance(obj, dict):
        raise InputError(f"{p}: a gait file must hold a JSON object")
    for key in ("representation", "genome"):
        if key not in obj:
            raise InputError(f"{p}: missing key {key!r}")
    try:
        rep = get_representation(obj["representation"])
    except ValueError as exc:
        raise InputError(f"{p}: {exc}") from None
    try:
        genome = rep.from_json(obj["genome"])
    except ValueError as exc:
        raise InputError(f"{p}: bad genome: {exc}") from None
    decoded = rep.decode(genome)
    loop = obj.get("loop", True)
    if not isinstance(loop, bool):
        raise InputError(f"{p}: 'loop' must be true or false, got {loop!r}")
    if not loop and "schedule" not in obj:
        raise InputError(f"{p}: a run file (loop false) needs its 'schedule'")
    schedule = decoded
    if "schedule" in obj:
        try:
            stored = stored_schedule(obj, default_passes=decoded.passes if loop else 1)
        except ValueError as exc:
            raise InputError(f"{p}: bad schedule: {exc}") from None
        if loop and stored != decoded:
            raise InputError(
                f"{p}: the stored schedule does not match the genome's decode "
                "(edited file, or written by a different version of the representation)"
            )
        n = stored.intro.size + stored.masks.size
        if not loop and not np.array_equal(decoded.unrolled(n), stored.unrolled(n)):
            raise InputError(
                f"{p}: the stored run does not match the genome's decode (edited file?)"
            )
        if not loop:
            schedule = stored  # the run itself, played once
    try:
        pre_click = stored_pre_click_updates(obj)
        stored_max_updates(obj)
    except ValueError as exc:
        raise InputError(f"{p}: {exc}") from None
    return GaitFile(
        representation=rep.name,
        genome=genome,
        schedule=schedule,
        game_version=str(obj.get("game_version", "")),
        extra=file_extras(obj),
        pre_click_updates=pre_click,
    )


def stored_pre_click_updates(obj: dict[str, Any]) -> int:
    """A parsed file's ``pre_click_updates`` (0 when absent).

    Raises:
        ValueError: If it is not a whole number in the engine's range.
    """
    from totter.game import check_pre_click_updates

    value = obj.get("pre_click_updates", 0)
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(f"'pre_click_updates' must be a whole number, got {value!r}")
    return check_pre_click_updates(value)
