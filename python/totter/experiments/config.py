"""Configuration of trials and experiments, and their TOML form.

A *trial* is one GA run, fully described by a :class:`TrialConfig`. An *arm* is a named
trial configuration repeated over several seeds. An *experiment* is a set of arms shown
side by side (one table, one figure); a *study* is a set of experiments loaded from one
TOML file. Arms are defined once, by name, and experiments refer to them, so an arm
shared by several experiments (the paper's steady-state Bitmask GA with Seeding(500, 25)
appears in all four) is run once.

TOML layout::

    [study]
    name = "paper"
    trials = 5            # trials per arm
    seed = 1              # study seed; trial i of every arm gets trial_seed(seed, i)

    [defaults]            # TrialConfig fields shared by every arm
    population = 25

    [arms.bitmask-seeded-500]
    representation = "bitmask"
    init = "seeded"
    pool = 500

    [experiments.2]
    title = "Initial population seeding"
    arms = { "Random" = "bitmask-random", "Seeded-500" = "bitmask-seeded-500" }

Every unknown key or arm name is an error naming the key and its line.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from totter.evaluation.registry import EVALUATORS, setting_owner
from totter.experiments.tomllines import ConfigError, Located
from totter.fitness import FITNESS
from totter.ga import ALGORITHMS, INITIALISATIONS, SEEDING_MAX_UPDATES, GAConfig
from totter.gaits.registry import REPRESENTATIONS, get_representation
from totter.nesting import MAX_NESTING, nesting_depth
from totter.units import UPDATES_PER_SECOND

#: Names accepted for ``TrialConfig.representation`` (the gait registry's).
REPRESENTATION_NAMES = tuple(REPRESENTATIONS)
#: Names accepted for ``TrialConfig.algorithm`` (the GA registry's).
ALGORITHM_NAMES = tuple(ALGORITHMS)
#: Names accepted for ``TrialConfig.init`` (the initialisation registry's).
INIT_NAMES = tuple(INITIALISATIONS)
#: Names accepted for ``TrialConfig.fitness`` (the fitness registry's).
FITNESS_NAMES = tuple(FITNESS)
#: Keys every trial's stored form has held at these values whatever its evaluator, since
#: before each evaluator kind held its own settings: a trial whose kind does not own them
#: still writes (and reads) them so, and every stored trial keeps its identity.
STORED_FOR_EVERY_TRIAL: dict[str, Any] = {"page": "totter", "url": None}


#: Upper bounds of the numbers of a trial or study: far above any real use, they turn a
#: slip of the keyboard (``pool = 5e8``) into an error instead of a run that never ends.
MAX_POPULATION = 100_000
MAX_POOL = 10_000_000
MAX_EVALUATIONS = 100_000_000
MAX_GAME_SECONDS = 3600.0
MAX_TRIALS = 100_000
#: Seeds are stored as SQLite integers (signed 64-bit).
MAX_SEED = 2**63 - 1


def game_updates(seconds: float) -> int:
    """A limit in game seconds as game updates (30 a second): the one conversion."""
    return round(seconds * UPDATES_PER_SECOND)


#: The GA's own defaults, which a trial's GA fields share (but for ``init``).
_GA = GAConfig()


@dataclass(frozen=True)
class TrialConfig:
    """Everything that defines one GA trial (one seed of one arm).

    Attributes:
        representation: Gait representation: ``keystroke``, ``keyup-keydown``, ``bitmask``
            or ``bitmask-duration``; or a feedback controller, ``controller`` (linear) or
            ``controller-mlp`` (8 tanh units).
        algorithm: ``steady-state``, ``generational`` or ``cellular``; ``cma-es`` for
            controllers.
        population: Population size (25 in the paper; the cellular GA needs a grid).
        init: Initialisation: ``random`` or ``seeded`` (Seeding(M, N) with N = population).
        pool: M, the seeding pool size (ignored for random initialisation).
        seeding_seconds: Game-second limit of a seeding evaluation (20 in the paper).
        seeding_counts: Whether seeding evaluations count toward the budget (the paper and
            the original code: no; they are stored and reported separately).
        crossover_probability: Probability that two parents are crossed (0.9).
        mutation_probability: Probability that a child is mutated (0.15); the start value
            when ``dynamic_mutation`` is on is 1.0 as in the paper's m(t).
        dynamic_mutation: Use m(t) = 1 - 0.85 t/T over the budget.
        dynamic_replacement: Use P_r(x) = (1 - f_x / F)^alpha(t) replacement.
        tournament_size: Tournament size; ``None`` means population / 4 as in the paper.
        time_limit_seconds: Game-second limit of an evaluation (45 in the paper).
        evaluations: The budget, in fitness evaluations (1000 in the paper).
        fitness: Fitness function name (``paper``: the paper's F(distance, minutes)).
        seed: The trial's seed; the runner sets it from the study seed and trial index.
        options: Extra algorithm options passed through unchanged (e.g. the cellular
            neighbourhood), for choices the paper leaves open.
        evaluator: The evaluator kind that plays the genomes, a name registered in
            :mod:`totter.evaluation.registry` (``engine``, our native engine, by default).
        evaluator_settings: The kind's own settings: an instance of the settings class
            it registers, or a table of them (``None``: its defaults; a kind without
            settings has ``None``). In TOML and the stored JSON they stand at the top
            level beside the other fields (:meth:`from_dict`, :meth:`to_dict`).
        start_genomes: Genomes (JSON text) the first population starts with.
    """

    representation: str = _GA.representation
    algorithm: str = _GA.algorithm
    population: int = _GA.population
    init: str = "seeded"  # the paper's trial; the bare GA (GAConfig) starts random
    pool: int = _GA.pool
    seeding_seconds: float = SEEDING_MAX_UPDATES / UPDATES_PER_SECOND
    seeding_counts: bool = _GA.seeding_counts
    crossover_probability: float = _GA.crossover_probability
    mutation_probability: float = _GA.mutation_probability
    dynamic_mutation: bool = _GA.dynamic_mutation
    dynamic_replacement: bool = _GA.dynamic_replacement
    tournament_size: int | None = _GA.tournament_size
    time_limit_seconds: float = 45.0
    evaluations: int = 1000
    fitness: str = "paper"
    seed: int = 0
    options: dict[str, Any] = field(default_factory=dict)
    evaluator: str = "engine"
    evaluator_settings: Any = None
    start_genomes: tuple[str, ...] = ()
    #: The trial's GA, made from the fields above and ``options`` (not a parameter).
    ga: GAConfig = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Validate every field; raise ConfigError naming the bad one."""
        _choice("representation", self.representation, REPRESENTATION_NAMES)
        _choice("algorithm", self.algorithm, ALGORITHM_NAMES)
        _choice("init", self.init, INIT_NAMES)
        _choice("fitness", self.fitness, FITNESS_NAMES)
        _choice("evaluator", self.evaluator, tuple(EVALUATORS))  # kinds registered since too
        self._check_evaluator_settings()
        # The population before the start genomes, which are counted against it: a bad
        # population is reported as itself, at its own line.
        _int_at_least("population", self.population, 2, MAX_POPULATION)
        self._check_start_genomes()
        _int_at_least("pool", self.pool, 1, MAX_POOL)
        _int_at_least("evaluations", self.evaluations, 1, MAX_EVALUATIONS)
        _int_at_least("seed", self.seed, 0, MAX_SEED)
        if self.tournament_size is not None:
            _int_at_least("tournament_size", self.tournament_size, 1, MAX_POPULATION)
        for name in ("crossover_probability", "mutation_probability"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ConfigError(f"{name} must be a number in [0, 1], got {value!r}", name)
            if not 0.0 <= float(value) <= 1.0:
                raise ConfigError(f"{name} must be in [0, 1], got {value}", name)
        for name in ("seeding_seconds", "time_limit_seconds"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not 0 < value <= MAX_GAME_SECONDS
            ):
                raise ConfigError(
                    f"{name} must be a number of game seconds in (0, {MAX_GAME_SECONDS:g}], "
                    f"got {value!r}",
                    name,
                )
        for name in ("seeding_counts", "dynamic_mutation", "dynamic_replacement"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name} must be true or false", name)
        if not isinstance(self.options, dict):
            raise ConfigError("options must be a table", "options")
        valid = GA_OPTION_NAMES
        for key in self.options:
            if key not in valid:
                raise ConfigError(f"unknown option {key!r} (valid: {', '.join(valid)})", "options")
        if self.init == "seeded" and self.pool < self.population:
            raise ConfigError(
                f"pool (M = {self.pool}) must be at least the population (N = {self.population})",
                "pool",
            )
        values = {name: getattr(self, name) for name in GA_SHARED_FIELDS}
        try:
            ga = GAConfig(**values, seeding_max_updates=self.seeding_max_updates, **self.options)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        object.__setattr__(self, "ga", ga)

    def _check_evaluator_settings(self) -> None:
        """The kind's settings, made from a table and checked by the kind."""
        kind = EVALUATORS[self.evaluator]
        cls, given = kind.settings_class(), self.evaluator_settings
        if cls is None:
            if given:
                raise _settings_of_another_kind(next(iter(given)))
            object.__setattr__(self, "evaluator_settings", None)
            return
        if given is None or isinstance(given, dict):
            table = dict(given or {})
            names = kind.setting_names()
            for key in table:
                if key not in names:
                    raise _settings_of_another_kind(key, kind.name)
            try:
                given = cls(**table)
            except ConfigError:
                raise
            except (TypeError, ValueError) as exc:
                raise ConfigError(f"evaluator {kind.name!r}: {exc}") from None
        elif not isinstance(given, cls):
            raise ConfigError(
                f"evaluator_settings of evaluator {kind.name!r} must be a {cls.__name__}, "
                f"got {type(given).__name__}"
            )
        check = getattr(given, "check", None)
        if callable(check):
            check(self)
        object.__setattr__(self, "evaluator_settings", given)

    def _check_start_genomes(self) -> None:
        given = self.start_genomes
        if isinstance(given, str) or not isinstance(given, (tuple, list)):
            raise ConfigError(
                "start_genomes must be a list of genomes (JSON text)", "start_genomes"
            )
        if not all(isinstance(g, str) for g in given):
            raise ConfigError("start_genomes must hold genomes as JSON text", "start_genomes")
        object.__setattr__(self, "start_genomes", tuple(given))
        if isinstance(self.population, int) and len(given) > self.population:
            raise ConfigError(
                f"{len(given)} start genomes for a population of {self.population}",
                "start_genomes",
            )
        for i in range(len(given)):
            try:
                self.start_genome(i)
            except (ValueError, TypeError, KeyError, IndexError) as exc:
                raise ConfigError(
                    f"start genome {i + 1} is not a {self.representation} genome ({exc})",
                    "start_genomes",
                ) from None

    def start_genome(self, index: int) -> Any:
        """Start genome ``index`` (of ``start_genomes``), parsed by the representation."""
        rep = get_representation(self.representation)
        return rep.from_json(json.loads(self.start_genomes[index]))

    @property
    def in_process(self) -> bool:
        """Whether the trial must run alone in this process, one run at a time.

        That is, its evaluator kind is registered ``in_process`` (a browser).
        """
        return EVALUATORS[self.evaluator].in_process

    def value_of(self, key: str) -> Any:
        """The value of one key of the trial's dict form (a field or a kind's setting)."""
        if key in TRIAL_FIELDS:
            return getattr(self, key)
        settings = self.evaluator_settings
        if settings is not None and key in {f.name for f in dataclasses.fields(settings)}:
            return getattr(settings, key)
        if key in STORED_FOR_EVERY_TRIAL:
            return STORED_FOR_EVERY_TRIAL[key]
        raise _unknown_trial_key(key)

    @property
    def max_updates(self) -> int:
        """The evaluation limit in game updates (30 per game second)."""
        return game_updates(self.time_limit_seconds)

    @property
    def seeding_max_updates(self) -> int:
        """The seeding evaluation limit in game updates."""
        return game_updates(self.seeding_seconds)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict of every parameter (the stored and TOML form).

        The evaluator kind's settings stand beside the fields, after ``evaluator``.
        """
        out: dict[str, Any] = {}
        for name in TRIAL_FIELDS:
            out[name] = copy.deepcopy(getattr(self, name))
            if name == "evaluator":
                out.update(STORED_FOR_EVERY_TRIAL)
                out.update(_stored_settings(self.evaluator_settings))
        # Only when given, so that trials stored before the field existed keep their JSON
        # (and resume).
        if out["start_genomes"]:
            out["start_genomes"] = list(out["start_genomes"])
        else:
            del out["start_genomes"]
        return out

    def to_json(self) -> str:
        """Canonical JSON (sorted keys), as stored."""
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrialConfig:
        """Build from a dict (the :meth:`to_dict` form), rejecting unknown keys with ConfigError.

        The keys that are not fields are the evaluator kind's own settings.
        """
        fields_, settings = _split_settings(data)
        return cls(**fields_, evaluator_settings=settings)

    def replace(self, **changes: Any) -> TrialConfig:
        """A copy with some keys of the dict form changed (validated).

        A kind's setting is kept while the evaluator stays the same.
        """
        data = self.to_dict()
        if changes.get("evaluator", self.evaluator) != self.evaluator:
            for key in _stored_settings(self.evaluator_settings):
                data.pop(key, None)
        data.update(changes)
        return TrialConfig.from_dict(data)


#: Parameter names of TrialConfig's dict form that are its own fields, in declaration
#: order (its ``ga`` is made from them; the kind's settings stand beside them).
TRIAL_FIELDS: tuple[str, ...] = tuple(
    f.name for f in dataclasses.fields(TrialConfig) if f.init and f.name != "evaluator_settings"
)


def trial_keys() -> tuple[str, ...]:
    """Every key a trial's dict form may have: its fields and every kind's settings.

    In the stored order (each kind's settings after ``evaluator``). Loads every
    registered kind's settings class: for messages and TOML checks only.
    """
    at = TRIAL_FIELDS.index("evaluator") + 1
    owned = [*STORED_FOR_EVERY_TRIAL]
    for kind in EVALUATORS.values():
        owned += [n for n in kind.setting_names() if n not in owned]
    return (*TRIAL_FIELDS[:at], *owned, *TRIAL_FIELDS[at:])


def is_trial_key(key: str) -> bool:
    """Whether ``key`` may stand in a trial's dict form (see :func:`trial_keys`)."""
    return key in TRIAL_FIELDS or key in STORED_FOR_EVERY_TRIAL or key in trial_keys()


def _stored_settings(settings: Any) -> dict[str, Any]:
    """A kind's settings as they stand in a trial's dict form."""
    if settings is None:
        return {}
    skip = getattr(settings, "STORED_ONLY_WHEN_SET", ())
    out = {}
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        if f.name in skip and value == f.default:
            continue
        out[f.name] = copy.deepcopy(value)
    return out


def _split_settings(data: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """A trial's dict form as (its fields, its kind's settings table).

    A key that is no field is a setting of the trial's kind. Of the others, one of
    :data:`STORED_FOR_EVERY_TRIAL` at its value, or a setting of another kind at its
    default, says nothing and is dropped; any other is an error naming it.

    Raises:
        ConfigError: For a key no field or kind has, or another kind's setting.
    """
    fields_ = {k: v for k, v in data.items() if k in TRIAL_FIELDS}
    rest = {k: v for k, v in data.items() if k not in TRIAL_FIELDS}
    if "evaluator_settings" in rest:
        raise _unknown_trial_key("evaluator_settings")
    kind = EVALUATORS.get(fields_.get("evaluator", "engine"))
    if kind is None:  # the unknown evaluator is the error, said by the trial
        return fields_, rest or None
    own = kind.setting_names() if rest else ()
    table = {}
    for key, value in rest.items():
        if key in own:
            table[key] = value
        elif key in STORED_FOR_EVERY_TRIAL and _same(value, STORED_FOR_EVERY_TRIAL[key]):
            continue
        elif not _at_another_kinds_default(key, value):
            raise _settings_of_another_kind(key, kind.name)
    return fields_, table or None


def _same(a: object, b: object) -> bool:
    return type(a) is type(b) and a == b


def _at_another_kinds_default(key: str, value: object) -> bool:
    owner = setting_owner(key)
    if owner is None:
        return False
    cls = owner.settings_class()
    default = {f.name: f.default for f in dataclasses.fields(cls)}[key]
    return _same(value, default)


def _settings_of_another_kind(key: str, kind: str | None = None) -> ConfigError:
    """The error for ``key`` in a trial of evaluator ``kind``: whose setting it is."""
    owner = setting_owner(key)
    if owner is None or owner.name == kind:
        return _unknown_trial_key(key)
    *most, last = owner.setting_names()
    names = f"{', '.join(most)} and {last} are settings" if most else f"{last} is a setting"
    return ConfigError(f'{names} of evaluator = "{owner.name}"', key)


def _unknown_trial_key(key: str) -> ConfigError:
    return ConfigError(f"unknown trial parameter {key!r} (valid: {', '.join(trial_keys())})")


#: GAConfig fields a trial sets under the same name.
GA_SHARED_FIELDS: tuple[str, ...] = tuple(
    f.name for f in dataclasses.fields(GAConfig) if f.name in TRIAL_FIELDS
)
#: GAConfig fields a trial may set through ``options`` (those it does not cover; the
#: seeding limit is ``seeding_seconds``).
GA_OPTION_NAMES: tuple[str, ...] = tuple(
    f.name
    for f in dataclasses.fields(GAConfig)
    if f.name not in GA_SHARED_FIELDS and f.name != "seeding_max_updates"
)


def _choice(name: str, value: object, valid: tuple[str, ...]) -> None:
    if not isinstance(value, str) or value not in valid:
        raise ConfigError(f"unknown {name} {value!r} (valid: {', '.join(valid)})", name)


def _int_at_least(name: str, value: object, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{name} must be an integer, got {value!r}", name)
    if value < low:
        raise ConfigError(f"{name} must be at least {low}, got {value}", name)
    if value > high:
        raise ConfigError(f"{name} must be at most {high}, got {value}", name)


def trial_seed(study_seed: int, trial_index: int) -> int:
    """The seed of trial ``trial_index`` in a study seeded with ``study_seed``.

    Derived with :class:`numpy.random.SeedSequence`, so it depends only on the two
    numbers, never on the worker that runs the trial. Every arm's trial ``i`` shares the
    seed (common random numbers across arms).
    """
    state = np.random.SeedSequence([int(study_seed), int(trial_index)]).generate_state(1, np.uint64)
    return int(state[0] >> np.uint64(1))


@dataclass(frozen=True)
class Experiment:
    """One experiment: arms shown in one table and one figure.

    Attributes:
        key: The experiment's key in the TOML (``"1"`` ... for the paper).
        title: A human title.
        arms: Display label -> arm name, in table order.
        note: Free text (e.g. which table of the paper it reproduces).
    """

    key: str
    title: str
    arms: dict[str, str]
    note: str = ""


@dataclass(frozen=True)
class Study:
    """A set of experiments over named arms, as loaded from TOML.

    Attributes:
        name: Study name (``paper`` for the preset).
        title: A human title.
        trials: Trials per arm.
        seed: Study seed; trial seeds derive from it (see :func:`trial_seed`).
        arms: Arm name -> configuration (without the per-trial seed).
        experiments: Experiments in file order.
        source: Where it came from (file name), for messages.
    """

    name: str
    title: str
    trials: int
    seed: int
    arms: dict[str, TrialConfig]
    experiments: list[Experiment]
    source: str = ""

    def used_arms(self) -> list[str]:
        """Arm names used by at least one experiment, each once, in first-use order."""
        seen: dict[str, None] = {}
        for exp in self.experiments:
            for arm in exp.arms.values():
                seen.setdefault(arm, None)
        return list(seen)

    def trial_configs(self) -> list[tuple[str, int, TrialConfig]]:
        """(arm name, trial index, config with its seed) for every trial to run."""
        out = []
        for arm in self.used_arms():
            for i in range(self.trials):
                out.append((arm, i, self.arms[arm].replace(seed=trial_seed(self.seed, i))))
        return out

    def with_overrides(
        self,
        *,
        trials: int | None = None,
        evaluations: int | None = None,
        pool_scale: float | None = None,
        seed: int | None = None,
        experiments: list[str] | None = None,
    ) -> Study:
        """A copy with fewer trials, a smaller budget, a chosen subset of experiments, etc.

        Args:
            trials: Trials per arm.
            evaluations: Budget per trial for every arm.
            pool_scale: Multiply every seeding pool by this (at least the population).
            seed: Study seed.
            experiments: Keep only these experiment keys (ConfigError for unknown ones).
        """
        exps = self.experiments
        if experiments is not None:
            known = {e.key for e in exps}
            for key in experiments:
                if key not in known:
                    raise ConfigError(
                        f"unknown experiment {key!r} in study {self.name!r} "
                        f"(valid: {', '.join(e.key for e in exps)})"
                    )
            exps = [e for e in exps if e.key in experiments]
        arms = dict(self.arms)
        for name, cfg in arms.items():
            changes: dict[str, Any] = {}
            if evaluations is not None:
                changes["evaluations"] = evaluations
            if pool_scale is not None:
                changes["pool"] = max(cfg.population, round(cfg.pool * pool_scale))
            if changes:
                try:
                    arms[name] = cfg.replace(**changes)
                except ConfigError as exc:
                    raise ConfigError(f"arm {name!r}: {exc}") from None
        if trials is not None:
            _int_at_least("trials", trials, 1, MAX_TRIALS)
        if seed is not None:
            _int_at_least("seed", seed, 0, MAX_SEED)
        return dataclasses.replace(
            self,
            trials=self.trials if trials is None else trials,
            seed=self.seed if seed is None else seed,
            arms=arms,
            experiments=list(exps),
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (stored with a run, so resume needs no TOML)."""
        return {
            "name": self.name,
            "title": self.title,
            "trials": self.trials,
            "seed": self.seed,
            "source": self.source,
            "arms": {name: cfg.to_dict() for name, cfg in self.arms.items()},
            "experiments": [dataclasses.asdict(e) for e in self.experiments],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Study:
        """Inverse of :meth:`to_dict`."""
        return cls(
            name=data["name"],
            title=data["title"],
            trials=data["trials"],
            seed=data["seed"],
            source=data.get("source", ""),
            arms={n: TrialConfig.from_dict(c) for n, c in data["arms"].items()},
            experiments=[Experiment(**e) for e in data["experiments"]],
        )


# --------------------------------------------------------------------------- TOML


_STUDY_KEYS = ("name", "title", "trials", "seed")
_EXPERIMENT_KEYS = ("title", "arms", "note")


def _trial_from_table(loc: Located, path: tuple[str, ...], table: object, base: dict) -> dict:
    if not isinstance(table, dict):
        raise loc.error(path, f"[{'.'.join(path)}] must be a table")
    merged = dict(base)
    for key, value in table.items():
        if not is_trial_key(key) or key == "seed":
            valid = ", ".join(f for f in trial_keys() if f != "seed")
            raise loc.error(
                (*path, key), f"unknown parameter {key!r} in [{'.'.join(path)}] (valid: {valid})"
            )
        merged[key] = value
    return merged


#: Longest study name: it becomes a folder name (``runs/NAME-TIMESTAMP``).
MAX_NAME_LENGTH = 100


def _file_name_problem(name: object) -> str | None:
    """Why ``name`` cannot be a study's name (a plain file name), or None if it can."""
    if not isinstance(name, str):
        return f"must be a string, got {name!r}"
    if not name.strip():
        return "must not be empty"
    if len(name) > MAX_NAME_LENGTH:
        return f"must be at most {MAX_NAME_LENGTH} characters"
    if "/" in name or "\\" in name or name in (".", ".."):
        return f"must be a plain file name, not a path: {name!r}"
    if name != name.strip() or not name.isprintable():
        return f"must be a plain file name (no control characters or edge spaces): {name!r}"
    return None


def _read_text(path: Path) -> str:
    """A TOML file's text (ConfigError for one that is not UTF-8 text)."""
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(str(exc)) from None


def _load_toml(text: str, source: str) -> dict[str, Any]:
    """Parse TOML text, refusing bad TOML and values nested deeper than MAX_NESTING.

    Raises:
        ConfigError: With the file's name and the reason.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: invalid TOML: {exc}") from None
    except RecursionError:
        data = None
    if data is None or nesting_depth(data) > MAX_NESTING:
        raise ConfigError(
            f"{source}: lists or tables are nested more than {MAX_NESTING} deep; "
            "no setting takes that"
        )
    return data


def parse_study(text: str, source: str = "<toml>") -> Study:
    """Parse a study from TOML text.

    Args:
        text: The TOML document.
        source: File name used in error messages.

    Returns:
        The validated :class:`Study`.

    Raises:
        ConfigError: For bad TOML, unknown sections, parameters or arm names (with the
            line), or invalid values.
    """
    data = _load_toml(text, source)
    loc = Located(source, text)
    for key in data:
        if key not in ("study", "defaults", "arms", "experiments"):
            raise loc.error(
                (key,),
                f"unknown section {key!r} (valid: study, defaults, arms, experiments)",
            )
    study = data.get("study", {})
    for key in study:
        if key not in _STUDY_KEYS:
            raise loc.error(
                ("study", key), f"unknown key {key!r} in [study] (valid: {', '.join(_STUDY_KEYS)})"
            )
    defaults = _trial_from_table(loc, ("defaults",), data.get("defaults", {}), {})
    arms: dict[str, TrialConfig] = {}
    for name, table in data.get("arms", {}).items():
        merged = _trial_from_table(loc, ("arms", name), table, defaults)
        try:
            arms[name] = TrialConfig.from_dict(merged)
        except (ConfigError, TypeError) as exc:
            # Point at the value's own line: in the arm, else in [defaults].
            key = getattr(exc, "key", None)
            if key is not None and key in table:
                where: tuple[str, ...] = ("arms", name, key)
            elif key is not None and key in defaults:
                where = ("defaults", key)
            else:
                where = ("arms", name)
            raise loc.error(where, f"arm {name!r}: {exc}") from None
    experiments = []
    for key, table in data.get("experiments", {}).items():
        path = ("experiments", key)
        if not isinstance(table, dict):
            raise loc.error(path, f"[experiments.{key}] must be a table")
        for k in table:
            if k not in _EXPERIMENT_KEYS:
                raise loc.error(
                    (*path, k),
                    f"unknown key {k!r} in [experiments.{key}] "
                    f"(valid: {', '.join(_EXPERIMENT_KEYS)})",
                )
        raw_arms = table.get("arms")
        if isinstance(raw_arms, list):
            raw_arms = {a: a for a in raw_arms}
        if not isinstance(raw_arms, dict) or not raw_arms:
            raise loc.error(path, f'experiment {key!r} needs arms = {{ Label = "arm-name" }}')
        for label, arm in raw_arms.items():
            if arm not in arms:
                valid = ", ".join(arms) or "none defined"
                raise loc.error(
                    (*path, "arms", label),
                    f"unknown arm {arm!r} in experiment {key!r} (defined arms: {valid})",
                )
        experiments.append(
            Experiment(
                key=str(key),
                title=str(table.get("title", f"Experiment {key}")),
                arms={str(label): str(arm) for label, arm in raw_arms.items()},
                note=str(table.get("note", "")),
            )
        )
    if not experiments:
        raise ConfigError(f"{source}: no [experiments.*] defined")
    trials = study.get("trials", 5)
    seed = study.get("seed", 1)
    try:
        _int_at_least("trials", trials, 1, MAX_TRIALS)
        _int_at_least("seed", seed, 0, MAX_SEED)
    except ConfigError as exc:
        raise loc.error(("study", exc.key or ""), str(exc)) from None
    name = study.get("name", Path(source).stem)
    problem = _file_name_problem(name)
    if problem is not None:
        raise loc.error(("study", "name"), f"[study] name {problem}")
    return Study(
        name=name,
        title=str(study.get("title", name)),
        trials=trials,
        seed=seed,
        arms=arms,
        experiments=experiments,
        source=Path(source).name,
    )


def preset_names() -> list[str]:
    """Names of the studies shipped with Totter (``paper``, ...)."""
    root = resources.files("totter.experiments") / "presets"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def load_study(name_or_path: str | Path) -> Study:
    """Load a shipped preset by name (``"paper"``) or a study TOML file by path.

    Raises:
        ConfigError: For an unknown preset, a missing file, or a bad study.
    """
    text_name = str(name_or_path)
    path = Path(text_name)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ConfigError(f"study file not found: {text_name}")
        return parse_study(_read_text(path), source=str(path))
    if text_name not in preset_names():
        raise ConfigError(
            f"unknown study {text_name!r}: not a preset ({', '.join(preset_names())}) "
            "nor a .toml file"
        )
    res = resources.files("totter.experiments") / "presets" / f"{text_name}.toml"
    return parse_study(res.read_text(encoding="utf-8"), source=f"{text_name}.toml")


def load_trial_config(path: str | Path) -> TrialConfig:
    """Load one trial from a TOML file of TrialConfig keys (top level or under [trial]).

    Raises:
        ConfigError: For a missing file, bad TOML or unknown parameters (with the line).
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"config file not found: {path}")
    text = _read_text(p)
    data = _load_toml(text, str(path))
    loc = Located(str(path), text)
    prefix: tuple[str, ...] = ()
    if "trial" in data and isinstance(data["trial"], dict):
        for key in data:
            if key != "trial":
                raise loc.error((key,), f"unknown key {key!r} beside [trial]")
        data, prefix = data["trial"], ("trial",)
    for key in data:
        if not is_trial_key(key):
            raise loc.error(
                (*prefix, key),
                f"unknown parameter {key!r} (valid: {', '.join(trial_keys())})",
            )
    try:
        return TrialConfig.from_dict(data)
    except ConfigError as exc:
        raise loc.error((*prefix, exc.key) if exc.key in data else prefix, str(exc)) from None
