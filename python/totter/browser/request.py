"""A play on a page as ``totter play-in-browser`` asks for it: rules and prediction.

The command parses its options, calls :func:`check_play_mode` before any browser starts,
plays, and prints the page's run beside :func:`predicted` (what our engine gives for the
same keys) and, for an exact play, the :func:`verdict` comparing the two.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from totter.browser.kind import exact_play_problem
from totter.errors import InputError


def check_play_mode(
    exact: bool, page: str, url: str | None, *, pace: float | None, video: Any | None
) -> None:
    """The rules of the two modes: what needs exact play, and what exact play needs.

    Raises:
        InputError: For ``--pace`` or ``--video`` in real time, a video of another kind
            than GIF or MP4, or exact play of a page that cannot be played so.
    """
    if pace is not None and not exact:
        raise InputError("--pace is for --exact play (real time runs at wall speed)")
    if video is not None:
        if not exact:
            raise InputError("--video needs --exact (a run played update by update)")
        if video.suffix.lower() not in (".gif", ".mp4"):
            raise InputError(f"--video {video}: give a .gif or .mp4 file")
    if exact and (problem := exact_play_problem(page, url)) is not None:
        raise InputError(problem)


def predicted(masks: np.ndarray, limit: int) -> dict[str, Any]:
    """Our engine's run of ``masks`` clicked before any update, as the page plays it.

    The page's game is clicked before any update (exact play makes sure of it; in real
    time it is the nearest model), whatever start the gait file was made for.
    """
    from totter.browser.exact import engine_prediction

    p = engine_prediction(masks, limit)
    return {
        "status": p.status,
        "distance": p.distance,
        "game_seconds": p.game_seconds,
        "updates": p.updates,
    }


def verdict(run: Any, simulated: dict[str, Any]) -> list[str]:
    """What differs between an exact play's :class:`BrowserRun` and the engine (empty: nothing)."""
    from totter.browser.exact import shown_seconds

    differences = []
    if run.status != simulated["status"]:
        differences.append(
            f"the page's outcome is {run.status}, the engine's {simulated['status']}"
        )
    if run.distance != simulated["distance"]:
        differences.append(f"the page shows {run.distance} m, the engine {simulated['distance']} m")
    want = shown_seconds(simulated["status"], simulated["game_seconds"])
    if want is not None and run.shown_seconds != want:
        differences.append(f"the page shows {run.shown_seconds} s, the engine {want} s")
    return differences
