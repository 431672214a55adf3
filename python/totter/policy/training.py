"""``train-policy``: the two recipes that train a closed-loop policy.

Every stage shares one budget of engine updates (``minutes`` times
:data:`UPDATES_PER_MINUTE`, so a training stops at the same point on any machine and its
result depends only on its settings and seed, never on the thread count).

``recipe="rhythm"`` (the default) evolves a linear policy over the features, its clock
included, by CMA-ES on perturbed starts (:mod:`totter.policy.rhythm`): the policy that
finishes. ``recipe="dagger"`` learns an MLP from the search in three stages:

1. **Imitation.** The beam (:func:`~totter.policy.expert.expert_run`) finds a finished
   run from each of ``expert_runs`` perturbed starts; the policy learns their keys
   (:func:`~totter.policy.fit.fit`) at the states their exact replays pass through.
2. **DAgger.** Each round plays the policy on ``dagger_starts`` fresh perturbed starts,
   half of them taken over from an expert run part-way (so the policy also meets the
   later race, the hurdle and the finish, before it can get there itself). Where a run
   ends short of the finish, the beam continues from states the policy reached (exactly
   as it left them: ``label_back`` updates before the end and every ``label_every``
   updates before that); its keys label the states on the way, every label joins the
   data set, and the policy is fitted again. (``expert="rollout"``: a cheaper teacher, a
   one-step search at each state with the policy's own rollouts as its look-ahead.)
3. **ES.** Antithetic OpenAI-ES over the weights (:func:`~totter.policy.evolve.es_step`),
   scored on ``es_starts`` perturbed starts per step; a step is kept only when the policy
   it gives scores at least as well on a fixed check set.

The state after every round is a checkpoint (``checkpoint.npz`` and the policy so far in
the training directory); a training started again with the same settings resumes there.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from totter.atomic import atomic_path
from totter.errors import InputError
from totter.game import Game, continue_games
from totter.policy.evolve import EsSettings, EsState, es_step, run_score
from totter.policy.expert import expert_continuation, expert_run, rollout_labels
from totter.policy.fit import FitSettings, fit
from totter.policy.harness import JUDGE_MAX_UPDATES, Starts, perturbed_starts, run_pilots
from totter.policy.network import PolicyNet, save_policy
from totter.policy.rhythm import (
    RhythmSettings,
    cma_round,
    dump_cma,
    judge_policy,
    judgement_key,
    linear_policy,
    load_cma,
    new_cma,
    pool_round,
    window_policy,
    window_weights,
)
from totter.search.engine import LocalEngine

#: Engine updates a minute of training is worth: what two cores of the reference machine
#: (2-core AMD EPYC, 8 lanes) played per minute in a default training, its beams' Python
#: work included (about 250 k updates a second).
UPDATES_PER_MINUTE = 15_000_000
#: The recipes, the default first.
RECIPES = ("rhythm", "dagger")


@dataclass(frozen=True)
class TrainConfig:
    """A training: its budget, seed, network and the settings of its three stages.

    Attributes:
        minutes: The budget, as minutes of :data:`UPDATES_PER_MINUTE` engine updates.
        seed: Seed of every random choice (starts, minibatches, ES directions).
        recipe: ``"rhythm"`` (CMA-ES of a linear clock-driven policy, ``rhythm``'s
            settings; the fields of the MLP stages below are not used) or ``"dagger"``
            (the MLP: imitation, DAgger, ES).
        rhythm: The rhythm recipe's settings.
        hidden: Hidden layer sizes of the network (dagger).
        interval: Updates each decision holds (the beam's segment, so that its runs are
            exactly what such a policy can press).
        from_runs: Run files (finished runs, as ``sprint`` writes them) the imitation
            stage also learns from, each from its own start.
        expert_runs: Perturbed starts the imitation stage searches a run from.
        expert_width: Width of those beams.
        dagger_share: Share of the budget left after imitation that DAgger may use (the
            rest is ES's).
        dagger_starts: Policy runs per DAgger round.
        expert: DAgger's teacher: ``"rollout"`` (at each labelled state, every key effect
            held one decision and then the policy's own rollout of ``rollout_horizon``
            updates, :func:`~totter.policy.expert.rollout_labels`) or ``"beam"`` (a short
            beam from the state, :func:`~totter.policy.expert.expert_continuation`).
        rollout_horizon: Updates of the rollout teacher's look-ahead.
        rollout_tail: The rollout teacher labels every decision of this many updates
            before a run's end (short of the finish), and every ``rollout_every`` updates
            before that.
        rollout_every: See ``rollout_tail`` (0: only the tail).
        label_back: Updates before a run's end at which the beam teacher takes over.
        label_every: Also every this many updates along a run from where the policy
            took over (0: only near its end).
        label_horizon: Updates each expert continuation searches.
        label_width: Width of those beams.
        es_starts: Perturbed starts each ES step scores a policy on.
        check_starts: Perturbed starts that judge whether an ES step is kept.
        fit: How the network is fitted after imitation.
        refit: How it is fitted again after each DAgger round.
        es: The ES settings.
        threads: Native threads (results do not depend on it).
    """

    minutes: float = 60.0
    seed: int = 1
    recipe: str = "rhythm"
    rhythm: RhythmSettings = field(default_factory=RhythmSettings)
    hidden: tuple[int, ...] = (64, 64)
    interval: int = 5
    from_runs: tuple[str, ...] = ()
    expert_runs: int = 10
    expert_width: int = 32
    dagger_share: float = 0.8
    dagger_starts: int = 16
    expert: str = "beam"
    rollout_horizon: int = 90
    rollout_tail: int = 90
    rollout_every: int = 20
    label_back: tuple[int, ...] = (15, 40, 80)
    label_every: int = 60
    label_horizon: int = 90
    label_width: int = 8
    es_starts: int = 16
    check_starts: int = 64
    fit: FitSettings = field(default_factory=lambda: FitSettings(epochs=100, batch=128))
    refit: FitSettings = field(default_factory=lambda: FitSettings(epochs=15, batch=128))
    es: EsSettings = field(default_factory=EsSettings)
    threads: int | None = None

    def validate(self) -> None:
        """Raise :class:`InputError` naming the first setting that cannot train."""
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InputError(f"seed must be a whole number >= 0, got {self.seed!r}")
        if not 0 < self.minutes <= 10_000:
            raise InputError(f"minutes must be in (0, 10000], got {self.minutes!r}")
        if self.recipe not in RECIPES:
            raise InputError(f"recipe must be one of {', '.join(RECIPES)}, got {self.recipe!r}")
        self.rhythm.validate()
        if self.interval < 1 or not self.hidden or min(self.hidden) < 1:
            raise InputError("the network needs hidden layers of >= 1 unit and interval >= 1")
        dagger = self.recipe == "dagger"  # the rhythm recipe learns from no run
        if self.expert_runs < 0 or (dagger and self.expert_runs == 0 and not self.from_runs):
            raise InputError("expert_runs must be >= 1, or 0 with from_runs to learn from")
        for name in ("expert_width", "dagger_starts", "label_horizon"):
            if getattr(self, name) < 1:
                raise InputError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        if self.label_width < 1 or self.es_starts < 1 or self.check_starts < 1:
            raise InputError("label_width, es_starts and check_starts must be >= 1")
        if not 0.0 <= self.dagger_share <= 1.0:
            raise InputError(f"dagger_share must be in [0, 1], got {self.dagger_share!r}")
        if not self.label_back or min(self.label_back) < 1:
            raise InputError("label_back needs update counts >= 1")
        if self.expert not in ("rollout", "beam"):
            raise InputError(f"expert must be 'rollout' or 'beam', got {self.expert!r}")
        if self.rollout_horizon < 1 or self.rollout_tail < 0:
            raise InputError("rollout_horizon must be >= 1 and rollout_tail >= 0")
        if self.rollout_every < 0 or self.rollout_every % self.interval:
            raise InputError("rollout_every must be >= 0 and a multiple of interval")
        if self.label_every < 0 or self.label_every % self.interval:
            raise InputError("label_every must be >= 0 and a multiple of interval")
        self.fit.validate()
        self.refit.validate()
        self.es.validate()

    @property
    def budget(self) -> int:
        """The engine-update budget."""
        return int(self.minutes * UPDATES_PER_MINUTE)

    def identity(self) -> dict[str, Any]:
        """Everything that decides the result (threads do not)."""
        d = asdict(self)
        d.pop("threads")
        return json.loads(json.dumps(d))


@dataclass
class Progress:
    """Where a training stands (what a progress display shows)."""

    stage: str
    round: int
    played: int
    budget: int
    data: int
    last: dict[str, float]


@dataclass
class _State:
    stage: str = "imitation"
    round: int = 0
    played: int = 0
    features: list[np.ndarray] = field(default_factory=list)
    masks: list[np.ndarray] = field(default_factory=list)
    experts: list[tuple[int, np.ndarray]] = field(default_factory=list)
    policy: PolicyNet | None = None
    es: EsState | None = None
    check_score: float = -np.inf
    rng: dict[str, Any] = field(default_factory=dict)
    wall_seconds: float = 0.0
    # The rhythm recipe: the pool's best window gait so far (its worst start's score, its
    # period, its windows), the CMA-ES state, the best judgement's key.
    pool_best: tuple[float, float, np.ndarray] | None = None
    cma: Any = None
    best_key: tuple[float, float, float] | None = None


def _save(directory: Path, config: TrainConfig, state: _State) -> None:
    arrays: dict[str, np.ndarray] = {
        "features": np.concatenate(state.features) if state.features else np.zeros((0, 0)),
        "masks": np.concatenate(state.masks) if state.masks else np.zeros(0, np.uint8),
        "expert_pre_click": np.array([n for n, _ in state.experts], np.int64),
        "expert_lengths": np.array([len(k) for _, k in state.experts], np.int64),
        "expert_keys": np.concatenate([k for _, k in state.experts])
        if state.experts
        else np.zeros(0, np.uint8),
    }
    if state.policy is not None:
        arrays["params"] = state.policy.params
    if state.es is not None:
        arrays["es_m"], arrays["es_v"] = state.es.m, state.es.v
    if state.pool_best is not None:
        arrays["pool_weights"] = state.pool_best[2]
    if state.cma is not None:
        arrays["cma"] = dump_cma(state.cma)
    meta = {
        "identity": config.identity(),
        "stage": state.stage,
        "round": state.round,
        "played": state.played,
        "es_step": state.es.step if state.es else 0,
        "check_score": state.check_score,
        "rng": state.rng,
        "wall_seconds": state.wall_seconds,
        "pool_best": None if state.pool_best is None else list(state.pool_best[:2]),
        "best_key": state.best_key,
        "period": state.policy.period if state.policy is not None else None,
    }
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    with atomic_path(directory / "checkpoint.npz") as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays)


def _load(directory: Path, config: TrainConfig) -> _State | None:
    path = directory / "checkpoint.npz"
    if not path.is_file():
        return None
    try:
        with np.load(path) as z:
            a = {k: z[k] for k in z.files}
        meta = json.loads(a["meta"].tobytes().decode())
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(f"{path} is not a training checkpoint: {exc}") from None
    if meta.get("identity") != config.identity():
        raise InputError(
            f"{path} belongs to a training with other settings; use another directory "
            "or the same settings"
        )
    state = _State(stage=meta["stage"], round=meta["round"], played=meta["played"])
    state.rng, state.check_score = meta["rng"], float(meta["check_score"])
    state.wall_seconds = float(meta.get("wall_seconds", 0.0))
    if len(a["masks"]):
        state.features, state.masks = [a["features"]], [a["masks"]]
    at = 0
    for n, length in zip(a["expert_pre_click"], a["expert_lengths"], strict=True):
        state.experts.append((int(n), a["expert_keys"][at : at + length]))
        at += int(length)
    if "params" in a:
        dagger = config.recipe == "dagger"
        state.policy = PolicyNet(
            config.hidden if dagger else (),
            config.interval if dagger else config.rhythm.interval,
            float(meta.get("period") or 30.0),
            a["params"],
        )
    if meta.get("pool_best") is not None:
        metres, period = meta["pool_best"]
        state.pool_best = (float(metres), float(period), a["pool_weights"])
    if "cma" in a:
        state.cma = load_cma(a["cma"])
    if meta.get("best_key") is not None:
        state.best_key = tuple(float(v) for v in meta["best_key"])
    if "es_m" in a:
        state.es = EsState(a["es_m"], a["es_v"], int(meta["es_step"]))
    return state


def _finished_run(path: str) -> tuple[int, np.ndarray]:
    """(pre-click updates, keys) of a finished run file."""
    from totter.gaits.files import load_gait

    gait = load_gait(path)
    keys = np.asarray(gait.masks_for(JUDGE_MAX_UPDATES), np.uint8)
    runs = run_pilots(
        Starts(np.array([gait.pre_click_updates]), np.zeros(1, np.uint64), 0.0),
        schedules=[keys],
        max_updates=len(keys),
    )
    if runs.status[0] != "finished":
        raise InputError(f"{path}: not a finished run ({runs.status[0]} at {runs.distance[0]} m)")
    return gait.pre_click_updates, keys[: int(runs.updates[0])]


def _label_course(
    pre_click: int,
    prefix: np.ndarray,
    keys: np.ndarray,
    interval: int,
    threads: int | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The features and keys at each decision of ``keys`` played after ``prefix``."""
    run = run_pilots(
        Starts(np.array([pre_click]), np.zeros(1, np.uint64), 0.0),
        schedules=[np.concatenate([prefix, keys])],
        forced=[prefix],
        max_updates=len(prefix) + len(keys),
        record=True,
        interval=interval,
        threads=threads,
    )
    assert run.courses is not None
    c = run.courses[0]
    return c.features, c.wanted


