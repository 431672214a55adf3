"""Measure how closely the engine tracks the real game on recorded reference runs.

A reference file (``.npz``, format in the shared reference README) holds key schedules
and the real game's per-update states. This module runs every schedule on the engine
with :func:`totter.game.rollout` and reports, per run and in summary:

- the first update at which any part's centre (x, y) is more than 0.01, 0.1 and 1 world
  units (Euclidean distance) from the reference; a run that never leaves the reference
  within its recorded states reports ``n_rec + 1`` and is marked *censored* ("never");
- whether the outcome class (fallen / finished / timeout) agrees;
- the end-update and final-distance differences (engine minus reference);
- the Spearman rank correlation of final distances over all runs.

Usage::

    python -m totter.fidelity PATH.npz [--json] [--threads N]

A set of *whole runs* (a ``run_length`` key, as in ``far/far.npz``, or states recorded
past the looped sets' 45 s) is played without looping, each run for its own length; a
looped set (``dev``, ``devlong``) repeats each schedule up to 1350 updates. Either way
the first figure is the count of *exact* runs: every float64 of every part's state equal
to the real game's, bit for bit, at every recorded update, with the same outcome and end
update.

An engine state missing where the reference has one (the engine's game ended earlier)
counts as diverged: the engine no longer tracks the real game there. In the summary a
censored run counts as never leaving the reference (it matched the whole recorded game),
so a perfect engine meets every floor; the medians with censored runs taken at
``n_rec + 1`` are also given, as lower bounds.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import zipfile
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from totter.errors import InputError
from totter.game import DEFAULT_MAX_UPDATES, MAX_UPDATES_LIMIT, PARTS, RUN_STATUS, rollout
from totter.web.replay import finite_json

if TYPE_CHECKING:
    from rich.console import Console

#: Distances (world units) at which a run counts as having left the reference.
THRESHOLDS: tuple[float, ...] = (0.01, 0.1, 1.0)
#: The threshold the issue's floors are stated for.
KEY_THRESHOLD = 0.1
#: A run "tracks well" when its first > 0.1 update is at least this (or never).
GOOD_TRACKING_UPDATES = 30
#: Outcome classes, as :func:`totter.game.rollout` reports them.
OUTCOMES: tuple[str, ...] = tuple(str(s) for s in RUN_STATUS)
#: Keys a reference file must hold.
REQUIRED_KEYS: tuple[str, ...] = (
    "masks",
    "states",
    "n_rec",
    "outcome",
    "end_update",
    "final_score",
)
#: The floors of issue 2, stated for the 40-run dev set (36 and 38 of 40); the two
#: counts are applied as fractions of the runs so that other sets can be judged.
FLOORS: dict[str, float] = {
    "median_first_over_0.1": 90,
    "runs_first_over_0.1_at_least_30": 36 / 40,
    "outcome_agreement": 38 / 40,
    "spearman_final_distance": 0.9,
}
#: Runs traced per native call, to bound memory for large files.
CHUNK_RUNS = 256
#: Trace memory per native call for long runs.
TRACE_BUDGET_BYTES = 256 * 1024**2


class FidelityError(InputError):
    """A reference file that cannot be used, with a one-line reason."""


@dataclass(frozen=True)
class Reference:
    """The parts of a reference file the comparison uses.

    Attributes:
        path: Where it was loaded from.
        names: One name per run.
        masks: uint8 (R, N) key schedules, one mask per update.
        states: float64 (R, T, 12, 6) real-game states; index 0 = spawn.
        n_rec: int (R,) last recorded state index of each run.
        outcome: str (R,) ``fallen`` / ``finished`` / ``timeout``.
        end_update: int (R,) the update at which the real game ended (N on timeout).
        final_score: float64 (R,) the real game's score at the end, in metres.
        run_length: int (R,) updates in each whole-run schedule (played once, no
            looping), or None for a looped set.
        pre_click_updates: int (R,) updates each run's page ran before its first click
            (``preclick/preclick.npz``); all 0 when the file does not say.
    """

    path: str
    names: list[str]
    masks: np.ndarray
    states: np.ndarray
    n_rec: np.ndarray
    outcome: np.ndarray
    end_update: np.ndarray
    final_score: np.ndarray
    run_length: np.ndarray | None = None
    pre_click_updates: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.names)

    def pre_click(self, indices: Sequence[int]) -> list[int]:
        """The updates before the first click of the runs ``indices``."""
        if self.pre_click_updates is None:
            return [0] * len(indices)
        return [int(self.pre_click_updates[i]) for i in indices]

    @property
    def whole_runs(self) -> bool:
        """True when the schedules are whole runs, played once each for their length."""
        return self.run_length is not None


@dataclass(frozen=True)
class FirstOver:
    """The first update at which a run left the reference by more than a threshold.

    Attributes:
        threshold: Distance in world units.
        update: The first state index (= update count) above it, or ``n_rec + 1``.
        censored: True when the run never went above it within its recorded states.
    """

    threshold: float
    update: int
    censored: bool


@dataclass(frozen=True)
class RunComparison:
    """Engine versus reference for one schedule."""

    name: str
    n_rec: int
    first_over: tuple[FirstOver, ...]
    ref_outcome: str
    sim_outcome: str
    outcome_agrees: bool
    ref_end_update: int
    sim_end_update: int
    end_update_diff: int
    ref_distance: float
    sim_distance: float
    distance_diff: float
    exact: bool = False

    def first(self, threshold: float) -> FirstOver:
        """The :class:`FirstOver` entry for ``threshold``."""
        for f in self.first_over:
            if math.isclose(f.threshold, threshold):
                return f
        raise KeyError(f"no first-over figure for threshold {threshold}")


@dataclass(frozen=True)
class Summary:
    """Figures over all runs of a reference file (see :func:`summarize`).

    ``median_first_over`` is ``inf`` ("never"; ``null`` in JSON, with
    ``median_first_over_never`` true) when most runs never left the reference.
    """

    n_runs: int
    exact_runs: int
    median_first_over: dict[str, float]
    median_first_over_never: dict[str, bool]
    median_first_over_lower_bound: dict[str, float]
    censored_first_over: dict[str, int]
    runs_first_over_0_1_at_least_30: int
    outcome_agreement: int
    median_abs_end_update_diff: float
    median_abs_distance_diff: float
    max_abs_distance_diff: float
    spearman_final_distance: float | None
    floors: dict[str, bool]


@dataclass(frozen=True)
class FidelityReport:
    """Per-run comparisons and their summary."""

    path: str
    max_updates: int
    thresholds: tuple[float, ...]
    runs: list[RunComparison]
    summary: Summary
    whole_runs: bool = False

    def to_dict(self) -> dict:
        """A JSON-ready dict (NaN becomes ``None``)."""
        runs = []
        for r in self.runs:
            d = asdict(r)
            d["first_over"] = {_tkey(f.threshold): asdict(f) for f in r.first_over}
            runs.append(d)
        out = {
            "exact_runs": self.summary.exact_runs,
            "n_runs": self.summary.n_runs,
            "path": self.path,
            "max_updates": self.max_updates,
            "whole_runs": self.whole_runs,
            "thresholds": list(self.thresholds),
            "summary": asdict(self.summary),
            "runs": runs,
        }
        return finite_json(out)


def _tkey(threshold: float) -> str:
    return f"{threshold:g}"


def load_reference(path: str | Path) -> Reference:
    """Loads and checks a reference ``.npz`` file.

    Args:
        path: The file.

    Returns:
        The :class:`Reference`.

    Raises:
        FidelityError: If the file is missing, unreadable, lacks a needed key, or its
            arrays have inconsistent shapes.
    """
    p = Path(path)
    if not p.exists():
        raise FidelityError(f"reference file not found: {p}")
    if not p.is_file():
        raise FidelityError(f"reference path is not a file: {p}")
    if not zipfile.is_zipfile(p):
        raise FidelityError(f"{p} is not a .npz file (not a zip archive)")
    try:
        data = np.load(p, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile) as e:
        raise FidelityError(f"cannot read {p} as a .npz file: {e}") from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise FidelityError(f"{p} is a single array, not a .npz reference file")
    with data:
        missing = [k for k in REQUIRED_KEYS if k not in data.files]
        if missing:
            raise FidelityError(f"{p} lacks the key(s) {', '.join(missing)} of a reference file")
        try:
            arrays = {
                k: data[k]
                for k in (*REQUIRED_KEYS, "names", "parts", "run_length", "pre_click_updates")
                if k in data.files
            }
        except ValueError as e:
            raise FidelityError(f"cannot read the arrays of {p}: {e}") from None
    return _check_reference(str(p), arrays)


def _check_reference(path: str, a: dict[str, np.ndarray]) -> Reference:
    masks, states = a["masks"], a["states"]
    if masks.ndim != 2 or masks.shape[0] == 0 or masks.shape[1] == 0:
        raise FidelityError(f"{path}: masks must be a non-empty 2-D array, got {masks.shape}")
    if not np.issubdtype(masks.dtype, np.integer):
        raise FidelityError(f"{path}: masks must be integers, got {masks.dtype}")
    if masks.min() < 0 or masks.max() > 15:
        raise FidelityError(f"{path}: masks must be 0-15")
    r = masks.shape[0]
    if states.ndim != 4 or states.shape[0] != r or states.shape[2:] != (len(PARTS), 6):
        raise FidelityError(
            f"{path}: states must be ({r}, T, {len(PARTS)}, 6), got {tuple(states.shape)}"
        )
    for k in ("n_rec", "outcome", "end_update", "final_score"):
        if a[k].shape != (r,):
            raise FidelityError(f"{path}: {k} must have shape ({r},), got {tuple(a[k].shape)}")
    n_rec = a["n_rec"].astype(np.int64)
    if n_rec.min() < 0 or n_rec.max() >= states.shape[1]:
        raise FidelityError(f"{path}: n_rec must be in 0..{states.shape[1] - 1}")
    outcome = a["outcome"].astype(str)
    bad = sorted(set(outcome) - set(OUTCOMES))
    if bad:
        raise FidelityError(f"{path}: unknown outcome(s) {bad}; expected {list(OUTCOMES)}")
    if "parts" in a and tuple(a["parts"].astype(str)) != PARTS:
        raise FidelityError(f"{path}: part order {list(a['parts'])} differs from {list(PARTS)}")
    names = [str(n) for n in a["names"]] if "names" in a else [f"run_{i}" for i in range(r)]
    if len(names) != r:
        raise FidelityError(f"{path}: names must have {r} entries, got {len(names)}")
    run_length = _run_lengths(path, a, masks.shape[1], states.shape[1], n_rec)
    pre_click = _pre_click_updates(path, a, r)
    return Reference(
        path=path,
        names=names,
        masks=masks.astype(np.uint8),
        states=states.astype(np.float64, copy=False),
        n_rec=n_rec,
        outcome=outcome,
        end_update=a["end_update"].astype(np.int64),
        final_score=a["final_score"].astype(np.float64),
        run_length=run_length,
        pre_click_updates=pre_click,
    )


def _pre_click_updates(path: str, a: dict[str, np.ndarray], r: int) -> np.ndarray | None:
    """Each run's updates before its first click, or None when the set does not say."""
    if "pre_click_updates" not in a:
        return None
    n = a["pre_click_updates"]
    if n.shape != (r,) or not np.issubdtype(n.dtype, np.integer):
        raise FidelityError(f"{path}: pre_click_updates must be ({r},) integers")
    if n.min() < 0 or n.max() > MAX_UPDATES_LIMIT:
        raise FidelityError(f"{path}: pre_click_updates must be in 0..{MAX_UPDATES_LIMIT}")
    return n.astype(np.int64)


