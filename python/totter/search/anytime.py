"""An anytime search: a method to its first finish, wider beams, then a polish of the best.

``beam`` and ``portfolio`` end by themselves when a game first finishes. Unless told
``first``, a search of one goes on:

1. the method alone (the same generator, the same steps) to its first finish;
2. for a beam, one fresh beam of each of its ``then_widths`` in turn, from the same start,
   each stopped once it stands where the best run finishes (so it ends only with a faster
   finish, or none): a wider beam finishes sooner, and the narrow first one has already
   given a finish;
3. a :class:`~totter.search.polish.PolishSearch` of the best run so far (its default
   settings) for the rest of the budget.

The search's best is the best of every phase's, so it only ever gets faster.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from totter.errors import InputError
from totter.game import UPDATES_PER_SECOND
from totter.search.base import Run, Search, _text, _untext
from totter.search.beam import BeamSearch
from totter.search.config import BeamConfig, PolishConfig, SearchConfig, method_class
from totter.search.engine import SearchEngine
from totter.search.polish import PolishSearch


class AnytimeSearch(Search):
    """The method ``config.method`` to its first finish, wider beams, then a polish."""

    def __init__(self, config: SearchConfig, rng: np.random.Generator) -> None:
        super().__init__(config, rng)
        # The first phase shares the generator: it draws exactly what the method alone does.
        self.first = method_class(config.method)(config, rng)
        self.name = self.first.name
        params = self.first.params
        #: Widths of the fresh beams searched after the first finish, in turn.
        self.then_widths: tuple[int, ...] = (
            params.then_widths if isinstance(params, BeamConfig) else ()
        )
        #: Fresh beams begun so far; the one in progress, if any.
        self.begun = 0
        self.wider: BeamSearch | None = None
        #: The run the polish started from (the best when the wider beams were done).
        self.polish_from: Run | None = None
        self.polish: PolishSearch | None = None

    def progress(self) -> tuple[float, float]:
        """(metres, game seconds) of the phase in progress."""
        return (self.polish or self.wider or self.first).progress()

    def _step(self, engine: SearchEngine) -> None:
        if not self.first.done:
            self.first.step(engine)
            if self.first.best is not None:
                self._offer(self.first.best)
            if self.first.done and not (self.best is not None and self.best.finished):
                self.done = True  # nothing finished: nothing to polish
            return
        if self.wider is None and self.begun < len(self.then_widths):
            self.wider = self._wider(self.begun)
            self.begun += 1
        if self.wider is not None:
            self.wider.step(engine)
            if self.wider.best is not None and self.wider.best.finished:
                self._offer(self.wider.best)
            if self.wider.done:
                self.wider = None
            return
        if self.polish is None:
            assert self.best is not None
            self.polish_from = self.best
            self.polish = self._polish(self.best)
        self.polish.step(engine)
        self._offer(self.polish.best)
        self.done = self.polish.done

    def _wider(self, k: int) -> BeamSearch:
        """Fresh beam number ``k``: ``then_widths[k]`` wide, stopped at the best's finish."""
        assert self.best is not None and self.best.finished
        width = self.then_widths[k]
        params = replace(self.first.params, width=width, early_width=width, then_widths=())
        config = replace(
            self.config,
            params=params,
            # Standing where the best run finishes, it can no longer beat it.
            max_game_seconds=(self.best.updates - 1) / UPDATES_PER_SECOND,
            first=True,
            max_engine_updates=None,
        )
        return BeamSearch(config, np.random.default_rng([self.config.seed, k]))

    def _polish(self, run: Run) -> PolishSearch:
        """The polish of ``run``, a finished run (its start keys stay as they are)."""
        assert run.finished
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
        arrays["anytime_meta"] = _text(json.dumps({"begun": self.begun}))
        if self.wider is not None:
            arrays.update({f"wider_{n}": a for n, a in self.wider.state_arrays().items()})
        if self.polish is not None:
            assert self.polish_from is not None
            arrays["polish_from"] = self.polish_from.keys.copy()
            arrays.update({f"then_{n}": a for n, a in self.polish.state_arrays().items()})
        return arrays

    def _load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.first.load_state_arrays(_prefixed(arrays, "first_"))
        first = self.first.best
        finished = self.first.done and first is not None and first.finished
        meta = json.loads(_untext(arrays["anytime_meta"])) if "anytime_meta" in arrays else {}
        begun = meta.get("begun", 0) if isinstance(meta, dict) else None
        if type(begun) is not int or not 0 <= begun <= len(self.then_widths):
            raise InputError(f"the anytime meta's begun must be 0..{len(self.then_widths)}")
        if begun and not finished:
            raise InputError("a wider beam was begun before the first finish")
        self.begun, self.wider, self.polish, self.polish_from = begun, None, None, None
        wider = _prefixed(arrays, "wider_")
        if wider:
            if not begun:
                raise InputError("a wider beam is in progress before any began")
            self.wider = self._wider(begun - 1)
            self.wider.load_state_arrays(wider)
        then = _prefixed(arrays, "then_")
        if then:
            if not finished or wider or begun < len(self.then_widths):
                raise InputError("a polish is in progress before the wider beams are done")
            if "polish_from" not in arrays:
                raise InputError("a polish is in progress without the run it started from")
            start = self.played(np.asarray(arrays["polish_from"], np.uint8))
            if not start.finished:
                raise InputError("the run the polish started from does not finish")
            self.polish_from = start
            self.polish = self._polish(start)
            self.polish.load_state_arrays(then)


def _prefixed(arrays: dict[str, np.ndarray], prefix: str) -> dict[str, np.ndarray]:
    return {n[len(prefix) :]: a for n, a in arrays.items() if n.startswith(prefix)}
