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
from totter.gaits.base import Genome, KeySchedule
from totter.gaits.registry import get_representation

#: Keys written by :func:`save_gait` itself (not extras).
_RESERVED = (
    "format",
    "representation",
    "genome",
    "game_version",
    "schedule",
    "schedule_intro",
    "schedule_passes",
    "loop",
)
#: Milliseconds per update (the game's 30 Hz clock).
_MS_PER_UPDATE = 100 / 3


@dataclass(frozen=True)
class GaitFile:
    """A loaded gait file.

    Attributes:
        representation: The representation's registry name.
        genome: The validated genome.
        schedule: Its key schedule (checked against a fresh decode).
        game_version: The game version the file was written for.
        extra: Every other key of the file (e.g. ``fitness``, ``distance``, ``seed``).
        loop: False for a run file: ``schedule.masks`` is then the whole run, played
            once (``rollout(..., loop=False)``).
    """

    representation: str
    genome: Genome
    schedule: KeySchedule
    game_version: str
    extra: dict[str, Any] = field(default_factory=dict)
    loop: bool = True

    def masks_for(self, max_updates: int) -> np.ndarray:
        """The masks to give ``rollout(..., loop=self.loop)`` for ``max_updates``."""
        if not self.loop:
            return self.schedule.masks
        return self.schedule.for_rollout(max_updates)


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
    clash = sorted(set(extra) & set(_RESERVED))
    if clash:
        raise ValueError(f"extra key {clash[0]!r} is reserved in a gait file")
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
        raise ValueError("a run must be a non-empty 1-D sequence of masks")
    if not np.issubdtype(run.dtype, np.integer) or run.min() < 0 or run.max() > 15:
        raise ValueError("a run's masks must be integers in 0-15")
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
            raise ValueError(
                f"the run holds mask {int(run[a])} for {b - a} update(s) at update {a}: "
                f"a Bitmask-Duration gene lasts at least {MIN_DURATION_MS} ms (2 updates)"
            )
        while ms > MAX_DURATION_MS:  # split a very long hold
            genes.append((letter[int(run[a])], MAX_DURATION_MS - MAX_DURATION_MS % 100))
            ms -= MAX_DURATION_MS - MAX_DURATION_MS % 100
        genes.append((letter[int(run[a])], ms))
    return genes


def save_run(path: str | os.PathLike[str], masks: np.ndarray, **extra: Any) -> Path:
    """Write a run file: a whole, non-looping schedule and its Bitmask-Duration genome.

    Written atomically (a temporary file renamed into place).

    Raises:
        ValueError: As :func:`run_genome`, or for a clashing extra key.
    """
    from totter.game import GAME_VERSION

    clash = sorted(set(extra) & set(_RESERVED))
    if clash:
        raise ValueError(f"extra key {clash[0]!r} is reserved in a gait file")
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
    obj.update(extra)
    out = Path(path)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text(json.dumps(obj) + "\n", encoding="utf-8")
    os.replace(tmp, out)
    return out


def load_gait(path: str | os.PathLike[str]) -> GaitFile:
    """Read and check a gait file written by :func:`save_gait`.

    Raises:
        FileNotFoundError: If the file does not exist.
        ValueError: For bad JSON, a missing key, an unknown representation, an invalid
            genome, or a stored schedule that does not match the genome's decode.
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no gait file at {p}")
    try:
        obj = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p} is not valid JSON: {exc}") from None
    if not isinstance(obj, dict):
        raise ValueError(f"{p}: a gait file must hold a JSON object")
    for key in ("representation", "genome"):
        if key not in obj:
            raise ValueError(f"{p}: missing key {key!r}")
    try:
        rep = get_representation(obj["representation"])
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from None
    try:
        genome = rep.from_json(obj["genome"])
    except ValueError as exc:
        raise ValueError(f"{p}: bad genome: {exc}") from None
    schedule = rep.decode(genome)
    loop = obj.get("loop", True)
    if not isinstance(loop, bool):
        raise ValueError(f"{p}: 'loop' must be true or false, got {loop!r}")
    if not loop:
        return _load_run(p, obj, rep.name, genome, schedule)
    if "schedule" in obj:
        try:
            stored = KeySchedule(
                np.asarray(obj["schedule"], dtype=np.int64),
                np.asarray(obj.get("schedule_intro", []), dtype=np.int64),
                int(obj.get("schedule_passes", schedule.passes)),
            )
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{p}: bad schedule: {exc}") from None
        if stored != schedule:
            raise ValueError(
                f"{p}: the stored schedule does not match the genome's decode "
                "(edited file, or written by a different version of the representation)"
            )
    extra = {k: v for k, v in obj.items() if k not in _RESERVED}
    return GaitFile(
        representation=rep.name,
        genome=genome,
        schedule=schedule,
        game_version=str(obj.get("game_version", "")),
        extra=extra,
    )


def _load_run(
    p: Path, obj: dict[str, Any], name: str, genome: Genome, decoded: KeySchedule
) -> GaitFile:
    """The run of a ``"loop": false`` file, checked against its genome's decode."""
    if "schedule" not in obj:
        raise ValueError(f"{p}: a run file (loop false) needs its 'schedule'")
    try:
        masks = np.asarray(obj["schedule"], dtype=np.int64)
        if masks.ndim != 1 or masks.size == 0:
            raise ValueError("it must be a non-empty list of masks")
        if masks.min() < 0 or masks.max() > 15:
            raise ValueError("masks must be in 0-15")
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{p}: bad schedule: {exc}") from None
    if not np.array_equal(decoded.unrolled(masks.size), masks):
        raise ValueError(f"{p}: the stored run does not match the genome's decode (edited file?)")
    extra = {k: v for k, v in obj.items() if k not in _RESERVED}
    return GaitFile(
        representation=name,
        genome=genome,
        schedule=KeySchedule(masks.astype(np.uint8)),
        game_version=str(obj.get("game_version", "")),
        extra=extra,
        loop=False,
    )
