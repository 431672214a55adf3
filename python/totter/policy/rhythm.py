"""Evolving a rhythmic linear policy on perturbed starts (``train-policy --recipe rhythm``).

A linear policy over the features (the observation with its clock, the time, the torso's
x) is a gait and its feedback in one: the clock's ``sin`` and ``cos`` give each key a
window of the cycle, the body's state moves the windows. Three stages, one period or one
generation of work a round:

1. **Pool.** For each clock period in ``periods``, ``pool`` random *window gaits* (each
   key held over one window of the cycle, its start and length drawn uniformly: a linear
   policy with weights on the clock alone, :func:`window_policy`) each play the same
   ``pool_starts`` perturbed starts for ``pool_updates``; the one whose worst start gets
   furthest starts the evolution. A gait of the clock alone cannot be knocked off its
   rhythm, so the pool finds gaits that run from any start.
2. **Gait.** CMA-ES (the ``cma`` package) over the window gait's starts and lengths (its
   period kept) for ``gait_generations``, every candidate scored by its mean
   :func:`~totter.policy.evolve.speed_score` over the same ``gait_starts`` fresh perturbed
   starts of ``gait_updates``: the fastest open-loop rhythm.
3. **Robust.** A fresh diagonal CMA-ES (step ``robust_sigma0``) over every weight of the
   linear policy, from the best window gait: every generation plays each of
   ``population`` candidates on the same ``starts`` fresh perturbed starts of
   ``max_updates``, scored by their mean speed score, so that the body's state moves the
   windows to run faster without falling. Every ``check_every`` generations the
   distribution's mean is judged on a fixed check set (to the judge's limit); the best
   one judged (most finishes, then the faster median, then metres) is the policy.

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
    Judgement,
    Starts,
    judge,
    run_each_on_starts,
    run_pilots,
)
from totter.policy.network import FEATURES, PolicyNet

#: Weights of a linear policy: four rows of FEATURES, then four biases.
N_WEIGHTS = 4 * FEATURES + 4
#: Feature indices of the clock's sin and cos (the observation's last two entries).
CLOCK_FEATURES = (FEATURES - 4, FEATURES - 3)


#: Logit of a window gait's key at the middle of its window, above its threshold (the
#: clock's weights then dwarf the state's, as a rhythm's should).
WINDOW_GAIN = 20.0
#: A window gait's parameters: per key (Q, W, O, P) its window's start and length, as
#: shares of the cycle (its period is the clock's).
N_WINDOW_PARAMS = 8


@dataclass(frozen=True)
class RhythmSettings:
    """How the rhythm recipe searches (see the module docs).

    Attributes:
        interval: Updates each decision holds its keys for.
        periods: Clock periods (updates) the pool tries.
        pool: Random window gaits per period.
        pool_starts: Perturbed starts every pool gait plays (scored by its worst).
        pool_updates: Updates each pool run may last.
        gait_generations: Generations of the gait stage.
        gait_starts: Perturbed starts each gait-stage candidate plays per generation.
        gait_updates: Updates each gait-stage run may last.
        sigma0: The gait stage's initial step size (in window parameters).
        population: CMA-ES candidates per generation (both stages).
        starts: Perturbed starts each candidate plays per robust generation.
        robust_sigma0: The robust stage's initial step size (in weights).
        check_every: Robust generations between judgements of the mean on the check set.
        max_updates: Updates a robust-stage run may last.
    """

    interval: int = 2
    periods: tuple[float, ...] = (14.0, 18.0, 22.0, 26.0, 30.0, 36.0, 44.0, 52.0)
    pool: int = 256
    pool_starts: int = 4
    pool_updates: int = 1800
    gait_generations: int = 60
    gait_starts: int = 8
    gait_updates: int = 1800
    sigma0: float = 0.1
    population: int = 24
    starts: int = 16
    robust_sigma0: float = 2.0
    check_every: int = 10
    max_updates: int = 3600

    def validate(self) -> None:
        """Raise :class:`InputError` naming the first setting that cannot search."""
        if not self.periods or not all(1.0 <= p <= 3000.0 for p in self.periods):
            raise InputError("rhythm periods must be one or more update counts in 1..3000")
        names = (
            "pool",
            "pool_starts",
            "pool_updates",
            "gait_starts",
            "gait_updates",
            "starts",
            "check_every",
            "max_updates",
        )
        for name in names:
            if getattr(self, name) < 1:
                raise InputError(f"rhythm {name} must be >= 1, got {getattr(self, name)!r}")
        if self.population < 2:
            raise InputError(f"rhythm population must be >= 2, got {self.population!r}")
        if not 2 <= self.interval <= 30:
            # A run file's genes last at least 2 updates: a policy deciding every update
            # could make runs that replay, the watch page and the browser cannot play.
            raise InputError(
                f"rhythm interval must be in 2..30 updates (a run file holds a key state "
                f"at least 2), got {self.interval!r}"
            )
        if self.gait_generations < 0:
            raise InputError("rhythm gait_generations must be >= 0")
        if not (self.sigma0 > 0 and self.robust_sigma0 > 0):
            raise InputError("rhythm sigma0 and robust_sigma0 must be > 0")


def linear_policy(weights: np.ndarray, period: float, interval: int) -> PolicyNet:
    """The linear policy of ``weights`` (:data:`N_WEIGHTS`) with a clock of ``period``."""
    w = np.asarray(weights, np.float64)
    if w.shape != (N_WEIGHTS,):
        raise InputError(f"a linear policy has {N_WEIGHTS} weights, got shape {w.shape}")
    scale = np.full(FEATURES, 1.0 / math.sqrt(FEATURES))
    params = np.concatenate([np.zeros(FEATURES), scale, w])
    return PolicyNet((), interval, float(period), params)


def window_weights(windows: np.ndarray) -> np.ndarray:
    """The linear policy's weights that hold each key over its window of the cycle.

    Key ``k`` (Q, W, O, P) is held while the clock's phase is within its window,
    ``(phase - windows[2k]) mod 1 < windows[2k + 1]``: while ``cos(2 pi (phase - centre))``,
    the clock's ``sin`` and ``cos`` weighted by the centre's, is above ``cos(pi length)``.
    Starts are taken modulo 1 and lengths clipped to [0, 1].
    """
    p = np.asarray(windows, np.float64)
    if p.shape != (N_WINDOW_PARAMS,):
        raise InputError(f"a window gait has {N_WINDOW_PARAMS} parameters, got shape {p.shape}")
    w = np.zeros(N_WEIGHTS)
    amplitude = WINDOW_GAIN * math.sqrt(FEATURES)  # the features are scaled by 1/sqrt(F)
    for k in range(4):
        start, length = p[2 * k] % 1.0, float(np.clip(p[2 * k + 1], 0.0, 1.0))
        centre = 2 * math.pi * (start + length / 2)
        w[k * FEATURES + CLOCK_FEATURES[0]] = amplitude * math.sin(centre)
        w[k * FEATURES + CLOCK_FEATURES[1]] = amplitude * math.cos(centre)
        w[4 * FEATURES + k] = -WINDOW_GAIN * math.cos(math.pi * length)
    return w


def window_policy(windows: np.ndarray, period: float, interval: int) -> PolicyNet:
    """The window gait ``windows`` with a clock of ``period``, as a linear policy."""
    return linear_policy(window_weights(windows), period, interval)


def pool_round(
    period: float,
    rng: np.random.Generator,
    starts: Starts,
    settings: RhythmSettings,
    threads: int | None = None,
) -> tuple[np.ndarray, float, int]:
    """Random window gaits of one period on ``starts``.

    Returns the best's parameters, its worst start's metres (a finish counts by its
    speed) and the updates played.
    """
    params = rng.random((settings.pool, N_WINDOW_PARAMS))
    policies = [window_policy(p, period, settings.interval) for p in params]
    runs = run_each_on_starts(policies, starts, settings.pool_updates, threads)
    scores = speed_score(runs, settings.pool_updates).reshape(settings.pool, len(starts))
    worst = scores.min(axis=1)
    best = int(np.argmax(worst))  # the first of equals
    return params[best], float(worst[best]), int(runs.updates.sum())


#: What the cma package is needed by, in the error when it is missing.
_NEEDED_BY = "the rhythm recipe"


def new_cma(
    x0: np.ndarray,
    sigma0: float,
    settings: RhythmSettings,
    seed_rng: np.random.Generator,
    diagonal: bool = True,
) -> Any:
    """A CMA-ES at ``x0`` drawing from its own child of ``seed_rng``.

    ``diagonal``: a diagonal covariance (the robust stage's hundreds of weights); the gait
    stage's eight window parameters learn a full one.
    """
    rng = np.random.default_rng(seed_rng.integers(0, 2**63))
    return cma_strategy(
        x0, sigma0, settings.population, rng, diagonal, needed_by=_NEEDED_BY, error=InputError
    )


def cma_round(
    es: Any,
    period: float,
    starts: Starts,
    settings: RhythmSettings,
    windows: bool = False,
    threads: int | None = None,
) -> tuple[float, float, int]:
    """One generation: (best candidate's mean score, the population's mean, updates).

    ``windows``: the gait stage (the candidates are window gaits, their runs last
    ``gait_updates``); else the robust stage (linear policies, runs of ``max_updates``).
    Either has a clock of ``period`` and scores a candidate by its mean speed score on
    ``starts``.
    """
    xs = [np.asarray(x, np.float64) for x in es.ask()]
    if windows:
        policies = [window_policy(x, period, settings.interval) for x in xs]
        limit = settings.gait_updates
    else:
        policies = [linear_policy(x, period, settings.interval) for x in xs]
        limit = settings.max_updates
    runs = run_each_on_starts(policies, starts, limit, threads)
    scores = speed_score(runs, limit).reshape(len(xs), len(starts)).mean(axis=1)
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
