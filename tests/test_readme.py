"""The README's commands run as written (with tiny budgets), so the tour cannot drift.

Every ``$ totter ...`` line of every ```console block is run in order in one temporary
folder, as a reader would type it, with its budget shrunk where it has one (the budget
changes numbers, never what a command accepts or prints). A line that needs what CI does
not have (a browser, a server that runs until stopped, a remote Dask scheduler) is parsed
instead: its options must exist and take the values given. Each output line the README
shows must begin as the command's output does (up to its first digit). The ```python
blocks are run too.
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import typer.main
from typer.testing import CliRunner

from totter.cli import app

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

#: Lines that need what a test machine does not have: parsed, not run.
PARSE_ONLY = (
    re.compile(r"^serve\b"),  # runs until Ctrl-C
    re.compile(r"^play-in-browser\b"),  # Chromium and a QWOP page
    re.compile(r"--evaluator browser"),
    re.compile(r"--scheduler tcp://"),  # a scheduler on another machine
)
#: Commands whose printed result depends on the budget (only its shape is the README's).
BUDGET_SHAPED = (re.compile(r"^sprint\b"),)


@dataclass
class Command:
    """One ``$`` line of a console block and the output the README shows under it."""

    text: str
    shown: list[str] = field(default_factory=list)

    @property
    def args(self) -> list[str]:
        words = shlex.split(self.text, comments=True)
        assert words and words[0] == "totter", f"not a totter command: {self.text}"
        return words[1:]


def console_commands(markdown: str) -> list[Command]:
    """The commands of every ```console block, continuation lines joined."""
    out: list[Command] = []
    for block in re.findall(r"^```console\n(.*?)^```", markdown, flags=re.M | re.S):
        pending = ""
        for line in block.splitlines():
            if pending:
                pending += " " + line.strip()
            elif line.startswith("$ "):
                pending = line[2:].strip()
            elif out and line.strip():
                out[-1].shown.append(line.strip())
                continue
            else:
                continue
            if pending.endswith("\\"):
                pending = pending[:-1].rstrip()
                continue
            out.append(Command(pending))
            pending = ""
    return out


def _set(args: list[str], option: str, value: str) -> list[str]:
    """``args`` with ``option`` set to ``value`` (replaced, or added)."""
    if option in args:
        i = args.index(option)
        return [*args[: i + 1], value, *args[i + 2 :]]
    return [*args, option, value]


def tiny(args: list[str]) -> list[str]:
    """The command with its budget shrunk to seconds, whatever the README gives."""
    name = args[0]
    if name == "evolve":
        # The tour's trial takes a second or two: run as written, it must print what the
        # README shows (the engine is deterministic). Only longer ones are shrunk.
        if int(args[args.index("--evaluations") + 1]) > 1000 if "--evaluations" in args else 1:
            args = _set(_set(args, "--evaluations", "30"), "--pool", "30")
    elif name == "sprint":
        if "--minutes" in args:
            i = args.index("--minutes")
            args = args[:i] + args[i + 2 :]
        args = [*_set(args, "--updates", "40000"), "--no-progress"]
    elif args[:2] == ["experiment", "run"]:
        for option, value in (("--trials", "1"), ("--evaluations", "26"), ("--pool-scale", "0.01")):
            args = _set(args, option, value)
        args = [*args, "--no-progress"]
    elif args[:2] == ["experiment", "resume"]:
        args = [*args, "--no-progress"]
    elif name == "train-policy":
        for option, value in (("--minutes", "0.01"), ("--expert-runs", "0"), ("--hidden", "8")):
            args = _set(args, option, value)
        run = str(ROOT / "tests" / "data" / "best-run.json")
        args = [*_set(_set(args, "--from-run", run), "--expert", "rollout"), "--no-progress"]
    elif name == "replay" and "--video" in args:
        args = _set(_set(args, "--stride", "10"), "--width", "64")
    return args


def _click_command(args: list[str]):
    """The Click command a command line names, and the arguments left for it."""
    cmd = typer.main.get_command(app)
    while hasattr(cmd, "commands") and args and args[0] in cmd.commands:
        cmd, args = cmd.commands[args[0]], args[1:]
    return cmd, args


def _prefix(line: str) -> str:
    """A shown output line up to its first digit: what any budget prints alike."""
    return re.split(r"[0-9]", line, maxsplit=1)[0].strip()


def test_readme_has_the_tour_and_longer_runs():
    text = README.read_text(encoding="utf-8")
    tour = text.split("## A five-minute tour", 1)[1].split("\n## ", 1)[0]
    assert "## Longer runs" in text
    # No long budget in the tour itself: those are in "Longer runs".
    for cmd in console_commands(tour):
        assert "--minutes" not in cmd.args, cmd.text
        if cmd.args[:2] == ["experiment", "run"]:
            assert "--evaluations" in cmd.args and "--trials" in cmd.args, cmd.text


def test_every_readme_command_runs(tmp_path, monkeypatch):
    commands = console_commands(README.read_text(encoding="utf-8"))
    assert len(commands) >= 10, "the README lost its console blocks"
    (tmp_path / "benchmarks").symlink_to(ROOT / "benchmarks")
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    for cmd in commands:
        args = cmd.args
        if any(p.search(" ".join(args)) for p in PARSE_ONLY):
            click_cmd, rest = _click_command(args)
            click_cmd.make_context(" ".join(args[:1]), list(rest))  # raises if it does not parse
            continue
        if args[0] == "replay" and not Path(args[1]).exists() and "sprint" in args[1]:
            # A sprint's tiny budget finds no finish: replay a finishing run instead.
            Path(args[1]).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(ROOT / "tests" / "data" / "finishing-run.json", args[1])
        result = runner.invoke(app, tiny(args))
        output = result.stdout + result.stderr
        assert result.exit_code == 0, f"$ totter {' '.join(tiny(args))}\n{output}"
        if any(p.search(" ".join(args)) for p in BUDGET_SHAPED):
            continue
        for line in cmd.shown:
            assert _prefix(line) in output, f"$ {cmd.text}: README shows {line!r}, got\n{output}"


def test_readme_python_blocks_run():
    blocks = re.findall(r"^```python\n(.*?)^```", README.read_text(encoding="utf-8"), re.M | re.S)
    assert blocks
    for code in blocks:
        if "gymnasium" in code:
            pytest.importorskip("gymnasium")
        with contextlib.redirect_stdout(io.StringIO()) as printed:
            exec(compile(code, str(README), "exec"), {})
        for expected in re.findall(r"^# (.+)$", code, flags=re.M):
            assert expected.strip() in printed.getvalue(), expected
