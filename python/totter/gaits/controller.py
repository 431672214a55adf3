"""Feedback controllers: a genome of real numbers, the weights of a policy run in the engine.

Unlike the paper's four representations, a controller is not a fixed sequence of inputs:
every ``decision_interval`` updates it reads the runner's state (the observation of
:mod:`totter.envs.observation`, computed natively) and chooses the keys. The policy runs
inside the engine's update loop (``totter._engine.run_policy_batch``), not in Python.

Genome layout (a plain list of floats; see the engine's ``policy`` module):

- gene 0: the clock gene ``g``; the observation's clock has a period of
  ``2 ** clamp(g, -2, 2)`` game seconds (0.25 to 4);
- linear (``hidden = 0``): ``W`` (4 x 85, row-major: one row per key Q, W, O, P), ``b`` (4);
  logits ``z = b + W x / sqrt(85)``;
- two-layer (``hidden = h``): ``W1`` (h x 85), ``b1`` (h), ``W2`` (4 x h), ``b2`` (4);
  ``z = b2 + W2 tanh(b1 + W1 x / sqrt(85)) / sqrt(h)``.

Key k is held while ``z_k > 0``; weights of unit size give logits of unit size. Defaults
(chosen on seeds 0-2 of ``benchmarks/controllers.py``): a decision every 3 updates (100 ms);
random genomes start near an open-loop oscillator with weak feedback: weights on the two clock
inputs from N(0, 6), every other weight and bias from N(0, 0.3), the clock gene from
N(0, 0.5). Evolution then tunes the rhythm and the feedback.

:meth:`Controller.decode` returns the masks the controller actually produces in a run from
spawn of ``horizon`` updates (1350 = 45 game seconds by default), cut at the update where the
game ends; a gait file of a controller therefore holds a ``schedule`` any tool can replay
(for ``horizon`` updates; past that, a looped replay is open loop and no longer the
controller).

The options (hidden units, decision interval, horizon) are not stored in a genome or gait
file: a registry name stands for one set of them, so changing a default changes what stored
genomes decode to (``load_gait`` then reports a schedule mismatch). Register a new name
instead.

Genomes are fixed-length real vectors, so the GA operators for them are the real-valued ones
(``"blend"`` and ``"two-point"`` crossover, ``"gaussian"`` mutation); the length-changing
operators of the paper do not apply.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from totter.errors import InputError
from totter.gaits.base import Genome, KeySchedule, Representation
from totter.units import DEFAULT_MAX_UPDATES, UPDATES_PER_SECOND

#: Updates of the decoded schedule (45 game seconds).
DEFAULT_HORIZON = DEFAULT_MAX_UPDATES
#: Entries in an observation (must equal the engine's ``OBS_DIM``).
OBS_DIM = 85


def n_params(hidden: int) -> int:
    """Genes of a controller genome with ``hidden`` tanh units (0: linear)."""
    if hidden == 0:
        return 1 + 4 * OBS_DIM + 4
    return 1 + hidden * OBS_DIM + hidden + 4 * hidden + 4


class Controller(Representation):
    """A feedback controller: the clock gene and the weights of a linear or tanh policy.

    Args:
        hidden: Hidden tanh units (0: linear policy).
        decision_interval: Updates each decision holds its keys for.
        horizon: Updates of the decoded schedule (the evaluation limit it is valid for).
        init_sd: Standard deviation of random weights.
        mutation_sd: Standard deviation of the ``"gaussian"`` mutation, per gene.
        cma_sigma0: Initial step size of the ``cma-es`` algorithm.
        clock_init_sd: Standard deviation of random weights on the clock inputs.

    Attributes:
        real_valued: True: genomes are fixed-length real vectors (the GA uses the
            real-valued operators).
        default_crossovers: The crossovers the GA uses for it unless told otherwise.
        default_mutations: The mutations the GA uses for it unless told otherwise.
    """

    name: ClassVar[str] = "controller"
    alphabet: ClassVar[tuple[str, ...]] = ()
    real_valued: ClassVar[bool] = True
    default_crossovers: ClassVar[tuple[str, ...]] = ("blend", "two-point")
    default_mutations: ClassVar[tuple[str, ...]] = ("gaussian",)
    #: Default hidden units of the class (subclasses change it).
    default_hidden: ClassVar[int] = 0

    def __init__(
        self,
        hidden: int | None = None,
        decision_interval: int = 3,
        horizon: int = DEFAULT_HORIZON,
        init_sd: float = 0.3,
        mutation_sd: float = 0.1,
        cma_sigma0: float = 0.5,
        clock_init_sd: float = 6.0,
    ) -> None:
        hidden = self.default_hidden if hidden is None else hidden
        for what, v, low in (
            ("hidden", hidden, 0),
            ("decision_interval", decision_interval, 1),
            ("horizon", horizon, 1),
        ):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise InputError(f"controller {what} must be an integer >= {low}, got {v!r}")
        for what, v in (
            ("init_sd", init_sd),
            ("mutation_sd", mutation_sd),
            ("cma_sigma0", cma_sigma0),
        ):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v < math.inf:
                raise InputError(f"controller {what} must be a positive number, got {v!r}")
        self.hidden = int(hidden)
        self.decision_interval = int(decision_interval)
        self.horizon = int(horizon)
        self.init_sd = float(init_sd)
        self.mutation_sd = float(mutation_sd)
        self.cma_sigma0 = float(cma_sigma0)
        if isinstance(clock_init_sd, bool) or not 0 <= clock_init_sd < math.inf:
            raise InputError(f"controller clock_init_sd must be >= 0, got {clock_init_sd!r}")
        self.clock_init_sd = float(clock_init_sd)
        self.length = n_params(self.hidden)
        self.min_length = self.max_length = self.length  # type: ignore[misc]

    # ----------------------------------------------------------------- genes
    def random_gene(self, rng: np.random.Generator) -> float:
        """A weight drawn from N(0, init_sd)."""
        return float(rng.normal(0.0, self.init_sd))

    def clock_weights(self) -> np.ndarray:
        """Gene indices of the first layer's weights on the two clock inputs."""
        rows = 4 if self.hidden == 0 else self.hidden
        base = 1 + OBS_DIM * np.arange(rows)
        return np.concatenate([base + OBS_DIM - 2, base + OBS_DIM - 1])

    def random(self, rng: np.random.Generator) -> Genome:
        """A random controller.

        The clock gene is drawn from N(0, 0.5), the weights on the clock inputs from
        N(0, clock_init_sd) and every other gene from N(0, init_sd).
        """
        genes = rng.normal(0.0, self.init_sd, size=self.length)
        genes[0] = rng.normal(0.0, 0.5)
        idx = self.clock_weights()
        genes[idx] = rng.normal(0.0, self.clock_init_sd, size=idx.size)
        return [float(x) for x in genes]

    def letter(self, gene: Any) -> str:
        """Controllers have no letters."""
        raise InputError("controller genes are real numbers, not letters")

    # ------------------------------------------------------------ validation
    def validate(self, genome: object) -> None:
        """Raise ValueError unless ``genome`` is a list of ``length`` finite floats."""
        if not isinstance(genome, list):
            raise InputError(f"a controller genome must be a list, got {type(genome).__name__}")
        if len(genome) != self.length:
            raise InputError(
                f"a controller genome with {self.hidden} hidden units has {self.length} genes, "
                f"got {len(genome)}"
            )
        for i, g in enumerate(genome):
            if isinstance(g, bool) or not isinstance(g, (float, int, np.floating)):
                raise InputError(f"gene {i} of a controller genome is {g!r}, not a number")
            if not math.isfinite(g):
                raise InputError(f"gene {i} of a controller genome is {g!r}, not finite")

    def to_json(self, genome: Genome) -> list:
        """The JSON form: the list of floats."""
        self.validate(genome)
        return [float(g) for g in genome]

    def from_json(self, obj: object) -> Genome:
        """Parse and validate a list of numbers."""
        if not isinstance(obj, list):
            raise InputError(f"a controller genome must be a list, got {type(obj).__name__}")
        self.validate(obj)
        return [float(g) for g in obj]

    # -------------------------------------------------------------- decoding
    def params(self, genomes: list[Genome]) -> np.ndarray:
        """The (n, genes) float64 parameter array of validated genomes."""
        for g in genomes:
            self.validate(g)
        return np.asarray(genomes, dtype=np.float64).reshape(len(genomes), self.length)

    def run(
        self,
        genomes: list[Genome],
        max_updates: int,
        *,
        record_masks: bool = False,
        threads: int | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """Run controllers natively from spawn (one batched, threaded engine call).

        Returns:
            ``(status codes 0 fallen / 1 finished / 2 timeout, end updates, distances,
            game seconds, (n, max_updates) masks held or None)``.
        """
        from totter import _engine

        if int(_engine.OBS_DIM) != OBS_DIM:  # pragma: no cover - guards a rebuilt engine
            raise RuntimeError("the engine's observation size changed; update OBS_DIM")
        return _engine.run_policy_batch(
            self.params(genomes),
            self.hidden,
            int(max_updates),
            self.decision_interval,
            bool(record_masks),
            threads,
        )

    def decode(self, genome: Genome) -> KeySchedule:
        """The masks the controller holds in a run of ``horizon`` updates (to its end)."""
        self.validate(genome)
        _, updates, _, _, masks = self.run([genome], self.horizon, record_masks=True, threads=1)
        assert masks is not None
        return KeySchedule(masks[0, : int(updates[0])])

    def clock_period_seconds(self, genome: Genome) -> float:
        """The clock period of a genome, in game seconds (for the environment's option)."""
        from totter import _engine

        return float(_engine.policy_clock_period(float(genome[0]))) / UPDATES_PER_SECOND

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(hidden={self.hidden}, "
            f"decision_interval={self.decision_interval}, horizon={self.horizon})"
        )


class MLPController(Controller):
    """A controller with 8 hidden tanh units (``"controller-mlp"``)."""

    name: ClassVar[str] = "controller-mlp"
    default_hidden: ClassVar[int] = 8
