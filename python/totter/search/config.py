"""Search settings as documented dataclasses (the ``totter sprint`` options come from them).

:class:`SearchConfig` holds what every method shares; each method adds its own
dataclass. Budgets and thread counts decide how long and where a search runs, not what it
finds, so they are left out of :meth:`SearchConfig.identity`, the part a checkpoint must
match to be resumed.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from totter.errors import InputError
from totter.game import MAX_THREADS, MAX_UPDATES_LIMIT, UPDATES_PER_SECOND, Game
from totter.search.registry import METHODS


class SearchConfigError(InputError):
    """A search setting out of range, with a message naming it."""


def _whole_in(name: str, value: object, upper: int, lower: int = 1) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not lower <= value <= upper:
        raise SearchConfigError(f"{name} must be a whole number in {lower}..{upper}, got {value!r}")


def _finite_in(name: str, value: object, lo: float, hi: float, *, with_lo: bool = False) -> None:
    """A finite number in (lo, hi], or in [lo, hi] ``with_lo``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SearchConfigError(f"{name} must be a number, got {value!r}")
    above = lo <= value if with_lo else lo < value
    if not math.isfinite(value) or not above or not value <= hi:
        low = "[" if with_lo else "("
        raise SearchConfigError(f"{name} must be in {low}{lo:g}, {hi:g}], got {value!r}")


def _check_fields(
    obj: object,
    ints: dict[str, int | str] | None = None,
    floats: dict[str, tuple[float, float]] | None = None,
) -> None:
    """Check fields: whole numbers in 1..upper, finite numbers in (lo, hi].

    An upper bound may name the field that bounds it; every entry of a tuple is checked.
    """
    for name, upper in (ints or {}).items():
        value = getattr(obj, name)
        high = getattr(obj, upper) if isinstance(upper, str) else upper
        for v in value if isinstance(value, tuple) else (value,):
            _whole_in(name, v, high)
    for name, (lo, hi) in (floats or {}).items():
        _finite_in(name, getattr(obj, name), lo, hi)


def check_setting_names(cls: type, names: Iterable[str], what: str) -> None:
    """Raises :class:`SearchConfigError` for the first name ``cls`` has no field for."""
    known = {f.name for f in fields(cls)}
    for name in names:
        if name not in known:
            raise SearchConfigError(
                f"unknown {what} setting {name!r} (valid: {', '.join(sorted(known))})"
            )


def settings_from(cls: type, values: dict[str, Any], what: str) -> Any:
    """``cls`` (a method's settings dataclass) from JSON values: lists become tuples.

    Raises:
        SearchConfigError: For a name ``cls`` does not have, naming the ``what`` setting.
    """
    check_setting_names(cls, values, what)
    try:
        return cls(**{n: tuple(v) if isinstance(v, list) else v for n, v in values.items()})
    except TypeError as exc:
        raise SearchConfigError(str(exc)) from None


