"""One trial, one config: TrialConfig derives its GAConfig; names come from the registries."""

import dataclasses
import json

import pytest

from totter.experiments.config import (
    ALGORITHM_NAMES,
    FITNESS_NAMES,
    GA_OPTION_NAMES,
    GA_SHARED_FIELDS,
    INIT_NAMES,
    REPRESENTATION_NAMES,
    TRIAL_FIELDS,
    ConfigError,
    TrialConfig,
    game_updates,
)
from totter.fitness import FITNESS
from totter.ga import ALGORITHMS, INITIALISATIONS, GAConfig
from totter.gaits.registry import REPRESENTATIONS

#: A trial config as stored by a run made before the GA config was derived (the whole
#: stored form: every key, in this order).
STORED_BEFORE = (
    '{"algorithm": "cellular", "crossover_probability": 0.8, "dynamic_mutation": true, '
    '"dynamic_replacement": false, "evaluations": 60, "evaluator": "engine", "fitness": '
    '"distance", "init": "seeded", "mutation_probability": 0.2, "options": {"cell_update": '
    '"asynchronous", "neighbourhood": "moore"}, "page": "totter", "pool": 30, "population": '
    '9, "representation": "keystroke", "seed": 7, "seeding_counts": true, "seeding_seconds": '
    '5.0, "time_limit_seconds": 12.5, "tournament_size": 3, "url": null}'
)


def test_name_lists_are_the_registries():
    assert tuple(REPRESENTATIONS) == REPRESENTATION_NAMES
    assert tuple(ALGORITHMS) == ALGORITHM_NAMES
    assert tuple(INITIALISATIONS) == INIT_NAMES
    assert tuple(FITNESS) == FITNESS_NAMES


def test_trial_defaults_are_the_ga_defaults_but_init():
    trial, ga = TrialConfig(), GAConfig()
    differing = [n for n in GA_SHARED_FIELDS if getattr(trial, n) != getattr(ga, n)]
    assert differing == ["init"]  # the paper's trial seeds; the bare GA starts random
    assert trial.seeding_max_updates == ga.seeding_max_updates == 600


def test_shared_and_option_fields_cover_the_ga_config_once():
    ga_fields = [f.name for f in dataclasses.fields(GAConfig)]
    assert sorted([*GA_SHARED_FIELDS, *GA_OPTION_NAMES, "seeding_max_updates"]) == sorted(ga_fields)
    assert not set(GA_SHARED_FIELDS) & set(GA_OPTION_NAMES)
    assert "ga" not in TRIAL_FIELDS


def test_the_trial_nests_its_ga_config():
    cfg = TrialConfig(
        algorithm="cellular",
        population=9,
        pool=30,
        seeding_seconds=5.0,
        options={"neighbourhood": "moore"},
    )
    assert cfg.ga == GAConfig(
        algorithm="cellular",
        population=9,
        init="seeded",
        pool=30,
        seeding_max_updates=150,
        neighbourhood="moore",
    )
    assert cfg.replace(population=16).ga.population == 16


def test_a_stored_config_loads_and_stores_the_same():
    cfg = TrialConfig.from_dict(json.loads(STORED_BEFORE))
    assert cfg.to_json() == STORED_BEFORE
    assert cfg.ga.cell_update == "asynchronous" and cfg.ga.seeding_max_updates == 150
    assert cfg.max_updates == 375


def test_ga_is_not_a_parameter():
    with pytest.raises(ConfigError, match="unknown trial parameter 'ga'"):
        TrialConfig.from_dict({"ga": {}})
    with pytest.raises(TypeError):
        TrialConfig(ga=GAConfig())  # type: ignore[call-arg]


def test_a_bad_ga_option_is_a_config_error():
    with pytest.raises(ConfigError, match="grid"):
        TrialConfig(algorithm="cellular", population=10, pool=10)
    with pytest.raises(ConfigError, match="unknown option 'seeding_max_updates'"):
        TrialConfig(options={"seeding_max_updates": 10})


@pytest.mark.parametrize(
    ("seconds", "updates"), [(45.0, 1350), (20.0, 600), (0.05, 2), (1 / 60, 0)]
)
def test_game_updates(seconds, updates):
    assert game_updates(seconds) == updates
