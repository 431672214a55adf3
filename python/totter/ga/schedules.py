"""Dynamic parameter control over the evaluation budget.

Time is counted in evaluations: ``t`` is the number of budget evaluations used when
a step's children are made (the initial population's evaluations included, seeding
evaluations only when they count toward the budget), and ``T`` is the budget. So
``t / T`` runs from about 0 at the first step to about 1 at the last.

- Dynamic mutation, the paper's m(t) = 1 - 0.85 t / T: :data:`DYNAMIC_MUTATION`
  (1.0 at t = 0, 0.575 at T/2, 0.15 at T).
- Dynamic replacement exponent, the paper's alpha(t) = 0.5 + 1.5 t / T:
  :data:`DYNAMIC_ALPHA` (0.5, 1.25, 2.0), used by :func:`replacement_probabilities`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from totter.errors import InputError


@dataclass(frozen=True)
class LinearSchedule:
    """A value moving linearly from ``start`` (t = 0) to ``end`` (t = T).

    ``t`` is clipped to [0, T].
    """

    start: float
    end: float

    def __post_init__(self) -> None:
        for name in ("start", "end"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"schedule {name} must be a finite number, got {v!r}")

    def __call__(self, t: float, horizon: float) -> float:
        """The value at time ``t`` of horizon ``T`` (both in evaluations, T > 0)."""
        if not horizon > 0:
            raise InputError(f"the schedule horizon T must be positive, got {horizon!r}")
        frac = min(1.0, max(0.0, float(t) / float(horizon)))
        return self.start + (self.end - self.start) * frac


#: The paper's dynamic mutation probability m(t) = 1 - 0.85 t / T.
DYNAMIC_MUTATION = LinearSchedule(1.0, 0.15)
#: The paper's dynamic replacement exponent alpha(t) = 0.5 + 1.5 t / T.
DYNAMIC_ALPHA = LinearSchedule(0.5, 2.0)


def dynamic_mutation_rate(t: float, horizon: float) -> float:
    """m(t) = 1 - 0.85 t / T."""
    return DYNAMIC_MUTATION(t, horizon)


def replacement_exponent(t: float, horizon: float) -> float:
    """alpha(t) = 0.5 + 1.5 t / T."""
    return DYNAMIC_ALPHA(t, horizon)


def replacement_probabilities(fitness: np.ndarray, alpha: float) -> np.ndarray:
    """The paper's replacement distribution: P_r(x) proportional to (1 - f_x / F)^alpha.

    F is the population's total fitness. Edge cases (the paper's fitness is normally
    >= 0): if any fitness is negative, all are first shifted so the worst is 0; if F is
    then 0 (all equal to the worst) or every weight is 0, the choice is uniform. Bases
    below 0 cannot occur after the shift (f_x <= F) and are clipped for safety.

    Args:
        fitness: The population's fitness values.
        alpha: The exponent alpha(t).

    Returns:
        Probabilities summing to 1, higher for less fit individuals.
    """
    f = np.asarray(fitness, dtype=np.float64)
    if f.size == 0:
        raise InputError("empty population")
    if not np.all(np.isfinite(f)):
        raise InputError("fitness values must be finite")
    if f.min() < 0:
        f = f - f.min()
    total = f.sum()
    if not total > 0:
        return np.full(f.size, 1.0 / f.size)
    w = np.clip(1.0 - f / total, 0.0, None) ** float(alpha)
    s = w.sum()
    if not s > 0:
        return np.full(f.size, 1.0 / f.size)
    return w / s