def _run_lengths(
    path: str, a: dict[str, np.ndarray], n_masks: int, n_states: int, n_rec: np.ndarray
) -> np.ndarray | None:
    """Each run's length for a whole-run set, or None for a looped set.

    A set is whole-run when it says so (``run_length``) or when its states reach past
    the looped sets' 1350 updates (then every run is its full mask row).
    """
    r = len(n_rec)
    if "run_length" in a:
        lengths = a["run_length"]
        if lengths.shape != (r,) or not np.issubdtype(lengths.dtype, np.integer):
            raise FidelityError(f"{path}: run_length must be ({r},) integers")
        lengths = lengths.astype(np.int64)
        if lengths.min() < 1 or lengths.max() > n_masks:
            raise FidelityError(f"{path}: run_length must be in 1..{n_masks} (the mask columns)")
        if np.any(n_rec > lengths):
            raise FidelityError(f"{path}: a run's recorded states reach past its run_length")
        return lengths
    if n_states - 1 > DEFAULT_MAX_UPDATES:
        if np.any(n_rec > n_masks):
            raise FidelityError(
                f"{path}: recorded states reach past the schedules' {n_masks} masks"
            )
        return np.full(r, n_masks, dtype=np.int64)
    return None


def states_equal(sim: np.ndarray, ref: np.ndarray) -> bool:
    """True when two state arrays hold the same float64 bits (``-0.0`` is not ``0.0``)."""
    if sim.shape != ref.shape:
        return False
    a = np.ascontiguousarray(sim, dtype=np.float64).view(np.uint64)
    b = np.ascontiguousarray(ref, dtype=np.float64).view(np.uint64)
    return bool(np.array_equal(a, b))