@dataclass(frozen=True)
class BeamConfig:
    """Beam search over key segments with a survival look-ahead.

    All games in the beam stand at the same update; each is extended by every key effect
    held one segment, and the children are ranked by the best of their look-aheads (the
    child's own last keys repeated at several periods, then random segments). The first
    step in which a child finishes gives the search's finish.

    Attributes:
        width: Games kept per step.
        lookaheads: Look-ahead runs per child.
        lookahead_updates: Updates each look-ahead plays.
        periods: Periods (updates) whose last keys a look-ahead repeats; the look-aheads
            past these are random.
        max_children: Children of one game kept at most per step (9 = no limit): a
            lower cap keeps several lineages in the beam instead of one.
        early_width: Games kept per step during the first ``early_seconds`` of game
            time: a wider start tries more ways of getting going before the beam
            narrows to the fastest.
        early_seconds: How long the start lasts, in game seconds (0: no wider start).
        screen: Children per kept game that play every look-ahead: the others play one,
            their parent's best period (its stride), and only the ``screen * width``
            best of those go on to the rest (0: every child plays every look-ahead).
            Children of one game stride alike, so this keeps the beam's choices close
            at well under half the cost.
        stall_metres: Metres the lead must gain in every ``stall_seconds`` (after the
            first 10 game seconds); short of that the beam has stalled, and it backs up
            (0: never).
        stall_seconds: The window of the stall test, in game seconds.
        backtrack_metres: How far back a stalled beam returns: to its latest snapshot
            (one per game second, over the last 30) this many metres behind its lead.
        restarts: Most times the beam backs up. Each time it keeps fewer children per
            game from then on (``max_children`` halved, at least 1): more lineages.
        then_widths: Anytime only (a search not told ``first``): after the first finish,
            one fresh beam of each of these widths in turn (``width`` and
            ``early_width`` both; the other settings as here), from the same start, to a
            finish sooner than the best so far, before the polish. A wider beam
            finishes sooner but costs more (``benchmarks/scaling.py``): the narrow
            first beam gives a finish quickly, the wide one the better run
            (empty: polish the first finish at once).
        then_race: Anytime only: fresh beams of each of ``then_widths`` raced from the
            start, each with its own generator. Which way of getting going a beam
            settles on is decided in its first second by its random look-aheads, and
            the ways differ by seconds at the finish; at ``race_seconds`` the racer
            whose lead game is furthest on (the search's objective) goes on alone and
            the others are dropped (1: one beam, no race).
        race_seconds: Game seconds the ``then_race`` racers run side by side.
    """

    width: int = 32
    lookaheads: int = 6
    lookahead_updates: int = 60
    periods: tuple[int, ...] = (20, 25, 30, 35, 40, 50)
    max_children: int = 9
    early_width: int = 32
    early_seconds: float = 0.0
    screen: int = 3
    stall_metres: float = 6.0
    stall_seconds: float = 5.0
    backtrack_metres: float = 10.0
    restarts: int = 4
    then_widths: tuple[int, ...] = (192,)
    then_race: int = 4
    race_seconds: float = 8.0

    def validate(self) -> None:
        """Raises :class:`SearchConfigError` naming a bad value."""
        _check_fields(
            self,
            ints={
                "then_widths": 100_000,
                "width": 100_000,
                "lookaheads": 1000,
                "lookahead_updates": 3000,
                "periods": 3000,
                "max_children": 9,
                "early_width": 100_000,
            },
        )
        if not isinstance(self.then_widths, tuple):
            raise SearchConfigError(
                f"then_widths must be a list of widths, got {self.then_widths!r}"
            )
        _whole_in("screen", self.screen, 1000, lower=0)
        _whole_in("then_race", self.then_race, 64, lower=1)
        _finite_in("race_seconds", self.race_seconds, 0.0, 1e4, with_lo=True)
        _whole_in("restarts", self.restarts, 100, lower=0)
        _finite_in("early_seconds", self.early_seconds, 0.0, 1e4, with_lo=True)
        _finite_in("stall_metres", self.stall_metres, 0.0, 100.0, with_lo=True)
        # The trail keeps 30 game seconds: a longer stall window could never be tested.
        _check_fields(self, floats={"stall_seconds": (0.0, 30.0), "backtrack_metres": (0.0, 100.0)})


@dataclass(frozen=True)
class ArchiveConfig:
    """Archive search in the spirit of Go-Explore.

    Every state reached is filed in a cell (the torso's distance, height and angle, each
    binned); a cell keeps the fastest way found to it. Each step returns exactly to some
    cells (their saved game states), chosen the more often the further and the less
    visited they are, and explores from each with random key segments.

    Attributes:
        batch: Cells explored from per step.
        explore_segments: Segments played from each chosen cell.
        cell_metres: Width of a distance bin, in metres.
        height_bins: Bin size of the torso's height (world units).
        angle_bins: Bin size of the torso's angle (radians).
        temperature: How sharply selection prefers the cells furthest along (metres).
    """

    batch: int = 64
    explore_segments: int = 6
    cell_metres: float = 0.5
    height_bins: float = 1.0
    angle_bins: float = 0.5
    temperature: float = 1.0

    def validate(self) -> None:
        """Raises :class:`SearchConfigError` naming a bad value."""
        _check_fields(
            self,
            ints={"batch": 100_000, "explore_segments": 1000},
            floats={
                "cell_metres": (0.0, 100.0),
                "height_bins": (0.0, 100.0),
                "angle_bins": (0.0, 10.0),
                "temperature": (0.0, 1000.0),
            },
        )


