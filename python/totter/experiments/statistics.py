"""Statistics of a run's arms: MBF, MAF, sigma_MBF, bootstrap intervals, Welch's t-test.

Definitions (per arm, over its finished trials):
    MBF: mean over trials of the best fitness at the end of the budget.
    MAF: mean over trials of the population's mean fitness at the end of the budget.
    sigma_MBF: sample standard deviation (ddof = 1) over trials of the best fitness at
        the end of the budget; undefined (NaN, shown "n/a") with fewer than 2 trials.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from totter.fitness import race_key

_BOOTSTRAP_SAMPLES = 2000


@dataclass
class ArmStats:
    """Statistics of one arm (as shown in one experiment).

    Attributes:
        label: The arm's label in the experiment (e.g. ``"Keystroke"``).
        arm: The arm's name in the study.
        trials: Finished trials.
        planned: Trials in the study.
        best: Best fitness at the end of each finished trial.
        mean: Population mean fitness at the end of each finished trial.
        initial_best: Best fitness of each trial's initial population.
        curves: (trials, evaluations) best fitness after each budget evaluation.
        best_distance: Distance of the arm's best gait: of the trials' best gaits, the
            first in a race (:func:`totter.fitness.race_key`: a finish by its time, ahead
            of any run that did not finish).
        best_game_seconds: Game seconds that run took.
        standing: Share of trials whose best gait is still standing at the time limit.
        finished: Share of trials whose best gait crossed the finish line.
    """

    label: str
    arm: str
    trials: int
    planned: int
    best: np.ndarray
    mean: np.ndarray
    initial_best: np.ndarray
    curves: np.ndarray
    best_distance: float
    best_game_seconds: float
    standing: float
    finished: float
    statuses: list[str] = field(default_factory=list)

    @property
    def mbf(self) -> float:
        """Mean best fitness."""
        return float(np.mean(self.best)) if self.trials else math.nan

    @property
    def maf(self) -> float:
        """Mean average fitness."""
        return float(np.mean(self.mean)) if self.trials else math.nan

    @property
    def sigma_mbf(self) -> float:
        """Sample standard deviation of the best fitness over trials (NaN below 2 trials)."""
        if self.trials < 2:
            return math.nan
        return float(np.std(self.best, ddof=1))

    def bootstrap_ci(self, level: float = 0.95, seed: int = 0) -> tuple[float, float]:
        """Percentile bootstrap interval of the MBF (deterministic for a given seed)."""
        if self.trials == 0:
            return math.nan, math.nan
        rng = np.random.default_rng(seed)
        idx = rng.integers(0, self.trials, size=(_BOOTSTRAP_SAMPLES, self.trials))
        means = self.best[idx].mean(axis=1)
        lo, hi = np.quantile(means, [(1 - level) / 2, 1 - (1 - level) / 2])
        return float(lo), float(hi)


@dataclass
class ExperimentStats:
    """One experiment's arms.

    Attributes:
        key: The experiment's key (``"1"`` ...).
        title: Its title.
        note: Its note (which paper table it reproduces).
        arms: Arm statistics in table order.
    """

    key: str
    title: str
    note: str
    arms: list[ArmStats]

    def arm(self, label: str) -> ArmStats | None:
        """The arm with this label, if present."""
        for a in self.arms:
            if a.label == label:
                return a
        return None


def json_number(x: float) -> float | None:
    """A number for JSON: rounded to 6 places; None for NaN and infinities."""
    return None if x is None or not math.isfinite(x) else round(float(x), 6)


def fmt(x: float, digits: int = 2) -> str:
    """A number for a table: ``digits`` decimals, ``n/a`` for NaN and infinities."""
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def arm_numbers(rows: list[Any], curves: dict[int, np.ndarray]) -> tuple:
    """An arm's numbers from its finished trials' rows and best-fitness curves.

    Returns:
        (best, mean, initial best, curves, best distance, its game seconds, standing
        share, finished share, best statuses), empty or NaN without trials.
    """
    if not rows:
        empty = np.zeros(0)
        return empty, empty, empty, np.zeros((0, 0)), math.nan, math.nan, math.nan, math.nan, []
    s = [r.summary for r in rows]
    best = np.array([x["best_fitness"] for x in s], dtype=np.float64)
    mean = np.array([x["mean_fitness"] for x in s], dtype=np.float64)
    init = np.array([x["initial_best_fitness"] for x in s], dtype=np.float64)
    length = min(len(curves[r.id]) for r in rows)
    curve = np.stack([curves[r.id][:length] for r in rows]) if length else np.zeros((len(rows), 0))
    statuses = [str(x["best_status"]) for x in s]
    top = min(range(len(s)), key=lambda i: trial_race_key(s[i]))
    standing = float(np.mean([st == "timeout" for st in statuses]))
    finished = float(np.mean([st == "finished" for st in statuses]))
    return (
        best,
        mean,
        init,
        curve,
        float(s[top]["best_distance"]),
        float(s[top]["best_game_seconds"]),
        standing,
        finished,
        statuses,
    )


def trial_race_key(summary: dict[str, Any]) -> tuple[int, float, float]:
    """A trial's best gait's place in a race (:func:`totter.fitness.race_key`)."""
    return race_key(
        summary["best_status"] == "finished",
        summary["best_distance"],
        summary["best_game_seconds"],
    )


def welch(a: ArmStats, b: ArmStats) -> tuple[float, float]:
    """Welch's t statistic and two-sided p-value of the arms' final best fitness.

    Returns NaNs when either arm has fewer than two trials or both have zero variance.
    """
    from scipy import stats

    if a.trials < 2 or b.trials < 2:
        return math.nan, math.nan
    if np.std(a.best) == 0 and np.std(b.best) == 0:
        return math.nan, math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # near-identical samples
        res = stats.ttest_ind(a.best, b.best, equal_var=False)
    return float(res.statistic), float(res.pvalue)
