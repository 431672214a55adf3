"""How much memory a trial needs, estimated before it starts, and the bound it must keep.

A trial keeps every genome it evaluated (the recording evaluator's cache answers a genome
asked for again) with its fitness history, and evaluates its seeding pool in one batch
(every genome, its key row and its outcome at once); the engine's prefix cache adds up to
some 90 MB. The figures are measured (peak resident memory of ``totter evolve`` at pools of
20 000 to 80 000 genomes and budgets of 10 000 to 60 000 evaluations;
``tests/experiments/test_trial_memory.py`` checks one within 1.5 times).
"""

from __future__ import annotations

from typing import Any

from totter.experiments.config import ConfigError, TrialConfig

#: The process beside its trial: Python, numpy, the engine.
TRIAL_BASE_BYTES = 60 * 1024**2
#: The engine's prefix cache at its fullest, and what it grows by per update played.
PREFIX_CACHE_BYTES = 90 * 1024**2
PREFIX_CACHE_BYTES_PER_UPDATE = 15
#: A seeding genome while its pool is evaluated (genome, text, outcome), and per update
#: of its key row.
POOL_GENOME_BYTES = 1600
POOL_BYTES_PER_UPDATE = 1
#: An evaluation of the budget kept to the trial's end (its genome's cache entry, history).
EVALUATION_BYTES = 720
#: A trial (or the trials a study runs at once) estimated over this is refused.
MAX_TRIAL_BYTES = 8 * 1024**3


def trial_bytes(cfg: TrialConfig) -> int:
    """The peak memory of one trial of ``cfg``, estimated."""
    pool = cfg.pool if cfg.init == "seeded" else 0
    played = pool * cfg.seeding_max_updates + cfg.evaluations * cfg.max_updates
    cache = min(PREFIX_CACHE_BYTES, played * PREFIX_CACHE_BYTES_PER_UPDATE)
    seeding = pool * (POOL_GENOME_BYTES + POOL_BYTES_PER_UPDATE * cfg.seeding_max_updates)
    return TRIAL_BASE_BYTES + cache + seeding + cfg.evaluations * EVALUATION_BYTES


def check_trial_memory(
    configs: list[Any], at_once: int = 1, *, lower: str, limit: int = MAX_TRIAL_BYTES
) -> None:
    """Refuse, before any work, trials estimated to need more than ``limit`` bytes.

    Args:
        configs: The trials (:class:`TrialConfig`).
        at_once: Trials that run at the same time (worker processes).
        lower: The options that lower the estimate, for the message.
        limit: The bound.

    Raises:
        ConfigError: With the estimate and ``lower``.
    """
    if not configs:
        return
    biggest = max(configs, key=trial_bytes)
    need = trial_bytes(biggest) * max(1, min(at_once, len(configs)))
    if need <= limit:
        return
    seeded = biggest.init == "seeded"
    what = f"{biggest.evaluations} evaluations" + (f", a pool of {biggest.pool}" if seeded else "")
    times = f" x {min(at_once, len(configs))} at once" if at_once > 1 else ""
    raise ConfigError(
        f"the trial would need about {need / 1024**3:.1f} GiB of memory ({what}{times}), "
        f"over the {limit / 1024**3:.0f} GiB limit: lower {lower}"
    )
