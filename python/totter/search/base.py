"""What every search method shares: nodes, runs, best-so-far and checkpoint packing.

A node is a game and the keys that led to it; a run is a whole schedule from spawn.

A method subclasses :class:`Search` and implements :meth:`Search._step` (one iteration
through a :class:`~totter.search.engine.SearchEngine`) and the packing of its own state.
The public surface is :meth:`Search.step`, :attr:`Search.done`, :attr:`Search.best` and
:meth:`Search.progress`; the runner drives it and never looks inside.
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np

from totter.errors import InputError
from totter.game import MAX_UPDATES_LIMIT, Game, rollout
from totter.search.config import SearchConfig
from totter.search.engine import SearchEngine
from totter.units import UPDATES_PER_SECOND


@dataclass(frozen=True)
class Node:
    """A game part-way through a run and every key pressed since spawn."""

    game: Game
    keys: np.ndarray

    @property
    def updates(self) -> int:
        """Updates played since spawn."""
        return int(self.game.updates)


@dataclass(frozen=True)
class Run:
    """A whole, non-looping key schedule from spawn, and how it ends on the engine.

    Attributes:
        keys: uint8, one mask per update, from spawn to the finish (or as far as the
            search got).
        status: ``"finished"``, ``"fallen"`` or ``"running"`` (not ended) after the keys.
        updates: Updates the run lasts (the finish update when finished).
        distance: The game's score there (metres).
        pre_click_updates: Its start: updates the game ran before its first click (see
            :class:`totter.game.Game`); the same keys from another start are another run.
    """

    keys: np.ndarray
    status: str
    updates: int
    distance: float
    pre_click_updates: int = 0

    @property
    def finished(self) -> bool:
        """Whether the run finishes 100 m."""
        return self.status == "finished"

    @property
    def finish_seconds(self) -> float | None:
        """Game seconds at the finish (updates / 30), or None."""
        return self.updates / UPDATES_PER_SECOND if self.finished else None

    def better_than(self, other: Run | None) -> bool:
        """Whether this run ranks above ``other``.

        Finished beats unfinished; then fewer updates (finished), or more metres and
        then more updates (unfinished).
        """
        if other is None:
            return True
        if self.finished != other.finished:
            return self.finished
        if self.finished:
            return self.updates < other.updates
        return (self.distance, self.updates) > (other.distance, other.updates)

    def verify(self) -> Run:
        """The run replayed from its start on the engine (a check that it is what it says)."""
        r = rollout(
            self.keys[None, :],
            max(1, len(self.keys)),
            loop=False,
            pre_click_updates=self.pre_click_updates,
        )
        status = str(r.status[0])
        return Run(
            keys=self.keys[: int(r.updates[0])],
            status="running" if status == "timeout" else status,
            updates=int(r.updates[0]),
            distance=float(r.distance[0]),
            pre_click_updates=self.pre_click_updates,
        )

    @staticmethod
    def played(keys: np.ndarray, pre_click_updates: int = 0) -> Run:
        """The run these keys make from that start, as the engine plays them."""
        k = np.asarray(keys, np.uint8)
        return Run(k, "running", k.size, 0.0, pre_click_updates).verify()

    @staticmethod
    def of(node: Node) -> Run:
        """The run that led to ``node`` (from the start its game reports)."""
        g = node.game
        keys = node.keys[: g.updates].copy()
        return Run(keys, g.status, g.updates, float(g.distance), g.pre_click_updates)


class Search(ABC):
    """One search in progress.

    Args:
        config: The search's settings.
        rng: Its random generator (the only source of randomness).
    """

    #: The method's registry name (:mod:`totter.search.registry`).
    name: str = ""
    #: Its settings dataclass (``SearchConfig.params``; ``--param`` fills it in).
    settings: type
    #: Whether it ends by itself at its first finish: a search of it then goes on
    #: (wider beams, a polish) unless told ``first`` (:mod:`totter.search.anytime`).
    first_finish: bool = False

    def __init__(self, config: SearchConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.params = config.params
        self.rng = rng
        self.steps = 0
        self.best: Run | None = None
        self.done = False
        #: A run the search was given to improve on (a polish's): only a better one
        #: is worth writing.
        self.given: Run | None = None

    def start_node(self) -> Node:
        """Where the search begins: spawn, played through ``config.start_keys``.

        Raises:
            ValueError: If the game ends during the start keys.
        """
        game = self.config.spawn()
        keys = np.asarray(self.config.start_keys, np.uint8)
        for m in keys:
            game.step(int(m))
            if game.ended:
                raise InputError(
                    f"the start keys end the game at update {game.updates} ({game.status})"
                )
        return Node(game, keys)

    def played(self, keys: np.ndarray) -> Run:
        """The run these keys make from the search's start (:meth:`Run.played`)."""
        return Run.played(keys, self.config.pre_click_updates)

    def unpack(self, prefix: str, arrays: dict[str, np.ndarray]) -> list[Node]:
        """The nodes a checkpoint holds (:func:`unpack_nodes`), from the search's start."""
        return unpack_nodes(prefix, arrays, self.config.pre_click_updates)

    def step(self, engine: SearchEngine) -> None:
        """One iteration; sets :attr:`done` when the search has nothing left to do."""
        if self.done:
            return
        self._step(engine)
        self.steps += 1

    @abstractmethod
    def _step(self, engine: SearchEngine) -> None: ...

    @abstractmethod
    def progress(self) -> tuple[float, float]:
        """(metres reached, game seconds there) of the search's lead game."""

    def _offer(self, run: Run) -> None:
        if run.better_than(self.best):
            self.best = run

    # --- checkpoints -----------------------------------------------------------------

    def state_arrays(self) -> dict[str, np.ndarray]:
        """Everything needed to go on exactly from here, as named arrays."""
        meta = {
            "steps": self.steps,
            "done": self.done,
            "rng": self.rng.bit_generator.state,
        }
        arrays = {"meta": _text(json.dumps(meta, default=_json_int))}
        if self.best is not None:
            arrays["best_keys"] = self.best.keys
            arrays["best_info"] = _text(
                json.dumps(
                    {
                        "status": self.best.status,
                        "updates": self.best.updates,
                        "distance": self.best.distance,
                    }
                )
            )
        arrays.update(self._state_arrays())
        return arrays

    def load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """Restores what :meth:`state_arrays` gave (raises ValueError on a bad one).

        Every field is checked, and the stored best run is replayed from spawn: a
        checkpoint's claims about it (finished, where, when) are trusted only if the
        engine reproduces them.
        """
        try:
            meta = json.loads(_untext(arrays["meta"]))
            if not isinstance(meta, dict):
                raise InputError("its meta is not a table")
            self.steps = _whole(meta.get("steps"), "steps")
            if not isinstance(meta.get("done"), bool):
                raise InputError(f"done must be true or false, got {meta.get('done')!r}")
            self.done = meta["done"]
            self.rng.bit_generator.state = meta["rng"]
            if "best_info" in arrays:
                info = json.loads(_untext(arrays["best_info"]))
                start = self.config.pre_click_updates
                self.best = _replayed(arrays["best_keys"], info, start)
            self._load_state_arrays(arrays)
        except (KeyError, TypeError, ValueError, OverflowError, IndexError) as exc:
            what = f"{type(exc).__name__} {exc}" if isinstance(exc, KeyError) else str(exc)
            raise InputError(f"the checkpoint's search state is unreadable ({what})") from None

    @abstractmethod
    def _state_arrays(self) -> dict[str, np.ndarray]: ...

    @abstractmethod
    def _load_state_arrays(self, arrays: dict[str, np.ndarray]) -> None: ...


