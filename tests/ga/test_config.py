import pytest

from totter.ga import GAConfig, GAConfigError


def test_defaults_are_the_papers():
    c = GAConfig()
    assert (c.algorithm, c.representation, c.population) == ("steady-state", "bitmask", 25)
    assert c.crossover_probability == 0.9 and c.mutation_probability == 0.15
    assert c.crossovers == ("cut-and-splice", "two-point")
    assert c.mutations == ("replacement", "insertion", "swap", "deletion")
    assert c.tournament_size is None and c.replacement_k == 5 and c.replacement_rule == "worst-k"
    assert c.pool == 500 and c.seeding_max_updates == 600 and not c.seeding_counts
    assert c.dynamic_mutation_range == (1.0, 0.15) and c.dynamic_alpha_range == (0.5, 2.0)
    assert c.elitism == 0 and c.neighbourhood == "von-neumann" and c.mate_choice == "fittest"
    assert GAConfig(dynamic_replacement=True).replacement_rule == "dynamic"


def test_dict_round_trip_and_unknown_keys():
    c = GAConfig(algorithm="cellular", grid_shape=(5, 5), crossovers=["two-point"])
    assert c.crossovers == ("two-point",) and c.grid_shape == (5, 5)
    d = c.to_dict()
    assert d["grid_shape"] == [5, 5]
    assert GAConfig.from_dict(d) == c
    with pytest.raises(GAConfigError, match="unknown GA option 'popsize'"):
        GAConfig.from_dict({"popsize": 3})
    assert c.replace(population=9, grid_shape=None).grid() == (3, 3)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"algorithm": "island"}, "unknown algorithm 'island'.*steady-state"),
        ({"representation": "morse"}, "unknown representation 'morse'"),
        ({"selection": "rank"}, "unknown selection 'rank'.*tournament"),
        ({"crossovers": ("uniform",)}, "unknown crossover 'uniform'"),
        ({"crossovers": ()}, "crossovers must be a non-empty list"),
        ({"crossovers": "two-point"}, "crossovers must be a non-empty list"),
        ({"mutations": ("flip",)}, "unknown mutation 'flip'"),
        ({"mutations": ("creep",)}, "creep.*needs"),
        ({"init": "lhs"}, "unknown init 'lhs'"),
        ({"replacement": "oldest"}, "unknown replacement 'oldest'"),
        ({"neighbourhood": "hex"}, "unknown neighbourhood 'hex'"),
        ({"mate_choice": "best"}, "unknown mate_choice 'best'"),
        ({"cell_update": "chaotic"}, "unknown cell_update"),
        ({"cell_replacement": "never"}, "unknown cell_replacement"),
        ({"duration_creep": "maybe"}, "unknown duration_creep"),
        ({"crossover_probability": 1.5}, "crossover_probability must be in"),
        ({"crossover_probability": -0.1}, "crossover_probability must be in"),
        ({"crossover_probability": True}, "crossover_probability must be a number"),
        ({"mutation_probability": "0.1"}, "mutation_probability must be a number"),
        ({"mutation_probability": float("nan")}, "mutation_probability must be in"),
        ({"dynamic_mutation_range": (1.0, 1.5)}, "dynamic_mutation_range"),
        ({"dynamic_mutation_range": (1.0,)}, "dynamic_mutation_range must be a pair"),
        ({"dynamic_alpha_range": (0.5, float("inf"))}, "dynamic_alpha_range"),
        ({"population": 1}, "population must be at least 2"),
        ({"population": 25.0}, "population must be an integer"),
        ({"tournament_size": 0}, "tournament_size must be at least 1"),
        ({"tournament_size": 26}, "tournament_size .* exceeds"),
        ({"replacement_k": 30}, "replacement_k .* exceeds"),
        ({"elitism": 25}, "elitism .* must be below"),
        ({"elitism": -1}, "elitism must be at least 0"),
        ({"children_per_step": 0}, "children_per_step"),
        ({"init": "seeded", "pool": 10}, r"pool \(M = 10\) must be at least"),
        ({"creep_sd_ms": 0}, "creep_sd_ms"),
        ({"dynamic_mutation": 1}, "dynamic_mutation must be true or false"),
        ({"algorithm": "cellular", "population": 20}, "cannot form a square grid"),
    ],
)
def test_bad_config_is_a_clear_error(kwargs, match):
    with pytest.raises(GAConfigError, match=match):
        GAConfig(**kwargs)


def test_config_error_is_a_value_error():
    assert issubclass(GAConfigError, ValueError)
