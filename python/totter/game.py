"""The Python face of the native QWOP engine: :class:`Game` and :func:`rollout`.

Clocks and units (``totter.units``, README "Clocks and units"): one *update* is one game
tick (keys read, one 0.04 s physics step); *game seconds* are updates / 30, the game's
own timer; distance is the game's score in metres (torso x / 10, rounded as the game
rounds it); bodies are in world units with +y pointing down.

This module is where the facts about the game are exported once: the engine's own
(parts, version, which keys win, outcome codes), the clock and the limits
(``totter.units``, which the engine-free layers import directly) and where things are
in the world (``totter.scene``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from totter import _engine
from totter.errors import InputError
from totter.scene import (  # noqa: F401 (re-exported: the facts are read here)
    CAMERA_LEAD,
    FINISH_LINE_PX,
    FINISH_X,
    HURDLE_BOXES,
    HURDLE_X,
    JUMP_LINE_PX,
    JUMP_X,
    PIXELS_PER_UNIT,
    RUNNER_JOINTS,
    SCREEN,
    START_X,
    TRACK_END_X,
    TRACK_HALF_HEIGHT,
    TRACK_TOP_Y,
    TRACK_Y,
    WALL,
)
from totter.units import (  # noqa: F401 (re-exported, as above)
    DEFAULT_MAX_UPDATES,
    HUMAN_RECORD_SECONDS,
    KEY_BITS,
    SEEDING_MAX_UPDATES,
    TRACK_LENGTH_M,
    UNITS_PER_METRE,
    UPDATES_PER_SECOND,
)

#: An internal error of the native engine (a bug, never bad input: every bad input is
#: refused before it reaches the engine, a bad game state by :meth:`Game.from_bytes`).
#: One of Totter's errors (:class:`~totter.errors.TotterError`) and a ``RuntimeError``;
#: the command line prints it as one line.
EngineError: type[RuntimeError] = _engine.EngineError

#: Part names in the order of every ``bodies`` / ``trace`` array.
PARTS: tuple[str, ...] = tuple(_engine.PART_NAMES)
#: Half-extents (world units) of each part's box, from the game's sprite atlas.
PART_HALF_EXTENTS: dict[str, tuple[float, float]] = {
    name: (float(hx), float(hy))
    for name, (hx, hy) in zip(PARTS, _engine.PART_HALF_EXTENTS, strict=True)
}
#: Fields of a part's state, in array order.
FIELDS: tuple[str, ...] = ("x", "y", "angle", "vx", "vy", "omega")
#: The hurdle's bodies, in the row order of :attr:`Game.hurdle`.
HURDLE_PARTS: tuple[str, ...] = ("hurdleBase", "hurdleTop")
#: Version of the simulated physics and rules; stored with every result.
GAME_VERSION: str = _engine.GAME_VERSION
#: The mask with the same effect as each of the 16 masks (Q beats W, O beats P: Q+W acts
#: as Q, O+P as O), from the engine; ``EFFECTIVE_MASKS[schedule]`` maps a whole schedule.
EFFECTIVE_MASKS: np.ndarray = np.array(list(_engine.EFFECTIVE_MASKS), dtype=np.uint8)
EFFECTIVE_MASKS.flags.writeable = False
#: The 9 distinct effects, ascending: the masks that are their own effect (thighs none /
#: W / Q x knees none / P / O).
KEY_EFFECTS: np.ndarray = np.unique(EFFECTIVE_MASKS)
KEY_EFFECTS.flags.writeable = False
#: The engine's outcome codes, by name: a run's end (``rollout``, the controllers'
#: ``run_policy_batch``) and a game's state (``continue_games``, ``NativeVecGame.status``).
RUN_STATUS: np.ndarray = np.array(["fallen", "finished", "timeout"])
GAME_STATUS: np.ndarray = np.array(["running", "fallen", "finished"])
RUN_STATUS.flags.writeable = False
GAME_STATUS.flags.writeable = False
#: Refuse runs longer than this many updates (about 2.6 game hours).
MAX_UPDATES_LIMIT = 300_000
#: Most native threads a call may ask for.
MAX_THREADS = 1024
#: Refuse traces larger than this many bytes.
MAX_TRACE_BYTES = 4 * 1024**3


def _check_mask(mask: object) -> int:
    if isinstance(mask, (bool, np.bool_)) or not isinstance(mask, (int, np.integer)):
        raise TypeError(f"a key mask must be an integer 0-15, got {type(mask).__name__}")
    if not 0 <= int(mask) <= 15:
        raise InputError(f"a key mask must be in 0-15 (Q=8, W=4, O=2, P=1), got {int(mask)}")
    return int(mask)


def check_pre_click_updates(value: object, name: str = "pre_click_updates") -> int:
    """``value`` as a count of updates before the first click, or an error naming it.

    Raises:
        TypeError: If ``value`` is not an integer.
        ValueError: If it is outside 0..``MAX_UPDATES_LIMIT``.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
    if not 0 <= int(value) <= MAX_UPDATES_LIMIT:
        raise InputError(f"{name} must be in 0..{MAX_UPDATES_LIMIT}, got {int(value)}")
    return int(value)


