"""The learned policy's network and file: the engine's decisions are the NumPy function's,
files round-trip, and bad files are refused with a message naming the problem."""

from __future__ import annotations

import json

import numpy as np
import pytest

from totter.errors import InputError
from totter.policy import (
    FEATURES,
    PolicyNet,
    is_policy_file,
    load_policy,
    n_params,
    reference_starts,
    run_pilots,
    save_policy,
)


def _policy(seed: int = 0, hidden: tuple[int, ...] = (12, 7)) -> PolicyNet:
    p = PolicyNet.random(hidden, np.random.default_rng(seed), interval=3)
    # A bias towards pressing keys, so that runs change their keys often.
    p.layers()[-1][1][:] = np.array([0.3, -0.2, 0.1, 0.4])
    return p


def test_parameter_count_matches_the_layers():
    assert n_params((5,)) == 2 * FEATURES + 5 * FEATURES + 5 + 4 * 5 + 4
    p = _policy()
    total = 2 * FEATURES + sum(w.size + b.size for w, b in p.layers())
    assert total == len(p.params) == n_params((12, 7))


def test_the_engine_decides_as_the_numpy_network():
    p = _policy(3)
    runs = run_pilots(reference_starts(), policies=[p], record=True, max_updates=400)
    assert runs.courses is not None
    c = runs.courses[0]
    assert len(c.wanted) == len(c.features) > 20
    np.testing.assert_array_equal(p.masks(c.features), c.wanted)
    # Decisions come every `interval` updates, and the keys between them are held.
    assert np.all(np.diff(c.decided_at) == 3)
    assert len(set(c.wanted.tolist())) > 1, "a policy that never changes tests nothing"


def test_a_policy_file_round_trips(tmp_path):
    p = _policy(1)
    p.training = {"note": "test"}
    path = save_policy(p, tmp_path / "p.json")
    assert is_policy_file(path)
    q = load_policy(path)
    assert q.hidden == p.hidden and q.interval == p.interval and q.period == p.period
    np.testing.assert_array_equal(q.params, p.params)
    assert q.training == {"note": "test"}


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda o: o.update(format="other/1"), "not a policy file"),
        (lambda o: o.pop("params"), "missing key 'params'"),
        (lambda o: o.update(params=o["params"][:-1]), "parameters"),
        (lambda o: o.update(params=["x"] * len(o["params"])), "list of numbers"),
        (lambda o: o.update(hidden=[0]), "hidden"),
        (lambda o: o.update(hidden=7), "hidden"),
        (lambda o: o.update(interval=0), "interval"),
        (lambda o: o.update(period=float("inf")), "period"),
        (lambda o: o.update(training=[1]), "training"),
    ],
)
def test_bad_policy_files_are_refused_by_name(tmp_path, edit, message):
    obj = _policy().to_json()
    edit(obj)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(obj))
    with pytest.raises(InputError, match=message):
        load_policy(path)


def test_non_finite_parameters_and_broken_json_are_refused(tmp_path):
    p = _policy()
    params = p.params.copy()
    params[FEATURES * 2 + 3] = np.nan
    with pytest.raises(InputError, match="finite"):
        PolicyNet(p.hidden, p.interval, p.period, params)
    path = tmp_path / "half.json"
    path.write_text('{"format": "totter-policy/1", "params": [1, 2')
    with pytest.raises(InputError, match="not valid JSON"):
        load_policy(path)
    with pytest.raises(FileNotFoundError):
        load_policy(tmp_path / "absent.json")
    assert not is_policy_file(tmp_path / "absent.json")
    assert not is_policy_file("tests/data/best-run.json")  # a run file is not a policy
