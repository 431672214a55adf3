"""Atomic writes: a failed write leaves the old file as it was and no temporary behind."""

import os
import stat
from pathlib import Path

import pytest

from totter.atomic import UnsafeDestinationError, atomic_path, write_text


def test_success_replaces_the_file_and_keeps_its_mode(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")
    os.chmod(target, 0o640)
    write_text(target, "new")
    assert target.read_text() == "new"
    assert target.stat().st_mode & 0o777 == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_a_failure_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.gif"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="disk full"), atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".gif"
        tmp.write_text("half a fi")
        raise RuntimeError("disk full")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.gif"]


def test_a_new_file_gets_the_usual_mode(tmp_path):
    umask = os.umask(0o022)
    try:
        path = write_text(tmp_path / "new.txt", "x")
    finally:
        os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o644


def test_special_files_are_refused_and_left_as_they_are(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    specials = [(fifo, "a FIFO"), (tmp_path, "a folder")]
    if os.geteuid() == 0:  # a copy of /dev/null, as root would meet the real one
        null = tmp_path / "null"
        os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))
        specials.append((null, "a device"))
    for path, kind in specials:
        with pytest.raises(UnsafeDestinationError, match=kind):
            write_text(path, "x")
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    if os.geteuid() == 0:
        assert stat.S_ISCHR((tmp_path / "null").stat().st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["fifo", "null"] if os.geteuid() == 0 else ["fifo"]
    )


def test_a_link_is_written_through(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    to_fifo = tmp_path / "to-fifo"
    os.mkfifo(tmp_path / "fifo")
    to_fifo.symlink_to(tmp_path / "fifo")
    with pytest.raises(UnsafeDestinationError, match="FIFO"):
        write_text(to_fifo, "x")
    dangling = tmp_path / "dangling.json"
    dangling.symlink_to(tmp_path / "made.json")
    write_text(dangling, "made")
    assert dangling.is_symlink() and (tmp_path / "made.json").read_text() == "made"


def test_the_command_line_refuses_a_fifo_before_any_work(tmp_path):
    from typer.testing import CliRunner

    from totter.cli import app

    fifo, gif, mp4 = (tmp_path / f"out.{ext}" for ext in ("json", "gif", "mp4"))
    for path in (fifo, gif, mp4):
        os.mkfifo(path)
    data = Path(__file__).parent / "data" / "finishing-run.json"
    for args in (
        ["evolve", "--evaluations", "100000", "--out", str(fifo)],
        ["replay", str(data), "--video", str(gif)],
        ["replay", str(data), "--video", str(mp4)],
    ):
        result = CliRunner().invoke(app, args)
        lines = [line for line in result.output.splitlines() if line.strip()]
        assert result.exit_code == 2 and len(lines) == 1, result.output
        assert "is a FIFO" in lines[0], lines
    assert stat.S_ISFIFO(fifo.stat().st_mode)
