"""Evolving a rhythmic linear policy on perturbed starts (``train-policy --recipe rhythm``).

A linear policy over the features (the observation with its clock, the time, the torso's
x) is a gait and its feedback in one: the clock's ``sin`` and ``cos`` give each key a
window of the cycle, the body's state moves the windows. Three stages, one period or one
generation of work a round:

1. **Pool.** For each clock period in ``periods``, ``pool`` random policies (clock weights
   large, the others small) each play the reference start for ``pool_updates``; the one
   that gets furthest starts the evolution with its period.
2. **Gait.** CMA-ES (the ``cma`` package, diagonal) over the weights and biases for
   ``gait_generations``, each candidate scored by its metres after ``gait_updates`` from
   the reference start: one exact start is the cheapest way to a gait that runs.
3. **Robust.** A fresh CMA-ES (step ``robust_sigma0``) from the gait's best: every
   generation plays each of ``population`` candidates on the same ``starts`` fresh
   perturbed starts, scored by :func:`~totter.policy.evolve.speed_score` (a finish by its
   speed, anything else by its metres), so robustness comes first and speed after. Every
   ``check_every`` generations the distribution's mean is judged on a fixed check set; the
   best one judged (most finishes, then the faster median, then metres) is the policy.

The network sees its features scaled by ``1/sqrt(FEATURES)`` (stored as the policy's input
scale), so weights of unit size give logits of unit size. CMA-ES draws from the training's
own generator; its state (pickled with that generator) is in the checkpoint, so a resumed
training ends as an uninterrupted one.
"""

from __future__ import annotations

import math
import pickle
from dataclasses import dataclass
from typing import Any

import numpy as np

from totter.cma_strategy import cma_strategy, import_cma
from totter.errors import InputError
from totter.policy.evolve import speed_score
from totter.policy.harness import (
    JUDGE_MAX_UPDATES,
    Judgement,
    Starts,
    judge,
    reference_starts,
    run_each_on_starts,
    run_pilots,
)
from totter.policy.network import FEATURES, PolicyNet

#: Weights of a linear policy: four rows of FEATURES, then four biases.
N_WEIGHTS = 4 * FEATURES + 4
#: Feature indices of the clock's sin and cos (the observation's last two entries).
CLOCK_FEATURES = (FEATURES - 4, FEATURES - 3)


@dataclass(frozen=True)
class RhythmSettings:
    """How the rhythm recipe searches (see the module docs).

    Attributes:
        interval: Updates each decision holds its keys for.
        periods: Clock periods (updates) the pool tries.
        pool: Random policies per period.
        pool_updates: Updates each pool run may last.
        init_sd: Standard deviation of a pool policy's weights and biases.
        clock_sd: Standard deviation of its weights on the clock's sin and cos.
        gait_generations: Generations of the gait stage.
        gait_updates: Updates each gait-stage run lasts (its metres there are its score).
        sigma0: The gait stage's initial step size.
        population: CMA-ES candidates per generation (both stages).
        starts: Perturbed starts each candidate plays per robust generation.
        robust_sigma0: The robust stage's initial step size.
        check_every: Robust generations between judgements of the mean on the check set.
        max_updates: Updates a robust-stage run may last.
    """

    interval: int = 3
    periods: tuple[float, ...] = (15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 80.0)
    pool: int = 64
    pool_updates: int = 600
    init_sd: float = 0.3
    clock_sd: float = 6.0
    gait_generations: int = 60
    gait_updates: int = 1350
    sigma0: float = 0.5
    population: int = 16
    starts: int = 16
    robust_sigma0: float = 0.2
    check_every: int = 10
    max_updates: int = JUDGE_MAX_UPDATES

    def validate(self) -> None:
        """Raise :class:`InputError` naming the first setting that cannot search."""
        if not self.periods or not all(1.0 <= p <= 3000.0 for p in self.periods):
            raise InputError("rhythm periods must be one or more update counts in 1..3000")
        names = ("interval", "pool", "pool_updates", "gait_updates", "starts", "check_every")
        for name in names:
            if getattr(self, name) < 1:
                raise InputError(f"rhythm {name} must be >= 1, got {getattr(self, name)!r}")
        if self.population < 2:
            raise InputError(f"rhythm population must be >= 2, got {self.population!r}")
        if self.interval > 30 or self.gait_generations < 0:
            raise InputError("rhythm interval must be in 1..30 and gait_generations >= 0")
        if not (self.sigma0 > 0 and self.robust_sigma0 > 0):
            raise InputError("rhythm sigma0 and robust_sigma0 must be > 0")
        if not (self.init_sd >= 0 and self.clock_sd >= 0):
            raise InputError("rhythm init_sd and clock_sd must be >= 0")
        if self.max_updates < 1:
            raise InputError("rhythm max_updates must be >= 1")


