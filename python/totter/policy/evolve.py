"""Fine-tuning a policy by evolution strategies in the engine (antithetic OpenAI-ES).

Each step perturbs the network's weights (not its input standardisation) along
``population / 2`` Gaussian directions, both ways, plays every perturbed policy on the
same perturbed starts natively (one batch: every policy and start in lanes), and moves the
weights along the rank-weighted directions with Adam. The score of a run is
:func:`run_score`: a finish is worth more than any distance and an earlier finish more.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from totter.errors import InputError
from totter.policy.harness import JUDGE_MAX_UPDATES, PilotRuns, Starts, run_each_on_starts
from totter.policy.network import FEATURES, PolicyNet
from totter.units import UPDATES_PER_SECOND

#: A finish scores this plus the game seconds it beat the judge's limit by.
FINISH_SCORE = 200.0


def run_score(runs: PilotRuns, max_updates: int = JUDGE_MAX_UPDATES) -> np.ndarray:
    """Per run: metres reached, or a finish's ``FINISH_SCORE`` + seconds to spare."""
    limit = max_updates / UPDATES_PER_SECOND
    return np.where(
        runs.finished, FINISH_SCORE + (limit - runs.game_seconds), np.asarray(runs.distance)
    )


def speed_score(runs: PilotRuns, max_updates: int = JUDGE_MAX_UPDATES) -> np.ndarray:
    """Per run: metres reached, or for a finish ``100 * limit / its time``.

    Continuous at the limit (a finish just in time scores 100 m), so that a slow, sure gait
    is led towards a faster one rather than towards a jump at the first finish.
    """
    limit = max_updates / UPDATES_PER_SECOND
    t = np.maximum(np.asarray(runs.game_seconds, np.float64), 1e-9)
    return np.where(runs.finished, 100.0 * limit / t, np.asarray(runs.distance, np.float64))


@dataclass(frozen=True)
class EsSettings:
    """How :func:`es_step` searches.

    Attributes:
        population: Perturbed policies per step (even: each direction both ways).
        sigma: Standard deviation of the perturbation, per weight.
        learning_rate: Adam's step size on the weights.
    """

    population: int = 16
    sigma: float = 0.02
    learning_rate: float = 0.01

    def validate(self) -> None:
        """Raise :class:`InputError` for settings that cannot search."""
        if self.population < 2 or self.population % 2:
            raise InputError(f"ES population must be even and >= 2, got {self.population}")
        if not self.sigma > 0 or not self.learning_rate > 0:
            raise InputError("ES needs a positive sigma and learning rate")


@dataclass
class EsState:
    """Adam's moments and step count between ES steps (resumable)."""

    m: np.ndarray
    v: np.ndarray
    step: int = 0

    @classmethod
    def fresh(cls, policy: PolicyNet) -> EsState:
        """Zero moments for this policy's weights."""
        n = len(policy.params) - 2 * FEATURES
        return cls(np.zeros(n), np.zeros(n), 0)


def _centred_ranks(x: np.ndarray) -> np.ndarray:
    ranks = np.empty(len(x))
    ranks[np.argsort(x, kind="stable")] = np.arange(len(x))
    return ranks / (len(x) - 1) - 0.5


def es_step(
    policy: PolicyNet,
    state: EsState,
    starts: Starts,
    rng: np.random.Generator,
    settings: EsSettings = EsSettings(),
    threads: int | None = None,
    max_updates: int = JUDGE_MAX_UPDATES,
) -> tuple[float, int]:
    """One ES step on ``policy`` in place.

    Returns:
        (the mean score of the population, the engine updates it played).
    """
    settings.validate()
    half = settings.population // 2
    weights = policy.params[2 * FEATURES :]
    eps = rng.standard_normal((half, len(weights)))
    signs = np.concatenate([np.ones(half), -np.ones(half)])
    dirs = np.concatenate([eps, eps])
    trials = []
    for d, sign in zip(dirs, signs, strict=True):
        p = policy.params.copy()
        p[2 * FEATURES :] += sign * settings.sigma * d
        trials.append(PolicyNet(policy.hidden, policy.interval, policy.period, p))
    n = len(starts)
    runs = run_each_on_starts(trials, starts, max_updates, threads)
    scores = run_score(runs, max_updates).reshape(len(trials), n).mean(axis=1)
    r = _centred_ranks(scores)
    grad = ((r * signs)[:, None] * dirs).sum(axis=0) / (settings.population * settings.sigma)
    state.step += 1
    state.m = 0.9 * state.m + 0.1 * grad
    state.v = 0.999 * state.v + 0.001 * grad * grad
    mhat = state.m / (1 - 0.9**state.step)
    vhat = state.v / (1 - 0.999**state.step)
    weights += settings.learning_rate * mhat / (np.sqrt(vhat) + 1e-8)
    return float(scores.mean()), int(runs.updates.sum())
