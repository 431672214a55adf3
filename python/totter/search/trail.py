"""The beam's trail: snapshots of it once a game second, to back up to when it stalls.

A beam commits to one lineage early, and some lineages stall (most often hung on the
hurdle at 50 m) where others run on. The game is exact and deterministic, so the search
can return to where the beam stood some metres back and choose again. A snapshot holds
only keys (every game in the beam stands at the same update, so the keys form a
matrix); the games come back by replaying them from spawn, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from totter.errors import InputError
from totter.game import UPDATES_PER_SECOND, Game
from totter.search.base import Node
from totter.search.engine import SearchEngine


@dataclass(frozen=True)
class Snapshot:
    """The beam at one update: every game's keys (n, updates), strides and the lead's metres."""

    keys: np.ndarray
    strides: np.ndarray
    distance: float

    @property
    def updates(self) -> int:
        """The update every game of the snapshot stands at."""
        return int(self.keys.shape[1])


class Trail:
    """Snapshots of the beam, one per game second, over the last ``keep_seconds``."""

    def __init__(self, keep_seconds: float) -> None:
        self.keep_updates = round(keep_seconds * UPDATES_PER_SECOND)
        self.snapshots: list[Snapshot] = []

    def record(self, beam: list[Node], strides: list[int]) -> None:
        """Keeps the beam if a game second has begun since the last snapshot."""
        updates = beam[0].updates
        if self.snapshots and (
            updates // UPDATES_PER_SECOND <= self.snapshots[-1].updates // UPDATES_PER_SECOND
        ):
            return
        keys = np.stack([n.keys for n in beam])
        self.snapshots.append(
            Snapshot(keys, np.asarray(strides, np.int64), float(beam[0].game.distance))
        )
        while self.snapshots[0].updates < updates - self.keep_updates:
            self.snapshots.pop(0)

    def gained(self, updates: int, distance: float, seconds: float) -> float | None:
        """Metres the lead gained over the last ``seconds`` (None: not that long kept)."""
        since = updates - round(seconds * UPDATES_PER_SECOND)
        past = [s for s in self.snapshots if s.updates <= since]
        return None if not past else distance - past[-1].distance

    def back(self, distance: float, metres: float) -> Snapshot:
        """The latest snapshot at least ``metres`` behind ``distance`` (else the oldest).

        The snapshots after it are dropped.
        """
        behind = [i for i, s in enumerate(self.snapshots) if s.distance <= distance - metres]
        i = behind[-1] if behind else 0
        del self.snapshots[i + 1 :]
        return self.snapshots[i]

    @staticmethod
    def restore(snapshot: Snapshot, engine: SearchEngine, spawn: Game) -> list[Node]:
        """The snapshot's games, replayed from ``spawn`` through their keys."""
        games = engine.run(
            [spawn], snapshot.keys, np.zeros(len(snapshot.keys), np.int64), states=True
        )
        assert games.games is not None
        return [Node(g, k.copy()) for g, k in zip(games.games, snapshot.keys, strict=True)]

    # --- checkpoints -----------------------------------------------------------------

    def pack(self) -> dict[str, np.ndarray]:
        """The snapshots as arrays (keys flattened; shapes and lead metres beside)."""
        s = self.snapshots
        return {
            "trail_shapes": np.array([x.keys.shape for x in s], np.int64).reshape(-1, 2),
            "trail_distances": np.array([x.distance for x in s], np.float64),
            "trail_keys": np.concatenate([x.keys.ravel() for x in s]).astype(np.uint8)
            if s
            else np.zeros(0, np.uint8),
            "trail_strides": np.concatenate([x.strides for x in s]).astype(np.int64)
            if s
            else np.zeros(0, np.int64),
        }

    def unpack(self, arrays: dict[str, np.ndarray]) -> None:
        """Restores what :meth:`pack` gave (ValueError when the arrays disagree)."""
        shapes = np.asarray(arrays["trail_shapes"], np.int64).reshape(-1, 2)
        distances = np.asarray(arrays["trail_distances"], np.float64)
        keys = np.asarray(arrays["trail_keys"], np.uint8)
        strides = np.asarray(arrays["trail_strides"], np.int64)
        sizes = shapes[:, 0] * shapes[:, 1]
        if (
            len(distances) != len(shapes)
            or sizes.sum() != len(keys)
            or shapes[:, 0].sum() != len(strides)
            or np.any(shapes < 0)
        ):
            raise InputError("the beam's trail is damaged")
        snapshots, k0, s0 = [], 0, 0
        for (n, u), d in zip(shapes.tolist(), distances.tolist(), strict=True):
            snapshots.append(
                Snapshot(keys[k0 : k0 + n * u].reshape(n, u).copy(), strides[s0 : s0 + n].copy(), d)
            )
            k0, s0 = k0 + n * u, s0 + n
        self.snapshots = snapshots
