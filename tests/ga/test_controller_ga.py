"""Controllers in the GA framework: real-valued operators, every algorithm, CMA-ES, the CLI."""

import json

import numpy as np
import pytest

from totter.evaluation import ControllerEvaluator
from totter.ga import ALGORITHMS, GAConfig, GAConfigError, make_algorithm
from totter.ga.operators import CROSSOVERS, MUTATIONS, BlendCrossover, GaussianMutation
from totter.gaits import get_representation


def test_real_operators_keep_length_and_are_seeded():
    rep = get_representation("controller")
    rng = np.random.default_rng(0)
    a, b = rep.random(rng), rep.random(rng)
    c1, c2 = BlendCrossover().cross(a, b, np.random.default_rng(1))
    d1, d2 = BlendCrossover().cross(a, b, np.random.default_rng(1))
    assert c1 == d1 and c2 == d2 and len(c1) == len(c2) == rep.length
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    w = hi - lo
    assert np.all(np.asarray(c1) >= lo - 0.5 * w - 1e-12)
    assert np.all(np.asarray(c1) <= hi + 0.5 * w + 1e-12)
    m = GaussianMutation().mutate(a, rep, np.random.default_rng(2))
    diff = np.asarray(m) - np.asarray(a)
    assert len(m) == rep.length and np.all(diff != 0)
    assert 0.05 < diff.std() < 0.2  # rep.mutation_sd = 0.1
    rep.validate(c1)
    rep.validate(m)
    assert "blend" in CROSSOVERS and "gaussian" in MUTATIONS
    with pytest.raises(ValueError):
        BlendCrossover().cross(a, b[:-1], rng)


def test_config_picks_real_operators():
    cfg = GAConfig(representation="controller")
    assert cfg.crossovers == ("blend", "two-point") and cfg.mutations == ("gaussian",)
    assert GAConfig(representation="controller", crossovers=("blend",)).crossovers == ("blend",)
    with pytest.raises(GAConfigError):
        GAConfig(representation="controller", mutations=("insertion",))
    with pytest.raises(GAConfigError):
        GAConfig(representation="controller", crossovers=("cut-and-splice",))
    with pytest.raises(GAConfigError):
        GAConfig(representation="bitmask", mutations=("gaussian",))
    assert GAConfig().crossovers == ("cut-and-splice", "two-point")


@pytest.mark.parametrize("algorithm", list(ALGORITHMS))
@pytest.mark.parametrize("init", ["random", "seeded"])
def test_every_algorithm_evolves_controllers_deterministically(algorithm, init):
    cfg = GAConfig(
        algorithm=algorithm, representation="controller", population=9, init=init, pool=18
    )
    runs = []
    for _ in range(2):
        ga = make_algorithm(cfg, np.random.default_rng(4), budget=27)
        ev = ControllerEvaluator("controller", fitness="distance", max_updates=150)
        runs.append(ga.run(ev))
    a, b = runs
    assert len(a.best_fitness) == 27
    assert a.best_fitness == b.best_fitness and a.best_genome[-1] == b.best_genome[-1]
    assert a.best_fitness[-1] >= a.initial_best_fitness
    get_representation("controller").validate(a.best_genome[-1])


def test_cma_es_needs_real_genomes():
    pytest.importorskip("cma", reason="cma-es needs the cma package (gym extra)")
    with pytest.raises(ValueError):
        make_algorithm(GAConfig(algorithm="cma-es", representation="bitmask"), 0, budget=50)


def test_cli_evolve_controller(tmp_path):
    from typer.testing import CliRunner

    from totter.cli.app import app

    out = tmp_path / "ctl.json"
    res = CliRunner().invoke(
        app,
        [
            "evolve",
            "--representation",
            "controller",
            "--algorithm",
            "cma-es",
            "--init",
            "random",
            "--population",
            "8",
            "--evaluations",
            "24",
            "--out",
            str(out),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    assert summary["representation"] == "controller" and summary["evaluations"] == 24
    gait = json.loads(out.read_text())
    assert gait["representation"] == "controller" and len(gait["genome"]) == 345
    assert len(gait["schedule"]) > 0
    res = CliRunner().invoke(app, ["replay", str(out), "--json"])
    assert res.exit_code == 0, res.output
    replay = json.loads(res.stdout.strip().splitlines()[-1])
    assert replay["distance"] == pytest.approx(summary["best_distance"])