def pack_nodes(prefix: str, nodes: list[Node]) -> dict[str, np.ndarray]:
    """Nodes as four arrays: game bytes and keys, each concatenated, with offsets."""
    blobs = [n.game.to_bytes() for n in nodes]
    return {
        f"{prefix}_games": np.frombuffer(b"".join(blobs), np.uint8).copy(),
        f"{prefix}_game_ends": np.cumsum([len(b) for b in blobs], dtype=np.int64),
        f"{prefix}_keys": np.concatenate([n.keys for n in nodes]).astype(np.uint8)
        if nodes
        else np.zeros(0, np.uint8),
        f"{prefix}_key_ends": np.cumsum([len(n.keys) for n in nodes], dtype=np.int64),
    }


def unpack_nodes(prefix: str, arrays: dict[str, np.ndarray], pre_click_updates: int) -> list[Node]:
    """The nodes :func:`pack_nodes` packed (ValueError for damaged state).

    A game's bytes hold the effect of its start but not its count: ``pre_click_updates``
    (the search's start) is what each restored game reports.
    """
    games, game_ends = arrays[f"{prefix}_games"], arrays[f"{prefix}_game_ends"]
    keys, key_ends = arrays[f"{prefix}_keys"], arrays[f"{prefix}_key_ends"]
    if len(game_ends) != len(key_ends):
        raise InputError(f"{prefix}: game and key counts differ")
    nodes, g0, k0 = [], 0, 0
    raw = np.asarray(games, np.uint8).tobytes()
    for g1, k1 in zip(game_ends.tolist(), key_ends.tolist(), strict=True):
        game = Game.from_bytes(raw[g0:g1], pre_click_updates)
        node_keys = np.asarray(keys[k0:k1], np.uint8).copy()
        if game.updates != len(node_keys):
            raise InputError(f"{prefix}: a game's update count disagrees with its keys")
        nodes.append(Node(game, node_keys))
        g0, k0 = g1, k1
    return nodes