@dataclass(frozen=True)
class HorizonConfig:
    """Receding-horizon optimisation (the cross-entropy method) of the next keys.

    From the best state so far, plans of ``horizon_segments`` segments are drawn from a
    per-segment distribution over the key effects, scored by where they leave the runner
    after a look-ahead that repeats the plan's own last keys, and the distribution moves
    toward the elite plans; then the best plan's first segments are played for good and
    the distribution shifts on.

    Attributes:
        horizon_segments: Segments in a plan.
        population: Plans per iteration.
        elite: Plans the distribution moves toward.
        iterations: Iterations per committed step.
        commit_segments: Segments of the best plan played for good per step.
        lookahead_updates: Updates played after a plan, repeating its last keys.
        smoothing: Weight of the old distribution in each update (0 = elites only).
    """

    horizon_segments: int = 12
    population: int = 96
    elite: int = 12
    iterations: int = 3
    commit_segments: int = 2
    lookahead_updates: int = 45
    smoothing: float = 0.3

    def validate(self) -> None:
        """Raises :class:`SearchConfigError` naming a bad value."""
        _check_fields(
            self,
            ints={
                "horizon_segments": 1000,
                "population": 100_000,
                "elite": "population",
                "iterations": 1000,
                "commit_segments": "horizon_segments",
                "lookahead_updates": 3000,
            },
        )
        if not isinstance(self.smoothing, (int, float)) or not 0.0 <= self.smoothing < 1.0:
            raise SearchConfigError(f"smoothing must be in [0, 1), got {self.smoothing!r}")


#: The portfolio's default lanes: the plain beam, and one that starts three times as
#: wide and keeps at most three children per game (more lineages). Each is the faster of
#: the two on some seeds (docs/search.md).
DEFAULT_LANES: tuple[BeamConfig, ...] = (
    BeamConfig(),
    BeamConfig(max_children=3, early_width=96, early_seconds=10.0),
)
#: The most lanes a portfolio may run.
MAX_LANES = 16
#: Largest seed, as for experiments (a signed 64-bit integer, as stores keep it).
MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class PortfolioConfig:
    """Several beams side by side, in lockstep, each with its own settings.

    A beam commits to one lineage early, and whether that lineage's gait gets past the
    hurdle quickly is close to chance: beams that differ only in their settings stall
    on different seeds. The lanes of a portfolio step together, so all stand at the
    same update, and the first step in which any lane finishes gives the search's
    finish (the earliest finish of that step): no lane could have finished sooner. Each
    lane has its own random generator seeded with the search's seed, so a lane plays
    exactly the run a ``beam`` search with its settings would.

    Attributes:
        lanes: Each lane's beam settings (on the command line, a JSON list of objects
            of :class:`BeamConfig` fields; fields left out take their defaults).
    """

    lanes: tuple[BeamConfig, ...] = DEFAULT_LANES

    def __post_init__(self) -> None:
        if not isinstance(self.lanes, (tuple, list)):
            raise SearchConfigError(f"lanes must be a list of beam settings, got {self.lanes!r}")
        lanes = []
        for k, lane in enumerate(self.lanes, start=1):
            if isinstance(lane, dict):
                try:
                    lane = settings_from(BeamConfig, lane, "beam")
                except SearchConfigError as exc:
                    raise SearchConfigError(f"lane {k}: {exc}") from None
            if not isinstance(lane, BeamConfig):
                raise SearchConfigError(f"lane {k} must be beam settings, got {lane!r}")
            lanes.append(lane)
        object.__setattr__(self, "lanes", tuple(lanes))

    def validate(self) -> None:
        """Raises :class:`SearchConfigError` naming a bad value."""
        if not 1 <= len(self.lanes) <= MAX_LANES:
            raise SearchConfigError(f"lanes must hold 1..{MAX_LANES} beams, got {len(self.lanes)}")
        for k, lane in enumerate(self.lanes, start=1):
            try:
                lane.validate()
            except SearchConfigError as exc:
                raise SearchConfigError(f"lane {k}: {exc}") from None


