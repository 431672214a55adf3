"""What a search is given from outside: its method's settings and where it starts.

``totter sprint`` parses its options and hands them here: ``--param NAME=VALUE`` items
become the method's settings dataclass (:func:`parse_params`), and ``--start-from`` a
gait or run file becomes the search's start keys or the run a polish improves on
(:func:`search_starts`), each file checked against this engine and the search's start.
Every problem is a :class:`~totter.search.config.SearchConfigError` naming the option.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from totter.gaits import load_gait
from totter.gaits.files import MAX_FILE_UPDATES, GaitFile
from totter.game import GAME_VERSION
from totter.nesting import MAX_NESTING, nesting_depth
from totter.search.base import Run
from totter.search.config import (
    SearchConfigError,
    check_setting_names,
    method_class,
    settings_from,
)
from totter.units import UPDATES_PER_SECOND


def parse_params(method: str, items: list[str]) -> Any:
    """The method's settings dataclass from ``NAME=VALUE`` items (JSON values).

    Raises:
        SearchConfigError: For an unknown name, a bad value or a malformed item.
    """
    settings = method_class(method).settings
    values: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep:
            raise SearchConfigError(f"--param takes NAME=VALUE, got {item!r}")
        check_setting_names(settings, [name], method)
        try:
            value = json.loads(text)
            too_deep = nesting_depth(value) > MAX_NESTING
        except ValueError:  # not JSON, or an integer of more digits than Python converts
            shown = text if len(text) <= 60 else f"{text[:60]}... ({len(text)} characters)"
            raise SearchConfigError(f"--param {name}: {shown!r} is not a number or list") from None
        except RecursionError:
            too_deep = True
        if too_deep:
            raise SearchConfigError(
                f"--param {name}: lists are nested more than {MAX_NESTING} deep; "
                "no setting takes that"
            )
        values[name] = value
    return settings_from(settings, values, method)


def search_starts(
    method: str, path: Path | None, seconds: float | None, pre_click: int
) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(start keys, run to polish) from ``--start-from`` and ``--start-seconds``.

    Args:
        method: The search method (a polish takes a whole run, the others start keys).
        path: The gait or run file, if any.
        seconds: Game seconds of it played before the search (default 5; not a polish's).
        pre_click: The search's start: a file made for another is refused.

    Raises:
        SearchConfigError: Naming the file or option and the problem.
    """
    if method != "polish":
        if path is None:
            return (), ()
        return _start_keys(path, 5.0 if seconds is None else seconds, pre_click), ()
    if path is None:
        raise SearchConfigError("--method polish needs --start-from RUN, the run to polish")
    if seconds is not None:
        raise SearchConfigError("--start-seconds does not apply to a polish (it takes the run)")
    return (), _polish_run(path, pre_click)


def _polish_run(path: Path, pre_click: int) -> tuple[int, ...]:
    """The masks of a run file that finishes on this engine.

    The file must be for the same start (``pre_click`` updates before the click).

    Raises:
        SearchConfigError: For a looping gait, a run of another game version, or one
            that does not finish.
    """
    gf = load_gait(path)
    if gf.loop:
        raise SearchConfigError(f"{path} is a looping gait, not a run: a polish takes a run file")
    if gf.game_version != GAME_VERSION:
        raise SearchConfigError(
            f"{path} is a run of game version {gf.game_version or '(none)'}; this engine "
            f"is {GAME_VERSION}"
        )
    _check_pre_click(path, gf, pre_click)
    keys = gf.schedule.masks
    if len(keys) > MAX_FILE_UPDATES:
        raise SearchConfigError(
            f"{path}: field schedule holds a run of {len(keys)} updates, over the "
            f"{MAX_FILE_UPDATES} (one game hour) a run file may play"
        )
    run = Run.played(keys, pre_click)
    if not run.finished:
        raise SearchConfigError(
            f"{path} does not finish ({run.status} at {run.distance:.1f} m after "
            f"{run.updates / UPDATES_PER_SECOND:.2f} game s): a polish needs a finished run"
        )
    return tuple(int(m) for m in keys[: run.updates])


def _check_pre_click(path: Path, gf: GaitFile, pre_click: int) -> None:
    """A file made for another start (updates before the click) is refused."""
    if gf.pre_click_updates != pre_click:
        raise SearchConfigError(
            f"{path} was made for a game clicked after {gf.pre_click_updates} updates; "
            f"add --pre-click {gf.pre_click_updates}"
        )


def _start_keys(path: Path, seconds: float, pre_click: int) -> tuple[int, ...]:
    """The first ``seconds`` of a gait (looped) or a run file, as masks.

    The file must be for the same start (``pre_click`` updates before the click).
    """
    if not (math.isfinite(seconds) and 0 < seconds <= 3600):
        raise SearchConfigError(f"--start-seconds must be in (0, 3600], got {seconds}")
    gf = load_gait(path)
    _check_pre_click(path, gf, pre_click)
    n = round(seconds * UPDATES_PER_SECOND)
    if not gf.loop and n > len(gf.schedule):
        raise SearchConfigError(
            f"{path} is a run of {len(gf.schedule)} updates, shorter than --start-seconds"
        )
    return tuple(int(m) for m in gf.schedule.unrolled(n))
