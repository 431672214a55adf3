"""A search method is one new file: a toy one, written to a temporary module as
docs/architecture.md says, registered by one call and run through ``run_search`` (with a
checkpoint and a resume) and ``totter sprint``."""

from __future__ import annotations

import ast
import json
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from totter.cli import app
from totter.search import METHODS, SearchConfig, SearchConfigError, register, run_search

#: The toy method's module: a random walk of held masks (none or P, which never fall).
TOY_MODULE = '''
"""A toy search: each step holds none or P, at random, for ``segments`` segments."""

from dataclasses import dataclass

import numpy as np

from totter.search.base import Node, Run, Search, pack_nodes
from totter.search.config import SearchConfigError
from totter.search.keys import held


@dataclass(frozen=True)
class ToyConfig:
    """Settings of the toy search.

    Attributes:
        segments: Segments added a step.
    """

    segments: int = 2

    def validate(self) -> None:
        if not isinstance(self.segments, int) or not 1 <= self.segments <= 50:
            raise SearchConfigError(f"segments must be in 1..50, got {self.segments!r}")


class ToySearch(Search):
    name = "toy"
    settings = ToyConfig

    def __init__(self, config, rng):
        super().__init__(config, rng)
        self.node = self.start_node()

    def progress(self):
        return float(self.node.game.distance), self.node.updates / 30

    def _step(self, engine):
        masks = self.rng.integers(0, 2, size=(1, self.params.segments)).astype(np.uint8)
        keys = held(masks, self.config.segment)
        r = engine.run([self.node.game], keys, np.zeros(1, np.int64), states=True)
        self.node = Node(r.games[0], np.concatenate([self.node.keys, keys[0]]))
        self._offer(Run.of(self.node))
        if self.node.game.ended or self.node.updates >= self.config.max_updates:
            self.done = True

    def _state_arrays(self):
        return pack_nodes("toy", [self.node])

    def _load_state_arrays(self, arrays):
        (self.node,) = self.unpack("toy", arrays)
'''


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """The toy method, registered as ``toy`` from a module in a temporary folder."""
    (tmp_path / "toy_search.py").write_text(TOY_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    register("toy", "toy_search:ToySearch")
    yield sys.modules.get("toy_search")
    METHODS.unregister("toy")
    sys.modules.pop("toy_search", None)


def _config(updates: int, **params) -> SearchConfig:
    toy_config = METHODS["toy"].settings
    return SearchConfig(
        method="toy", seed=5, max_engine_updates=updates, params=toy_config(**params)
    )


def test_a_toy_method_runs_checkpoints_and_resumes_to_the_same_run(toy, tmp_path):
    assert "toy" in METHODS and METHODS["toy"].settings.__name__ == "ToyConfig"
    whole = run_search(_config(400), tmp_path / "whole")
    part = run_search(_config(100), tmp_path / "part", checkpoint_seconds=0.0)
    assert not part.complete and part.steps < whole.steps
    assert (tmp_path / "part" / "checkpoint.npz").is_file()
    again = run_search(_config(400), tmp_path / "part")
    assert again.resumed and again.steps == whole.steps
    assert np.array_equal(again.run.keys, whole.run.keys)
    with pytest.raises(SearchConfigError, match=r"segments must be in 1\.\.50"):
        _config(100, segments=0)


def test_a_toy_method_runs_through_totter_sprint(toy, tmp_path):
    runner = CliRunner()
    args = ["sprint", "--method", "toy", "--param", "segments=3", "--updates", "300"]
    res = runner.invoke(app, [*args, "--dir", str(tmp_path / "s"), "--no-progress", "--json"])
    assert res.exit_code == 0, res.output
    line = json.loads(res.stdout.strip().splitlines()[-1])
    assert line["updates"] > 0 and line["steps"] >= 1
    saved = json.loads((tmp_path / "s" / "run.json").read_text())
    assert saved["method"] == "toy" and saved["settings"]["params"] == {"segments": 3}
    bad = runner.invoke(app, [*args, "--param", "width=3", "--dir", str(tmp_path / "b")])
    assert bad.exit_code == 2 and "unknown toy setting 'width'" in bad.output


def test_an_unknown_method_lists_the_registered_ones():
    with pytest.raises(SearchConfigError, match=r"unknown search method 'mine' \(valid: archive"):
        SearchConfig(method="mine")


def test_the_registry_imports_no_method():
    """So a method module may import the search's base and config without a circle."""
    import totter.search.registry as registry

    tree = ast.parse(Path(registry.__file__).read_text())
    imported = [
        n.module if isinstance(n, ast.ImportFrom) else a.name
        for n in ast.walk(tree)
        if isinstance(n, (ast.Import, ast.ImportFrom))
        for a in n.names
    ]
    assert imported and not [m for m in imported if m and m.startswith("totter")], imported
    assert list(METHODS)[:5] == ["beam", "archive", "horizon", "portfolio", "polish"]


def test_every_method_names_its_settings_and_whether_it_stops_at_its_first_finish():
    first = {name for name in METHODS if METHODS[name].first_finish}
    assert first == {"beam", "portfolio"}
    for name in METHODS:
        assert METHODS[name].name == name
        METHODS[name].settings().validate()


def test_a_class_that_does_not_name_its_settings_is_refused(tmp_path, monkeypatch):
    (tmp_path / "bare_search.py").write_text(
        textwrap.dedent(
            """
            from totter.search.base import Search

            class Bare(Search):
                name = "bare"
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    register("bare", "bare_search:Bare")
    try:
        with pytest.raises(TypeError, match="names its settings class"):
            METHODS["bare"]
        with pytest.raises(ValueError, match="already registered"):
            register("bare", "bare_search:Bare")
    finally:
        METHODS.unregister("bare")
