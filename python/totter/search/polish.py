"""Polishing a finished run: local edits and re-searched stretches (see :class:`PolishConfig`).

The run is held as its keys and an exact copy of its game at every update, so a changed
run is judged by playing only what comes after its first changed key, from the copy
before it: the same bits as replaying it from spawn. A change is kept only when the
whole run then finishes sooner, and every kept run is replayed once more from spawn
before it is adopted.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np

from totter.errors import InputError
from totter.game import UPDATES_PER_SECOND
from totter.search.base import Run, Search, _text, _untext
from totter.search.beam import BeamSearch
from totter.search.config import BeamConfig, PolishConfig, SearchConfig
from totter.search.edits import Edit, local_edits
from totter.search.engine import SearchEngine

#: Names of the two kinds of change, as counted in :attr:`PolishSearch.kept`.
EDIT, RESEARCH = "edit", "research"


class UnfinishedRunError(InputError):
    """The run given to a polish does not finish on this engine."""


class PolishSearch(Search):
    """Local search over a whole run; its best is always a finished run.

    Args:
        config: The settings; ``config.start_run`` is the run to polish.
        rng: Unused (every draw comes from a generator seeded by the attempt), kept for
            the interface.
        fixed_updates: Updates at the start of the run that no change may touch.

    Raises:
        UnfinishedRunError: When ``config.start_run`` does not finish.
    """

    name = "polish"
    settings = PolishConfig
    params: PolishConfig

    def __init__(self, config: SearchConfig, rng: np.random.Generator, fixed_updates: int = 0):
        super().__init__(config, rng)
        self.fixed_updates = fixed_updates
        given = np.asarray(config.start_run, np.uint8)
        start = self.played(given)
        if not start.finished:
            raise UnfinishedRunError(
                f"the run does not finish ({start.status}, {start.distance:.1f} m after "
                f"{start.updates / UPDATES_PER_SECOND:.2f} game s): a polish needs a finished run"
            )
        #: The run polished from.
        self.start = self.given = start
        #: Re-search attempts begun so far (the next one's index).
        self.attempt = 0
        self.research: BeamSearch | None = None
        #: Where the local sweep stands in :attr:`edits` (None: swept, nothing left).
        self.cursor: int | None = 0
        #: Changes kept, by kind.
        self.kept = {EDIT: 0, RESEARCH: 0}
        self._adopt(start)

    # --- the run held ----------------------------------------------------------------

    def _adopt(self, run: Run) -> None:
        """Makes ``run`` the one polished: its games at every update, its edits."""
        self.best = run
        self.keys = run.keys
        game = self.config.spawn()
        self.games = [game.copy()]
        self.metres = np.zeros(run.updates + 1)
        for u, mask in enumerate(run.keys.tolist(), start=1):
            game.step(mask)
            self.games.append(game.copy())
            self.metres[u] = game.distance
        self.edits = [
            e
            for e in local_edits(run.keys, self.params.max_shift, self.params.short_segment)
            if e.start >= self.fixed_updates
        ]

    def _keep(self, keys: np.ndarray, updates: int, kind: str) -> bool:
        """Adopts the finished run ``keys[:updates]`` once a replay from spawn confirms it."""
        candidate = self.played(keys[:updates].copy())
        if not candidate.finished or candidate.updates != updates:
            return False  # the engine is exact: this would be a bug, and it is not kept
        self._adopt(candidate)
        self.kept[kind] += 1
        self.cursor = 0
        return True

    @property
    def finish(self) -> int:
        """The finish update of the run held."""
        return self.keys.size

    def progress(self) -> tuple[float, float]:
        """(metres, game seconds) of the re-search's lead, or the run's finish."""
        if self.research is not None and self.research.beam:
            return self.research.progress()
        return self.best.distance, self.finish / UPDATES_PER_SECOND

    # --- steps -----------------------------------------------------------------------

    def _step(self, engine: SearchEngine) -> None:
        if self.cursor is not None:
            self._edit_step(engine)
        else:
            self._research_step(engine)

    def _edit_step(self, engine: SearchEngine) -> None:
        """The next batch of local edits; the one that finishes soonest is kept."""
        assert self.cursor is not None
        finish = self.finish
        batch = self.edits[self.cursor : self.cursor + self.params.batch]
        if not batch:  # swept (or no local edits asked for)
            self.cursor = None
            return
        self.cursor += len(batch)
        runs = [e.apply(self.keys) for e in batch]
        firsts = np.array(
            [_first_change(r, self.keys, e) for r, e in zip(runs, batch, strict=True)]
        )
        # Only a finish before the run's own counts: play at most up to update finish - 1
        # (a change in the last update cannot finish sooner).
        keep = np.flatnonzero(firsts < finish - 1)
        if keep.size == 0:
            return
        runs, firsts = [runs[i] for i in keep], firsts[keep]
        lengths = finish - 1 - firsts
        rows = np.zeros((len(runs), int(lengths.max())), np.uint8)
        for row, run, a, n in zip(rows, runs, firsts.tolist(), lengths.tolist(), strict=True):
            row[:n] = run[a : a + n]
        used, starts = np.unique(firsts, return_inverse=True)
        result = engine.run([self.games[a] for a in used.tolist()], rows, starts, lengths=lengths)
        better = np.flatnonzero((result.status == "finished") & (result.updates < finish))
        if better.size:
            j = int(better[np.argmin(result.updates[better])])  # ties: the first listed
            self._keep(runs[j], int(result.updates[j]), EDIT)

    def _research_step(self, engine: SearchEngine) -> None:
        """One step of the current re-search (begun if there is none)."""
        if self.research is None:
            self.research = self._research(self.attempt)
            self.attempt += 1
        beam = self.research
        beam.step(engine)
        best = beam.best
        if best is not None and best.finished and best.updates < self.finish:
            self.research = None
            self._keep(best.keys, best.updates, RESEARCH)
            return
        if beam.done or self._behind(beam):
            self.research = None

    def _research(self, attempt: int) -> BeamSearch:
        """Re-search number ``attempt``: a beam from the run's state some seconds in."""
        p = self.params
        width = p.widths[attempt % len(p.widths)]
        start = round(p.from_seconds[attempt % len(p.from_seconds)] * UPDATES_PER_SECOND)
        start = min(max(start, self.fixed_updates), self.finish - 1)
        # The beam's look-aheads repeat its periods (random ones hardly ever win), so a
        # re-search of one start and width finds the same every time: each round of every
        # (start, width) pair looks ahead for a different number of updates.
        rounds = attempt // math.lcm(len(p.widths), len(p.from_seconds))
        ahead = p.lookahead_updates[rounds % len(p.lookahead_updates)]
        config = replace(
            self.config,
            method=BeamSearch.name,
            # Stop when the beam stands where the run finishes: later is no better.
            max_game_seconds=(self.finish - 1) / UPDATES_PER_SECOND,
            params=BeamConfig(width=width, early_width=width, lookahead_updates=ahead),
            start_keys=tuple(self.keys[:start].tolist()),
            start_run=(),
            first=True,
            max_engine_updates=None,
        )
        return BeamSearch(config, np.random.default_rng([self.config.seed, attempt]))

    def _behind(self, beam: BeamSearch) -> bool:
        """Whether the re-search's lead is ``margin_metres`` behind the run there."""
        margin = self.params.margin_metres
        if not margin or not beam.beam:
            return False
        lead = beam.beam[0].game
        if lead.updates >= self.finish:
            return True
        return float(lead.distance) < self.metres[lead.updates] - margin

    # --- checkpoints -----------------------------------------------------------------

    def _state_arrays(self) -> dict[str, np.ndarray]:
        meta = {
            "attempt": self.attempt,
            "cursor": self.cursor,
            "kept": self.kept,
            "research": self.research is not None,
        }
        arrays = {"polish_keys": self.keys.copy(), "polish_meta": _text(json.dumps(meta))}
        if self.research is not None:
            arrays.update({f"research_{n}": a for n, a in self.research.state_arrays().items()})
        return arrays

    def _load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        meta = json.loads(_untext(arrays["polish_meta"]))
        keys = np.asarray(arrays["polish_keys"], np.uint8)
        run = self.played(keys)
        if not run.finished or run.updates != keys.size:
            raise InputError("the polished run does not finish where it ends")
        if not run.better_than(self.start) and run.updates != self.start.updates:
            raise InputError("the polished run is slower than the run it started from")
        self._adopt(run)
        if not isinstance(meta, dict) or not isinstance(meta.get("kept"), dict):
            raise InputError("its polish meta is not a table with kept")
        # Each step begins at most one re-search or keeps at most one change.
        self.attempt = _count(meta["attempt"], "polish attempt", self.steps)
        cursor = meta["cursor"]
        self.cursor = None if cursor is None else _count(cursor, "polish cursor", len(self.edits))
        self.kept = {
            kind: _count(meta["kept"][kind], f"polish kept {kind}", self.steps)
            for kind in (EDIT, RESEARCH)
        }
        self.research = None
        if meta["research"]:
            if self.attempt < 1:
                raise InputError("a re-search is in progress before any began")
            prefix = "research_"
            own = {n[len(prefix) :]: a for n, a in arrays.items() if n.startswith(prefix)}
            self.research = self._research(self.attempt - 1)
            self.research.load_state_arrays(own)


def _count(value: object, name: str, high: int) -> int:
    """A stored count: a whole number in 0..high (not a bool, not a float)."""
    if type(value) is not int or not 0 <= value <= high:
        raise InputError(f"{name} must be a whole number in 0..{high}, got {str(value)[:40]}")
    return value


def _first_change(run: np.ndarray, keys: np.ndarray, edit: Edit) -> int:
    """The first update where ``run`` differs from ``keys`` (at or after the edit's start)."""
    differs = np.flatnonzero(run[edit.start : edit.end] != keys[edit.start : edit.end])
    return edit.start + int(differs[0])