class Game:
    """One QWOP game, stepped update by update from a fresh page load.

    Args:
        pre_click_updates: Updates the page ran between the runner's appearance and the
            first click (default 0, as every reference run). Each one adds the head's
            torque, −4 · (head angle + 0.2), without stepping the world, and the game
            never clears it, so the first step carries all of them: a person's game (the
            page's loop runs while the intro shows) has N > 0, and the same keys then
            give another run. ``step`` counts updates from the click.

    Example:
        >>> g = Game()
        >>> g.step(0b1000, n=30)  # hold Q for one game second
        >>> g.bodies.shape
        (12, 6)
        >>> late = Game(pre_click_updates=5)  # clicked five updates after the runner appeared
        >>> Game().head_torque, round(late.head_torque, 3)
        (0.0, -5.29)
    """

    def __init__(self, pre_click_updates: int = 0) -> None:
        self.pre_click_updates = check_pre_click_updates(pre_click_updates)
        self._native = _engine.NativeGame(self.pre_click_updates)

    def reset(self) -> None:
        """Return to this game's spawn state: a fresh page load, clicked as this one was."""
        self._native.reset(self.pre_click_updates)

    def step(self, mask: int, n: int = 1) -> None:
        """Run ``n`` updates holding the keys of ``mask`` (Q=8, W=4, O=2, P=1)."""
        mask = _check_mask(mask)
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
            raise TypeError(f"n must be an integer, got {type(n).__name__}")
        if not 0 <= int(n) <= MAX_UPDATES_LIMIT:
            raise InputError(f"n must be in 0..{MAX_UPDATES_LIMIT}, got {int(n)}")
        self._native.step(mask, int(n))

    def copy(self) -> Game:
        """An independent copy of this game, state and all."""
        return Game._wrap(self._native.copy(), self.pre_click_updates)

    @classmethod
    def _wrap(cls, native: _engine.NativeGame, pre_click_updates: int = 0) -> Game:
        g = cls.__new__(cls)
        g._native = native
        g.pre_click_updates = pre_click_updates
        return g

    def to_bytes(self) -> bytes:
        """The whole game state as bytes (tagged with the game version and checksummed).

        :meth:`from_bytes` gives back the same game bit for bit, so stepping it goes on
        exactly as stepping this one would. Games also pickle this way (for Dask workers).
        """
        return self._native.to_bytes()

    @classmethod
    def from_bytes(cls, data: bytes | bytearray | memoryview, pre_click_updates: int = 0) -> Game:
        """The game :meth:`to_bytes` wrote.

        The state holds the effect of the updates before the first click (in the head's
        torque) but not their count: ``pre_click_updates`` says what :meth:`reset` returns
        to and what :attr:`pre_click_updates` reports.

        Raises:
            TypeError: If ``data`` is not bytes-like.
            ValueError: Naming the problem, for bytes that are not a game state of this
                engine (another game version, truncated, corrupt).
        """
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise TypeError(f"a game state must be bytes, got {type(data).__name__}")
        pre = check_pre_click_updates(pre_click_updates)
        try:
            native = _engine.NativeGame.from_bytes(bytes(data))
        except ValueError as exc:  # the engine names the problem; it is the input's
            raise InputError(str(exc)) from None
        return cls._wrap(native, pre)

    def __reduce__(self) -> tuple:
        return (Game.from_bytes, (self.to_bytes(), self.pre_click_updates))

    @property
    def bodies(self) -> np.ndarray:
        """Float64 array (12, 6): x, y, angle, vx, vy, omega per part (see PARTS)."""
        return self._native.state()

    @property
    def fallen(self) -> bool:
        """Whether the runner has fallen (head, upper arm or forearm hit the track)."""
        return self._native.fallen

    @property
    def jumped(self) -> bool:
        """Whether the jump rule has fired (the left foot touched the track past 98.9 m)."""
        return self._native.jumped

    @property
    def finished(self) -> bool:
        """Whether the runner has finished (left foot landed beyond 100 m)."""
        return self._native.finished

    @property
    def ended(self) -> bool:
        """Whether the game is over (fallen or finished)."""
        return self._native.ended

    @property
    def distance(self) -> float:
        """The game's score in metres, as the game shows it."""
        return self._native.score

    @property
    def updates(self) -> int:
        """Updates (physics steps) run so far."""
        return self._native.updates

    @property
    def game_seconds(self) -> float:
        """The game's timer: 1/30 s per update until the game ends."""
        return self._native.score_time

    @property
    def head_torque(self) -> float:
        """The head's accumulated torque (the game never clears it)."""
        return self._native.head_torque

    @property
    def camera_x(self) -> float:
        """The camera's x in pixels (it drives the floor segments)."""
        return self._native.camera_x

    @property
    def track_x(self) -> list[float]:
        """Centre x of the three floor segments."""
        return self._native.track_x

    @property
    def hurdle(self) -> np.ndarray:
        """The hurdle's state: (2, 6) float64, like :attr:`bodies`.

        Rows are the base and the top (``HURDLE_PARTS``); columns are ``FIELDS``.
        """
        return self._native.hurdle

    @property
    def status(self) -> str:
        """``"finished"``, ``"fallen"`` or ``"running"``."""
        if self.finished:
            return "finished"
        return "fallen" if self.fallen else "running"


