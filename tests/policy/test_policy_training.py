"""train-policy at smoke budgets: its stages run in order, the result is the seed's whatever
the thread count, a resumed training ends as an uninterrupted one, and a checkpoint of
other settings is refused."""

from __future__ import annotations

import numpy as np
import pytest

from totter.errors import InputError
from totter.policy import load_policy
from totter.policy.fit import FitSettings, agreement, fit
from totter.policy.network import PolicyNet
from totter.policy.training import TrainConfig, Trainer

RUN = "tests/data/best-run.json"


def _tiny(**kw) -> TrainConfig:
    base = dict(
        minutes=0.02,
        recipe="dagger",
        from_runs=(RUN,),
        expert_runs=0,
        hidden=(8,),
        dagger_starts=2,
        label_back=(15,),
        label_every=0,
        label_horizon=10,
        label_width=2,
        es_starts=2,
        check_starts=2,
        expert="rollout",
        fit=FitSettings(epochs=3, batch=64),
        refit=FitSettings(epochs=1, batch=64),
        threads=1,
    )
    base.update(kw)
    return TrainConfig(**base)


def _train(config: TrainConfig, directory) -> tuple[Trainer, list[str]]:
    t = Trainer(config, directory)
    stages = []
    while not t.done:
        stages.append(t.state.stage)
        t.step()
    return t, stages


@pytest.mark.parametrize("expert", ["rollout", "beam"])
def test_the_stages_run_in_order_and_write_the_policy(tmp_path, expert):
    t, stages = _train(_tiny(expert=expert), tmp_path / "a")
    assert stages[0] == "imitation" and "dagger" in stages and stages[-1] == "es"
    assert stages == sorted(stages, key=["imitation", "dagger", "es"].index)
    assert t.state.played >= t.config.budget
    p = load_policy(tmp_path / "a" / "policy.json")
    np.testing.assert_array_equal(p.params, t.policy.params)
    assert p.training["engine_updates"] == t.state.played
    # DAgger added labels beyond the run it imitated.
    assert sum(len(m) for m in t.state.masks) > len(t.state.masks[0])


def test_the_result_is_the_seeds_for_any_thread_count(tmp_path):
    one, _ = _train(_tiny(threads=1), tmp_path / "one")
    two, _ = _train(_tiny(threads=2), tmp_path / "two")
    np.testing.assert_array_equal(one.policy.params, two.policy.params)
    assert one.state.played == two.state.played
    other, _ = _train(_tiny(seed=2), tmp_path / "other")
    assert not np.array_equal(one.policy.params, other.policy.params)


def test_a_resumed_training_ends_as_an_uninterrupted_one(tmp_path):
    whole, _ = _train(_tiny(), tmp_path / "whole")
    part = Trainer(_tiny(), tmp_path / "part")
    for _ in range(3):
        part.step()
    assert not part.done
    resumed = Trainer(_tiny(threads=2), tmp_path / "part")
    assert resumed.resumed and resumed.state.round == 3
    while not resumed.done:
        resumed.step()
    np.testing.assert_array_equal(whole.policy.params, resumed.policy.params)
    assert whole.state.played == resumed.state.played


def test_a_checkpoint_of_other_settings_is_refused(tmp_path):
    t = Trainer(_tiny(), tmp_path / "x")
    t.step()
    with pytest.raises(InputError, match="other settings"):
        Trainer(_tiny(seed=9), tmp_path / "x")
    (tmp_path / "y").mkdir()
    (tmp_path / "y" / "checkpoint.npz").write_bytes(b"not a checkpoint")
    with pytest.raises(InputError, match="not a training checkpoint"):
        Trainer(_tiny(), tmp_path / "y")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (dict(minutes=0), "minutes"),
        (dict(seed=-1), "seed"),
        (dict(expert_runs=0, from_runs=()), "expert_runs"),
        (dict(dagger_share=1.5), "dagger_share"),
        (dict(label_every=7), "label_every"),
        (dict(hidden=()), "hidden"),
    ],
)
def test_bad_settings_are_refused_by_name(tmp_path, change, message):
    with pytest.raises(InputError, match=message):
        Trainer(_tiny(**change), tmp_path / "z")


def test_an_unfinished_run_file_is_refused(tmp_path):
    from totter.gaits.files import load_gait, save_run

    masks = load_gait(RUN).masks_for(1300)[:300]
    save_run(tmp_path / "short.json", masks)
    t = Trainer(_tiny(from_runs=(str(tmp_path / "short.json"),)), tmp_path / "t")
    with pytest.raises(InputError, match="not a finished run"):
        t.step()


def test_fitting_learns_the_teachers_keys():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(400, 87))
    masks = ((x[:, 0] > 0) * 8 + (x[:, 1] > 0.5) * 2).astype(np.uint8)
    p = PolicyNet.random((16,), rng)
    before = agreement(p, x, masks)
    fit(p, x, masks, rng, FitSettings(epochs=60, batch=64))
    assert agreement(p, x, masks) > max(0.9, before + 0.3)
