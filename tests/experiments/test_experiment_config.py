import pytest

from totter.experiments.config import (
    ConfigError,
    TrialConfig,
    load_study,
    load_trial_config,
    parse_study,
    preset_names,
    trial_seed,
)

SMALL = """\
[study]
name = "small"
trials = 2
seed = 3

[defaults]
population = 9
pool = 20

[arms.ss]
evaluations = 40

[arms.cell]
algorithm = "cellular"
init = "random"

[experiments.a]
title = "A"
arms = { "SS" = "ss", "Cell" = "cell" }

[experiments.b]
arms = { "Again" = "ss" }
"""


def test_paper_preset_is_the_papers_four_experiments():
    assert "paper" in preset_names()
    st = load_study("paper")
    assert st.trials == 5
    exps = {e.key: e for e in st.experiments}
    assert list(exps) == ["1", "2", "3", "4"]
    assert list(exps["1"].arms) == ["Keystroke", "Keyup-Keydown", "Bitmask", "Bitmask-Duration"]
    assert list(exps["2"].arms) == [
        "Random",
        "Seeded-50",
        "Seeded-250",
        "Seeded-500",
        "Seeded-1000",
    ]
    assert list(exps["3"].arms) == ["Static", "Dynamic M", "Dynamic R", "Dynamic R-M"]
    assert list(exps["4"].arms) == ["SS-R", "SS-S", "Gen-R", "Gen-S", "Cell-R", "Cell-S"]
    for cfg in st.arms.values():
        assert cfg.population == 25
        assert cfg.evaluations == 1000
        assert cfg.time_limit_seconds == 45.0
        assert cfg.seeding_seconds == 20.0
        assert cfg.crossover_probability == 0.9
        assert cfg.mutation_probability == 0.15
        assert cfg.fitness == "paper"
        assert not cfg.seeding_counts
    e1 = {label: st.arms[a] for label, a in exps["1"].arms.items()}
    assert [c.representation for c in e1.values()] == [
        "keystroke",
        "keyup-keydown",
        "bitmask",
        "bitmask-duration",
    ]
    assert all(
        c.algorithm == "steady-state" and c.init == "seeded" and c.pool == 500 for c in e1.values()
    )
    e2 = {label: st.arms[a] for label, a in exps["2"].arms.items()}
    assert e2["Random"].init == "random"
    assert [e2[f"Seeded-{m}"].pool for m in (50, 250, 500, 1000)] == [50, 250, 500, 1000]
    e3 = {label: st.arms[a] for label, a in exps["3"].arms.items()}
    assert [(c.dynamic_mutation, c.dynamic_replacement) for c in e3.values()] == [
        (False, False),
        (True, False),
        (False, True),
        (True, True),
    ]
    e4 = {label: st.arms[a] for label, a in exps["4"].arms.items()}
    for label, cfg in e4.items():
        algo = {"SS": "steady-state", "Gen": "generational", "Cell": "cellular"}[label[:-2]]
        assert cfg.algorithm == algo
        assert cfg.init == ("random" if label.endswith("R") else "seeded")
        assert cfg.representation == "bitmask"


def test_shared_arms_run_once():
    st = load_study("paper")
    exps = {e.key: e for e in st.experiments}
    shared = {exps["1"].arms["Bitmask"], exps["2"].arms["Seeded-500"]}
    shared |= {exps["3"].arms["Static"], exps["4"].arms["SS-S"]}
    assert len(shared) == 1
    assert exps["2"].arms["Random"] == exps["4"].arms["SS-R"]
    assert len(st.used_arms()) == 15
    assert len(st.trial_configs()) == 75


def test_trial_seeds_are_fixed_and_shared_across_arms():
    assert trial_seed(1, 0) == trial_seed(1, 0)
    assert trial_seed(1, 0) != trial_seed(1, 1) != trial_seed(2, 1)
    st = parse_study(SMALL, "small.toml")
    seeds = {(a, i): c.seed for a, i, c in st.trial_configs()}
    assert seeds[("ss", 0)] == seeds[("cell", 0)] == trial_seed(3, 0)
    assert seeds[("ss", 1)] != seeds[("ss", 0)]


