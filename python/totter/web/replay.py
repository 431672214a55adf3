"""Gait files and replays for the watch page.

Gait and run files are read by ``totter.gaits`` (``load_gait``, and ``stored_schedule``
for an uploaded file that holds only a ``schedule``); see docs/interfaces.md.
Replays are computed here, on the server, with ``rollout(trace=True)``: the page
only draws the frames it is sent.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from totter.errors import InputError
from totter.fitness import FITNESS, race_key
from totter.gaits import KeySchedule
from totter.gaits.files import (
    ScheduledGait,
    file_extras,
    replay_updates,
    stored_max_updates,
    stored_pre_click_updates,
    stored_schedule,
)
from totter.game import GAME_VERSION, UPDATES_PER_SECOND, Game, rollout
from totter.policy.runs import as_run_object, load_gait_or_policy

#: Refuse gait files larger than this (bytes).
MAX_GAIT_BYTES = 2 * 1024 * 1024
#: Longest replay the server computes (10 game minutes).
MAX_REPLAY_UPDATES = 600 * UPDATES_PER_SECOND
#: Longest schedule loop accepted from a file.
MAX_UPDATES_LIMIT_SCHEDULE = 100_000
#: Digits kept in the frames sent to the page.
_DIGITS = 4


class GaitError(InputError):
    """A gait that cannot be read or replayed; the message says why."""


class GaitNotFoundError(GaitError):
    """No gait by that name."""


@dataclass(frozen=True)
class GaitData(ScheduledGait):
    """What a replay needs from a gait, wherever it was stored.

    Attributes:
        name: A label for the page.
        schedule: Its key schedule: a loop after an intro, or a run played once
            (``loop`` False, as ``totter sprint`` writes).
        representation: The genome's representation, if known.
        genome: The genome as stored (JSON-ready), if any.
        game_version: The game version the gait was evolved on, if recorded.
        extra: Other stored fields (fitness, distance, seed, ...).
        pre_click_updates: Updates the game ran before its first click.
    """

    name: str
    schedule: KeySchedule
    representation: str | None = None
    genome: Any = None
    game_version: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    pre_click_updates: int = 0

    def unrolled(self, n: int) -> np.ndarray:
        """The masks of the first ``n`` updates (see :meth:`KeySchedule.unrolled`)."""
        return self.schedule.unrolled(n)


def gait_from_json(obj: object, name: str) -> GaitData:
    """Read a parsed gait file for its schedule; a genome, if any, is not checked.

    The watch page's file picker accepts any JSON with a ``schedule``; files from the
    gait folder go through :func:`load_gait_file`, which checks the genome too.

    Args:
        obj: The parsed JSON.
        name: A label for the page.

    Returns:
        The gait.

    Raises:
        GaitError: When a field is missing or malformed.
    """
    if not isinstance(obj, dict):
        raise GaitError("a gait file must hold a JSON object")
    try:
        obj = as_run_object(obj, name)
        schedule = stored_schedule(obj, max_length=MAX_UPDATES_LIMIT_SCHEDULE)
        pre_click = stored_pre_click_updates(obj)
        stored_max_updates(obj)
    except ValueError as exc:
        raise GaitError(str(exc)) from None
    rep = obj.get("representation")
    version = obj.get("game_version")
    return GaitData(
        name=name,
        schedule=schedule,
        representation=rep if isinstance(rep, str) else None,
        genome=obj.get("genome"),
        game_version=version if isinstance(version, str) else None,
        extra=file_extras(obj),
        pre_click_updates=pre_click,
    )


def load_gait_file(path: Path) -> GaitData:
    """Read and check a gait, run or policy file (a policy as its run).

    :func:`totter.policy.runs.load_gait_or_policy` reads it.

    Args:
        path: The file.

    Returns:
        The gait.

    Raises:
        GaitError: For a missing, oversized or malformed file (named without the
            server's folders).
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise GaitError(f"cannot read gait file {path.name}: {exc.strerror}") from exc
    if size > MAX_GAIT_BYTES:
        raise GaitError(f"gait file {path.name} is over {MAX_GAIT_BYTES // 1024} KiB")
    try:
        g = load_gait_or_policy(path)
    except (ValueError, OSError) as exc:
        # Name the file, not where it lives on the server.
        raise GaitError(str(exc).replace(str(path), path.name)) from None
    return GaitData(
        name=path.name,
        schedule=g.schedule,
        representation=g.representation,
        genome=_jsonable(g.genome),
        game_version=g.game_version,
        extra=dict(g.extra),
        pre_click_updates=g.pre_click_updates,
    )


def _jsonable(obj: Any) -> Any:
    try:
        json.dumps(obj)
        return obj
    except (TypeError, ValueError):
        return repr(obj)


def list_gait_files(directory: Path | None) -> list[dict[str, Any]]:
    """Summaries of the ``*.json`` gait files directly inside ``directory``.

    Args:
        directory: The folder given with ``--gaits`` (None: no gait folder).

    Returns:
        One dict per file, ranked as a race (:func:`totter.fitness.race_key`: finished
        runs by finish time first, then the others by distance; files that record no
        outcome last, each group by name): ``id``, ``name``, ``source`` and, when the
        file reads, ``representation``, ``fitness``, ``fitness_name``, ``distance``,
        ``game_seconds``, ``status`` and ``finish_seconds`` (as far as it records them);
        else ``error``.
    """
    if directory is None or not directory.is_dir():
        return []
    out = []
    for path in sorted(directory.iterdir()):
        if path.suffix != ".json" or not path.is_file():
            continue
        # A name that is not UTF-8 (kept by Python as surrogates) is listed readably, as
        # an error: the page could neither show nor ask for it as it is.
        name = path.name.encode("utf-8", "surrogateescape").decode("utf-8", "replace")
        entry: dict[str, Any] = {"id": f"file:{name}", "name": name, "source": "file"}
        if name != path.name:
            entry["error"] = "its file name is not UTF-8 (rename the file to replay it)"
            out.append(entry)
            continue
        try:
            g = load_gait_file(path)
        except GaitError as exc:
            entry["error"] = str(exc)
        else:
            entry["representation"] = g.representation
            entry["length"] = len(g.schedule)
            entry.update(_recorded_outcome(g.extra))
            for key in ("fitness", "distance"):
                value = g.extra.get(key)
                if not isinstance(value, (int, float)) or isinstance(value, bool):
                    continue
                if math.isfinite(value):
                    entry[key] = float(value)
                else:
                    entry["error"] = (
                        f"its stored {key} is {value}, not a finite number (its replay is shown)"
                    )
        out.append(entry)
    return sorted(out, key=_file_rank)


def _recorded_outcome(extra: dict[str, Any]) -> dict[str, Any]:
    """What a gait or run file records of how it ended: status, game seconds, finish time.

    A run file (``totter sprint``) says ``finished`` and ``finish_seconds``; a gait file
    (``totter evolve``) its best evaluation's ``status`` and ``game_seconds``.
    """
    out: dict[str, Any] = {}
    name = extra.get("fitness_name")
    if isinstance(name, str):
        out["fitness_name"] = name
    finished = extra.get("finished") is True or extra.get("status") == "finished"
    status = extra.get("status")
    if isinstance(status, str):
        out["status"] = status
    elif isinstance(extra.get("finished"), bool):
        out["status"] = "finished" if finished else "unfinished"
    for key in ("finish_seconds", "game_seconds"):
        value = extra.get(key)
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if number and math.isfinite(value):
            out["game_seconds"] = float(value)
            break
    if finished and "game_seconds" in out:
        out["finish_seconds"] = out["game_seconds"]
    return out


def _file_rank(entry: dict[str, Any]) -> tuple:
    """A listed file's place: ranked as a race, files with no recorded outcome last."""
    recorded = "status" in entry and "error" not in entry
    key = race_key(
        entry.get("status") == "finished", entry.get("distance"), entry.get("game_seconds")
    )
    return (not recorded, key if recorded else (), entry["name"])


def finite_json(obj: object) -> object:
    """``obj`` with every float that is not finite replaced by None (JSON has none).

    Numpy scalars become Python numbers; tuples become lists.
    """
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_json(v) for v in obj]
    if isinstance(obj, np.generic):
        return finite_json(obj.item())
    return obj


