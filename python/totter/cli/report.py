"""``totter report``: a run's tables, figures and findings, from its store."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from totter.cli.common import (
    ForceOption,
    print_json,
)
from totter.cli.errors import (
    check_writable_dir,
    err,
    plain,
)
from totter.cli.errors import user_errors as _user_errors


def report(
    run_dir: Annotated[Path, typer.Argument(help="A run directory.")],
    out_dir: Annotated[
        Path | None, typer.Option("--out", help="Where to write (default: RUN/report).")
    ] = None,
    json_out: Annotated[
        bool,
        typer.Option(
            "--json", help='Print only {"experiments": {KEY: {ARM: {MBF, MAF, sigma_MBF}}}}.'
        ),
    ] = False,
    force: ForceOption = False,
) -> None:
    """Tables (Markdown, CSV), figures (PNG, SVG) and the findings checklist of a run.

    Everything is computed from the run's store, so it works after the run and on a copy.
    A report is made again over an earlier one (the files its report.json lists); any
    other file of the same name in --out is replaced only with --force.
    """
    from totter.experiments.report import write_report

    with _user_errors():
        if out_dir is not None:
            check_writable_dir("--out", out_dir)
        rep, where = write_report(run_dir, out_dir, force=force)
    if json_out:
        print_json(rep.table_json())
        return
    sys.stdout.write((where / "report.md").read_text(encoding="utf-8"))
    err.print(
        f"wrote {plain(where)}/report.md, tables.csv, report.json and experiment-*.png/.svg/.csv"
    )
