"""A learned closed-loop policy: an MLP over the runner's state and the clock, and its file.

The network reads :data:`FEATURES` numbers, computed natively every ``interval`` updates:
the observation of :mod:`totter.envs.observation` (85 numbers, its clock of ``period``
updates), the game's time (updates / 1500) and the torso's x (world units / 1000, about
the fraction of the race run, so that it knows when the hurdle comes). It sees them
standardised (``(x - offset) * scale``), then ``tanh`` hidden layers, then four logits
(Q, W, O, P); a key is held while its logit is above 0. The engine runs it
(``totter._engine.run_pilot_batch``); :meth:`PolicyNet.logits` is the same function in
NumPy, for training.

A policy file is JSON: ``{"format": "totter-policy/1", "hidden": [...], "interval": d,
"period": p, "params": [...], "training": {...}}``; ``params`` is the one vector the
engine reads (offset, scale, then each layer's row-major weights and biases).
"""

from __future__ import annotations

import itertools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from totter import _engine
from totter.atomic import write_text
from totter.errors import InputError
from totter.game import Game

#: The file format's name and version.
POLICY_FORMAT = "totter-policy/1"
#: Inputs of the network.
FEATURES: int = int(_engine.LEARNED_FEATURES)
#: Keys of the four outputs, in order (Q, W, O, P).
OUTPUT_BITS = np.array([8, 4, 2, 1], dtype=np.uint8)


def n_params(hidden: tuple[int, ...]) -> int:
    """Parameters of a network with these hidden layer sizes (offset and scale included)."""
    return int(_engine.learned_policy_n_params(list(hidden)))


def _check_shape(hidden: object, interval: object, period: object) -> None:
    if not isinstance(hidden, (list, tuple)) or not all(
        isinstance(h, int) and not isinstance(h, bool) and 1 <= h <= 4096 for h in hidden
    ):
        raise InputError(f"hidden must be a list of layer sizes in 1..4096, got {hidden!r}")
    if isinstance(interval, bool) or not isinstance(interval, int) or not 1 <= interval <= 30:
        raise InputError(f"interval must be an integer in 1..30 updates, got {interval!r}")
    if (
        isinstance(period, bool)
        or not isinstance(period, (int, float))
        or not math.isfinite(period)
        or not 1 <= period <= 3000
    ):
        raise InputError(f"period must be a number of updates in 1..3000, got {period!r}")


