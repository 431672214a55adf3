"""Full disks and read-only media: a small tmpfs filled to the brim, then a read-only
remount (mounting needs root, as CI runs; elsewhere these tests are skipped).

A full disk is said as such, with the file named, and leaves nothing half-made behind;
a store on read-only media is reported; a sprint checks its folder before any work.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from typer.testing import CliRunner

from totter.cli import app

SMALL = """\
[study]
name = "small"
trials = 1
seed = 4

[defaults]
population = 9
pool = 9
evaluations = 20

[arms.ss]

[experiments.1]
title = "Small"
arms = { "SS" = "ss" }
"""

runner = CliRunner()


def _mount(*args: str) -> None:
    subprocess.run(["mount", *args], check=True, capture_output=True, text=True)


@contextlib.contextmanager
def _tmpfs(where: Path, size: str) -> Iterator[Path]:
    where.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root (CI runs as root)")
    try:
        _mount("-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where))
    except (OSError, subprocess.CalledProcessError) as exc:
        pytest.skip(f"cannot mount a tmpfs here: {getattr(exc, 'stderr', exc)}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False, capture_output=True)


def _fill(disk: Path) -> Path:
    """Fill ``disk`` to the last byte; the filler file, to remove to free it."""
    filler = disk / "filler"
    with open(filler, "wb", buffering=0) as f:
        for chunk in (65536, 1):
            with contextlib.suppress(OSError):
                while True:
                    f.write(b"\0" * chunk)
    return filler


def _one_error(result, *needles: str) -> str:
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert result.exit_code == 2 and len(lines) == 1, result.output
    assert lines[0].startswith("error:"), lines
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def test_experiment_run_on_a_full_disk_leaves_nothing_and_works_once_freed(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(SMALL)
    with _tmpfs(tmp_path / "disk", "2m") as disk:
        filler = _fill(disk)
        run = disk / "runs" / "small"
        args = ["experiment", "run", str(study), "--dir", str(run), "--no-progress"]
        _one_error(runner.invoke(app, args), "disk is full", "nothing was left behind")
        assert sorted(p.name for p in disk.iterdir()) == ["filler"]
        filler.unlink()
        result = runner.invoke(app, [*args, "--workers", "1"])
        assert result.exit_code == 0, result.output
        assert runner.invoke(app, ["report", str(run), "--json"]).exit_code == 0


def test_sprint_on_a_full_disk_fails_before_any_work_naming_the_file(tmp_path):
    with _tmpfs(tmp_path / "disk", "1m") as disk:
        _fill(disk)
        run = disk / "d"
        # A budget of hours: only failing before the search starts ends it in time.
        proc = subprocess.run(
            [sys.executable, "-m", "totter.cli", "sprint", "--dir", str(run), "--minutes", "600",
             "--no-progress"],
            capture_output=True, text=True, timeout=120, check=False,
        )  # fmt: skip
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and "No space left on device" in lines[0], proc.stderr
        assert "checkpoint.npz" in lines[0], lines
        assert sorted(p.name for p in disk.iterdir()) == ["filler"]


def test_a_store_on_read_only_media_is_reported(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(SMALL)
    with _tmpfs(tmp_path / "disk", "8m") as disk:
        run = disk / "run"
        args = ["experiment", "run", str(study), "--dir", str(run), "--workers", "1"]
        assert runner.invoke(app, [*args, "--no-progress"]).exit_code == 0
        report = ["report", str(run), "--json", "--dir"]
        writable = runner.invoke(app, [*report, str(tmp_path / "before")])
        assert writable.exit_code == 0, writable.output
        _mount("-o", "remount,ro", str(disk))
        result = runner.invoke(app, [*report, str(tmp_path / "after")])
        assert result.exit_code == 0, result.output
        assert result.stdout == writable.stdout
        assert (tmp_path / "after" / "report.md").exists()
        # A sprint there is refused before any work, naming the folder.
        sprint = runner.invoke(app, ["sprint", "--dir", str(disk / "s"), "--no-progress"])
        _one_error(sprint, "--dir", "Read-only file system")