def _finite_number(text: str) -> float:
    """A JSON number as a float, refusing what overflows to infinity (``1e400``)."""
    value = float(text)
    if not math.isfinite(value):
        raise InputError(f"{text} is too large for a number")
    return value


def _no_constant(name: str) -> None:
    raise InputError(f"{name} is not a number (JSON has no NaN or Infinity)")


def parse_gait_json(text: str) -> object:
    """Parse an uploaded gait file: strict JSON, with no NaN, Infinity or overflowing number.

    Raises:
        ValueError: With the reason.
    """
    return json.loads(text, parse_constant=_no_constant, parse_float=_finite_number)


def resolve_gait_file(directory: Path | None, name: str) -> Path:
    """The file called ``name`` directly inside ``directory``, never anything else.

    The name is matched against the folder's listing, so no path the client sends
    is ever joined onto the file system.

    Raises:
        GaitError: When there is no such gait file.
    """
    if directory is None or not directory.is_dir():
        raise GaitNotFoundError("the server was started without a gait folder (--gaits DIR)")
    for path in directory.iterdir():
        if path.name == name and path.suffix == ".json" and path.is_file():
            return path
    raise GaitNotFoundError(f"no gait file named {name!r}")


def _fitness_values(distance: float, seconds: float) -> dict[str, float]:
    values = {}
    for key, fn in FITNESS.items():
        try:
            v = float(fn(distance, seconds))
        except Exception:  # a broken fitness must not break a replay
            continue
        if math.isfinite(v):
            values[key] = v
    return values


