"""How much memory a search needs, estimated before it starts, and the bound it must keep.

A beam holds, each step, every game it keeps and all nine children of each (exact game
states, with their key histories), and a trail of its keys over the last 30 game
seconds; its memory grows with its width. The figures are measured (peak resident
memory of ``totter sprint`` at several widths; ``tests/search/test_search_memory.py``
checks one within 1.5 times). Methods whose memory does not grow with a width setting
(``archive``, ``horizon``) are not estimated.
"""

from __future__ import annotations

from totter.game import UPDATES_PER_SECOND
from totter.search.beam import TRAIL_SECONDS
from totter.search.config import (
    BeamConfig,
    PolishConfig,
    PortfolioConfig,
    SearchConfig,
    SearchConfigError,
    method_class,
)

#: Peak memory a step of a beam needs per game it keeps: the game, its nine children's
#: exact states and the engine's copies of them (measured: 390-430 KB).
BYTES_PER_KEPT_GAME = 410 * 1024
#: Key-history bytes per kept game and update of the run: its own, its children's.
HISTORY_BYTES_PER_UPDATE = 10
#: Bytes of one exact game state that a polish keeps for every update of its run.
GAME_STATE_BYTES = 18 * 1024
#: Memory of the search process beside its games (Python, numpy, the engine).
SEARCH_BASE_BYTES = 80 * 1024**2
#: A search estimated to need more than this is refused before it starts.
MAX_SEARCH_BYTES = 8 * 1024**3


def _beam_bytes(beam: BeamConfig, updates: int) -> int:
    """A beam's games and histories at its widest, and its trail (a snapshot a second)."""
    width = max(beam.width, beam.early_width)
    per_game = BYTES_PER_KEPT_GAME + HISTORY_BYTES_PER_UPDATE * updates
    snapshots = min(updates // UPDATES_PER_SECOND, round(TRAIL_SECONDS))
    return width * (per_game + snapshots * updates)


def _polish_bytes(polish: PolishConfig, updates: int) -> int:
    beam = BeamConfig(width=max(polish.widths), early_width=max(polish.widths))
    return updates * GAME_STATE_BYTES + _beam_bytes(beam, updates)


def estimate_bytes(config: SearchConfig) -> int | None:
    """The peak memory of ``config``'s search, estimated (None for a method not estimated)."""
    updates = config.max_updates
    params = config.params
    if isinstance(params, BeamConfig):
        need = _beam_bytes(params, updates)
    elif isinstance(params, PortfolioConfig):
        need = sum(_beam_bytes(lane, updates) for lane in params.lanes)
    elif isinstance(params, PolishConfig):
        need = _polish_bytes(params, updates)
    else:
        return None
    if method_class(config.method).first_finish and not config.first:
        # Then its wider beams (one width at a time: its racers side by side for the
        # race's first seconds, then one) and its polish.
        if isinstance(params, BeamConfig):
            race_updates = min(updates, round(params.race_seconds * UPDATES_PER_SECOND))
            for width in params.then_widths:
                wide = BeamConfig(width=width, early_width=width)
                racing = params.then_race * _beam_bytes(wide, race_updates)
                need = max(need, _beam_bytes(wide, updates), racing)
        need = max(need, _polish_bytes(PolishConfig(), updates))
    return SEARCH_BASE_BYTES + need


def check_memory(config: SearchConfig, limit: int = MAX_SEARCH_BYTES) -> None:
    """Refuse, before any work, a search estimated to need more than ``limit`` bytes.

    Raises:
        SearchConfigError: With the estimate and the settings that lower it.
    """
    need = estimate_bytes(config)
    if need is None or need <= limit:
        return
    wider = isinstance(config.params, BeamConfig) and config.params.then_widths and not config.first
    lower = {
        "beam": "--param width=N and early_width=N"
        + (", then_widths=[...] or then_race=N" if wider else ""),
        "portfolio": "the lanes' width and early_width (--param lanes=[...])",
        "polish": "--param widths=[...]",
    }.get(config.method, "the method's widths")
    raise SearchConfigError(
        f"the search would need about {need / 1024**3:.1f} GiB of memory, over the "
        f"{limit / 1024**3:.0f} GiB limit (about {BYTES_PER_KEPT_GAME // 1024} KB a game "
        f"the beam keeps): lower {lower}"
    )
