"""Supervised fitting of a policy to labelled states (imitation and DAgger's aggregate).

Each key is a binary decision, so the loss is the logistic loss of the four logits against
the keys the teacher held, weighted per sample; Adam over minibatches drawn from the
caller's generator. The input standardisation (the network's offset and scale) is set
from the data before the first epoch. NumPy only, so it runs wherever the package does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from totter.errors import InputError
from totter.policy.network import FEATURES, OUTPUT_BITS, PolicyNet


def key_targets(masks: np.ndarray) -> np.ndarray:
    """(n, 4) float 0/1 targets (Q, W, O, P) of (n,) key masks."""
    m = np.asarray(masks, np.uint8).reshape(-1, 1)
    return ((m & OUTPUT_BITS) > 0).astype(np.float64)


@dataclass(frozen=True)
class FitSettings:
    """How :func:`fit` trains.

    Attributes:
        epochs: Passes over the data.
        batch: Samples per Adam step.
        learning_rate: Adam's step size.
        weight_decay: L2 penalty per weight (not on biases).
    """

    epochs: int = 30
    batch: int = 256
    learning_rate: float = 2e-3
    weight_decay: float = 1e-5

    def validate(self) -> None:
        """Raise :class:`InputError` for settings that cannot train."""
        if self.epochs < 0 or self.batch < 1:
            raise InputError("fit needs epochs >= 0 and batch >= 1")
        if not self.learning_rate > 0 or self.weight_decay < 0:
            raise InputError("fit needs a positive learning rate and a weight decay >= 0")


def standardise(policy: PolicyNet, features: np.ndarray) -> None:
    """Set the policy's input offset and scale from the features' mean and spread."""
    x = np.asarray(features, np.float64)
    policy.offset[:] = x.mean(axis=0)
    policy.scale[:] = 1.0 / (x.std(axis=0) + 1e-2)


def _loss_and_grads(
    policy: PolicyNet, x: np.ndarray, y: np.ndarray, w: np.ndarray, decay: float
) -> tuple[float, list[tuple[np.ndarray, np.ndarray]]]:
    layers = policy.layers()
    acts = [(x - policy.offset) * policy.scale]
    for i, (wt, b) in enumerate(layers):
        z = acts[-1] @ wt.T + b
        acts.append(np.tanh(z) if i + 1 < len(layers) else z)
    z = acts[-1]
    # Logistic loss, stable: softplus(z) - y z.
    loss_each = np.logaddexp(0.0, z) - y * z
    total = float((loss_each.sum(axis=1) * w).sum() / w.sum())
    delta = (1.0 / (1.0 + np.exp(-z)) - y) * (w / w.sum())[:, None]
    grads: list[tuple[np.ndarray, np.ndarray]] = []
    for i in range(len(layers) - 1, -1, -1):
        wt, _ = layers[i]
        gw = delta.T @ acts[i] + decay * wt
        gb = delta.sum(axis=0)
        grads.append((gw, gb))
        if i:
            delta = (delta @ wt) * (1.0 - acts[i] ** 2)
    grads.reverse()
    return total, grads


def fit(
    policy: PolicyNet,
    features: np.ndarray,
    masks: np.ndarray,
    rng: np.random.Generator,
    settings: FitSettings = FitSettings(),
    weights: np.ndarray | None = None,
    restandardise: bool = True,
) -> float:
    """Train ``policy`` in place to press ``masks`` at ``features``; returns the last loss.

    Args:
        policy: The policy (its parameters change).
        features: (n, FEATURES) inputs.
        masks: (n,) the teacher's key masks.
        rng: The generator that orders the minibatches.
        settings: Epochs, batch, learning rate, weight decay.
        weights: (n,) sample weights (default: all 1).
        restandardise: Set the input offset and scale from ``features`` first.

    Raises:
        InputError: For mismatched or empty data.
    """
    settings.validate()
    x = np.asarray(features, np.float64)
    if x.ndim != 2 or x.shape[1] != FEATURES or len(x) == 0:
        raise InputError(f"features must be (n > 0, {FEATURES}), got {x.shape}")
    y = key_targets(masks)
    if len(y) != len(x):
        raise InputError(f"{len(x)} feature rows for {len(y)} masks")
    w = np.ones(len(x)) if weights is None else np.asarray(weights, np.float64)
    if w.shape != (len(x),) or np.any(w < 0) or not np.all(np.isfinite(w)):
        raise InputError("weights must be one finite number >= 0 per sample")
    if restandardise:
        standardise(policy, x)
    params = [p for layer in policy.layers() for p in layer]
    m = [np.zeros_like(p) for p in params]
    v = [np.zeros_like(p) for p in params]
    beta1, beta2, eps = 0.9, 0.999, 1e-8
    step, loss = 0, float("nan")
    for _ in range(settings.epochs):
        order = rng.permutation(len(x))
        for at in range(0, len(x), settings.batch):
            idx = order[at : at + settings.batch]
            if w[idx].sum() <= 0:
                continue
            loss, grads = _loss_and_grads(policy, x[idx], y[idx], w[idx], settings.weight_decay)
            step += 1
            flat = [g for pair in grads for g in pair]
            for p, g, mi, vi in zip(params, flat, m, v, strict=True):
                mi *= beta1
                mi += (1 - beta1) * g
                vi *= beta2
                vi += (1 - beta2) * g * g
                mhat = mi / (1 - beta1**step)
                vhat = vi / (1 - beta2**step)
                p -= settings.learning_rate * mhat / (np.sqrt(vhat) + eps)
    return loss


def agreement(policy: PolicyNet, features: np.ndarray, masks: np.ndarray) -> float:
    """The share of samples whose every key the policy presses as the teacher did."""
    return float(np.mean(policy.masks(features) == np.asarray(masks, np.uint8)))
