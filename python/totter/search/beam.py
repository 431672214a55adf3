"""Beam search over key segments with a survival look-ahead (see :class:`BeamConfig`)."""

from __future__ import annotations

import numpy as np

from totter.errors import InputError
from totter.game import UPDATES_PER_SECOND, Game
from totter.search.base import Node, Run, Search, pack_nodes
from totter.search.config import BeamConfig
from totter.search.engine import SearchEngine
from totter.search.keys import KEY_EFFECTS, held, random_segments, repeat_tail
from totter.search.objective import state_values
from totter.search.trail import Trail

#: Game seconds of snapshots the beam keeps to back up to.
TRAIL_SECONDS = 30.0
#: No stall is called before this update: the first seconds of a run are slow.
STALL_FROM_UPDATES = 10 * UPDATES_PER_SECOND

#: Decimals of the rounded part positions that tell two children apart: children that
#: agree on all of them to 0.1 units are one state for the beam's purposes.
_DISTINCT_DECIMALS = 1


class BeamSearch(Search):
    """Time-synchronous beam search: every game in the beam stands at the same update."""

    name = "beam"
    settings = BeamConfig
    params: BeamConfig
    first_finish = True

    def __init__(self, config, rng) -> None:
        super().__init__(config, rng)
        self.beam: list[Node] = [self.start_node()]
        #: Per game in the beam: the index in ``periods`` of its best look-ahead (its
        #: stride, as far as the look-aheads tell), which screens its children.
        self.strides: list[int] = [0]
        self.trail = Trail(TRAIL_SECONDS)
        #: Times the beam has backed up, and the update it last backed up to.
        self.restarts = 0
        self.resumed_at = 0

    def progress(self) -> tuple[float, float]:
        """(metres, game seconds) of the beam's lead game."""
        lead = self.beam[0].game
        return float(lead.distance), lead.updates / UPDATES_PER_SECOND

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
            if self.restarts < self.params.restarts and self.trail.snapshots:
                self._back_up(engine)  # every child fell: choose again from further back
            else:
                self.done = True  # the best partial run stands
            return
        width = self._width()
        values, strides = self._look_ahead(
            engine,
            [kids.games[i] for i in alive],
            [histories[i] for i in alive],
            [self.strides[int(i) // n_keys] for i in alive],
            width,
        )
        self.beam, self.strides = self._select(alive, values, strides, kids, histories, width)
        self._offer(Run.of(self.beam[0]))
        if self.beam[0].updates >= self.config.max_updates:
            self.done = True
            return
        self.trail.record(self.beam, self.strides)
        if self._stalled():
            self._back_up(engine)

    def _stalled(self) -> bool:
        """Whether the lead gained under ``stall_metres`` in the last ``stall_seconds``."""
        p, lead = self.params, self.beam[0].game
        if not p.stall_metres or self.restarts >= p.restarts:
            return False
        since = min(lead.updates - self.resumed_at, lead.updates - STALL_FROM_UPDATES)
        if since < p.stall_seconds * UPDATES_PER_SECOND:
            return False  # the start is slow, and so is the stretch after backing up
        gained = self.trail.gained(lead.updates, float(lead.distance), p.stall_seconds)
        return gained is not None and gained < p.stall_metres

    def _back_up(self, engine: SearchEngine) -> None:
        """Return to the beam ``backtrack_metres`` back; keep fewer children from now on.

        A stall says the beam held too few lineages.
        """
        snapshot = self.trail.back(float(self.beam[0].game.distance), self.params.backtrack_metres)
        self.beam = Trail.restore(snapshot, engine, self.config.spawn())
        self.strides = snapshot.strides.tolist()
        self.restarts += 1
        self.resumed_at = snapshot.updates

    def _max_children(self) -> int:
        """Children of one game kept per step: ``max_children``, halved per back-up."""
        return max(1, -(-self.params.max_children // 2**self.restarts))

    def _width(self) -> int:
        """Games kept this step: ``early_width`` during the start, then ``width``."""
        p = self.params
        early = self.beam[0].updates < p.early_seconds * UPDATES_PER_SECOND
        return p.early_width if early else p.width

    def _look_ahead(
        self,
        engine: SearchEngine,
        games: list[Game],
        histories: list[np.ndarray],
        parent_strides: list[int],
        width: int,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Each child's value (the best over its look-aheads) and its best look-ahead.

        With ``screen``, every child first plays one look-ahead, its parent's stride;
        only the ``screen * width`` best of them play every look-ahead. The others keep
        the one value (they rank below the screened ones: ``-inf``).
        """
        p, seg = self.params, self.config.segment
        periods = p.periods[: p.lookaheads]
        n = len(games)
        values = np.full(n, -np.inf)
        strides = np.zeros(n, np.int64)
        chosen = np.arange(n)
        keep = p.screen * width
        has_strides = bool(periods) and len(histories[0]) >= max(periods)
        if p.screen and has_strides and n > keep:
            rows = np.stack(
                [
                    _tail(h, periods[s], p.lookahead_updates)
                    for h, s in zip(histories, parent_strides, strict=True)
                ]
            )
            ahead = engine.run(games, rows, np.arange(n), features=True)
            assert ahead.features is not None
            first = state_values(ahead.status, ahead.updates, ahead.features)
            chosen = np.lexsort((np.arange(n), -first))[:keep]
        segments = -(-p.lookahead_updates // seg)
        rows = random_segments(self.rng, chosen.size * p.lookaheads, segments, seg)
        rows = rows[:, : p.lookahead_updates]
        for a, c in enumerate(chosen):
            for j, period in enumerate(periods):
                tail = repeat_tail(histories[c], period, p.lookahead_updates)
                if tail is not None:
                    rows[a * p.lookaheads + j] = tail
        ahead = engine.run(
            [games[c] for c in chosen],
            rows,
            np.repeat(np.arange(chosen.size), p.lookaheads),
            features=True,
        )
        assert ahead.features is not None
        full = state_values(ahead.status, ahead.updates, ahead.features)
        full = full.reshape(chosen.size, p.lookaheads)
        values[chosen] = full.max(axis=1)
        if periods:  # a stride is a period's look-ahead, not a random one
            strides[chosen] = full[:, : len(periods)].argmax(axis=1)
        return values, strides

    def _select(
        self, alive, values, strides, kids, histories, width
    ) -> tuple[list[Node], list[int]]:
        """The best screened children, one per distinct state, and their strides.

        Best first; ties go to the lower index.
        """
        order = np.lexsort((np.arange(len(values)), -values))
        cap = self._max_children()
        chosen: list[Node] = []
        chosen_strides: list[int] = []
        seen: set[bytes] = set()
        per_parent: dict[int, int] = {}
        for j in order:
            if values[j] == -np.inf:
                break  # screened out: no full look-ahead
            i = alive[j]
            mark = np.round(kids.features[i, :, :2], _DISTINCT_DECIMALS).tobytes()
            parent = int(i) // len(KEY_EFFECTS)
            if mark in seen or per_parent.get(parent, 0) >= cap:
                continue
            seen.add(mark)
            per_parent[parent] = per_parent.get(parent, 0) + 1
            chosen.append(Node(kids.games[i], histories[i]))
            chosen_strides.append(int(strides[j]))
            if len(chosen) == width:
                break
        return chosen, chosen_strides

    def _state_arrays(self) -> dict[str, np.ndarray]:
        arrays = pack_nodes("beam", self.beam)
        arrays["beam_strides"] = np.asarray(self.strides, np.int64)
        arrays["beam_restarts"] = np.array([self.restarts, self.resumed_at], np.int64)
        arrays.update(self.trail.pack())
        return arrays

    def _load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        beam = self.unpack("beam", arrays)
        if not beam:
            raise InputError("the beam is empty")
        strides = np.asarray(arrays["beam_strides"], np.int64)
        periods = max(1, len(self.params.periods[: self.params.lookaheads]))
        if len(strides) != len(beam) or np.any((strides < 0) | (strides >= periods)):
            raise InputError("the beam's strides disagree with its games or its periods")
        self.beam, self.strides = beam, strides.tolist()
        self.restarts, self.resumed_at = (int(x) for x in arrays["beam_restarts"])
        self.trail.unpack(arrays)


def _tail(history: np.ndarray, period: int, length: int) -> np.ndarray:
    tail = repeat_tail(history, period, length)
    assert tail is not None, "screening starts once every history covers every period"
    return tail
