"""Receding-horizon optimisation of the next keys (cross-entropy method; HorizonConfig)."""

from __future__ import annotations

import numpy as np

from totter.errors import InputError
from totter.search.base import Node, Run, Search, pack_nodes
from totter.search.config import HorizonConfig
from totter.search.engine import SearchEngine
from totter.search.keys import KEY_EFFECTS, held
from totter.search.objective import state_values
from totter.units import UPDATES_PER_SECOND


class HorizonSearch(Search):
    """Model-predictive control on the exact game: plan, commit the plan's start, repeat."""

    name = "horizon"
    settings = HorizonConfig
    params: HorizonConfig

    def __init__(self, config, rng) -> None:
        super().__init__(config, rng)
        self.node = self.start_node()
        self.probs = self._uniform(self.params.horizon_segments)

    @staticmethod
    def _uniform(segments: int) -> np.ndarray:
        return np.full((segments, len(KEY_EFFECTS)), 1.0 / len(KEY_EFFECTS))

    def progress(self) -> tuple[float, float]:
        """(metres, game seconds) of the committed game."""
        return float(self.node.game.distance), self.node.updates / UPDATES_PER_SECOND

    def _sample(self) -> np.ndarray:
        """Plans (population, segments) of key-effect indices drawn from ``probs``."""
        cum = np.cumsum(self.probs, axis=1)
        u = self.rng.random((self.params.population, len(self.probs), 1))
        choice = (u > cum[None, :, :]).sum(axis=2)
        return np.minimum(choice, len(KEY_EFFECTS) - 1)

    def _score(self, engine: SearchEngine, plans: np.ndarray) -> np.ndarray:
        """Each plan's value after it and a look-ahead repeating its last segments."""
        p, seg = self.params, self.config.segment
        keys = held(KEY_EFFECTS[plans], seg)
        # The look-ahead repeats the plan's last six segments: a stride, if it is one.
        tail = keys[:, -min(keys.shape[1], 6 * seg) :]
        rows = np.concatenate([keys, _tile_rows(tail, p.lookahead_updates)], axis=1)
        r = engine.run([self.node.game], rows, np.zeros(len(rows), np.int64), features=True)
        assert r.features is not None
        return state_values(r.status, r.updates, r.features)

    def _step(self, engine: SearchEngine) -> None:
        p, seg = self.params, self.config.segment
        best_plan, best_value = None, -np.inf
        for _ in range(p.iterations):
            plans = self._sample()
            values = self._score(engine, plans)
            order = np.lexsort((np.arange(len(values)), -values))
            elite = plans[order[: p.elite]]
            if values[order[0]] > best_value:
                best_plan, best_value = plans[order[0]].copy(), float(values[order[0]])
            counts = np.stack([(elite == k).mean(axis=0) for k in range(len(KEY_EFFECTS))], axis=1)
            self.probs = p.smoothing * self.probs + (1.0 - p.smoothing) * counts
        assert best_plan is not None
        commit = held(KEY_EFFECTS[best_plan[: p.commit_segments]][None, :], seg)
        r = engine.run([self.node.game], commit, np.zeros(1, np.int64), states=True)
        assert r.games is not None
        self.node = Node(r.games[0], np.concatenate([self.node.keys, commit[0]]))
        self._offer(Run.of(self.node))
        status = str(r.status[0])
        if status != "running" or self.node.updates >= self.config.max_updates:
            self.done = True
            return
        # Shift the plan distribution on by what was committed.
        fresh = self._uniform(p.commit_segments)
        self.probs = np.concatenate([self.probs[p.commit_segments :], fresh])

    def _state_arrays(self) -> dict[str, np.ndarray]:
        arrays = pack_nodes("node", [self.node])
        arrays["probs"] = self.probs
        return arrays

    def _load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        nodes = self.unpack("node", arrays)
        probs = np.asarray(arrays["probs"], np.float64)
        if len(nodes) != 1 or probs.shape != (self.params.horizon_segments, len(KEY_EFFECTS)):
            raise InputError("the horizon search's state has the wrong shape")
        self.node, self.probs = nodes[0], probs


def _tile_rows(tail: np.ndarray, length: int) -> np.ndarray:
    """Each row of ``tail`` repeated to ``length`` columns."""
    reps = -(-length // tail.shape[1])
    return np.tile(tail, (1, reps))[:, :length]
