"""Gait files: a genome, its representation and its key schedule as JSON.

Layout (one JSON object)::

    {"format": "totter-gait", "representation": "bitmask", "genome": ["B", "D", ...],
     "game_version": "QWOP-v1", "schedule": [14, 14, ...], "schedule_intro": [],
     "schedule_passes": 1, ...extras (e.g. "fitness", "distance", "seed")}

``schedule`` is one loop of masks (one int per update, Q=8, W=4, O=2, P=1);
``schedule_intro`` (only non-empty for Keyup-Keydown) is played once before it.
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
)


@dataclass(frozen=True)
class GaitFile:
    """A loaded gait file.

    Attributes:
        representation: The representation's registry name.
        genome: The validated genome.
        schedule: Its key schedule (checked against a fresh decode).
        game_version: The game version the file was written for.
        extra: Every other key of the file (e.g. ``fitness``, ``distance``, ``seed``).
    """

    representation: str
    genome: Genome
    schedule: KeySchedule
    game_version: str
    extra: dict[str, Any] = field(default_factory=dict)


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