@dataclass(frozen=True)
class ContinueResult:
    """Where each continued game stands, one entry per row of keys.

    Attributes:
        status: ``"running"``, ``"fallen"`` or ``"finished"`` per row.
        updates: The game's update count from spawn where it stopped (at the end of the
            row's keys, or earlier when the game ended).
        distance: The game's score there, in metres.
        game_seconds: The game's timer there.
        games: The games themselves, if requested (``states=True``).
        features: Float64 (n, 12, 6): every part's state there (as :attr:`Game.bodies`),
            if requested (``features=True``).
    """

    status: np.ndarray
    updates: np.ndarray
    distance: np.ndarray
    game_seconds: np.ndarray
    games: list[Game] | None = None
    features: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.status)


def continue_games(
    games: Sequence[Game],
    keys: np.ndarray,
    *,
    starts: Sequence[int] | np.ndarray | None = None,
    lengths: Sequence[int] | np.ndarray | None = None,
    threads: int | None = None,
    states: bool = False,
    features: bool = False,
    lanes: int | None = None,
) -> ContinueResult:
    """Continue many games from given states with given keys, in native threads.

    Row ``i`` copies ``games[starts[i]]`` and plays ``keys[i, :lengths[i]]``, stopping
    early when its game ends; the given games are not changed. Each result is the same,
    bit for bit, as stepping from spawn through the same keys, for any ``threads``.

    Args:
        games: The start states.
        keys: uint8 (n, L) key masks (0-15), one row per continuation.
        starts: Index into ``games`` per row (default: row i starts from ``games[i]``
            when there are n games, or all from ``games[0]`` when there is one).
        lengths: Keys to play per row, 0..L (default: all L).
        threads: Native threads (default: all cores).
        states: Also return each row's final :class:`Game`.
        features: Also return each row's final part states, (n, 12, 6).
        lanes: Games stepped together in lock-step per thread, one of
            :data:`LANE_WIDTHS` (1: each alone; default: :func:`default_lanes`). Results
            are the same bits for any value.

    Returns:
        A :class:`ContinueResult`.

    Raises:
        TypeError: For arguments of the wrong type.
        ValueError: For bad shapes, masks, indices or lengths.
    """
    if isinstance(games, Game):
        games = [games]
    games = list(games)
    if not games or not all(isinstance(g, Game) for g in games):
        raise TypeError("games must be a non-empty sequence of Game")
    k = np.asarray(keys)
    if k.ndim != 2:
        raise InputError(f"keys must be 2-D (one row per continuation), got shape {k.shape}")
    if not np.issubdtype(k.dtype, np.integer):
        raise TypeError(f"keys must hold integer key masks, got dtype {k.dtype}")
    if k.size and (k.min() < 0 or k.max() > 15):
        raise InputError("keys must be masks in 0-15 (Q=8, W=4, O=2, P=1)")
    n, width = k.shape
    if starts is None:
        if len(games) not in (1, n):
            raise InputError(
                f"{len(games)} games for {n} rows: give starts, or one game or one per row"
            )
        start = np.zeros(n, np.int64) if len(games) == 1 else np.arange(n, dtype=np.int64)
    else:
        start = _index_array(starts, "starts", n)
        if n and (start.min() < 0 or start.max() >= len(games)):
            raise InputError(f"starts must index the {len(games)} games")
    if lengths is None:
        length = np.full(n, width, np.int64)
    else:
        length = _index_array(lengths, "lengths", n)
        if n and (length.min() < 0 or length.max() > width):
            raise InputError(f"lengths must be in 0..{width} (the keys' columns)")
    if threads is not None and (
        isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1
    ):
        raise InputError(f"threads must be a positive integer or None, got {threads!r}")
    codes, updates, score, timer, kept, feats = _engine.continue_games(
        [g._native for g in games],
        start,
        np.ascontiguousarray(k, dtype=np.uint8),
        length,
        None if threads is None else int(threads),
        bool(states),
        bool(features),
        _lanes_arg(lanes),
    )
    return ContinueResult(
        status=GAME_STATUS[codes],
        updates=updates,
        distance=score,
        game_seconds=timer,
        games=None
        if kept is None
        else [Game._wrap(g, games[i].pre_click_updates) for g, i in zip(kept, start, strict=True)],
        features=feats,
    )


