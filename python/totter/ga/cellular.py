"""The cellular GA: the population on a 2-D toroidal grid, mates chosen among neighbours.

Cells are numbered row-major: cell ``r * cols + c`` sits at row ``r``, column ``c``, and
the grid wraps around (row -1 is the last row, column ``cols`` is column 0). Each cell's
individual breeds with a mate chosen among its neighbours (von Neumann N, S, W, E by
default, or Moore's eight; duplicates on tiny grids are removed, and a cell is never its
own neighbour); crossover (probability 0.9) gives two children, of which the first (the
one that starts with the cell's own genes) is kept, then mutated (0.15 or m(t)); it then
takes the cell according to the replacement rule.

Defaults follow the paper, which describes the cellular GA as a specialised generational
GA: ``cell_update="synchronous"`` (every cell breeds from the previous grid, then the new
grid replaces it at once; one child per cell, so one generation = N evaluations) with
``cell_replacement="always"``. The mate is the fittest neighbour (the paper leaves this
open; it is the original code's choice). The original code's other choices are options:
``cell_update="asynchronous"`` (cells updated in place, sweeping row by row, one child
per step) and ``cell_replacement="better-than-both"`` (the child takes the cell only if
fitter than both parents). A budget that ends mid-generation updates only the first
cells in row-major order.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from totter.errors import InputError
from totter.ga.base import GeneticAlgorithm
from totter.ga.operators.selection import TournamentSelection
from totter.gaits.base import Genome

_VON_NEUMANN = ((-1, 0), (1, 0), (0, -1), (0, 1))
_MOORE = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


def grid_neighbours(rows: int, cols: int, kind: str = "von-neumann") -> list[list[int]]:
    """Each cell's neighbour cells on a ``rows`` x ``cols`` torus, in offset order.

    Args:
        rows: Grid rows.
        cols: Grid columns.
        kind: ``"von-neumann"`` (N, S, W, E) or ``"moore"`` (the 8 around, row-major).

    Returns:
        For each cell (row-major), its distinct neighbours other than itself.
    """
    if kind == "von-neumann":
        offsets = _VON_NEUMANN
    elif kind == "moore":
        offsets = _MOORE
    else:
        raise InputError(f"unknown neighbourhood {kind!r} (valid: von-neumann, moore)")
    out = []
    for r in range(rows):
        for c in range(cols):
            me = r * cols + c
            seen: list[int] = []
            for dr, dc in offsets:
                j = ((r + dr) % rows) * cols + (c + dc) % cols
                if j != me and j not in seen:
                    seen.append(j)
            out.append(seen)
    return out


class CellularGA(GeneticAlgorithm):
    """The cellular GA (see the module docstring)."""

    name: ClassVar[str] = "cellular"

    #: Generations (full sweeps of the grid) completed.
    generation: int = 0

    def _setup(self) -> None:
        cfg = self.config
        self.rows, self.cols = cfg.grid()
        self.neighbours = grid_neighbours(self.rows, self.cols, cfg.neighbourhood)
        if not all(self.neighbours):
            raise InputError("every cell needs at least one neighbour")
        self._mate_tournament = TournamentSelection(cfg.tournament_size or 2)
        self._cursor = 0
        self._pending_cells: list[tuple[int, int]] = []

    @property
    def next_cell(self) -> int:
        """The cell the next asynchronous step updates (row-major sweep)."""
        return self._cursor

    def choose_mate(self, cell: int) -> int:
        """The mate of ``cell`` among its neighbours, per ``config.mate_choice``."""
        neigh = self.neighbours[cell]
        rule = self.config.mate_choice
        if rule == "fittest":
            return neigh[int(np.argmax(self.fitness[neigh]))]
        if rule == "random":
            return neigh[int(self.rng.integers(len(neigh)))]
        return neigh[self._mate_tournament.select(self.fitness[neigh], self.rng)]

    def _child(self, cell: int) -> Genome:
        mate = self.choose_mate(cell)
        self._pending_cells.append((cell, mate))
        first, _ = self.crossover(self.population[cell], self.population[mate], self.rng)
        return self.mutation(first, self.mutation_rate(self._step_t), self.rng)

    def _ask_step(self, limit: int) -> list[Genome]:
        self._pending_cells = []
        if self.config.cell_update == "asynchronous":
            return [self._child(self._cursor)]
        n = min(self.config.population, limit)
        return [self._child(cell) for cell in range(n)]

    def _accept(self, f: float, cell: int, mate: int, old: np.ndarray) -> bool:
        rule = self.config.cell_replacement
        if rule == "always":
            return True
        if rule == "better-than-current":
            return f > old[cell]
        return f > max(old[cell], old[mate])

    def _tell_step(self, genomes: list[Genome], fitness: list[float]) -> None:
        old = self.fitness.copy()
        new_pop = list(self.population)
        new_fit = self.fitness.copy()
        for (cell, mate), g, f in zip(self._pending_cells, genomes, fitness, strict=True):
            if self._accept(f, cell, mate, old):
                new_pop[cell] = g
                new_fit[cell] = f
        self.population, self.fitness = new_pop, new_fit
        if self.config.cell_update == "asynchronous":
            self._cursor = (self._cursor + 1) % self.config.population
            if self._cursor == 0:
                self.generation += 1
        elif len(genomes) == self.config.population:
            self.generation += 1