def linear_policy(weights: np.ndarray, period: float, interval: int) -> PolicyNet:
    """The linear policy of ``weights`` (:data:`N_WEIGHTS`) with a clock of ``period``."""
    w = np.asarray(weights, np.float64)
    if w.shape != (N_WEIGHTS,):
        raise InputError(f"a linear policy has {N_WEIGHTS} weights, got shape {w.shape}")
    scale = np.full(FEATURES, 1.0 / math.sqrt(FEATURES))
    params = np.concatenate([np.zeros(FEATURES), scale, w])
    return PolicyNet((), interval, float(period), params)


def pool_round(
    period: float,
    rng: np.random.Generator,
    settings: RhythmSettings,
    threads: int | None = None,
) -> tuple[np.ndarray, float, int]:
    """Random policies of one period: (the best's weights, its metres, updates played)."""
    weights = rng.normal(0.0, settings.init_sd, (settings.pool, N_WEIGHTS))
    for k in range(4):
        for f in CLOCK_FEATURES:
            weights[:, k * FEATURES + f] = rng.normal(0.0, settings.clock_sd, settings.pool)
    policies = [linear_policy(w, period, settings.interval) for w in weights]
    runs = run_each_on_starts(policies, reference_starts(), settings.pool_updates, threads)
    metres = np.asarray(runs.distance, np.float64)
    best = int(np.argmax(metres))  # the first of equals
    return weights[best], float(metres[best]), int(runs.updates.sum())


#: What the cma package is needed by, in the error when it is missing.
_NEEDED_BY = "the rhythm recipe"


def new_cma(
    x0: np.ndarray, sigma0: float, settings: RhythmSettings, seed_rng: np.random.Generator
) -> Any:
    """A diagonal CMA-ES at ``x0`` drawing from its own child of ``seed_rng``."""
    rng = np.random.default_rng(seed_rng.integers(0, 2**63))
    return cma_strategy(
        x0, sigma0, settings.population, rng, True, needed_by=_NEEDED_BY, error=InputError
    )


def cma_round(
    es: Any,
    period: float,
    starts: Starts | None,
    settings: RhythmSettings,
    threads: int | None = None,
) -> tuple[float, float, int]:
    """One generation: (best candidate's mean score, the population's mean, updates).

    ``starts=None``: the gait stage (metres after ``gait_updates`` from the reference
    start); else the robust stage on those perturbed starts.
    """
    xs = [np.asarray(x, np.float64) for x in es.ask()]
    policies = [linear_policy(x, period, settings.interval) for x in xs]
    if starts is None:
        runs = run_each_on_starts(policies, reference_starts(), settings.gait_updates, threads)
        scores = np.asarray(runs.distance, np.float64)
    else:
        runs = run_each_on_starts(policies, starts, settings.max_updates, threads)
        scores = speed_score(runs, settings.max_updates).reshape(len(xs), len(starts))
        scores = scores.mean(axis=1)
    es.tell(xs, [-float(s) for s in scores])  # cma minimises
    return float(scores.max()), float(scores.mean()), int(runs.updates.sum())


def judge_policy(
    policy: PolicyNet, starts: Starts, threads: int | None = None
) -> tuple[Judgement, int]:
    """The policy judged on ``starts`` (to the judge's limit); and the updates played."""
    runs = run_pilots(starts, policies=[policy], threads=threads)
    return judge(runs), int(runs.updates.sum())


def judgement_key(j: Judgement) -> tuple[float, float, float]:
    """Orders judgements: more finishes, then a faster median, then more metres."""
    median = j.median_finish_seconds if math.isfinite(j.median_finish_seconds) else 1e9
    return (j.success_rate, -median, j.mean_distance)


def dump_cma(es: Any) -> np.ndarray:
    """The CMA-ES state (its generator included) as bytes, for a checkpoint."""
    return np.frombuffer(pickle.dumps(es), np.uint8)


def load_cma(data: np.ndarray) -> Any:
    """A CMA-ES state written by :func:`dump_cma` (the training's own checkpoint)."""
    import_cma(_NEEDED_BY, InputError)
    # Unpickling runs code: only the checkpoint this module wrote is read back. It names
    # classes by module path, so a state from another version of Totter may not load.
    try:
        return pickle.loads(np.asarray(data, np.uint8).tobytes())
    except Exception as exc:  # any failure to unpickle is a bad checkpoint
        raise InputError(
            f"the checkpoint's CMA-ES state cannot be read ({type(exc).__name__}: {exc}); "
            "train in another directory"
        ) from None
