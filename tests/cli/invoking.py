"""Running a command in-process and reading its one-line errors (shared by the CLI tests)."""

from __future__ import annotations

from typer.testing import CliRunner

from totter.cli import app


def invoke(*args):
    """``totter ARGS`` in this process (each argument made a string)."""
    return CliRunner().invoke(app, [str(a) for a in args])


def one_error(result, *parts):
    """The command ended with exactly one ``error:`` line on stderr holding ``parts``."""
    assert result.exit_code == 2, result.output
    lines = [ln for ln in result.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for part in parts:
        assert part in lines[0], lines[0]
    return lines[0]