def default_lanes() -> int:
    """The lane width batches use by default on this processor (1: each game alone).

    Games step in lock-step, several per thread, where the engine's lane solver is
    compiled for the processor's vector units (x86-64: 16 with AVX-512, 8 with AVX2 and
    FMA: two registers a value either way, two groups of lanes in flight at once);
    elsewhere each game steps alone. The environment variable ``TOTTER_LANES`` (one of
    :data:`LANE_WIDTHS`, read once per process) sets it instead; any other value is
    ignored. Either way the results are the same bits.
    """
    return int(_engine.lane_widths()[0])


def lane_solver_units() -> str:
    """The vector units the lane solver uses here: ``avx512``, ``avx2`` or ``none``.

    ``none`` is the portable code (with an exact emulated multiply-add). The environment
    variable ``TOTTER_VECTOR_UNITS`` (``avx2`` or ``none``, read once per process) keeps
    the solver from wider units than it names, so that one machine can time and test
    every path; the results are the same bits on each.
    """
    return str(_engine.lane_solver_units())


@dataclass(frozen=True)
class LaneCounters:
    """How full the engine's lock-step lanes were (see :func:`lane_counters`).

    Attributes:
        steps: Lock-step updates (one update of every busy lane; a game stepped alone
            counts one).
        games: Games stepped in them.
        lanes: Lanes those updates had, busy or not.
    """

    steps: int = 0
    games: int = 0
    lanes: int = 0

    def __add__(self, other: LaneCounters) -> LaneCounters:
        return LaneCounters(
            self.steps + other.steps, self.games + other.games, self.lanes + other.lanes
        )

    def __sub__(self, other: LaneCounters) -> LaneCounters:
        return LaneCounters(
            self.steps - other.steps, self.games - other.games, self.lanes - other.lanes
        )

    @property
    def games_per_step(self) -> float:
        """Mean games stepped per lock-step update (NaN when nothing was stepped)."""
        return self.games / self.steps if self.steps else float("nan")

    @property
    def occupancy(self) -> float:
        """Share of the lanes' places that held a game (NaN when nothing was stepped)."""
        return self.games / self.lanes if self.lanes else float("nan")


