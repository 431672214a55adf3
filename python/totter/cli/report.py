"""``totter report``: a run's tables, figures and findings, from its store."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from totter.cli.common import (
    ForceOption,
    print_json,
    renamed,
)
from totter.cli.errors import (
    check_writable_dir,
    err,
    plain,
)


def report(
    run_dir: Annotated[Path, typer.Argument(help="A run directory.")],
    out_dir: Annotated[
        Path | None,
        typer.Option("--dir", help="The folder to write the report in (default: RUN/report)."),
    ] = None,
    old_out_dir: Annotated[Path | None, typer.Option("--out", hidden=True)] = None,
    json_out: Annotated[
        bool,
        typer.Option(
            "--json",
            help='End the output with one JSON line: {"experiments": {KEY: {ARM: {MBF, MAF, '
            "sigma_MBF}}}} (sigma_MBF null below 2 trials).",
        ),
    ] = False,
    force: ForceOption = False,
) -> None:
    """Tables (Markdown, CSV), figures (PNG, SVG) and the findings checklist of a run.

    Everything is computed from the run's store, so it works after the run and on a copy.
    A report is made again over an earlier one (the files its report.json lists); any
    other file of the same name in --dir is replaced only with --force.
    The report (report.md) is also printed, as all human text is, on stderr; --json ends
    stdout with one JSON line of the tables.
    """
    from totter.experiments.report import write_report

    out_dir = renamed("--dir", out_dir, "--out", old_out_dir)
    if out_dir is not None:
        check_writable_dir("--dir", out_dir)
    rep, where = write_report(run_dir, out_dir, force=force)
    sys.stderr.write((where / "report.md").read_text(encoding="utf-8"))
    err.print(
        f"wrote {plain(where)}/report.md, tables.csv, report.json and experiment-*.png/.svg/.csv"
    )
    if json_out:
        print_json(rep.table_json())