@dataclass
class PolicyNet:
    """A learned policy: its shape and its parameter vector.

    Attributes:
        hidden: Hidden layer sizes (``tanh``).
        interval: Updates each decision holds its keys for.
        period: The observation clock's period, in updates.
        params: float64 (``n_params(hidden)``,): offset, scale, then the layers.
        training: What made it (free-form, stored in the file).
    """

    hidden: tuple[int, ...]
    interval: int
    period: float
    params: np.ndarray
    training: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _check_shape(self.hidden, self.interval, self.period)
        self.hidden = tuple(self.hidden)
        p = np.asarray(self.params, dtype=np.float64)
        if p.shape != (n_params(self.hidden),):
            raise InputError(
                f"a policy with hidden layers {list(self.hidden)} has "
                f"{n_params(self.hidden)} parameters, got shape {p.shape}"
            )
        if not np.all(np.isfinite(p)):
            raise InputError("policy parameters must be finite numbers")
        self.params = p

    @classmethod
    def random(
        cls,
        hidden: tuple[int, ...],
        rng: np.random.Generator,
        interval: int = 3,
        period: float = 30.0,
    ) -> PolicyNet:
        """Random weights (scaled by fan-in), offset 0 and scale 1."""
        sizes = [FEATURES, *hidden, 4]
        parts = [np.zeros(FEATURES), np.ones(FEATURES)]
        for n_in, n_out in itertools.pairwise(sizes):
            parts.append(rng.normal(0.0, 1.0 / math.sqrt(n_in), n_out * n_in))
            parts.append(np.zeros(n_out))
        return cls(tuple(hidden), interval, float(period), np.concatenate(parts))

    def layers(self, params: np.ndarray | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
        """(weights (out, in), biases (out,)) per layer, views into ``params``."""
        p = self.params if params is None else params
        sizes = [FEATURES, *self.hidden, 4]
        at = 2 * FEATURES
        out = []
        for n_in, n_out in itertools.pairwise(sizes):
            w = p[at : at + n_in * n_out].reshape(n_out, n_in)
            at += n_in * n_out
            out.append((w, p[at : at + n_out]))
            at += n_out
        return out

    @property
    def offset(self) -> np.ndarray:
        """The input offset (a view)."""
        return self.params[:FEATURES]

    @property
    def scale(self) -> np.ndarray:
        """The input scale (a view)."""
        return self.params[FEATURES : 2 * FEATURES]

    def logits(self, features: np.ndarray) -> np.ndarray:
        """(n, 4) logits for (n, FEATURES) features (NumPy; the engine's function)."""
        a = (np.asarray(features, np.float64) - self.offset) * self.scale
        layers = self.layers()
        for i, (w, b) in enumerate(layers):
            a = a @ w.T + b
            if i + 1 < len(layers):
                a = np.tanh(a)
        return a

    def act(self, game: Game) -> int:
        """The key mask the policy presses in ``game``'s state; hold it :attr:`interval` updates.

        The decision is the engine's own, the same bits as in the policy's native runs.
        """
        return int(
            _engine.learned_policy_act(self.params, list(self.hidden), self.period, game._native)
        )

    def features(self, game: Game) -> np.ndarray:
        """The (FEATURES,) inputs the policy sees in ``game``'s state."""
        return _engine.learned_features(game._native, self.period)

    def masks(self, features: np.ndarray) -> np.ndarray:
        """(n,) key masks for (n, FEATURES) features."""
        held = self.logits(features) > 0
        return (held * OUTPUT_BITS).sum(axis=1).astype(np.uint8)

    def to_json(self) -> dict[str, Any]:
        """The file's JSON object."""
        return {
            "format": POLICY_FORMAT,
            "hidden": list(self.hidden),
            "interval": self.interval,
            "period": self.period,
            "params": [float(v) for v in self.params],
            "training": self.training,
        }


def save_policy(policy: PolicyNet, path: str | os.PathLike[str]) -> Path:
    """Write a policy file (atomically: a reader never sees half a file)."""
    p = Path(path)
    write_text(p, json.dumps(policy.to_json(), indent=1) + "\n")
    return p


def is_policy_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a JSON file whose ``format`` says it holds a policy.

    Anything else (a gait file, a file that is not JSON, no file) is False: the caller's
    own loader then names the problem.
    """
    try:
        with open(path, encoding="utf-8") as f:
            obj = json.load(f)
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        return False
    return isinstance(obj, dict) and obj.get("format") == POLICY_FORMAT


def load_policy(path: str | os.PathLike[str]) -> PolicyNet:
    """Read and check a policy file written by :func:`save_policy`.

    Raises:
        FileNotFoundError: If there is no file.
        InputError: If it is not a valid policy file (the message names the problem).
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no policy file at {p}")
    try:
        obj = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise InputError(f"{p} is not valid JSON: {exc}") from None
    return policy_from_object(obj, p)


def policy_from_object(obj: object, where: str | os.PathLike[str]) -> PolicyNet:
    """Check a parsed policy file (as :func:`load_policy`); ``where`` names it.

    Raises:
        InputError: If it is not a valid policy (the message names the problem).
    """
    p = where
    if not isinstance(obj, dict) or obj.get("format") != POLICY_FORMAT:
        raise InputError(f"{p}: not a policy file (its format must be {POLICY_FORMAT!r})")
    for key in ("hidden", "interval", "period", "params"):
        if key not in obj:
            raise InputError(f"{p}: missing key {key!r}")
    params = obj["params"]
    if not isinstance(params, list) or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in params
    ):
        raise InputError(f"{p}: params must be a list of numbers")
    training = obj.get("training", {})
    if not isinstance(training, dict):
        raise InputError(f"{p}: training must be an object")
    try:
        return PolicyNet(
            obj["hidden"],
            obj["interval"],
            obj["period"],
            np.asarray(params, dtype=np.float64),
            training,
        )
    except InputError as exc:
        raise InputError(f"{p}: {exc}") from None