def lane_counters() -> LaneCounters:
    """The lock-step counters of this process so far (every batch of every thread).

    They only grow: measure a stretch of work by the difference of two readings.
    """
    return LaneCounters(*(int(x) for x in _engine.lane_counters()))


#: The lane widths ``rollout`` and ``continue_games`` accept.
LANE_WIDTHS: tuple[int, ...] = tuple(int(w) for w in _engine.lane_widths()[1])


def _lanes_arg(lanes: object) -> int | None:
    """``lanes`` checked: None or one of :data:`LANE_WIDTHS`."""
    if lanes is None:
        return None
    if isinstance(lanes, bool) or not isinstance(lanes, (int, np.integer)):
        raise TypeError(f"lanes must be an integer or None, got {type(lanes).__name__}")
    if int(lanes) not in LANE_WIDTHS:
        raise InputError(f"lanes must be one of {list(LANE_WIDTHS)} or None, got {lanes}")
    return int(lanes)


def _index_array(values: object, name: str, n: int) -> np.ndarray:
    a = np.asarray(values)
    if a.shape != (n,):
        raise InputError(f"{name} must have one entry per row ({n}), got shape {a.shape}")
    if n and not np.issubdtype(a.dtype, np.integer):
        raise TypeError(f"{name} must be integers, got dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.int64)


@dataclass(frozen=True)
class RolloutResult:
    """Outcomes of a batch of runs, one entry per schedule.

    Attributes:
        status: ``"fallen"``, ``"finished"`` or ``"timeout"`` per run.
        updates: The update at which the game ended, or ``max_updates``.
        distance: The game's score at the end, in metres.
        game_seconds: The game's timer at the end.
        trace: Float64 (n, max_updates + 1, 12, 6) states, index 0 = spawn, NaN
            after a run's end; ``None`` unless requested.
    """

    status: np.ndarray
    updates: np.ndarray
    distance: np.ndarray
    game_seconds: np.ndarray
    trace: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.status)


def _as_schedules(schedules: object) -> list[np.ndarray]:
    if isinstance(schedules, np.ndarray):
        if schedules.ndim != 2:
            raise InputError(
                f"a schedule array must be 2-D (one row per schedule), got {schedules.ndim}-D"
            )
        rows = list(schedules)
    elif isinstance(schedules, Sequence) and not isinstance(schedules, (str, bytes)):
        rows = list(schedules)
    else:
        raise TypeError(
            "schedules must be a 2-D uint8 array or a sequence of 1-D uint8 arrays, "
            f"got {type(schedules).__name__}"
        )
    out = []
    for i, row in enumerate(rows):
        arr = np.asarray(row)
        if arr.ndim != 1:
            raise InputError(f"schedule {i} must be 1-D, got shape {arr.shape}")
        if arr.size == 0:
            raise InputError(f"schedule {i} is empty")
        if arr.dtype != np.uint8:
            if not np.issubdtype(arr.dtype, np.integer):
                raise TypeError(f"schedule {i} must hold integer key masks, got dtype {arr.dtype}")
            if arr.min() < 0 or arr.max() > 15:
                raise InputError(f"schedule {i} has masks outside 0-15")
            arr = arr.astype(np.uint8)
        elif arr.max() > 15:
            raise InputError(f"schedule {i} has masks outside 0-15 (max {int(arr.max())})")
        # Each row gets its own buffer: the native side borrows every row, and
        # numpy's borrow tracking checks a new borrow against all earlier ones of
        # the same base array, which made a batch of views cost O(n^2).
        out.append(arr.copy() if arr.base is not None else np.ascontiguousarray(arr))
    if not out:
        raise InputError("no schedules given")
    return out


