"""An anytime search: a method that stops at its first finish, then a polish of that run.

``beam`` and ``portfolio`` end by themselves when a game first finishes. Unless told
``first``, a search of one goes on: the first phase is exactly the method alone (the
same generator, the same steps), and once it has finished a run, a
:class:`~totter.search.polish.PolishSearch` of that run (default settings) takes the
rest of the budget. The search's best is the better of the two phases', so it only ever
gets faster.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from totter.errors import InputError
from totter.search.base import Run, Search
from totter.search.config import PolishConfig, SearchConfig, method_class
from totter.search.engine import SearchEngine
from totter.search.polish import PolishSearch


class AnytimeSearch(Search):
    """The method ``config.method`` to its first finish, then a polish until the budget."""

    def __init__(self, config: SearchConfig, rng: np.random.Generator) -> None:
        super().__init__(config, rng)
        # The first phase shares the generator: it draws exactly what the method alone does.
        self.first = method_class(config.method)(config, rng)
        self.name = self.first.name
        self.polish: PolishSearch | None = None

    def progress(self) -> tuple[float, float]:
        """(metres, game seconds) of the phase in progress."""
        return (self.polish or self.first).progress()

    def _step(self, engine: SearchEngine) -> None:
        if not self.first.done:
            self.first.step(engine)
            if self.first.best is not None:
                self._offer(self.first.best)
            if self.first.done and not (self.best is not None and self.best.finished):
                self.done = True  # nothing finished: nothing to polish
            return
        if self.polish is None:
            self.polish = self._polish(self.first.best)
        self.polish.step(engine)
        self._offer(self.polish.best)
        self.done = self.polish.done

    def _polish(self, run: Run | None) -> PolishSearch:
        """The polish of the first phase's finished run (its start keys stay as they are)."""
        assert run is not None and run.finished
        config = replace(
            self.config,
            method=PolishSearch.name,
            params=PolishConfig(),
            start_keys=(),
            start_run=tuple(run.keys.tolist()),
            first=False,
        )
        return PolishSearch(
            config, np.random.default_rng(self.config.seed), len(self.config.start_keys)
        )

    def _state_arrays(self) -> dict[str, np.ndarray]:
        arrays = {f"first_{n}": a for n, a in self.first.state_arrays().items()}
        if self.polish is not None:
            arrays.update({f"then_{n}": a for n, a in self.polish.state_arrays().items()})
        return arrays

    def _load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.first.load_state_arrays(_prefixed(arrays, "first_"))
        then = _prefixed(arrays, "then_")
        self.polish = None
        if then:
            first = self.first.best
            if not (self.first.done and first is not None and first.finished):
                raise InputError("a polish is in progress before the first finish")
            self.polish = self._polish(first)
            self.polish.load_state_arrays(then)


def _prefixed(arrays: dict[str, np.ndarray], prefix: str) -> dict[str, np.ndarray]:
    return {n[len(prefix) :]: a for n, a in arrays.items() if n.startswith(prefix)}