def _whole(value: object, name: str) -> int:
    """A stored count: a whole number >= 0 (not a bool, not a float)."""
    if type(value) is not int or value < 0:
        raise InputError(f"{name} must be a whole number >= 0, got {str(value)[:40]}")
    return value


def _replayed(keys: np.ndarray, info: object, pre_click_updates: int) -> Run:
    """The stored best run, once the engine has replayed it to what ``info`` says.

    It is replayed from the search's start (``pre_click_updates`` after the runner
    appeared), which the run then carries.
    """
    if not isinstance(info, dict):
        raise InputError("the best run's record is not a table")
    k = np.asarray(keys)
    if k.ndim != 1 or k.dtype != np.uint8 or (k.size and int(k.max()) > 15):
        raise InputError("the best run's keys are not key masks (uint8 0-15)")
    if k.size > MAX_UPDATES_LIMIT:
        raise InputError(f"the best run has {k.size} keys, over {MAX_UPDATES_LIMIT}")
    distance = info.get("distance")
    if type(distance) not in (int, float):
        raise InputError(f"the best run's distance must be a number, got {distance!r}")
    updates = _whole(info.get("updates"), "updates")
    stored = Run(k.copy(), str(info.get("status")), updates, distance, pre_click_updates)
    replayed = stored.verify() if k.size else stored
    same = (replayed.status, replayed.updates, replayed.distance) == (
        stored.status,
        stored.updates,
        float(stored.distance),
    )
    if not same or len(replayed.keys) != len(stored.keys):
        raise InputError(
            f"the stored best run ({stored.status}, {stored.updates} updates, "
            f"{stored.distance} m) replays as {replayed.status}, {replayed.updates} updates, "
            f"{replayed.distance} m"
        )
    return stored


def _text(s: str) -> np.ndarray:
    return np.frombuffer(s.encode("utf-8"), np.uint8).copy()


def _untext(a: np.ndarray) -> str:
    return np.asarray(a, np.uint8).tobytes().decode("utf-8")


def _json_int(x: Any) -> Any:
    if isinstance(x, np.integer):
        return int(x)
    raise TypeError(f"cannot store {type(x).__name__} in a checkpoint")