class PrefixCache:
    """Snapshots of games part-way through their schedules, for :func:`rollout` to reuse.

    A run given a cache starts from the snapshot after the longest start it shares with an
    earlier run (compared by the keys' *effects*: Q+W acts as Q and O+P as O), and leaves
    snapshots for later runs. The game is deterministic and a snapshot is a complete copy
    of it, so results are the same bits with or without a cache; only the time changes.
    A GA's children share their start with a parent up to the first gene that differs,
    and a seeded population's budget runs continue the seeding runs of the same genomes.

    Args:
        every: Take a snapshot every this many updates...
        horizon: ...up to this update count.
        checkpoints: Keep at most this many of those (first in, first out).
        final_max_updates: A run of at most this many updates that reaches its limit
            standing leaves a snapshot of its last state...
        finals: ...and this many of those are kept.
        outcomes: How many runs' endings are kept: a run whose effective keys equal an
            ended run's up to its end (a fall after as many updates, or a time-out at the
            same limit) is answered without playing.

    A snapshot takes about 17 kB and an outcome at most 1.4 kB, so the defaults hold at
    most some 90 MB.

    Example:
        >>> cache = PrefixCache()
        >>> a = rollout([np.array([9, 9, 6, 6], np.uint8)], 300, cache=cache)
        >>> b = rollout([np.array([13, 9, 6, 6], np.uint8)], 300, cache=cache)  # 13 = Q+W+P
        >>> plain = rollout([np.array([9, 9, 6, 6], np.uint8)], 300)
        >>> cache.hits, bool(b.distance[0] == plain.distance[0])
        (1, True)
    """

    def __init__(
        self,
        every: int | None = None,
        horizon: int | None = None,
        checkpoints: int | None = None,
        final_max_updates: int | None = None,
        finals: int | None = None,
        outcomes: int | None = None,
    ) -> None:
        names = ("every", "horizon", "checkpoints", "final_max_updates", "finals", "outcomes")
        given = (every, horizon, checkpoints, final_max_updates, finals, outcomes)
        values = []
        for name, value, default in zip(names, given, _engine.PrefixCache.defaults(), strict=True):
            if value is None:
                value = default
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise InputError(
                    f"PrefixCache {name} must be a non-negative integer, got {value!r}"
                )
            values.append(int(value))
        if values[0] < 1:
            raise InputError("PrefixCache every must be at least 1")
        self.config = dict(zip(names, values, strict=True))
        self._native = _engine.PrefixCache(*values)

    @property
    def hits(self) -> int:
        """Runs that started from a snapshot."""
        return self._native.stats()[0]

    @property
    def skipped_updates(self) -> int:
        """Updates those runs did not have to play."""
        return self._native.stats()[1]

    @property
    def known(self) -> int:
        """Runs answered from a kept outcome without playing."""
        return self._native.stats()[3]

    @property
    def played_updates(self) -> int:
        """Updates the runs given this cache actually played."""
        return self._native.stats()[4]

    def __len__(self) -> int:
        """Snapshots held."""
        return self._native.stats()[2]

    def __repr__(self) -> str:
        return f"PrefixCache({len(self)} snapshots, {self.hits} hits, {self.known} known)"


