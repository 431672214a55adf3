"""Experiments: trial and study configs, the parallel runner, the SQLite store, reports.

- :mod:`~totter.experiments.config`: :class:`TrialConfig` (one trial), :class:`Study`
  (named arms x trials and the experiments over them) and their TOML form; the paper's
  study ships as the ``paper`` preset (``presets/paper.toml``).
- :mod:`~totter.experiments.trial`, :mod:`~totter.experiments.recording`: one trial, its
  evaluations stored as they happen and replayed on ``resume``.
- :mod:`~totter.experiments.local`: runs a study's trials in local worker processes
  (``totter.distributed.executor``: on Dask), with :mod:`~totter.experiments.progress`.
- :mod:`~totter.experiments.runner`: those entry points in one import.
- :mod:`~totter.experiments.store`: the SQLite results store.
- :mod:`~totter.experiments.report`: tables, figures, statistics and the paper's findings,
  from the store only.
"""

from totter.experiments.config import (
    ConfigError,
    Experiment,
    Study,
    TrialConfig,
    load_study,
    parse_study,
    preset_names,
    trial_seed,
)
from totter.experiments.store import SCHEMA_VERSION, Store, StoreError

__all__ = [
    "SCHEMA_VERSION",
    "ConfigError",
    "Experiment",
    "Store",
    "StoreError",
    "Study",
    "TrialConfig",
    "load_study",
    "parse_study",
    "preset_names",
    "trial_seed",
]