def centre_errors(sim: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """The largest part-centre distance at each state index.

    Args:
        sim: Engine states (T, 12, 6) (or (T, 12, >=2)); NaN where the engine has none.
        ref: Reference states of the same shape.

    Returns:
        float64 (T,): per index, the max over parts of the Euclidean distance between the
        (x, y) centres; ``inf`` where either state is missing (NaN).
    """
    if sim.shape[:2] != ref.shape[:2]:
        raise InputError(f"state shapes differ: {sim.shape} vs {ref.shape}")
    d = np.hypot(sim[..., 0] - ref[..., 0], sim[..., 1] - ref[..., 1])
    d = np.where(np.isnan(d), np.inf, d)
    return d.max(axis=-1)


def first_over(errors: np.ndarray, n_rec: int, threshold: float) -> FirstOver:
    """The first state index in ``0..n_rec`` whose error exceeds ``threshold``.

    Args:
        errors: Per-index errors, as from :func:`centre_errors`.
        n_rec: Last index to compare (inclusive).
        threshold: Distance in world units.

    Returns:
        A :class:`FirstOver`; ``update = n_rec + 1`` and ``censored = True`` if no
        compared index exceeds the threshold.
    """
    if not 0 <= n_rec < len(errors):
        raise InputError(f"n_rec {n_rec} outside 0..{len(errors) - 1}")
    over = np.flatnonzero(errors[: n_rec + 1] > threshold)
    if over.size == 0:
        return FirstOver(float(threshold), int(n_rec) + 1, True)
    return FirstOver(float(threshold), int(over[0]), False)


def compare_run(
    name: str,
    sim_states: np.ndarray,
    ref_states: np.ndarray,
    n_rec: int,
    sim_outcome: str,
    ref_outcome: str,
    sim_end: int,
    ref_end: int,
    sim_distance: float,
    ref_distance: float,
    thresholds: Sequence[float] = THRESHOLDS,
) -> RunComparison:
    """Compares one engine run with its reference run.

    Args:
        name: The run's name.
        sim_states: Engine trace (at least ``n_rec + 1`` indices, (.., 12, 6)).
        ref_states: Reference states (at least ``n_rec + 1`` indices).
        n_rec: Last recorded reference index.
        sim_outcome: The engine's outcome class.
        ref_outcome: The real game's outcome class.
        sim_end: The engine's end update.
        ref_end: The real game's end update.
        sim_distance: The engine's final score (m).
        ref_distance: The real game's final score (m).
        thresholds: Distances for the first-over figures.

    Returns:
        The :class:`RunComparison`.
    """
    k = n_rec + 1
    if len(sim_states) < k or len(ref_states) < k:
        raise InputError(f"{name}: need {k} states, got {len(sim_states)} and {len(ref_states)}")
    errors = centre_errors(sim_states[:k], ref_states[:k])
    exact = (
        states_equal(sim_states[:k], ref_states[:k])
        and str(sim_outcome) == str(ref_outcome)
        and int(sim_end) == int(ref_end)
    )
    return RunComparison(
        name=name,
        n_rec=int(n_rec),
        first_over=tuple(first_over(errors, n_rec, t) for t in thresholds),
        ref_outcome=str(ref_outcome),
        sim_outcome=str(sim_outcome),
        outcome_agrees=str(ref_outcome) == str(sim_outcome),
        ref_end_update=int(ref_end),
        sim_end_update=int(sim_end),
        end_update_diff=int(sim_end) - int(ref_end),
        ref_distance=float(ref_distance),
        sim_distance=float(sim_distance),
        distance_diff=float(sim_distance) - float(ref_distance),
        exact=exact,
    )


def spearman(a: Sequence[float], b: Sequence[float]) -> float | None:
    """Spearman rank correlation, or ``None`` when undefined (fewer than 2 or constant)."""
    from scipy.stats import spearmanr

    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if len(x) < 2 or np.all(x == x[0]) or np.all(y == y[0]):
        return None
    rho = float(spearmanr(x, y).statistic)
    return rho if math.isfinite(rho) else None


def censored_median(values: Sequence[float]) -> float:
    """The median, with ``inf`` standing for "never" (a censored run).

    With an even count whose upper middle value is ``inf`` and lower one finite, the
    lower one is taken (conservative); otherwise it is the ordinary median.
    """
    v = np.sort(np.asarray(values, dtype=float))
    if v.size == 0:
        raise InputError("median of no values")
    n = v.size
    lo, hi = v[(n - 1) // 2], v[n // 2]
    if math.isinf(hi) and not math.isinf(lo):
        return float(lo)
    return float(lo) if lo == hi else float((lo + hi) / 2)


def _first_or_never(f: FirstOver) -> float:
    return math.inf if f.censored else float(f.update)


def summarize(runs: Sequence[RunComparison], thresholds: Sequence[float] = THRESHOLDS) -> Summary:
    """Summary figures over runs.

    A censored run (it never left the reference while the real game was recorded, up to
    the end of that game) counts as *never* (``inf``) in the medians and as tracking in the
    count of runs with first > 0.1 at or after update 30: a perfect engine passes every
    floor. ``median_first_over_lower_bound`` instead counts censored runs at their
    ``n_rec + 1`` (what is observed), a lower bound of the median.

    Args:
        runs: Per-run comparisons.
        thresholds: The thresholds they were computed for.

    Returns:
        The :class:`Summary`, including which of the issue's floors hold.
    """
    if not runs:
        raise InputError("no runs to summarize")
    med = {
        _tkey(t): censored_median([_first_or_never(r.first(t)) for r in runs]) for t in thresholds
    }
    low = {_tkey(t): float(np.median([r.first(t).update for r in runs])) for t in thresholds}
    cens = {_tkey(t): sum(r.first(t).censored for r in runs) for t in thresholds}
    good = sum(
        r.first(KEY_THRESHOLD).censored or r.first(KEY_THRESHOLD).update >= GOOD_TRACKING_UPDATES
        for r in runs
    )
    agree = sum(r.outcome_agrees for r in runs)
    dd = np.abs([r.distance_diff for r in runs])
    rho = spearman([r.sim_distance for r in runs], [r.ref_distance for r in runs])
    key = _tkey(KEY_THRESHOLD)
    floors = {
        "median_first_over_0.1": med[key] >= FLOORS["median_first_over_0.1"],
        "runs_first_over_0.1_at_least_30": good
        >= FLOORS["runs_first_over_0.1_at_least_30"] * len(runs) - 1e-9,
        "outcome_agreement": agree >= FLOORS["outcome_agreement"] * len(runs) - 1e-9,
        "spearman_final_distance": rho is not None and rho >= FLOORS["spearman_final_distance"],
    }
    return Summary(
        n_runs=len(runs),
        exact_runs=sum(r.exact for r in runs),
        median_first_over=med,
        median_first_over_never={k: math.isinf(v) for k, v in med.items()},
        median_first_over_lower_bound=low,
        censored_first_over=cens,
        runs_first_over_0_1_at_least_30=int(good),
        outcome_agreement=int(agree),
        median_abs_end_update_diff=float(np.median(np.abs([r.end_update_diff for r in runs]))),
        median_abs_distance_diff=float(np.median(dd)),
        max_abs_distance_diff=float(dd.max()),
        spearman_final_distance=rho,
        floors=floors,
    )


def evaluate(
    ref: Reference,
    *,
    threads: int | None = None,
    max_updates: int = DEFAULT_MAX_UPDATES,
    thresholds: Sequence[float] = THRESHOLDS,
) -> FidelityReport:
    """Runs every schedule of ``ref`` on the engine and compares.

    Args:
        ref: A loaded reference.
        threads: Native threads for :func:`totter.game.rollout` (default: all cores).
        max_updates: Updates per run of a looped set (the outcome class is defined at
            1350); a whole-run set plays each run for its own ``run_length`` instead.
        thresholds: Distances for the first-over figures.

    Returns:
        The :class:`FidelityReport`.
    """
    if ref.run_length is None and ref.n_rec.max() > max_updates:
        raise FidelityError(
            f"{ref.path}: recorded states reach update {int(ref.n_rec.max())}, "
            f"beyond max_updates {max_updates}"
        )
    runs: list[RunComparison | None] = [None] * len(ref)
    for indices, limit, loop in _batches(ref, max_updates):
        per_call = _chunk_runs(limit)
        for lo in range(0, len(indices), per_call):
            chunk = indices[lo : lo + per_call]
            masks = ref.masks[chunk, : limit if not loop else ref.masks.shape[1]]
            res = rollout(
                masks,
                limit,
                loop=loop,
                trace=True,
                threads=threads,
                pre_click_updates=ref.pre_click(chunk),
            )
            assert res.trace is not None
            for j, i in enumerate(chunk):
                runs[i] = compare_run(
                    ref.names[i],
                    res.trace[j],
                    ref.states[i],
                    int(ref.n_rec[i]),
                    str(res.status[j]),
                    str(ref.outcome[i]),
                    int(res.updates[j]),
                    int(ref.end_update[i]),
                    float(res.distance[j]),
                    float(ref.final_score[i]),
                    thresholds,
                )
            del res
    done = [r for r in runs if r is not None]
    return FidelityReport(
        path=ref.path,
        max_updates=int(max_updates if ref.run_length is None else ref.run_length.max()),
        thresholds=tuple(float(t) for t in thresholds),
        runs=done,
        summary=summarize(done, thresholds),
        whole_runs=ref.whole_runs,
    )


def _batches(ref: Reference, max_updates: int) -> list[tuple[list[int], int, bool]]:
    """Groups of runs played with one limit: (run indices, update limit, loop)."""
    if ref.run_length is None:
        return [(list(range(len(ref))), int(max_updates), True)]
    groups: dict[int, list[int]] = {}
    for i, n in enumerate(ref.run_length):
        groups.setdefault(int(n), []).append(i)
    return [(idx, n, False) for n, idx in sorted(groups.items())]


def _chunk_runs(limit: int) -> int:
    """Runs traced per native call: at most CHUNK_RUNS, and about 256 MiB of trace."""
    per_run = (limit + 1) * len(PARTS) * 6 * 8
    return max(1, min(CHUNK_RUNS, TRACE_BUDGET_BYTES // per_run))


def run_fidelity(path: str | Path, *, threads: int | None = None) -> FidelityReport:
    """Loads ``path`` and evaluates the engine on it (see :func:`evaluate`)."""
    return evaluate(load_reference(path), threads=threads)


def _fmt_first(f: FirstOver) -> str:
    return f"never ({f.update})" if f.censored else str(f.update)


def _fmt_float(v: float | None, spec: str = ".3f") -> str:
    return "n/a" if v is None or not math.isfinite(v) else format(v, spec)


def _fmt_median(v: float) -> str:
    return "never" if math.isinf(v) else f"{v:g}"


def _count_floor(key: str, n: int) -> str:
    return f">= {math.ceil(FLOORS[key] * n - 1e-9)}/{n}"


def print_report(report: FidelityReport, console: Console | None = None) -> None:
    """Prints the per-run table and the summary with Rich.

    Args:
        report: The report.
        console: A ``rich.console.Console`` (default: a new one on stdout).
    """
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    # Wide enough for every column when stdout is a pipe or a file.
    con = console if console is not None else Console(width=None if sys.stdout.isatty() else 150)
    s = report.summary
    kind = "whole runs, each played once for its length" if report.whole_runs else "looped"
    con.print(
        f"exact runs: {s.exact_runs}/{s.n_runs} (every float64 of every part at every "
        f"recorded update, same outcome and end update; {kind})",
        markup=False,
        highlight=False,
    )
    table = Table(title=f"Fidelity: {escape(str(report.path))}", show_lines=False)
    table.add_column("run")
    table.add_column("exact", justify="center")
    for t in report.thresholds:
        table.add_column(f"first >{t:g}", justify="right")
    for col in ("real", "engine", "agree", "Δend", "real m", "engine m", "Δm"):
        table.add_column(col, justify="right")
    for r in report.runs:
        table.add_row(
            escape(r.name),
            "yes" if r.exact else "[red]no[/red]",
            *(_fmt_first(f) for f in r.first_over),
            r.ref_outcome,
            r.sim_outcome,
            "yes" if r.outcome_agrees else "[red]NO[/red]",
            f"{r.end_update_diff:+d}",
            f"{r.ref_distance:.1f}",
            f"{r.sim_distance:.1f}",
            f"{r.distance_diff:+.1f}",
        )
    con.print(table)
    n = s.n_runs
    st = Table(
        title="Summary",
        show_header=True,
        caption="floors: issue 2 (stated for the 40-run dev set; counts scale with the runs)",
    )
    st.add_column("figure")
    st.add_column("value", justify="right")
    st.add_column("floor", justify="right")
    st.add_column("met", justify="center")
    met = {k: ("yes" if v else "[red]no[/red]") for k, v in s.floors.items()}
    for t in report.thresholds:
        k = _tkey(t)
        floor = f">= {FLOORS['median_first_over_0.1']:g}" if math.isclose(t, KEY_THRESHOLD) else ""
        st.add_row(
            f"median first update > {k}",
            f"{_fmt_median(s.median_first_over[k])} "
            f"({s.censored_first_over[k]} censored; {s.median_first_over_lower_bound[k]:g} "
            "at n_rec+1)",
            floor,
            met["median_first_over_0.1"] if floor else "",
        )
    st.add_row(
        f"runs with first > {KEY_THRESHOLD:g} at >= {GOOD_TRACKING_UPDATES}",
        f"{s.runs_first_over_0_1_at_least_30}/{n}",
        _count_floor("runs_first_over_0.1_at_least_30", n),
        met["runs_first_over_0.1_at_least_30"],
    )
    st.add_row(
        "outcome class agreement",
        f"{s.outcome_agreement}/{n}",
        _count_floor("outcome_agreement", n),
        met["outcome_agreement"],
    )
    st.add_row("median |Δ end update|", f"{s.median_abs_end_update_diff:g}", "", "")
    st.add_row(
        "median / max |Δ final distance| (m)",
        f"{s.median_abs_distance_diff:.2f} / {s.max_abs_distance_diff:.2f}",
        "",
        "",
    )
    st.add_row(
        "Spearman of final distances",
        _fmt_float(s.spearman_final_distance),
        f">= {FLOORS['spearman_final_distance']:g}",
        met["spearman_final_distance"],
    )
    con.print(st)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: ``python -m totter.fidelity PATH.npz [--json] [--threads N]``.

    Returns:
        0 on success, 2 on a usage or input error.
    """
    ap = argparse.ArgumentParser(
        prog="python -m totter.fidelity",
        description="Compare the engine with recorded real-game runs.",
    )
    ap.add_argument("path", help="reference .npz file (e.g. reference/dev/dev.npz)")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead")
    ap.add_argument("--threads", type=int, default=None, help="native threads (default: all)")
    args = ap.parse_args(argv)
    try:
        report = run_fidelity(args.path, threads=args.threads)
    except (ValueError, TypeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(report.to_dict(), allow_nan=False))
    else:
        print_report(report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
