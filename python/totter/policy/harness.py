"""Judging a pilot (a learned policy or an open-loop run) on perturbed starts.

A person's game is not the reference start: the page runs ``N`` updates before the first
click (each adds the head's torque, which the game never clears, so the whole run feels
it), and a person's fingers are late now and then. :func:`perturbed_starts` draws such
starts: ``N`` uniform in 0..``max_pre_click`` and every change of the held keys one update
late with probability ``delay_prob``, from the run's own generator (so a run is the same
whichever batch it is played in). :func:`run_pilots` plays them natively, in lanes and
threads; :func:`judge` sums them up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from totter import _engine
from totter.errors import InputError
from totter.gaits.controller import Controller
from totter.game import RUN_STATUS, Game, check_pre_click_updates
from totter.policy.network import PolicyNet
from totter.units import UPDATES_PER_SECOND

#: The judged starts' pre-click updates are drawn from 0 to this (3 game seconds).
MAX_PRE_CLICK = 90
#: The share of key changes applied one update late.
DELAY_PROB = 0.05
#: Updates a judged run may last (180 game seconds, four times the human record): a slow,
#: sure gait still finishes; a pilot that stands still ends.
JUDGE_MAX_UPDATES = 180 * UPDATES_PER_SECOND


@dataclass(frozen=True)
class Starts:
    """Perturbed starts: per run, the updates before its first click and a delay seed.

    Attributes:
        pre_click: int (n,) updates before the first click.
        delay_seeds: uint64 (n,) seeds of each run's delay generator.
        delay_prob: The share of key changes applied one update late.
    """

    pre_click: np.ndarray
    delay_seeds: np.ndarray
    delay_prob: float = DELAY_PROB

    def __len__(self) -> int:
        return len(self.pre_click)

    def subset(self, which: np.ndarray | Sequence[int]) -> Starts:
        """The starts at these indices."""
        idx = np.asarray(which, dtype=np.int64)
        return Starts(self.pre_click[idx], self.delay_seeds[idx], self.delay_prob)


def perturbed_starts(
    seed: int | Sequence[int],
    n: int,
    max_pre_click: int = MAX_PRE_CLICK,
    delay_prob: float = DELAY_PROB,
) -> Starts:
    """``n`` perturbed starts drawn from ``seed`` (see the module docs).

    ``seed`` is a whole number >= 0, or several (one stream per tuple).

    Raises:
        InputError: For a negative seed or count, a bad pre-click bound or a probability
            outside [0, 1].
    """
    entropy = [seed] if isinstance(seed, (int, np.integer)) else list(seed)
    if not entropy or any(
        isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0 for v in entropy
    ):
        raise InputError(f"a start seed must be a whole number >= 0, got {seed!r}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise InputError(f"the number of starts must be a whole number >= 0, got {n!r}")
    check_pre_click_updates(max_pre_click, "max_pre_click")
    if not isinstance(delay_prob, (int, float)) or not 0.0 <= delay_prob <= 1.0:
        raise InputError(f"delay_prob must be in [0, 1], got {delay_prob!r}")
    rng = np.random.default_rng([*(int(v) for v in entropy), 0x5EED])
    pre = rng.integers(0, max_pre_click + 1, size=n)
    seeds = rng.integers(0, 2**63, size=n, dtype=np.uint64)
    return Starts(pre.astype(np.int64), seeds, float(delay_prob))


def reference_starts(n: int = 1) -> Starts:
    """``n`` unperturbed starts: the reference start (clicked at once), no late keys."""
    return Starts(np.zeros(n, np.int64), np.zeros(n, np.uint64), 0.0)


@dataclass(frozen=True)
class Course:
    """What one recorded run did: the masks held, and its policy's decisions.

    Attributes:
        masks: uint8 (u,) the mask held at each update from the start.
        features: float64 (k, FEATURES) what the policy saw at each decision.
        decided_at: uint32 (k,) the update (from spawn) of each decision.
        wanted: uint8 (k,) the mask it chose there (before any delay).
    """

    masks: np.ndarray
    features: np.ndarray
    decided_at: np.ndarray
    wanted: np.ndarray


@dataclass(frozen=True)
class PilotRuns:
    """The results of a batch of runs, one entry per run.

    Attributes:
        status: ``"fallen"``, ``"finished"`` or ``"timeout"`` per run.
        updates: Update count (from spawn) where each ended.
        distance: Metres.
        game_seconds: The game's timer there (the finish time of a finished run).
        courses: Each run's :class:`Course`, when recorded.
    """

    status: np.ndarray
    updates: np.ndarray
    distance: np.ndarray
    game_seconds: np.ndarray
    courses: list[Course] | None = None

    def __len__(self) -> int:
        return len(self.status)

    @property
    def finished(self) -> np.ndarray:
        """Bool (n,): which runs finished."""
        return self.status == "finished"

    def finish_seconds(self) -> np.ndarray:
        """(n,) finish times, ``inf`` for a run that did not finish."""
        return np.where(self.finished, self.game_seconds, np.inf)


def run_pilots(
    starts: Starts,
    *,
    policies: Sequence[PolicyNet] = (),
    controller: Controller | None = None,
    controller_genomes: Sequence[Sequence[float]] = (),
    schedules: Sequence[np.ndarray] = (),
    pilot_index: np.ndarray | Sequence[int] | None = None,
    games: Sequence[Game] | None = None,
    game_index: np.ndarray | Sequence[int] | None = None,
    forced: Sequence[np.ndarray] | None = None,
    limits: Sequence[int] | np.ndarray | None = None,
    max_updates: int = JUDGE_MAX_UPDATES,
    record: bool = False,
    interval: int = 5,
    period: float = 30.0,
    threads: int | None = None,
    lanes: int | None = None,
) -> PilotRuns:
    """Play one run per start, each driven by a pilot, natively (lanes, threads).

    Pilot ``p`` is ``policies[p]`` (all of one shape), then the evolved feedback
    controllers ``controller_genomes`` (of the representation ``controller``), then the
    open-loop ``schedules``.
    Run ``i`` starts from ``games[game_index[i]]`` when games are given (its pre-click
    updates are then the game's), else from spawn clicked after ``starts.pre_click[i]``
    updates; presses ``forced[i]`` (never late); then follows pilot ``pilot_index[i]``
    (default: pilot 0), its key changes late as ``starts`` says, until its game ends, its
    update count reaches ``max_updates`` or it has played ``limits[i]`` updates. With
    ``record``, each run's course is kept; a schedule's course samples the features
    every ``interval`` updates with a clock of ``period`` (a policy's, its own
    decisions), so that a policy of that shape can learn from it.

    Raises:
        InputError: For policies of different shapes, no pilot, or indices out of range.
    """
    n = len(starts)
    if not policies and not schedules and not controller_genomes:
        raise InputError("run_pilots needs a policy, a controller or a schedule")
    if controller_genomes and controller is None:
        raise InputError("give the controller representation with controller_genomes")
    shapes = {(p.hidden, p.interval, p.period) for p in policies}
    if len(shapes) > 1:
        raise InputError("the policies of one batch must have one shape")
    if games is None:
        distinct, game_index = np.unique(starts.pre_click, return_inverse=True)
        native = [Game(int(k))._native for k in distinct]
    else:
        if game_index is None:
            raise InputError("give game_index with games")
        native = [g._native for g in games]
    gi = np.asarray(game_index, dtype=np.int64).reshape(-1)
    pi = np.zeros(n, np.int64) if pilot_index is None else np.asarray(pilot_index, np.int64)
    n_pilots = len(policies) + len(controller_genomes) + len(schedules)
    if gi.shape != (n,) or pi.shape != (n,):
        raise InputError(f"need one game and one pilot index per start ({n})")
    if n and (pi.min() < 0 or pi.max() >= n_pilots or gi.min() < 0 or gi.max() >= len(native)):
        raise InputError("a pilot or game index is out of range")
    if forced is not None and len(forced) != n:
        raise InputError(f"need one forced key row per start ({n})")
    if limits is not None and (len(limits) != n or min(limits, default=0) < 0):
        raise InputError(f"need one update limit >= 0 per start ({n})")
    first = policies[0] if policies else None
    params = np.stack([p.params for p in policies]) if policies else np.zeros((0, 1), np.float64)
    codes, updates, distance, seconds, courses = _engine.run_pilot_batch(
        params,
        list(first.hidden) if first else [],
        first.interval if first else int(interval),
        first.period if first else float(period),
        [np.ascontiguousarray(s, dtype=np.uint8) for s in schedules],
        native,
        [int(i) for i in pi],
        [int(i) for i in gi],
        None if forced is None else [np.ascontiguousarray(f, dtype=np.uint8) for f in forced],
        [int(s) for s in starts.delay_seeds],
        float(starts.delay_prob),
        int(max_updates),
        bool(record),
        threads,
        lanes,
        controller.params([[float(v) for v in g] for g in controller_genomes])
        if controller is not None and controller_genomes
        else None,
        controller.hidden if controller is not None else 0,
        controller.decision_interval if controller is not None else 3,
        None if limits is None else [int(v) for v in limits],
    )
    return PilotRuns(
        status=np.asarray(RUN_STATUS)[codes],
        updates=updates,
        distance=distance,
        game_seconds=seconds,
        courses=None if courses is None else [Course(*c) for c in courses],
    )


def run_each_on_starts(
    policies: Sequence[PolicyNet],
    starts: Starts,
    max_updates: int = JUDGE_MAX_UPDATES,
    threads: int | None = None,
) -> PilotRuns:
    """Every policy (all of one shape) on every one of ``starts``, in one batch.

    The runs come policy-major: policy ``p``'s run from start ``i`` is ``p * len(starts) + i``.
    """
    n, k = len(starts), len(policies)
    return run_pilots(
        Starts(np.tile(starts.pre_click, k), np.tile(starts.delay_seeds, k), starts.delay_prob),
        policies=policies,
        pilot_index=np.repeat(np.arange(k), n),
        max_updates=max_updates,
        threads=threads,
    )


@dataclass(frozen=True)
class Judgement:
    """A pilot's figures over perturbed starts.

    Attributes:
        starts: How many starts were run.
        success_rate: The share that finished 100 m.
        median_finish_seconds: The median finish time, a non-finish counting as slower
            than any finish (``inf`` when half or more do not finish).
        best_finish_seconds: The fastest finish (``inf`` with none).
        mean_distance: Mean metres reached.
        finish_seconds: Every start's finish time (``inf``: did not finish).
        distance: Every start's metres reached.
    """

    starts: int
    success_rate: float
    median_finish_seconds: float
    best_finish_seconds: float
    mean_distance: float
    finish_seconds: np.ndarray
    distance: np.ndarray

    def as_json(self) -> dict[str, float | int | None]:
        """The figures as JSON numbers (``None`` for infinity)."""

        def num(v: float) -> float | None:
            return None if not math.isfinite(v) else round(float(v), 4)

        return {
            "starts": self.starts,
            "success_rate": round(self.success_rate, 4),
            "median_finish_seconds": num(self.median_finish_seconds),
            "best_finish_seconds": num(self.best_finish_seconds),
            "mean_distance": round(self.mean_distance, 3),
        }


def judge(runs: PilotRuns) -> Judgement:
    """Sum up a batch of runs (see :class:`Judgement`)."""
    t = runs.finish_seconds()
    n = len(t)
    if n == 0:
        raise InputError("no runs to judge")
    ordered = np.sort(t)
    # The median of an even count: the mean of the two middle values (inf if one is).
    mid = (ordered[(n - 1) // 2] + ordered[n // 2]) / 2
    return Judgement(
        starts=n,
        success_rate=float(np.mean(np.isfinite(t))),
        median_finish_seconds=float(mid),
        best_finish_seconds=float(ordered[0]),
        mean_distance=float(np.mean(runs.distance)),
        finish_seconds=t,
        distance=np.asarray(runs.distance, np.float64),
    )
