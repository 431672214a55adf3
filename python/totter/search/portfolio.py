"""Several beams side by side, in lockstep (see :class:`PortfolioConfig`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from totter.errors import InputError
from totter.search.base import Search
from totter.search.beam import BeamSearch
from totter.search.config import PortfolioConfig
from totter.search.engine import SearchEngine


class PortfolioSearch(Search):
    """Beam lanes stepped together; the first step with a finish in any lane ends it."""

    name = "portfolio"
    settings = PortfolioConfig
    params: PortfolioConfig
    first_finish = True

    def __init__(self, config, rng) -> None:
        super().__init__(config, rng)
        # Each lane is the beam search its settings make, with its own generator
        # seeded like a lone beam's: a lane's run does not depend on the other lanes.
        self.lanes = [
            BeamSearch(
                replace(config, method=BeamSearch.name, params=lane),
                np.random.default_rng(config.seed),
            )
            for lane in self.params.lanes
        ]

    def progress(self) -> tuple[float, float]:
        """(metres, game seconds) of the lead game of the lane that is furthest on."""
        return max(lane.progress() for lane in self.lanes)

    def _step(self, engine: SearchEngine) -> None:
        for lane in self.lanes:
            lane.step(engine)  # a lane that is done (all fallen) stays as it is
        for lane in self.lanes:
            if lane.best is not None:
                self._offer(lane.best)
        # Lanes stand at the same update, so this step's earliest finish is the first.
        if (self.best is not None and self.best.finished) or all(lane.done for lane in self.lanes):
            self.done = True

    def _state_arrays(self) -> dict[str, np.ndarray]:
        arrays: dict[str, np.ndarray] = {}
        for k, lane in enumerate(self.lanes):
            arrays.update({f"lane{k}_{name}": a for name, a in lane.state_arrays().items()})
        return arrays

    def _load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        if f"lane{len(self.lanes)}_meta" in arrays:
            raise InputError("the checkpoint holds more lanes than the settings")
        for k, lane in enumerate(self.lanes):
            prefix = f"lane{k}_"
            own = {n[len(prefix) :]: a for n, a in arrays.items() if n.startswith(prefix)}
            if "meta" not in own:
                raise InputError(f"the checkpoint has no lane {k + 1}")
            lane.load_state_arrays(own)
