"""A command is one new file: a toy one, written to a temporary module as
docs/architecture.md says and registered by one line, gets the one error boundary
(``error: ...``, exit 2) and the help style without a line of its own for them."""

from __future__ import annotations

import importlib
import sys

import pytest
from typer.testing import CliRunner

from totter.cli.app import app
from totter.cli.helpstyle import TotterCommand

#: The toy command's module: it parses, calls one domain function and prints.
TOY_MODULE = '''
"""``totter toy``: say hello a number of times."""

from typing import Annotated

import typer

from totter.errors import InputError, TotterError


def hello(count: int, how: str) -> str:
    """The domain function: the greeting (bad input is an error of the family)."""
    if count < 1:
        raise InputError(f"--count must be at least 1, got {count}")
    if how == "broken":
        raise TotterError("the greeter went away")
    if how == "file":
        open("/no/such/folder/greeting.txt", "w")
    if how == "bug":
        raise ValueError("a bug of ours, not bad input")
    return " ".join(["hello"] * count)


def toy(
    count: Annotated[int, typer.Option(help="How many times.")] = 1,
    how: Annotated[str, typer.Option(help="How to greet.")] = "plain",
) -> None:
    """Say hello COUNT times."""
    typer.echo(hello(count, how), err=True)
'''


@pytest.fixture
def toy_command(tmp_path, monkeypatch):
    """``totter toy``, registered as the recipe says, and removed again afterwards."""
    (tmp_path / "toy_command.py").write_text(TOY_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("toy_command")
    before = list(app.registered_commands)
    app.command("toy", cls=TotterCommand)(module.toy)
    yield
    app.registered_commands[:] = before
    sys.modules.pop("toy_command", None)


def _invoke(*args: str):
    return CliRunner().invoke(app, ["toy", *args])


def _one_error_line(result, text: str) -> None:
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert lines == [f"error: {text}"], result.output


def test_a_toy_command_runs_and_has_the_house_help(toy_command):
    res = _invoke("--count", "3")
    assert res.exit_code == 0 and res.output.strip() == "hello hello hello", res.output
    shown = _invoke("--help")
    assert shown.exit_code == 0 and "(default: 1)" in shown.output  # the help style's


def test_every_error_of_the_family_is_one_line_and_exit_2(toy_command):
    _one_error_line(_invoke("--count", "0"), "--count must be at least 1, got 0")
    _one_error_line(_invoke("--how", "broken"), "the greeter went away")
    _one_error_line(
        _invoke("--how", "file"), "No such file or directory: /no/such/folder/greeting.txt"
    )
    usage = _invoke("--count", "many")
    assert usage.exit_code == 2 and usage.output.startswith("error: Invalid value")


def test_the_boundary_does_not_catch_a_bare_value_error(toy_command):
    """A bare ValueError is a bug of ours: it keeps its traceback (exit 1), never an
    ``error:`` line that would pass for bad input."""
    res = _invoke("--how", "bug")
    assert res.exit_code == 1 and isinstance(res.exception, ValueError), res.output
    assert "error:" not in res.output