@dataclass(frozen=True)
class PolishConfig:
    """Local search over a whole finished run: edits kept only when the run finishes sooner.

    Two kinds of change are tried, each judged by the whole run replayed from spawn (from
    an exact copy of the run's state just before the first key that changed):

    - *Local edits*, swept from the finish backwards: a key change moved by 1 to
      ``max_shift`` updates, a segment of at most ``short_segment`` updates dropped (its
      neighbour held through it), a segment's keys changed to another key effect.
    - *Re-searches*: from the exact state at some update, a beam to the finish, spliced
      in when it finishes sooner. Attempt k starts ``from_seconds[k % len]`` game
      seconds into the run with ``widths[k % len]`` games (so every start meets every
      width when the lengths are coprime); a re-search whose lead falls
      ``margin_metres`` behind the run at the same update is given up.

    Attributes:
        batch: Local edits evaluated per step (0: no local edits, only re-searches).
        max_shift: Largest move of a key change, in updates.
        short_segment: Longest segment (updates) that may be dropped.
        widths: Widths of the successive re-searches (cycled).
        from_seconds: Game seconds into the run where the successive re-searches start
            (cycled; 0 is spawn: a fresh beam).
        margin_metres: A re-search is given up when its lead is this far behind the run
            at the same update (0: never).
        lookahead_updates: The re-search beams' look-ahead length in successive rounds
            of every (start, width) pair: a beam's look-aheads repeat its periods, so a
            pair tried again with the same length on an unchanged run finds the same.
    """

    batch: int = 256
    max_shift: int = 3
    short_segment: int = 5
    widths: tuple[int, ...] = (256, 224, 320)
    from_seconds: tuple[float, ...] = (15.0, 8.0, 20.0, 12.0)
    margin_metres: float = 1.5
    lookahead_updates: tuple[int, ...] = (60, 75, 45, 90)

    def validate(self) -> None:
        """Raises :class:`SearchConfigError` naming a bad value."""
        _check_fields(self, ints={"max_shift": 300, "widths": 100_000, "lookahead_updates": 3000})
        _whole_in("batch", self.batch, 100_000, lower=0)
        _whole_in("short_segment", self.short_segment, 300, lower=0)
        if not self.widths or not self.from_seconds or not self.lookahead_updates:
            raise SearchConfigError(
                "widths, from_seconds and lookahead_updates must each hold one value at least"
            )
        for value in self.from_seconds:
            _finite_in("from_seconds", value, 0.0, 1e4, with_lo=True)
        _finite_in("margin_metres", self.margin_metres, 0.0, 100.0, with_lo=True)


#: The default method: the one that finishes fastest in ``benchmarks/sprint.py``.
DEFAULT_METHOD = "beam"


def method_class(method: str) -> Any:
    """The ``Search`` class registered as ``method`` (:mod:`totter.search.registry`).

    Raises:
        SearchConfigError: For a name no method has, listing the valid ones.
    """
    if method not in METHODS:
        raise SearchConfigError(
            f"unknown search method {method!r} (valid: {', '.join(sorted(METHODS))})"
        )
    return METHODS[method]