def _round(a: np.ndarray) -> list:
    return np.round(a, _DIGITS).tolist()


def compute_replay(gait: GaitData, max_updates: int | None = None) -> dict[str, Any]:
    """Replay a gait from spawn and package it for the watch page.

    The outcome and the runner's frames come from ``rollout(trace=True)``; the
    hurdle, camera and displayed score per frame come from a :class:`Game` stepped
    with the same masks (the trace holds only the 12 parts).

    Args:
        gait: The gait.
        max_updates: The limit (default: the gait's ``max_updates`` if stored, a run's
            length, else 1350 = 45 game seconds).

    Returns:
        JSON-ready dict: ``outcome`` (status, updates, distance, game_seconds),
        ``fitness`` (per registered fitness), ``frames`` (per update, 12
        parts x (x, y, angle)), ``hurdle``, ``camera``, ``distance``, ``masks``.

    Raises:
        GaitError: For a bad ``max_updates``.
    """
    if max_updates is None:
        max_updates = replay_updates(gait.schedule, gait.extra)
        if not gait.loop:  # a run longer than the page shows plays its first part
            max_updates = min(max_updates, MAX_REPLAY_UPDATES)
    if isinstance(max_updates, bool) or not isinstance(max_updates, int):
        raise GaitError("max_updates must be an integer")
    if not 1 <= max_updates <= MAX_REPLAY_UPDATES:
        raise GaitError(f"max_updates must be in 1..{MAX_REPLAY_UPDATES}")
    masks_all = gait.unrolled(max_updates)
    res = rollout(
        [masks_all],
        max_updates,
        loop=False,
        trace=True,
        threads=1,
        pre_click_updates=gait.pre_click_updates,
    )
    status = str(res.status[0])
    updates = int(res.updates[0])
    distance = float(res.distance[0])
    seconds = float(res.game_seconds[0])
    assert res.trace is not None
    frames = res.trace[0, : updates + 1, :, :3]

    game = Game(pre_click_updates=gait.pre_click_updates)
    hurdle = [_flat_hurdle(game)]
    camera = [game.camera_x]
    shown = [game.distance]
    masks = []
    for k in range(updates):
        mask = int(masks_all[k])
        game.step(mask)
        masks.append(mask)
        hurdle.append(_flat_hurdle(game))
        camera.append(game.camera_x)
        shown.append(game.distance)
    return {
        "name": gait.name,
        "representation": gait.representation,
        "genome": finite_json(gait.genome),
        "game_version": gait.game_version,
        "version_ok": gait.game_version in (None, GAME_VERSION),
        "engine_version": GAME_VERSION,
        "stored": {k: _finite_or_none(v) for k, v in gait.extra.items() if _is_scalar(v)},
        "schedule_length": len(gait.schedule),
        "loop": gait.loop,
        "intro_length": int(gait.schedule.intro.size),
        "max_updates": max_updates,
        "pre_click_updates": gait.pre_click_updates,
        "outcome": {
            "status": status,
            "updates": updates,
            "distance": distance,
            "game_seconds": seconds,
        },
        "fitness": _fitness_values(distance, seconds),
        "frames": _round(frames),
        "hurdle": _round(np.asarray(hurdle)),
        "camera": _round(np.asarray(camera)),
        "distance": _round(np.asarray(shown)),
        "masks": masks,
    }


def _flat_hurdle(game: Game) -> list[float]:
    return [float(v) for v in game.hurdle[:, :3].ravel()]


def _finite_or_none(v: Any) -> Any:
    return None if isinstance(v, float) and not math.isfinite(v) else v


def _is_scalar(v: object) -> bool:
    return v is None or isinstance(v, (str, int, float, bool))
