"""The search as the policy's teacher: exact runs from a start, and continuations from a state.

Both are beam searches (:class:`totter.search.BeamSearch`) on the engine, so what they
teach is exact: the keys they give play, from that start, to the run they report.
:func:`expert_run` searches a whole race from a perturbed start (its first finish);
:func:`expert_continuation` searches a few seconds on from a state that the policy itself
reached (given by its start and the keys it held), as DAgger asks of its expert.
:func:`rollout_labels` is the cheaper teacher: a one-step search at each state, every key
effect tried and the policy's own rollouts as the look-ahead.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from totter.game import KEY_EFFECTS, Game
from totter.policy.harness import DELAY_PROB, Starts, run_pilots
from totter.policy.network import PolicyNet
from totter.search.base import Run
from totter.search.beam import BeamSearch
from totter.search.config import BeamConfig, SearchConfig
from totter.search.engine import SearchEngine
from totter.units import UPDATES_PER_SECOND


def _beam(width: int) -> BeamConfig:
    return BeamConfig(width=width, early_width=width, then_widths=())


def _search(config: SearchConfig, engine: SearchEngine) -> BeamSearch:
    search = BeamSearch(config, np.random.default_rng(config.seed))
    while not search.done:
        search.step(engine)
    return search


def expert_run(
    pre_click: int,
    engine: SearchEngine,
    *,
    width: int = 32,
    seed: int = 1,
    max_game_seconds: float = 80.0,
) -> Run | None:
    """The beam's first finish from spawn clicked after ``pre_click`` updates (None: none).

    Args:
        pre_click: Updates before the first click.
        engine: Where the beam's games run.
        width: The beam's width.
        seed: Its generator's seed.
        max_game_seconds: Give up on runs not finished by then.
    """
    config = SearchConfig(
        method="beam",
        seed=seed,
        first=True,
        params=_beam(width),
        pre_click_updates=int(pre_click),
        max_game_seconds=max_game_seconds,
        minutes=1e6,
    )
    best = _search(config, engine).best
    return best if best is not None and best.finished else None


def expert_continuation(
    pre_click: int,
    prefix: np.ndarray,
    horizon_updates: int,
    engine: SearchEngine,
    *,
    width: int = 16,
    seed: int = 1,
) -> np.ndarray | None:
    """The beam's keys for ``horizon_updates`` after ``prefix`` (fewer at a finish).

    Args:
        pre_click: Updates before the first click of the state's game.
        prefix: The keys held from spawn to the state.
        horizon_updates: How far on to search.
        engine: Where the beam's games run.
        width: The beam's width.
        seed: Its generator's seed.

    Returns:
        uint8 keys that follow ``prefix``, or None when every continuation falls.
    """
    prefix = np.asarray(prefix, np.uint8)
    config = SearchConfig(
        method="beam",
        seed=seed,
        params=_beam(width),
        pre_click_updates=int(pre_click),
        start_keys=tuple(int(m) for m in prefix),
        max_game_seconds=(len(prefix) + horizon_updates) / UPDATES_PER_SECOND,
        minutes=1e6,
        first=True,
    )
    best = _search(config, engine).best
    if best is None or best.status == "fallen" or len(best.keys) <= len(prefix):
        return None
    return np.asarray(best.keys[len(prefix) :], np.uint8)


#: A rollout that falls scores its distance less this many metres.
FALL_COST_METRES = 20.0
#: A rollout that finishes scores this many metres more than the track.
FINISH_BONUS_METRES = 50.0


def rollout_labels(
    policy: PolicyNet,
    states: Sequence[Game],
    *,
    horizon_updates: int,
    delay_seeds: np.ndarray,
    margin_metres: float = 0.2,
    threads: int | None = None,
) -> tuple[np.ndarray, int]:
    """The keys a one-step search picks at each state, the policy's own rollouts its look-ahead.

    At each state every key effect (:data:`totter.game.KEY_EFFECTS`) and the policy's own
    choice is held for one decision (``policy.interval`` updates), then the policy plays
    ``horizon_updates`` more with late keys as the harness has them (the same delay seed
    for every candidate of a state, so they are compared on the same luck). A candidate
    scores the metres it reaches, less :data:`FALL_COST_METRES` for a fall, plus
    :data:`FINISH_BONUS_METRES` for a finish. The label is the policy's own choice unless
    another beats it by more than ``margin_metres``: the teacher corrects the policy where
    that pays, and agrees with it elsewhere, so its labels are ones the policy can learn.

    Returns:
        (uint8 labels, one per state; the engine updates the rollouts played).
    """
    n = len(states)
    if n == 0:
        return np.zeros(0, np.uint8), 0
    own = np.array([policy.act(g) for g in states], np.uint8)
    effects = np.asarray(KEY_EFFECTS, np.uint8)
    k = len(effects) + 1
    candidates = np.concatenate([own[:, None], np.tile(effects, (n, 1))], axis=1)
    forced = [np.full(policy.interval, m, np.uint8) for m in candidates.reshape(-1)]
    begin = np.array([g.updates for g in states], np.int64)
    runs = run_pilots(
        Starts(
            np.zeros(n * k, np.int64),
            np.repeat(np.asarray(delay_seeds, np.uint64), k),
            DELAY_PROB,
        ),
        policies=[policy],
        games=list(states),
        game_index=np.repeat(np.arange(n), k),
        forced=forced,
        limits=np.full(n * k, policy.interval + horizon_updates),
        max_updates=int(begin.max()) + policy.interval + horizon_updates,
        threads=threads,
    )
    score = np.asarray(runs.distance, np.float64).copy()
    score[runs.status == "fallen"] -= FALL_COST_METRES
    score[runs.status == "finished"] += FINISH_BONUS_METRES
    score = score.reshape(n, k)
    best = score.argmax(axis=1)
    better = score[np.arange(n), best] > score[:, 0] + margin_metres
    labels = np.where(better, candidates[np.arange(n), best], own)
    played = int((runs.updates.astype(np.int64) - np.repeat(begin, k)).sum())
    return labels.astype(np.uint8), played
