"""One name per concept across commands, old names kept as hidden aliases for one release.

The time limit is ``--seconds`` (game seconds) everywhere; a video is ``--video PATH``
(its format from the suffix); ``--out`` names a file and ``--dir`` a folder. Help shows
defaults one way, "(default: X)", and no type beside a flag. Human text goes to stderr,
``--json`` to stdout.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import typer.main
from typer.testing import CliRunner

from totter.cli import app

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / "benchmarks" / "runs" / "beam-192.json"
GAIT = ROOT / "tests" / "data" / "best-gait.json"
runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def help_text(*command: str) -> str:
    result = runner.invoke(app, [*command, "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    return result.output


def commands():
    """Every command path, and its Click command."""
    root = typer.main.get_command(app)
    out = [((), root)]
    for name, cmd in root.commands.items():
        out.append(((name,), cmd))
        for sub, subcmd in getattr(cmd, "commands", {}).items():
            out.append(((name, sub), subcmd))
    return out


COMMANDS = [path for path, _ in commands()]


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c) or "totter")
def test_help_shows_defaults_one_way_and_no_bool(command):
    text = help_text(*command)
    assert "<bool>" not in text
    assert "[default:" not in text
    assert not re.search(r"\(default [0-9]", text), "a default written without a colon"
    assert not re.search(r"[;.] [Dd]efault[: ]", text), "a default outside (default: X)"


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c) or "totter")
def test_every_concrete_default_is_in_the_help(command):
    cmd = dict(commands())[command]
    import click

    ctx = click.Context(cmd)
    for param in cmd.get_params(ctx):
        if param.param_type_name != "option" or param.hidden:
            continue
        plain_flag = getattr(param, "is_flag", False) and not param.secondary_opts
        if param.default is None or plain_flag or param.name == "help":
            continue
        assert "(default: " in (param.help or ""), (command, param.name)


@pytest.mark.parametrize(
    ("command", "old", "new"),
    [
        (("evolve",), "--time-limit", "--seconds"),
        (("sprint",), "--max-seconds", "--seconds"),
        (("play-in-browser",), "--max-updates", "--seconds"),
        (("replay",), "--gif", "--video"),
        (("replay",), "--mp4", "--video"),
        (("report",), "--out", "--dir"),
    ],
)
def test_old_names_are_hidden(command, old, new):
    text = help_text(*command)
    assert new in text
    assert not re.search(re.escape(old) + r"\b", text), f"{old} is shown in --help"


def test_evolve_seconds_and_its_old_name(tmp_path):
    base = ["evolve", "--init", "random", "--evaluations", "30", "--population", "4", "--json"]
    new = invoke(*base, "--seconds", "4", "--out", tmp_path / "a.json")
    old = invoke(*base, "--time-limit", "4", "--out", tmp_path / "b.json")
    assert new.exit_code == 0 and old.exit_code == 0, (new.output, old.output)
    a, b = (json.loads(r.stdout.strip().splitlines()[-1]) for r in (new, old))
    assert a["best_fitness"] == b["best_fitness"] and a["best_game_seconds"] <= 4
    assert json.loads((tmp_path / "a.json").read_text())["max_updates"] == 120
    assert "warning: --time-limit is now --seconds" in old.stderr
    assert "warning" not in new.stderr
    both = invoke(*base, "--seconds", "4", "--time-limit", "5", "--out", tmp_path / "c.json")
    assert both.exit_code == 2 and "--time-limit is the old name of --seconds" in both.stderr


def test_sprint_seconds_and_its_old_name(tmp_path):
    for name in ("--seconds", "--max-seconds"):
        result = invoke("sprint", "--dir", tmp_path / name, name, "-1", "--no-progress")
        assert result.exit_code == 2 and "max_game_seconds" in result.stderr, result.stderr
    both = invoke("sprint", "--dir", tmp_path / "x", "--seconds", "50", "--max-seconds", "60")
    assert both.exit_code == 2 and "old name of --seconds" in both.stderr


def test_play_in_browser_seconds_and_its_old_name():
    result = invoke("play-in-browser", GAIT, "--seconds", "100000")
    assert result.exit_code == 2 and "--seconds must be" in result.stderr
    result = invoke("play-in-browser", GAIT, "--max-updates", "0")
    assert result.exit_code == 2 and "--max-updates must be" in result.stderr
    both = invoke("play-in-browser", GAIT, "--seconds", "2", "--max-updates", "61")
    assert both.exit_code == 2 and "old name of --seconds" in both.stderr


def test_replay_video_format_from_the_suffix(tmp_path):
    args = ["replay", GAIT, "--stride", "30", "--width", "64"]
    gif = invoke(*args, "--video", tmp_path / "run.gif")
    assert gif.exit_code == 0, gif.output
    assert (tmp_path / "run.gif").read_bytes()[:3] == b"GIF"
    assert "GIF" in gif.stderr
    old = invoke(*args, "--gif", tmp_path / "old.data")  # the old name: a GIF whatever the suffix
    assert old.exit_code == 0 and (tmp_path / "old.data").read_bytes()[:3] == b"GIF"
    assert "warning: --gif is now --video" in old.stderr
    bad = invoke(*args, "--video", tmp_path / "run.avi")
    assert bad.exit_code == 2 and "(valid: .gif, .mp4)" in bad.stderr
    assert not (tmp_path / "run.avi").exists()


def test_report_dir_and_its_old_name(tmp_path):
    from tests.experiments.test_report import make_store

    run = make_store(tmp_path / "run", trials=2, evaluations=5)
    new = invoke("report", run, "--dir", tmp_path / "new", "--json")
    old = invoke("report", run, "--out", tmp_path / "old", "--json")
    assert new.exit_code == 0 and old.exit_code == 0, (new.output, old.output)
    assert (tmp_path / "new" / "report.md").exists() and (tmp_path / "old" / "report.md").exists()
    assert new.stdout == old.stdout and json.loads(new.stdout)["experiments"]
    assert "# Report" in new.stderr and "warning: --out is now --dir" in old.stderr


@pytest.mark.parametrize("population", [2, 3, 4])
def test_a_small_population_runs(tmp_path, population):
    result = invoke(
        "evolve", "--population", population, "--init", "random", "--evaluations", "30",
        "--seconds", "3", "--out", tmp_path / "g.json", "--json",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    cfg = json.loads((tmp_path / "g.json").read_text())["config"]
    assert cfg["options"]["replacement_k"] == population


def test_replacement_k_is_an_option_with_its_range_in_help(tmp_path):
    assert "at least 2" in help_text("evolve") and "--replacement-k" in help_text("evolve")
    base = ["evolve", "--init", "random", "--evaluations", "30", "--seconds", "3"]
    ok = invoke(*base, "--replacement-k", "2", "--out", tmp_path / "g.json")
    assert ok.exit_code == 0, ok.output
    assert json.loads((tmp_path / "g.json").read_text())["config"]["options"] == {
        "replacement_k": 2
    }
    big = invoke(*base, "--population", "3", "--replacement-k", "4", "--out", tmp_path / "h.json")
    assert big.exit_code == 2 and "replacement_k (4) exceeds the population (3)" in big.stderr
    zero = invoke(*base, "--replacement-k", "0", "--out", tmp_path / "i.json")
    assert zero.exit_code == 2 and "--replacement-k" in zero.stderr
    default = invoke(*base, "--out", tmp_path / "j.json")
    assert default.exit_code == 0
    assert json.loads((tmp_path / "j.json").read_text())["config"]["options"] == {}


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (
            ["sprint", "--dir", "{tmp}/s", "--method", "nope"],
            "unknown search method 'nope' (valid: ",
        ),
        (["play-in-browser", str(GAIT), "--page", "nope"], "unknown --page 'nope' (valid: "),
        (["evolve", "--representation", "nope"], "unknown representation 'nope' (valid: "),
        (["replay", str(GAIT), "--fitness", "nope"], "unknown fitness 'nope' (valid: "),
    ],
)
def test_unknown_choices_are_listed_one_way(tmp_path, args, needle):
    result = invoke(*[a.replace("{tmp}", str(tmp_path)) for a in args])
    assert result.exit_code == 2 and needle in result.stderr, result.stderr


def test_human_text_on_stderr_json_on_stdout(tmp_path):
    quiet = invoke("evolve", "--init", "random", "--evaluations", "30", "--seconds", "3",
                   "--out", tmp_path / "g.json")  # fmt: skip
    assert quiet.exit_code == 0 and quiet.stdout == "" and "best fitness" in quiet.stderr
    for args in (
        ["replay", RUN, "--json"],
        ["bench", "--gaits", "4", "--evaluations", "30", "--json"],
        ["experiment", "list", "--json"],
        ["experiment", "list", "paper", "--json"],
    ):
        result = invoke(*args)
        assert result.exit_code == 0, result.output
        lines = result.stdout.strip().splitlines()
        assert len(lines) == 1, (args, result.stdout)
        assert isinstance(json.loads(lines[0]), dict) and result.stderr.strip()
        assert invoke(*args[:-1]).stdout == ""


def test_browser_exact_says_exact_not_real_time():
    from totter.experiments.config import TrialConfig

    exact = TrialConfig.from_dict(
        {"evaluator": "browser", "page": "qwop", "url": "http://x/", "exact": True}
    )
    real = TrialConfig.from_dict({"evaluator": "browser", "page": "qwop", "url": "http://x/"})

    def says(cfg: TrialConfig) -> str:
        return cfg.evaluator_settings.describe(cfg)

    assert "in real time" not in says(exact) and "exactly" in says(exact)
    assert "in real time" in says(real)