class Trainer:
    """One training (see the module docs): :meth:`run` it, or step it round by round.

    Args:
        config: Its settings.
        directory: Where its checkpoint goes (resumed when one is there).
    """

    def __init__(self, config: TrainConfig, directory: str | Path) -> None:
        config.validate()
        self.config = config
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        loaded = _load(self.directory, config)
        first = "imitation" if config.recipe == "dagger" else "pool"
        self.state = loaded if loaded is not None else _State(stage=first)
        self.rng = np.random.default_rng(config.seed)
        if self.state.rng:
            self.rng.bit_generator.state = self.state.rng
        self.engine = LocalEngine(config.threads)
        self.resumed = loaded is not None

    @property
    def done(self) -> bool:
        """Whether every stage is over."""
        return self.state.stage == "done"

    @property
    def policy(self) -> PolicyNet | None:
        """The policy so far (None before imitation ends)."""
        return self.state.policy

    def progress(self, last: dict[str, float] | None = None) -> Progress:
        """Where it stands."""
        s = self.state
        return Progress(
            s.stage, s.round, s.played, self.config.budget, sum(len(m) for m in s.masks), last or {}
        )

    def _play_starts(self, stream: int, index: int, n: int) -> Starts:
        """Starts of one of the training's streams.

        0 experts, 1 DAgger, 2 check, 3 ES; the rhythm recipe: 2 check, 4 pool, 5 robust
        CMA-ES, 6 gait CMA-ES.
        """
        return perturbed_starts((self.config.seed, stream, index), n)

    def step(self) -> dict[str, float]:
        """One round of the current stage, then a checkpoint; returns its figures."""
        stage = self.state.stage
        began = time.monotonic()
        if stage == "imitation":
            out = self._imitation_round()
        elif stage == "dagger":
            out = self._dagger_round()
        elif stage == "es":
            out = self._es_round()
        elif stage == "pool":
            out = self._pool_round()
        elif stage == "gait":
            out = self._gait_round()
        elif stage == "robust":
            out = self._robust_round()
        else:
            return {}
        self.state.round += 1
        self.state.rng = self.rng.bit_generator.state
        self.state.wall_seconds += time.monotonic() - began
        _save(self.directory, self.config, self.state)
        if self.state.policy is not None:
            self.write_policy(self.directory / "policy.json")
        return out

    def write_policy(self, path: str | Path) -> None:
        """Write the policy so far, with what made it, to ``path``."""
        p = self.state.policy
        assert p is not None
        p.training = {
            "config": self.config.identity(),
            "stage": self.state.stage,
            "engine_updates": self.state.played,
            "wall_seconds": round(self.state.wall_seconds, 1),
            "samples": int(sum(len(m) for m in self.state.masks)),
        }
        save_policy(p, path)

    def _learn_run(self, pre_click: int, keys: np.ndarray) -> None:
        c = self.config
        self.state.experts.append((pre_click, keys))
        if len(keys):
            x, y = _label_course(pre_click, keys[:0], keys, c.interval, c.threads)
            self.state.features.append(x)
            self.state.masks.append(y)

    def _imitation_round(self) -> dict[str, float]:
        c = self.config
        if self.state.round == 0:
            for path in c.from_runs:
                self._learn_run(*_finished_run(path))
        i = len(self.state.experts) - len(c.from_runs)
        out: dict[str, float] = {}
        if i < c.expert_runs:
            start = self._play_starts(0, 0, c.expert_runs)
            before = self.engine.played
            pre = int(start.pre_click[i])
            run = expert_run(pre, self.engine, width=c.expert_width, seed=c.seed + i)
            self.state.played += self.engine.played - before
            keys = np.asarray(run.keys, np.uint8) if run is not None else np.zeros(0, np.uint8)
            self._learn_run(pre, keys)
            out = {"expert": float(i), "finish_seconds": len(keys) / 30.0 if run else np.nan}
        if len(self.state.experts) >= c.expert_runs + len(c.from_runs):
            if not self.state.masks:
                raise InputError("no expert run finished: the imitation stage has no data")
            policy = PolicyNet.random(c.hidden, self.rng, interval=c.interval)
            out["loss"] = fit(
                policy,
                np.concatenate(self.state.features),
                np.concatenate(self.state.masks),
                self.rng,
                c.fit,
            )
            self.state.policy = policy
            self.state.stage = "dagger"
        return out

    def _dagger_budget(self) -> int:
        return int(self.config.budget * self.config.dagger_share)

    def _dagger_round(self) -> dict[str, float]:
        c, s = self.config, self.state
        policy = s.policy
        assert policy is not None
        starts = self._play_starts(1, s.round, c.dagger_starts)
        experts = [(n, k) for n, k in s.experts if len(k)]
        # Half the starts: the policy takes over an expert's run part-way.
        n_take = c.dagger_starts // 2 if experts else 0
        games: list[Game] = []
        forced: list[np.ndarray] = []
        for j in range(c.dagger_starts):
            if j < n_take:
                n_e, keys = experts[int(self.rng.integers(len(experts)))]
                at = int(self.rng.integers(0, len(keys) // c.interval)) * c.interval
                games.append(Game(n_e))
                forced.append(keys[:at])
            else:
                games.append(Game(int(starts.pre_click[j])))
                forced.append(np.zeros(0, np.uint8))
        runs = run_pilots(
            starts,
            policies=[policy],
            games=games,
            game_index=np.arange(c.dagger_starts),
            forced=forced,
            record=True,
            threads=c.threads,
        )
        assert runs.courses is not None
        s.played += int(runs.updates.sum())
        if c.expert == "rollout":
            labels = self._rollout_labels(policy, runs, games)
        else:
            labels = self._beam_labels(runs, games, forced)
        loss = fit(
            policy,
            np.concatenate(s.features),
            np.concatenate(s.masks),
            self.rng,
            c.refit,
            restandardise=False,
        )
        if s.played >= self._dagger_budget():
            s.stage = "es"
            s.es = EsState.fresh(policy)
        own = runs.finish_seconds()[n_take:]
        return {
            "labels": float(labels),
            "loss": loss,
            "own_finished": float(np.mean(np.isfinite(own))) if len(own) else 0.0,
            "own_metres": float(np.mean(runs.distance[n_take:])) if len(own) else 0.0,
        }

    def _rollout_labels(self, policy: PolicyNet, runs: Any, games: list[Game]) -> int:
        """Label decisions of the runs with :func:`rollout_labels`; returns how many."""
        c, s = self.config, self.state
        every = max(1, c.rollout_every // c.interval) if c.rollout_every else 0
        rows: list[tuple[int, int, int]] = []  # (run, decision index, its update)
        for j, course in enumerate(runs.courses):
            at = course.decided_at.astype(np.int64) - games[j].updates
            end = len(course.masks)
            tail = end - c.rollout_tail if runs.status[j] != "finished" else end
            for d, u in enumerate(at):
                if u >= tail or (every and d % every == 0):
                    rows.append((j, d, int(u)))
        if not rows:
            return 0
        width = max(len(runs.courses[j].masks) for j, _, _ in rows)
        keys = np.zeros((len(rows), max(width, 1)), np.uint8)
        for r, (j, _, _) in enumerate(rows):
            m = runs.courses[j].masks
            keys[r, : len(m)] = m
        reached = continue_games(
            games,
            keys,
            starts=[j for j, _, _ in rows],
            lengths=[u for _, _, u in rows],
            threads=c.threads,
            states=True,
        )
        assert reached.games is not None
        seeds = self.rng.integers(0, 2**63, size=len(rows), dtype=np.uint64)
        labels, played = rollout_labels(
            policy,
            reached.games,
            horizon_updates=c.rollout_horizon,
            delay_seeds=seeds,
            threads=c.threads,
        )
        s.played += played + sum(u for _, _, u in rows)
        s.features.append(np.stack([runs.courses[j].features[d] for j, d, _ in rows]))
        s.masks.append(labels)
        return len(rows)

    def _beam_labels(self, runs: Any, games: list[Game], forced: list[np.ndarray]) -> int:
        """Label states near each run's end with :func:`expert_continuation`."""
        c, s = self.config, self.state
        labels = 0
        before = self.engine.played
        for j in range(c.dagger_starts):
            if runs.status[j] == "finished":
                continue
            full = runs.courses[j].masks  # from the start: the forced keys, then the policy's
            start_at = len(forced[j])
            points = {(len(full) - back) // c.interval * c.interval for back in c.label_back}
            if c.label_every:
                points.update(range(start_at + c.label_every, len(full) - 15, c.label_every))
            for u in sorted(points):
                if u < start_at + c.interval:
                    continue
                pre = games[j].pre_click_updates
                keys = expert_continuation(
                    pre,
                    full[:u],
                    c.label_horizon,
                    self.engine,
                    width=c.label_width,
                    seed=c.seed + s.round,
                )
                if keys is None:
                    continue
                x, y = _label_course(pre, full[:u], keys, c.interval, c.threads)
                s.features.append(x)
                s.masks.append(y)
                labels += len(y)
        s.played += self.engine.played - before
        return labels

    def _check(self, policy: PolicyNet) -> tuple[float, int]:
        starts = self._play_starts(2, 0, self.config.check_starts)
        runs = run_pilots(starts, policies=[policy], threads=self.config.threads)
        return float(run_score(runs).mean()), int(runs.updates.sum())

    def _es_round(self) -> dict[str, float]:
        c, s = self.config, self.state
        policy, es = s.policy, s.es
        assert policy is not None and es is not None
        if not np.isfinite(s.check_score):
            s.check_score, played = self._check(policy)
            s.played += played
        trial = PolicyNet(policy.hidden, policy.interval, policy.period, policy.params.copy())
        starts = self._play_starts(3, s.round, c.es_starts)
        mean, played = es_step(trial, es, starts, self.rng, c.es, c.threads)
        s.played += played
        score, played = self._check(trial)
        s.played += played
        kept = score >= s.check_score
        if kept:
            s.policy, s.check_score = trial, score
        if s.played >= c.budget:
            s.stage = "done"
        return {"population_score": mean, "check_score": s.check_score, "kept": float(kept)}

    def _pool_round(self) -> dict[str, float]:
        """One period's random window gaits; the last period starts CMA-ES."""
        c, s = self.config, self.state
        r = c.rhythm
        period = r.periods[s.round]
        starts = self._play_starts(4, 0, r.pool_starts)
        windows, score, played = pool_round(period, self.rng, starts, r, c.threads)
        s.played += played
        if s.pool_best is None or score > s.pool_best[0]:
            s.pool_best = (score, float(period), windows)
        if s.round + 1 == len(r.periods):
            assert s.pool_best is not None
            if r.gait_generations:
                s.stage = "gait"
                s.cma = new_cma(s.pool_best[2], r.sigma0, r, self.rng, diagonal=False)
            else:
                self._start_robust(s.pool_best[2])
        return {"period": float(period), "pool_score": score}

    def _start_robust(self, windows: np.ndarray) -> None:
        """The robust stage's CMA-ES, from the linear policy of window gait ``windows``."""
        c, s = self.config, self.state
        s.cma = new_cma(window_weights(windows), c.rhythm.robust_sigma0, c.rhythm, self.rng)
        s.stage = "robust"

    def _gait_round(self) -> dict[str, float]:
        """One CMA-ES generation of window gaits; the last starts the robust stage."""
        c, s = self.config, self.state
        r = c.rhythm
        assert s.pool_best is not None and s.cma is not None
        generation = s.round - len(r.periods)
        starts = self._play_starts(6, generation, r.gait_starts)
        best, mean, played = cma_round(s.cma, s.pool_best[1], starts, r, True, c.threads)
        s.played += played
        if s.played >= c.budget:
            self._judge_mean()
            s.stage = "done"
        elif generation + 1 == r.gait_generations:
            self._start_robust(s.cma.result.xfavorite)
        return {"best_score": best, "mean_score": mean}

    def _judge_mean(self) -> dict[str, float]:
        """Judge the CMA-ES mean on the check set; keep it if it is the best judged."""
        c, s = self.config, self.state
        assert s.pool_best is not None and s.cma is not None
        mean = s.cma.result.xfavorite
        if s.stage == "gait":
            candidate = window_policy(mean, s.pool_best[1], c.rhythm.interval)
        else:
            candidate = linear_policy(mean, s.pool_best[1], c.rhythm.interval)
        j, played = judge_policy(candidate, self._play_starts(2, 0, c.check_starts), c.threads)
        s.played += played
        key = judgement_key(j)
        if s.best_key is None or key > s.best_key:
            s.policy, s.best_key = candidate, key
        return {"check_success": j.success_rate, "check_metres": j.mean_distance}

    def _robust_round(self) -> dict[str, float]:
        """One CMA-ES generation on perturbed starts; now and then, the mean judged."""
        c, s = self.config, self.state
        r = c.rhythm
        assert s.pool_best is not None and s.cma is not None
        generation = s.round - len(r.periods) - r.gait_generations
        starts = self._play_starts(5, generation, r.starts)
        best, mean, played = cma_round(s.cma, s.pool_best[1], starts, r, threads=c.threads)
        s.played += played
        out = {"best_score": best, "mean_score": mean}
        over = s.played >= c.budget
        if (generation + 1) % r.check_every == 0 or over:
            out.update(self._judge_mean())
        if over:
            s.stage = "done"
        return out

    def run(
        self,
        on_round: Callable[[Progress], None] | None = None,
        out: str | Path | None = None,
    ) -> PolicyNet:
        """Train to the end of the budget (from the checkpoint, if any); returns the policy.

        Args:
            on_round: Called after every round with the progress.
            out: Also write the policy there after every round.
        """
        while not self.done:
            figures = self.step()
            if out is not None and self.state.policy is not None:
                self.write_policy(Path(out))
            if on_round is not None:
                on_round(self.progress(figures))
        assert self.state.policy is not None
        return self.state.policy