def rollout(
    schedules: object,
    max_updates: int = DEFAULT_MAX_UPDATES,
    *,
    loop: bool = True,
    trace: bool = False,
    threads: int | None = None,
    cache: PrefixCache | None = None,
    pre_click_updates: int | Sequence[int] | np.ndarray = 0,
    lanes: int | None = None,
) -> RolloutResult:
    """Run many key schedules from spawn in native threads (GIL released).

    Args:
        schedules: A 2-D uint8 array (one schedule per row) or a sequence of 1-D
            uint8 arrays; each value a 4-bit key mask per update (Q=8, W=4, O=2, P=1).
        max_updates: Stop a run after this many updates (1350 = 45 game seconds).
        loop: Repeat a schedule shorter than ``max_updates``; if False, no keys
            are held after it ends.
        trace: Also return every part's state after every update.
        threads: Native threads to use (default: all cores). Results are the
            same bits for any value.
        cache: A :class:`PrefixCache` to start runs from snapshots of earlier ones
            (not used with ``trace``). Results are the same bits with or without it.
            It holds games clicked before any update, so runs with
            ``pre_click_updates`` above 0 play without it.
        pre_click_updates: Updates before the first click (see :class:`Game`): one count
            for every run, or one per schedule.
        lanes: Runs stepped together in lock-step per thread, one of
            :data:`LANE_WIDTHS` (1: each alone; default: :func:`default_lanes`). Results
            are the same bits for any value (a cache's counters may differ: a run may
            find fewer snapshots of the runs played beside it).

    Returns:
        A :class:`RolloutResult`.

    Raises:
        TypeError: For schedules of the wrong type or dtype, or a ``loop`` or ``trace``
            that is not a bool.
        ValueError: For bad masks, empty schedules, a bad ``max_updates``, ``threads``
            or ``lanes``, or a trace that would not fit in memory.
    """
    rows = _as_schedules(schedules)
    if isinstance(max_updates, bool) or not isinstance(max_updates, (int, np.integer)):
        raise TypeError(f"max_updates must be an integer, got {type(max_updates).__name__}")
    if not 1 <= max_updates <= MAX_UPDATES_LIMIT:
        raise InputError(f"max_updates must be in 1..{MAX_UPDATES_LIMIT}, got {max_updates}")
    for flag, value in (("loop", loop), ("trace", trace)):
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{flag} must be True or False, got {type(value).__name__}")
    if threads is not None:
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)):
            raise TypeError(f"threads must be an integer or None, got {type(threads).__name__}")
        if not 1 <= threads <= MAX_THREADS:
            raise InputError(f"threads must be in 1..{MAX_THREADS}, got {threads}")
        threads = int(threads)
    if trace:
        need = len(rows) * (int(max_updates) + 1) * 12 * 6 * 8
        if need > MAX_TRACE_BYTES:
            raise InputError(
                f"a trace of {len(rows)} runs x {int(max_updates) + 1} states needs "
                f"{need / 1024**3:.1f} GiB, over the {MAX_TRACE_BYTES / 1024**3:.0f} GiB limit; "
                "trace fewer runs at a time"
            )
    if cache is not None and not isinstance(cache, PrefixCache):
        raise TypeError(f"cache must be a PrefixCache or None, got {type(cache).__name__}")
    native_cache = cache._native if cache is not None and not trace else None
    pre_click = _pre_click_counts(pre_click_updates, len(rows))
    codes, updates, distance, seconds, tr = _engine.rollout(
        rows,
        int(max_updates),
        bool(loop),
        bool(trace),
        threads,
        native_cache,
        pre_click,
        _lanes_arg(lanes),
    )
    return RolloutResult(
        status=RUN_STATUS[codes],
        updates=updates,
        distance=distance,
        game_seconds=seconds,
        trace=tr,
    )


def _pre_click_counts(values: object, n: int) -> list[int]:
    """``rollout``'s ``pre_click_updates`` as one count or one per schedule."""
    if isinstance(values, (int, np.integer)) and not isinstance(values, (bool, np.bool_)):
        return [check_pre_click_updates(values)]
    if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
        raise TypeError(
            "pre_click_updates must be an integer or one integer per schedule, "
            f"got {type(values).__name__}"
        )
    counts = list(values)
    if len(counts) != n:
        raise InputError(
            f"pre_click_updates must have one entry per schedule ({n}), got {len(counts)}"
        )
    return [check_pre_click_updates(v, f"pre_click_updates[{i}]") for i, v in enumerate(counts)]
