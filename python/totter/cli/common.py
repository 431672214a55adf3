"""What the ``totter`` commands share: examples in help, JSON output, option types, bounds."""

from __future__ import annotations

import json
import math
import sys
from typing import Annotated, Any

import typer

from totter.cli.errors import UserError, err


def epilog(*lines: str) -> str:
    """A help epilog of example command lines."""
    body = "\n\n".join(f"  [bold]$[/bold] {line}" for line in lines)
    return f"[bold]Examples[/bold]\n\n{body}"


def print_json(obj: dict[str, Any]) -> None:
    """End stdout with one JSON line (stderr flushed first, so the line comes last)."""
    sys.stderr.flush()
    sys.stdout.write(json.dumps(obj, allow_nan=False, default=jsonable) + "\n")
    sys.stdout.flush()


def jsonable(x: Any) -> Any:
    """A value JSON can hold: numpy scalars as Python numbers, the rest as text."""
    if hasattr(x, "item"):
        return x.item()
    return str(x)


def finite(x: float) -> float | None:
    """``x`` as a float, or None when it is not finite (JSON has no NaN)."""
    return float(x) if x is not None and math.isfinite(float(x)) else None


#: Upper bounds of options (far above any real use: they catch slips, not choices).
MAX_WORKERS = 1024
MAX_POOL_SCALE = 1000.0
MAX_BENCH_GAITS = 1_000_000

# Options shared by several commands.
WorkersOption = Annotated[
    int | None,
    typer.Option(
        help="Worker processes, each running trials on one engine thread (default: all "
        "usable CPUs)."
    ),
]
#: Most trials a worker may run side by side (a slip guard, like MAX_WORKERS).
MAX_TRIALS_AT_ONCE = 4096
TrialsAtOnceOption = Annotated[
    int | None,
    typer.Option(
        help="Trials each local worker runs side by side, their batches in one engine call "
        "(1: one after another) (default: 32). Results do not depend on it.",
    ),
]
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        help="Run on Dask: tcp://HOST:8786 of a running scheduler, or 'local' for a "
        "local cluster of --workers processes (needs the 'distributed' extra).",
    ),
]
ProgressOption = Annotated[bool, typer.Option(help="Show the progress display.")]
ThreadsOption = Annotated[
    int | None,
    typer.Option(help="Native engine threads in this process (default: all cores)."),
]
GaitSecondsOption = Annotated[
    float | None,
    typer.Option(
        help="Time limit in game seconds (default: the file's stored limit, a run file's "
        "length, or 45)."
    ),
]
FitnessOption = Annotated[str, typer.Option(help="Fitness function to score the run.")]
JsonOption = Annotated[
    bool,
    typer.Option("--json", help="End stdout with one JSON line (human text is on stderr)."),
]
ForceOption = Annotated[
    bool,
    typer.Option(
        "--force",
        help="Replace output files that exist and that this command did not write (an "
        "output that is one of the command's inputs is refused even so).",
    ),
]


def renamed(new: str, value: Any, old: str, old_value: Any) -> Any:
    """The value of an option given under its name or its old one (a hidden alias).

    An old name still works for one release, with a warning on stderr.

    Raises:
        UserError: When both names are given different values.
    """
    if old_value is None:
        return value
    if value is not None and value != old_value:
        raise UserError(f"{old} is the old name of {new}: give {new} only")
    err.print(
        f"[yellow]warning:[/yellow] {old} is now {new}; the old name goes in the next release"
    )
    return old_value
