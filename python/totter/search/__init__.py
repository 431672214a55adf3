"""Search over the exact, deterministic game: runs from spawn to the finish line.

Where :mod:`totter.ga` evolves looping gaits, a search holds game *states* (exact
snapshots) and extends them with key segments, so its product is a *run*: a whole,
non-looping key schedule from spawn to the finish. Five methods share one objective
(:mod:`totter.search.objective`), one budget and checkpoint loop (:mod:`.runner`) and one
engine interface (:mod:`.engine`, native threads or Dask):

- ``portfolio``: several beams with different settings side by side, in lockstep;
- ``beam``: beam search over key segments with a survival look-ahead;
- ``archive``: Go-Explore-style cells, each keeping the fastest way found to it;
- ``horizon``: receding-horizon cross-entropy planning of the next keys;
- ``polish``: local edits and re-searched stretches of a finished run, each kept only
  when the whole run finishes sooner.

``beam`` and ``portfolio`` stop at their first finish only when told ``first``;
otherwise a beam searches again wider (its ``then_widths``) and the best run is polished
until the budget is spent (:mod:`.anytime`).

Example:
    >>> from totter.search import SearchConfig, run_search
    >>> result = run_search(SearchConfig(seed=1, minutes=10), "runs/sprint1")  # doctest: +SKIP
"""

from __future__ import annotations

from totter.search.archive import ArchiveSearch
from totter.search.base import Node, Run, Search
from totter.search.beam import BeamSearch
from totter.search.config import (
    DEFAULT_METHOD,
    ArchiveConfig,
    BeamConfig,
    HorizonConfig,
    PolishConfig,
    PortfolioConfig,
    SearchConfig,
    SearchConfigError,
)
from totter.search.engine import LocalEngine, SearchEngine
from totter.search.horizon import HorizonSearch
from totter.search.polish import PolishSearch, UnfinishedRunError
from totter.search.portfolio import PortfolioSearch
from totter.search.registry import METHODS, register
from totter.search.runner import CheckpointError, SearchResult, make_search, run_search

__all__ = [
    "DEFAULT_METHOD",
    "METHODS",
    "ArchiveConfig",
    "ArchiveSearch",
    "BeamConfig",
    "BeamSearch",
    "CheckpointError",
    "HorizonConfig",
    "HorizonSearch",
    "LocalEngine",
    "Node",
    "PolishConfig",
    "PolishSearch",
    "PortfolioConfig",
    "PortfolioSearch",
    "Run",
    "Search",
    "SearchConfig",
    "SearchConfigError",
    "SearchEngine",
    "SearchResult",
    "UnfinishedRunError",
    "make_search",
    "register",
    "run_search",
]
