"""A search's continuations on Dask workers (the search's other :class:`SearchEngine`).

Rows are split into chunks over the cluster's task slots; the games travel as bytes, each
beside its start (``pre_click_updates``, which its bytes do not hold). The results are the
same as :class:`~totter.search.engine.LocalEngine`'s for the same rows, so a search's run
does not depend on where its work went.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from totter.distributed.cluster import worker_slots
from totter.game import ContinueResult, Game, continue_games
from totter.search.engine import LocalEngine, SearchEngine


def _continue_chunk(
    game_bytes: list[tuple[bytes, int]],
    keys: np.ndarray,
    starts: np.ndarray,
    lengths: np.ndarray,
    states: bool,
    features: bool,
) -> tuple:
    """One Dask task: the games travel as bytes, and so do the games it returns."""
    games = [Game.from_bytes(b, pre) for b, pre in game_bytes]
    r = continue_games(
        games, keys, starts=starts, lengths=lengths, threads=1, states=states, features=features
    )
    kept = None if r.games is None else [(g.to_bytes(), g.pre_click_updates) for g in r.games]
    return r.status, r.updates, r.distance, r.game_seconds, kept, r.features


class DaskEngine(SearchEngine):
    """Rows split into chunks over the task slots of a Dask cluster.

    Args:
        client: A ``distributed.Client``.
        rows_per_task: Rows sent to one task at least (smaller batches run here).
        remote_only: Send even a batch of one task to the cluster (by default one task's
            worth runs here, where it costs no round trip); for timing the workers alone.
    """

    def __init__(self, client: Any, rows_per_task: int = 64, remote_only: bool = False) -> None:
        super().__init__()
        self.client = client
        self.rows_per_task = rows_per_task
        self.remote_only = remote_only
        self._local = LocalEngine()

    def _continue(self, games, keys, starts, lengths, states, features) -> ContinueResult:
        n = len(keys)
        tasks = min(worker_slots(self.client), max(1, n // self.rows_per_task))
        if tasks <= 1 and not (self.remote_only and n):
            return self._local._continue(games, keys, starts, lengths, states, features)
        futures = []
        for rows in np.array_split(np.arange(n), tasks):
            used = np.unique(starts[rows])
            local = np.searchsorted(used, starts[rows])
            payload = [(games[i].to_bytes(), games[i].pre_click_updates) for i in used]
            futures.append(
                self.client.submit(
                    _continue_chunk,
                    payload,
                    keys[rows],
                    local,
                    lengths[rows],
                    states,
                    features,
                    pure=False,
                )
            )
        parts = self.client.gather(futures)
        kept = [Game.from_bytes(b, pre) for p in parts for b, pre in p[4]] if states else None
        return ContinueResult(
            status=np.concatenate([p[0] for p in parts]),
            updates=np.concatenate([p[1] for p in parts]),
            distance=np.concatenate([p[2] for p in parts]),
            game_seconds=np.concatenate([p[3] for p in parts]),
            games=kept,
            features=np.concatenate([p[5] for p in parts]) if features else None,
        )
