"""Archive search in the spirit of Go-Explore (see :class:`ArchiveConfig`).

The archive maps a cell (binned torso distance, height and angle) to the fastest node
found in it. Each step chooses cells, returns to each exactly (its saved game), explores
with random key segments, and files every state met on the way: a new cell is added, a
known cell takes the newcomer if it got there in fewer updates.
"""

from __future__ import annotations

import numpy as np

from totter.errors import InputError
from totter.search.base import Node, Run, Search, pack_nodes
from totter.search.config import ArchiveConfig
from totter.search.engine import SearchEngine
from totter.search.keys import random_segments
from totter.search.objective import TORSO
from totter.units import UPDATES_PER_SECOND

#: World units per metre of the game's score.
_UNITS_PER_METRE = 10.0


class ArchiveSearch(Search):
    """Go-Explore-style archive of cells, each holding the fastest way found to it."""

    name = "archive"
    settings = ArchiveConfig
    params: ArchiveConfig

    def __init__(self, config, rng) -> None:
        super().__init__(config, rng)
        start = self.start_node()
        self.cells: dict[tuple[int, int, int], Node] = {self._cell(start.game.bodies): start}
        self.visits: dict[tuple[int, int, int], int] = {}

    def _cell(self, bodies: np.ndarray) -> tuple[int, int, int]:
        p = self.params
        x, y, angle = bodies[TORSO, 0], bodies[TORSO, 1], bodies[TORSO, 2]
        return (
            int(np.floor(x / (p.cell_metres * _UNITS_PER_METRE))),
            int(np.floor(y / p.height_bins)),
            int(np.floor(angle / p.angle_bins)),
        )

    def progress(self) -> tuple[float, float]:
        """(metres, game seconds) of the furthest cell."""
        far = self._lead()
        return float(far.game.distance), far.updates / UPDATES_PER_SECOND

    def _lead(self) -> Node:
        """The cell furthest along (ties: the one that has stood longest)."""
        return max(self.cells.values(), key=lambda n: (n.game.distance, n.updates))

    def _choose(self) -> list[tuple[int, int, int]]:
        """Cells to explore from: the further and the less visited, the likelier."""
        keys = [k for k, n in self.cells.items() if n.updates < self.config.max_updates]
        if not keys:
            return []
        far = np.array([self.cells[k].game.distance for k in keys])
        visits = np.array([self.visits.get(k, 0) for k in keys], dtype=np.float64)
        weight = np.exp((far - far.max()) / self.params.temperature) / np.sqrt(1.0 + visits)
        picks = self.rng.choice(len(keys), size=self.params.batch, p=weight / weight.sum())
        return [keys[i] for i in picks]

    def _step(self, engine: SearchEngine) -> None:
        chosen = self._choose()
        if not chosen:
            self.done = True
            return
        for k in chosen:
            self.visits[k] = self.visits.get(k, 0) + 1
        nodes = [self.cells[k] for k in chosen]
        seg = self.config.segment
        for _ in range(self.params.explore_segments):
            keys = random_segments(self.rng, len(nodes), 1, seg)
            r = engine.run([n.game for n in nodes], keys, np.arange(len(nodes)), states=True)
            assert r.games is not None
            going: list[Node] = []
            for i, game in enumerate(r.games):
                node = Node(game, np.concatenate([nodes[i].keys, keys[i]]))
                if r.status[i] == "finished":
                    self._offer(Run.of(node))
                elif r.status[i] == "running":
                    self._file(node)
                    going.append(node)
            if not going:
                break
            nodes = going
        self._offer(Run.of(self._lead()))

    def _file(self, node: Node) -> None:
        cell = self._cell(node.game.bodies)
        held = self.cells.get(cell)
        if held is None or node.updates < held.updates:
            self.cells[cell] = node

    def _state_arrays(self) -> dict[str, np.ndarray]:
        keys = list(self.cells)
        arrays = pack_nodes("cells", [self.cells[k] for k in keys])
        arrays["cell_keys"] = np.array(keys, np.int64).reshape(-1, 3)
        arrays["cell_visits"] = np.array([self.visits.get(k, 0) for k in keys], np.int64)
        return arrays

    def _load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        nodes = self.unpack("cells", arrays)
        keys = [tuple(int(v) for v in row) for row in arrays["cell_keys"]]
        visits = arrays["cell_visits"].tolist()
        if not (len(keys) == len(nodes) == len(visits)) or not nodes:
            raise InputError("the archive's cells, nodes and visits disagree")
        self.cells = dict(zip(keys, nodes, strict=True))
        self.visits = {k: int(v) for k, v in zip(keys, visits, strict=True) if v}
