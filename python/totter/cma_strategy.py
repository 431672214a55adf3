"""CMA-ES (the ``cma`` package) set up the way Totter runs it, for the GA and the policies.

Every normal draw comes from a numpy generator the caller owns (so a run is its seed's,
and the strategy pickles with its generator), nothing is printed or logged, and no
stopping rule fires: the caller's budget ends the search. The package is optional (the
``gym`` extra); :func:`import_cma` names what needed it when it is missing.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def import_cma(needed_by: str, error: type[Exception] = ImportError) -> Any:
    """The ``cma`` module; ``error`` naming ``needed_by`` and the install when it is missing."""
    try:
        import cma
    except ImportError:  # pragma: no cover - depends on the environment
        raise error(
            f"{needed_by} needs the cma package: pip install 'totter[gym]' (or pip install cma)"
        ) from None
    return cma


class NormalDraws:
    """CMA-ES's ``randn`` from a numpy generator (a class, so that a strategy pickles)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, *shape: int) -> np.ndarray:
        """Standard normal draws of this shape."""
        return self.rng.standard_normal(shape)


def cma_strategy(
    x0: np.ndarray,
    sigma0: float,
    popsize: int,
    rng: np.random.Generator,
    diagonal: bool,
    needed_by: str,
    error: type[Exception] = ImportError,
) -> Any:
    """A ``cma.CMAEvolutionStrategy`` at ``x0`` drawing from ``rng``, quiet, never stopping.

    ``diagonal``: a diagonal covariance (cheap in many dimensions).
    """
    cma = import_cma(needed_by, error)
    return cma.CMAEvolutionStrategy(
        np.asarray(x0, np.float64),
        sigma0,
        {
            "popsize": popsize,
            "randn": NormalDraws(rng),
            "seed": float("nan"),
            "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0,
            "CMA_diagonal": diagonal,
            "tolfun": 0.0,
            "tolx": 0.0,
            "tolfunhist": 0.0,
            "tolstagnation": 10**9,
        },
    )
