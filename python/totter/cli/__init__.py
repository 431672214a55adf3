"""The ``totter`` command line (Typer + Rich): evolve, experiment, report, replay, bench."""

from totter.cli.app import app, main

__all__ = ["app", "main"]
