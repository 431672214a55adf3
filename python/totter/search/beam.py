"""Beam search over key segments with a survival look-ahead (see :class:`BeamConfig`)."""

from __future__ import annotations

import numpy as np

from totter.game import Game
from totter.search.base import Node, Run, Search, pack_nodes, unpack_nodes
from totter.search.config import BeamConfig
from totter.search.engine import SearchEngine
from totter.search.keys import KEY_EFFECTS, held, random_segments, repeat_tail
from totter.search.objective import state_values

#: Decimals of the rounded part positions that tell two children apart: children that
#: agree on all of them to 0.1 units are one state for the beam's purposes.
_DISTINCT_DECIMALS = 1


class BeamSearch(Search):
    """Time-synchronous beam search: every game in the beam stands at the same update."""

    name = "beam"

    def __init__(self, config, rng) -> None:
        super().__init__(config, rng)
        self.params: BeamConfig = config.params
        self.beam: list[Node] = [self.start_node()]

    def progress(self) -> tuple[float, float]:
        """(metres, game seconds) of the beam's lead game."""
        lead = self.beam[0].game
        return float(lead.distance), lead.updates / 30

    def _step(self, engine: SearchEngine) -> None:
        seg = self.config.segment
        n_keys = len(KEY_EFFECTS)
        # Every game in the beam, extended by every key effect for one segment.
        starts = np.repeat(np.arange(len(self.beam)), n_keys)
        keys = held(np.tile(KEY_EFFECTS, len(self.beam))[:, None], seg)
        kids = engine.run([n.game for n in self.beam], keys, starts, states=True, features=True)
        assert kids.games is not None and kids.features is not None
        histories = [
            np.concatenate([self.beam[s].keys, k]) for s, k in zip(starts, keys, strict=True)
        ]
        finished = np.flatnonzero(kids.status == "finished")
        if finished.size:
            first = finished[np.argmin(kids.updates[finished])]
            self._offer(Run.of(Node(kids.games[first], histories[first])))
            self.done = True
            return
        alive = np.flatnonzero(kids.status == "running")
        if alive.size == 0:
            self.done = True  # every child fell: the best partial run stands
            return
        values = self._look_ahead(
            engine, [kids.games[i] for i in alive], [histories[i] for i in alive]
        )
        self.beam = self._select(alive, values, kids, histories)
        self._offer(Run.of(self.beam[0]))
        if self.beam[0].updates >= self.config.max_updates:
            self.done = True

    def _look_ahead(
        self, engine: SearchEngine, games: list[Game], histories: list[np.ndarray]
    ) -> np.ndarray:
        """The best value each child reaches over its look-aheads."""
        p, seg = self.params, self.config.segment
        n = len(games)
        segments = -(-p.lookahead_updates // seg)
        rows = random_segments(self.rng, n * p.lookaheads, segments, seg)[:, : p.lookahead_updates]
        for i, history in enumerate(histories):
            for j, period in enumerate(p.periods[: p.lookaheads]):
                tail = repeat_tail(history, period, p.lookahead_updates)
                if tail is not None:
                    rows[i * p.lookaheads + j] = tail
        ahead = engine.run(games, rows, np.repeat(np.arange(n), p.lookaheads), features=True)
        assert ahead.features is not None
        values = state_values(ahead.status, ahead.updates, ahead.features)
        return values.reshape(n, p.lookaheads).max(axis=1)

    def _select(self, alive, values, kids, histories) -> list[Node]:
        """The best children, one per distinct state, best first (ties: lower index)."""
        order = np.lexsort((np.arange(len(values)), -values))
        p = self.params
        early = self.beam[0].updates < p.early_seconds * 30
        width = p.early_width if early else p.width
        chosen: list[Node] = []
        seen: set[bytes] = set()
        per_parent: dict[int, int] = {}
        for j in order:
            i = alive[j]
            mark = np.round(kids.features[i, :, :2], _DISTINCT_DECIMALS).tobytes()
            parent = int(i) // len(KEY_EFFECTS)
            if mark in seen or per_parent.get(parent, 0) >= self.params.max_children:
                continue
            seen.add(mark)
            per_parent[parent] = per_parent.get(parent, 0) + 1
            chosen.append(Node(kids.games[i], histories[i]))
            if len(chosen) == width:
                break
        return chosen

    def _state_arrays(self) -> dict[str, np.ndarray]:
        return pack_nodes("beam", self.beam)

    def _load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        beam = unpack_nodes("beam", arrays)
        if not beam:
            raise ValueError("the beam is empty")
        self.beam = beam
