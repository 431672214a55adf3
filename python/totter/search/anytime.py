"""An anytime search: a method to its first finish, wider beams, then a polish of the best.

``beam`` and ``portfolio`` end by themselves when a game first finishes. Unless told
``first``, a search of one goes on:

1. the method alone (the same generator, the same steps) to its first finish;
2. for a beam, fresh beams of each of its ``then_widths`` in turn, from the same start,
   each stopped once it stands where the best run finishes (so it ends only with a faster
   finish, or none): a wider beam finishes sooner, and the narrow first one has already
   given a finish. Of each width ``then_race`` beams, each with its own generator, run
   side by side for the first ``race_seconds``; then the one furthest on goes on alone;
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
from totter.search.objective import state_values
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
        self.race: int = params.then_race if isinstance(params, BeamConfig) else 1
        self.race_updates = (
            round(params.race_seconds * UPDATES_PER_SECOND) if isinstance(params, BeamConfig) else 0
        )
        #: Widths begun so far; the fresh beams of the one in progress, raced side by side
        #: until the race is decided, then the winner alone (empty between widths).
        self.begun = 0
        #: The racers in progress by number (their generator's), in order.
        self._racers: dict[int, BeamSearch] = {}
        #: The run the polish started from (the best when the wider beams were done).
        self.polish_from: Run | None = None
        self.polish: PolishSearch | None = None

    @property
    def racers(self) -> list[BeamSearch]:
        """The fresh beams in progress, in the order of their numbers."""
        return list(self._racers.values())

    @property
    def racer_numbers(self) -> list[int]:
        """Each racer's number (its generator's), in the order of :attr:`racers`."""
        return list(self._racers)

    @property
    def wider(self) -> BeamSearch | None:
        """The fresh beam in progress: the first racer while several run, else the one."""
        return self.racers[0] if self.racers else None

    def progress(self) -> tuple[float, float]:
        """(metres, game seconds) of the phase in progress."""
        if self.polish is None and self.racers:
            return max(r.progress() for r in self.racers)
        return (self.polish or self.first).progress()

    def _step(self, engine: SearchEngine) -> None:
        if not self.first.done:
            self.first.step(engine)
            if self.first.best is not None:
                self._offer(self.first.best)
            if self.first.done and not (self.best is not None and self.best.finished):
                self.done = True  # nothing finished: nothing to polish
            return
        if not self._racers and self.begun < len(self.then_widths):
            self._racers = {j: self._wider(self.begun, j) for j in range(self.race)}
            self.begun += 1
        if self._racers:
            for racer in self._racers.values():
                racer.step(engine)
            self._racers = self._after_race_step(self._racers)
            return
        if self.polish is None:
            assert self.best is not None
            self.polish_from = self.best
            self.polish = self._polish(self.best)
        self.polish.step(engine)
        self._offer(self.polish.best)
        self.done = self.polish.done

    def _after_race_step(self, racers: dict[int, BeamSearch]) -> dict[int, BeamSearch]:
        """The racers that go on after a step: all while the race lasts, then the leader.

        A finish ends the race: the racers stand at the same update, so the others can
        only finish later. So does the race's end (every racer past ``race_updates``):
        the one whose lead game has the highest value goes on (ties: the lower number).
        """
        finishes = [r.best for r in racers.values() if r.best is not None and r.best.finished]
        for run in finishes:
            self._offer(run)
        if finishes:
            return {}
        going = {j: r for j, r in racers.items() if not r.done}
        if len(going) > 1 and min(r.beam[0].updates for r in going.values()) >= self.race_updates:
            leader = max(going, key=lambda j: _lead_value(going[j]))  # ties: the first
            going = {leader: going[leader]}
        return going

    def _wider(self, k: int, j: int = 0) -> BeamSearch:
        """Racer ``j`` of width ``k``: ``then_widths[k]`` wide, stopped at the best's finish.

        Racer 0 draws from the generator a lone fresh beam of that width has always had.
        """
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
        stream = [self.config.seed, k] if j == 0 else [self.config.seed, k, j]
        return BeamSearch(config, np.random.default_rng(stream))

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
        meta = {"begun": self.begun, "racers": self.racer_numbers}
        arrays["anytime_meta"] = _text(json.dumps(meta))
        for j, racer in self._racers.items():
            arrays.update({f"{_racer_prefix(j)}{n}": a for n, a in racer.state_arrays().items()})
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
        self.begun, self.polish, self.polish_from = begun, None, None
        numbers = meta.get("racers", [0] if _prefixed(arrays, "wider_") else [])
        if (
            not isinstance(numbers, list)
            or any(type(j) is not int or not 0 <= j < self.race for j in numbers)
            or numbers != sorted(set(numbers))
        ):
            raise InputError(
                f"the anytime meta's racers must be distinct numbers 0..{self.race - 1}, in order"
            )
        if numbers and not begun:
            raise InputError("a wider beam is in progress before any began")
        unknown = {n.split("_", 1)[0] for n in arrays if n.startswith("wider")}
        if unknown - {_racer_prefix(j)[:-1] for j in numbers}:
            raise InputError("the checkpoint holds a wider beam its anytime meta does not list")
        self._racers = {}
        for j in numbers:
            racer = self._wider(begun - 1, j)
            own = _prefixed(arrays, _racer_prefix(j))
            if not own:
                raise InputError(f"the checkpoint has no state for wider beam racer {j}")
            racer.load_state_arrays(own)
            self._racers[j] = racer
        wider = bool(numbers)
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


def _racer_prefix(j: int) -> str:
    """Where racer ``j``'s arrays are kept (racer 0 where the lone wider beam always was)."""
    return "wider_" if j == 0 else f"wider{j}_"


def _lead_value(beam: BeamSearch) -> float:
    """The search's objective for a beam's lead game."""
    lead = beam.beam[0].game
    return float(
        state_values(np.array([lead.status]), np.array([lead.updates]), lead.bodies[None])[0]
    )


def _prefixed(arrays: dict[str, np.ndarray], prefix: str) -> dict[str, np.ndarray]:
    return {n[len(prefix) :]: a for n, a in arrays.items() if n.startswith(prefix)}