def test_small_study_parses_with_defaults_and_overrides():
    st = parse_study(SMALL, "small.toml")
    assert st.used_arms() == ["ss", "cell"]
    assert st.arms["ss"].evaluations == 40 and st.arms["ss"].population == 9
    st2 = st.with_overrides(trials=1, evaluations=30, pool_scale=0.1, experiments=["b"])
    assert st2.trials == 1 and st2.used_arms() == ["ss"]
    assert st2.arms["ss"].evaluations == 30 and st2.arms["ss"].pool == 9
    with pytest.raises(ConfigError, match="unknown experiment 'zz'"):
        st.with_overrides(experiments=["zz"])
    assert type(st).from_dict(st.to_dict()) == st


def _line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def test_unknown_parameter_names_key_and_line():
    bad = SMALL.replace("evaluations = 40", "evaluations = 40\nmutaton_probability = 0.2")
    with pytest.raises(ConfigError) as exc:
        parse_study(bad, "small.toml")
    msg = str(exc.value)
    assert "'mutaton_probability'" in msg
    assert f"small.toml:{_line_of(bad, 'mutaton_probability')}:" in msg


def test_unknown_arm_names_key_and_line():
    bad = SMALL.replace('{ "Again" = "ss" }', '{ "Again" = "sss" }')
    with pytest.raises(ConfigError) as exc:
        parse_study(bad, "small.toml")
    msg = str(exc.value)
    assert "unknown arm 'sss'" in msg and "'b'" in msg
    assert f"small.toml:{_line_of(bad, 'sss')}:" in msg


def test_unknown_parameter_in_defaults_and_bad_values():
    bad = SMALL.replace("pool = 20", "pool = 20\n  colour = 'red'")
    with pytest.raises(ConfigError, match=r"small.toml:\d+: unknown parameter 'colour'"):
        parse_study(bad, "small.toml")
    bad = SMALL.replace('algorithm = "cellular"', 'algorithm = "annealing"')
    # Reported at the value's own line, not the arm's header.
    with pytest.raises(ConfigError, match=rf"small.toml:{_line_of(bad, 'annealing')}:"):
        parse_study(bad, "small.toml")
    with pytest.raises(ConfigError, match="unknown section 'extra'"):
        parse_study(SMALL + "\n[extra]\nx = 1\n", "small.toml")
    with pytest.raises(ConfigError, match="invalid TOML"):
        parse_study(SMALL + "\n[[[", "small.toml")
    with pytest.raises(ConfigError, match="unknown option 'nieghbourhood'"):
        parse_study(
            SMALL.replace('init = "random"', 'init = "random"\noptions = { nieghbourhood = 1 }'),
            "small.toml",
        )


def test_trial_config_validation():
    with pytest.raises(ConfigError, match="unknown representation"):
        TrialConfig(representation="morse")
    with pytest.raises(ConfigError, match="crossover_probability"):
        TrialConfig(crossover_probability=1.5)
    with pytest.raises(ConfigError, match="pool"):
        TrialConfig(pool=10, population=25)
    with pytest.raises(ConfigError, match="square"):
        TrialConfig(algorithm="cellular", population=24, init="random")
    with pytest.raises(ConfigError, match="unknown trial parameter"):
        TrialConfig.from_dict({"populaton": 3})
    assert TrialConfig().max_updates == 1350 and TrialConfig().seeding_max_updates == 600


def test_load_study_errors(tmp_path):
    with pytest.raises(ConfigError, match="unknown study 'nope'"):
        load_study("nope")
    with pytest.raises(ConfigError, match="not found"):
        load_study(tmp_path / "missing.toml")


def test_load_trial_config(tmp_path):
    p = tmp_path / "t.toml"
    p.write_text('[trial]\nrepresentation = "keystroke"\npopulation = 9\npool = 9\n')
    cfg = load_trial_config(p)
    assert cfg.representation == "keystroke" and cfg.population == 9
    p.write_text('representation = "keystroke"\n\nsped = 3\n')
    with pytest.raises(ConfigError, match=r"t.toml:3: unknown parameter 'sped'"):
        load_trial_config(p)