@dataclass(frozen=True)
class SearchConfig:
    """One search: the method, its settings, the seed and the budgets.

    Attributes:
        method: ``beam``, ``portfolio``, ``archive``, ``horizon`` or ``polish``.
        seed: Seed of the search's random generator.
        segment: Updates a key effect is held for (at least 2, so that a run is also a
            Bitmask-Duration genome, whose genes last at least 50 ms).
        max_game_seconds: Give up on a run that has not finished by then (game seconds).
        minutes: Wall-clock budget, in minutes (summed over resumes).
        max_engine_updates: Engine-update budget (``None``: no limit). Unlike the wall
            clock, it stops a search at the same point on any machine.
        threads: Native threads (default: all cores); results do not depend on it.
        params: The method's settings (its dataclass; default: its defaults).
        start_keys: Keys played from spawn before the search starts (for example an
            evolved gait's first seconds); the run found begins with them.
        pre_click_updates: Updates the game runs before its first click (see
            ``totter.game.Game``): the search plays that game, and its run file says so.
        start_run: The finished run a ``polish`` starts from (every update's mask).
        first: Stop at the first finish (``beam``, ``portfolio``); otherwise the search
            goes on polishing that run until a budget is spent.
    """

    method: str = DEFAULT_METHOD
    seed: int = 1
    segment: int = 5
    max_game_seconds: float = 100.0
    minutes: float = 10.0
    max_engine_updates: int | None = None
    threads: int | None = None
    params: Any = field(default=None)
    start_keys: tuple[int, ...] = ()
    pre_click_updates: int = 0
    start_run: tuple[int, ...] = ()
    first: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_keys", tuple(int(m) for m in self.start_keys))
        object.__setattr__(self, "start_run", tuple(int(m) for m in self.start_run))
        cls = method_class(self.method).settings
        if self.params is None:
            object.__setattr__(self, "params", cls())
        elif not isinstance(self.params, cls):
            raise SearchConfigError(
                f"params of method {self.method!r} must be a {cls.__name__}, "
                f"got {type(self.params).__name__}"
            )
        self.validate()

    @property
    def max_updates(self) -> int:
        """The run-length limit in updates."""
        return round(self.max_game_seconds * UPDATES_PER_SECOND)

    def validate(self) -> None:
        """Raises :class:`SearchConfigError` naming a bad value."""
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
            raise SearchConfigError(f"seed must be a whole number in 0..{MAX_SEED}, got {seed!r}")
        if isinstance(self.segment, bool) or not isinstance(self.segment, int):
            raise SearchConfigError(f"segment must be a whole number, got {self.segment!r}")
        if not 2 <= self.segment <= 300:
            raise SearchConfigError(f"segment must be in 2..300 updates, got {self.segment}")
        _finite_in("max_game_seconds", self.max_game_seconds, 0.0, 10_000.0)
        _finite_in("minutes", self.minutes, 0.0, 1e6)
        if self.max_engine_updates is not None:
            _whole_in("max_engine_updates", self.max_engine_updates, 10**15)
        if self.threads is not None:
            _whole_in("threads", self.threads, MAX_THREADS)
        _whole_in("pre_click_updates", self.pre_click_updates, MAX_UPDATES_LIMIT, lower=0)
        if any(not 0 <= m <= 15 for m in self.start_keys + self.start_run):
            raise SearchConfigError("start_keys and start_run must be key masks in 0-15")
        if not isinstance(self.first, bool):
            raise SearchConfigError(f"first must be true or false, got {self.first!r}")
        if (self.method == "polish") != bool(self.start_run):
            raise SearchConfigError(
                "a polish needs the run it starts from (start_run), and only a polish takes one"
            )
        if self.start_run and self.start_keys:
            raise SearchConfigError("a polish starts from a whole run, not from start keys")
        if len(self.start_keys) >= self.max_updates:
            raise SearchConfigError(
                f"start_keys ({len(self.start_keys)} updates) must end before "
                f"max_game_seconds ({self.max_updates} updates)"
            )
        self.params.validate()

    def identity(self) -> dict[str, Any]:
        """What decides the search's result: every setting but the budgets and threads."""
        identity = {
            "method": self.method,
            "seed": self.seed,
            "segment": self.segment,
            "max_game_seconds": self.max_game_seconds,
            "params": _params_identity(self.params, self.first),
            "start_keys": _digest(self.start_keys),
            "start_run": _digest(self.start_run),
            "first": self.first,
        }
        if self.pre_click_updates:  # absent at 0, as in checkpoints from before it existed
            identity["pre_click_updates"] = self.pre_click_updates
        # Through JSON, so that it equals what a checkpoint stored (tuples as lists,
        # nested settings as objects).
        return json.loads(json.dumps(identity))

    def spawn(self) -> Game:
        """A fresh game as this search plays it (clicked after ``pre_click_updates``)."""
        return Game(pre_click_updates=self.pre_click_updates)


def _params_identity(params: Any, first: bool) -> dict[str, Any]:
    """A method's settings as its identity: every field, but the anytime ones where idle.

    A beam's ``then_widths``, ``then_race`` and ``race_seconds`` came later than the other
    settings; they change nothing in a ``first`` search, where ``then_widths`` is empty,
    or in a portfolio's lanes, and the race's two change nothing with ``then_race`` 1, so
    they are left out there and checkpoints from before them resume.
    """
    table = asdict(params)
    if isinstance(params, BeamConfig) and (first or not params.then_widths):
        for name in _ANYTIME_FIELDS:
            del table[name]
    elif isinstance(params, BeamConfig) and params.then_race == 1:
        # One beam, no race: the anytime search of before the race, whose checkpoints
        # resume with --param then_race=1.
        del table["then_race"], table["race_seconds"]
    for lane in table.get("lanes", ()) if isinstance(params, PortfolioConfig) else ():
        for name in _ANYTIME_FIELDS:
            del lane[name]
    return table


#: A beam's settings that only an anytime search (after its first finish) reads.
_ANYTIME_FIELDS = ("then_widths", "then_race", "race_seconds")


def _digest(keys: tuple[int, ...]) -> str | None:
    """A short hash of key masks for a checkpoint to match (None when there are none)."""
    return hashlib.sha256(bytes(keys)).hexdigest()[:16] if keys else None
