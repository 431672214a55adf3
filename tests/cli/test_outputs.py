"""The one rule for outputs, at every command that writes files: an output that is an
input (the same path, a symbolic link, a hard link) is refused before any work, and a file
the command did not make is replaced only with ``--force``."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from tests.cli.invoking import invoke, one_error

RUN = Path(__file__).parents[1] / "data" / "finishing-run.json"
#: A beam small enough for a second or two.
TINY_BEAM = ("--method", "beam", "--param", "width=3", "--param", "lookaheads=2",
             "--param", "lookahead_updates=15", "--param", "periods=[10]",
             "--no-progress", "--updates", "3000")  # fmt: skip


def _aliases(tmp_path: Path, target: Path) -> list[Path]:
    """``target`` itself, a symbolic link to it and a hard link of it."""
    sym, hard = tmp_path / "sym.json", tmp_path / "hard.json"
    sym.symlink_to(target)
    os.link(target, hard)
    return [target, sym, hard]


# --------------------------------------------------------------------- the rule itself


def test_same_file_follows_symbolic_and_hard_links(tmp_path):
    from totter.outputs import same_file

    a = tmp_path / "a.json"
    a.write_text("{}")
    for alias in _aliases(tmp_path, a):
        assert same_file(alias, a) and same_file(a, alias)
    assert same_file(tmp_path / "new", tmp_path / "." / "new")
    other = tmp_path / "b.json"
    other.write_text("{}")
    assert not same_file(a, other) and not same_file(a, tmp_path / "missing")


def test_check_outputs_refuses_inputs_twins_and_strangers(tmp_path):
    from totter.outputs import Output, OutputError, check_outputs

    a, b = tmp_path / "a", tmp_path / "b"
    a.write_text("mine")
    with pytest.raises(OutputError, match=r"--o .* is the --i .* this command reads"):
        check_outputs([("--o", a)], [("--i", a)], force=True)
    with pytest.raises(OutputError, match="are one file"):
        check_outputs([("--x", b), ("--y", b)])
    with pytest.raises(OutputError, match="exists and was not written by this command"):
        check_outputs([("--o", a)])
    check_outputs([("--o", a)], force=True)
    check_outputs([Output("--o", a, own=True)])
    check_outputs([("--o", None), ("--p", b)], [("--i", None)])


# --------------------------------------------------------------------- sprint (items 1, 2)


def test_sprint_never_replaces_a_run_file_that_is_not_its_own(tmp_path):
    d = tmp_path / "d"
    d.mkdir()
    record = d / "run.json"
    shutil.copy(RUN, record)
    one_error(invoke("sprint", "--dir", d, *TINY_BEAM), "run.json exists", "--force")
    assert record.read_bytes() == RUN.read_bytes()
    assert sorted(p.name for p in d.iterdir()) == ["run.json"]
    # --force replaces it; the search's own run.json (beside its checkpoint) then resumes.
    done = invoke("sprint", "--dir", d, *TINY_BEAM, "--force")
    assert done.exit_code == 0, done.output
    assert (d / "checkpoint.npz").exists() and record.read_bytes() != RUN.read_bytes()
    again = invoke("sprint", "--dir", d, *TINY_BEAM)
    assert again.exit_code == 0, again.output


@pytest.mark.parametrize(
    "method",
    [
        ("--method", "beam"),
        ("--method", "beam", "--first"),
        ("--method", "portfolio", "--first"),
        ("--method", "polish"),
    ],
)
def test_sprint_refuses_a_start_that_is_its_run_file_even_with_force(tmp_path, method):
    d = tmp_path / "d"
    d.mkdir()
    record = d / "run.json"
    shutil.copy(RUN, record)
    for alias in _aliases(tmp_path, record):
        seconds = () if "polish" in method else ("--start-seconds", "3")
        result = invoke("sprint", "--dir", d, *method, "--start-from", alias, *seconds,
                        "--no-progress", "--updates", "2000", "--force")  # fmt: skip
        one_error(result, "this command reads")
        assert record.read_bytes() == RUN.read_bytes()
        assert sorted(p.name for p in d.iterdir()) == ["run.json"]


# --------------------------------------------------------------------- replay (item 3)


def test_replay_refuses_to_draw_over_its_gait_or_its_ghost(tmp_path):
    gait, ghost = tmp_path / "a.json", tmp_path / "b.json"
    shutil.copy(RUN, gait)
    shutil.copy(RUN, ghost)
    for alias in _aliases(tmp_path, gait):
        one_error(invoke("replay", gait, "--video", alias, "--force"), "this command reads")
        one_error(invoke("replay", gait, "--mp4", alias, "--force"), "this command reads")
    one_error(invoke("replay", gait, "--ghost", ghost, "--video", ghost, "--force"), "--ghost")
    assert gait.read_bytes() == ghost.read_bytes() == RUN.read_bytes()


def test_replay_replaces_an_existing_video_only_with_force(tmp_path):
    gif = tmp_path / "old.gif"
    gif.write_bytes(b"precious")
    small = ("--video", gif, "--stride", "60", "--width", "64", "--seconds", "2")
    one_error(invoke("replay", RUN, *small), "old.gif exists", "--force")
    assert gif.read_bytes() == b"precious"
    done = invoke("replay", RUN, *small, "--force")
    assert done.exit_code == 0, done.output
    assert gif.read_bytes()[:6] == b"GIF89a"


# --------------------------------------------------------------------- play-in-browser (item 4)


def test_play_in_browser_refuses_a_shot_over_its_gait_before_any_browser(tmp_path, monkeypatch):
    pytest.importorskip("playwright")
    from totter.browser import interface

    def no_browser(*args, **kwargs):
        raise AssertionError("a browser was started")

    monkeypatch.setattr(interface.BrowserPlayer, "__init__", no_browser)
    gait = tmp_path / "g.json"
    shutil.copy(RUN, gait)
    for alias in _aliases(tmp_path, gait):
        one_error(invoke("play-in-browser", gait, "--shot", alias, "--force"), "this command reads")
    url = ("--page", "qwop", "--url", "http://127.0.0.1:9/qwop-layout", "--exact")
    one_error(invoke("play-in-browser", gait, *url, "--video", tmp_path / "hard.json"), "--video")
    shot = tmp_path / "old.png"
    shot.write_bytes(b"precious")
    one_error(invoke("play-in-browser", gait, "--shot", shot), "old.png exists", "--force")
    assert shot.read_bytes() == b"precious" and gait.read_bytes() == RUN.read_bytes()


# --------------------------------------------------------------------- evolve (item 5)


def test_evolve_refuses_an_out_that_is_its_config_its_start_or_its_store(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text("[trial]\nseed = 1\nevaluations = 10\npopulation = 5\ninit = 'random'\n")
    text = config.read_bytes()
    for alias in _aliases(tmp_path, config):
        one_error(invoke("evolve", "--config", config, "--out", alias, "--force"), "--config")
    assert config.read_bytes() == text
    start = tmp_path / "s.json"
    shutil.copy(RUN, start)
    result = invoke("evolve", "--config", config, "--representation", "bitmask-duration",
                    "--start-from", start, "--out", start, "--force")  # fmt: skip
    one_error(result, "--start-from")
    d = tmp_path / "run"
    first = invoke("evolve", "--config", config, "--dir", d, "--out", tmp_path / "best.json")
    assert first.exit_code == 0, first.output
    store = (d / "results.sqlite").read_bytes()
    one_error(invoke("evolve", "--dir", d, "--out", d / "results.sqlite", "--force"), "one file")
    assert (d / "results.sqlite").read_bytes() == store


def test_evolve_replaces_an_existing_out_only_with_force(tmp_path):
    out = tmp_path / "best.json"
    shutil.copy(RUN, out)
    quick = ("--evaluations", "10", "--population", "5", "--init", "random", "--out", out)
    one_error(invoke("evolve", *quick), "best.json exists", "--force")
    assert out.read_bytes() == RUN.read_bytes()
    done = invoke("evolve", *quick, "--force")
    assert done.exit_code == 0, done.output
    assert out.read_bytes() != RUN.read_bytes()


# --------------------------------------------------------------------- report, experiment


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from tests.cli.studies import two_arm_study

    root = tmp_path_factory.mktemp("study")
    study = root / "s.toml"
    study.write_text(two_arm_study("s", trials=1, seed=2, evaluations=12, title="S"))
    d = root / "run"
    result = invoke("experiment", "run", study, "--dir", d, "--workers", "1", "--no-progress")
    assert result.exit_code == 0, result.output
    return d


def test_report_makes_itself_again_but_replaces_no_strangers_file(run_dir, tmp_path):
    first = invoke("report", run_dir)  # the default folder is the report's own
    assert first.exit_code == 0, first.output
    assert invoke("report", run_dir).exit_code == 0
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").write_text("my notes")
    one_error(invoke("report", run_dir, "--dir", out), "report.md exists", "--force")
    assert sorted(p.name for p in out.iterdir()) == ["report.md"]
    assert invoke("report", run_dir, "--dir", out, "--force").exit_code == 0
    assert invoke("report", run_dir, "--dir", out).exit_code == 0  # now its own files


def test_experiment_run_refuses_a_store_that_is_its_study(tmp_path):
    from tests.cli.studies import two_arm_study

    d = tmp_path / "d"
    d.mkdir()
    study = d / "results.sqlite"
    study.write_text(two_arm_study("s", trials=1, seed=2, evaluations=12, title="S"))
    text = study.read_bytes()
    one_error(invoke("experiment", "run", study, "--dir", d), "this command reads")
    assert study.read_bytes() == text


def test_evolve_writes_its_own_gait_file_again_but_not_another_trials(tmp_path):
    out = tmp_path / "best.json"
    quick = ("--evaluations", "10", "--population", "5", "--init", "random", "--out", out)
    assert invoke("evolve", *quick, "--seed", "1").exit_code == 0
    assert invoke("evolve", *quick, "--seed", "1").exit_code == 0  # the same trial's file
    one_error(invoke("evolve", *quick, "--seed", "2"), "best.json exists", "--force")
