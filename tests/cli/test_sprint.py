"""``totter sprint``: a real SIGKILL mid-search then resume gives the same run, and every
bad setting is one clear error that changes nothing on disk."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from unittest.mock import ANY

import numpy as np
import pytest
from typer.testing import CliRunner

from totter.cli import app
from totter.gaits import load_gait
from totter.game import rollout

#: A beam small enough to take a few seconds (about 7 s here with the engine's lanes, 240
#: steps), checkpointing often: long enough that each interruption below lands mid-search.
ARGS = [
    "--method", "beam", "--seed", "2", "--updates", "4000000", "--param", "width=48",
    "--param", "lookaheads=2", "--param", "lookahead_updates=20", "--param", "periods=[10]",
    "--no-progress",
    "--checkpoint-seconds", "0.2", "--json",
]  # fmt: skip


def _sprint(run_dir: Path, *extra: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen(
        [sys.executable, "-m", "totter.cli", "sprint", "--dir", str(run_dir), *ARGS, *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _finish(proc: subprocess.Popen) -> dict:
    out, errs = proc.communicate(timeout=300)
    assert proc.returncode == 0, errs
    return json.loads(out.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def whole(tmp_path_factory) -> dict:
    """The uninterrupted search every interrupted one must end as."""
    return _finish(_sprint(tmp_path_factory.mktemp("sprint") / "whole"))


def _stamp(run_dir: Path) -> int:
    """The checkpoint's modification time (0 while there is none)."""
    path = run_dir / "checkpoint.npz"
    return path.stat().st_mtime_ns if path.exists() else 0


def _wait_for_checkpoint(proc: subprocess.Popen, run_dir: Path, after: int = 0) -> None:
    """Wait until ``proc`` has written a checkpoint newer than ``after``."""
    deadline = time.monotonic() + 120
    while _stamp(run_dir) <= after:
        assert proc.poll() is None, "the search ended before its first checkpoint"
        assert time.monotonic() < deadline
        time.sleep(0.05)


_COUNTERS = ("finished", "finish_seconds", "distance", "updates", "engine_updates", "steps")


def test_sigkill_then_resume_gives_the_same_run(tmp_path, whole):
    killed_dir = tmp_path / "killed"
    proc = _sprint(killed_dir)
    deadline = time.monotonic() + 120
    while not (killed_dir / "checkpoint.npz").exists():
        assert proc.poll() is None, "the search ended before its first checkpoint"
        assert time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(0.5)
    assert proc.poll() is None, "the search ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert not (killed_dir / "run.json").exists()
    resumed = _finish(_sprint(killed_dir))
    assert resumed["resumed"] is True
    for key in _COUNTERS:
        assert resumed[key] == whole[key], key
    a, b = load_gait(whole["out"]), load_gait(resumed["out"])
    assert not a.loop and a.schedule == b.schedule


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_interrupt_then_resume_gives_the_same_run_counters_included(tmp_path, whole, how):
    # Stopped twice mid-search (in the middle of steps: they are short), then resumed to
    # its end: the same run, steps and engine updates as the uninterrupted search.
    run_dir = tmp_path / "t"
    for pause in (0.5, 0.8):
        before = _stamp(run_dir)
        proc = _sprint(run_dir)
        _wait_for_checkpoint(proc, run_dir, after=before)
        # Its first checkpoint written, the search is stepping (it writes one a step
        # apart, as often as every 0.2 s here).
        _wait_for_checkpoint(proc, run_dir, after=_stamp(run_dir))
        time.sleep(pause)
        assert proc.poll() is None, "the search ended before it could be stopped"
        proc.send_signal(how)
        _, errs = proc.communicate(timeout=60)
        assert proc.returncode == 128 + how and "checkpoint saved" in errs, errs
    resumed = _finish(_sprint(run_dir))
    assert resumed["resumed"] is True
    for key in _COUNTERS:
        assert resumed[key] == whole[key], key
    assert load_gait(resumed["out"]).schedule == load_gait(whole["out"]).schedule


def test_a_second_sprint_on_a_busy_folder_is_refused(tmp_path):
    run_dir = tmp_path / "d"
    first = _sprint(run_dir)
    try:
        _wait_for_checkpoint(first, run_dir)
        second = _sprint(run_dir)
        _, errs = second.communicate(timeout=120)
        assert second.returncode == 2, errs
        lines = errs.strip().splitlines()
        assert len(lines) == 1 and "being searched by another process" in lines[0], errs
        assert first.poll() is None, "the first search ended before the second was refused"
    finally:
        first.kill()
        first.communicate()
    assert sorted(p.name for p in run_dir.iterdir()) == [".lock", "checkpoint.npz"]


def test_two_sprints_started_together_do_not_both_run(tmp_path):
    run_dir = tmp_path / "d"
    procs = [_sprint(run_dir, "--updates", "40000") for _ in range(2)]
    results = [(p.wait(timeout=300), p.communicate()[1]) for p in procs]
    codes = sorted(code for code, _ in results)
    # One ran; the other was refused, or (started after the first ended) resumed its
    # finished search. Never two at once, and never a temporary file left behind.
    assert codes[0] == 0 and codes[1] in (0, 2), results
    for code, errs in results:
        if code == 2:
            assert "being searched by another process" in errs, errs
    assert not [p for p in run_dir.iterdir() if "tmp" in p.name]


runner = CliRunner()


def _invoke(*args: str):
    return runner.invoke(app, ["sprint", *args])


def _one_error_line(result, *needles: str) -> None:
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), result.output
    for needle in needles:
        assert needle in lines[0], lines[0]


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--minutes", "0"], ["minutes"]),
        (["--minutes", "nan"], ["minutes"]),
        (["--updates", "0"], ["max_engine_updates"]),
        (["--method", "nope"], ["unknown search method", "'nope'"]),
        (["--method", "[/red]x"], ["unknown search method", "[/red]x"]),
        (["--segment", "1"], ["segment"]),
        (["--param", "width"], ["NAME=VALUE"]),
        (["--method", "beam", "--param", "nope=3"], ["unknown beam setting", "nope"]),
        (["--method", "beam", "--param", "width=-3"], ["width"]),
        (["--method", "beam", "--param", "width=x"], ["not a number"]),
        (["--method", "portfolio", "--param", "width=3"], ["unknown portfolio setting", "width"]),
        (["--method", "portfolio", "--param", 'lanes=[{"width": 0}]'], ["lane 1: width"]),
        (["--method", "portfolio", "--param", 'lanes=[{"wide": 2}]'], ["lane 1: unknown beam"]),
        (["--threads", "0"], ["threads"]),
        (["--checkpoint-seconds", "-1"], ["checkpoint-seconds"]),
        (["--pre-click", "-1"], ["pre_click_updates"]),
    ],
)
def test_bad_settings_are_one_clear_error(tmp_path, args, needles):
    _one_error_line(_invoke("--dir", str(tmp_path / "d"), *args), *needles)
    assert not (tmp_path / "d").exists()


def test_a_checkpoint_of_other_settings_or_a_corrupt_one_is_left_as_it_is(tmp_path):
    d = tmp_path / "d"
    beam = ("--method", "beam")
    ok = _invoke("--dir", str(d), *beam, "--updates", "3000", "--param", "width=3", "--no-progress")
    assert ok.exit_code == 0, ok.output
    checkpoint = d / "checkpoint.npz"
    before = checkpoint.read_bytes()
    run_before = (d / "run.json").read_bytes()
    other = _invoke("--dir", str(d), *beam, "--updates", "3000", "--param", "width=4")
    _one_error_line(other, "other settings", "width 3 there, 4 here")
    seed = _invoke("--dir", str(d), *beam, "--updates", "3000", "--seed", "9", "--param", "width=3")
    _one_error_line(seed, "seed 1 there, 9 here")
    assert checkpoint.read_bytes() == before and (d / "run.json").read_bytes() == run_before
    corrupt = before[:100] + b"\x00garbage\x00" * 50 + before[600:]
    checkpoint.write_bytes(corrupt)
    bad = _invoke("--dir", str(d), *beam, "--updates", "3000", "--param", "width=3")
    _one_error_line(bad, "corrupt")
    assert checkpoint.read_bytes() == corrupt and (d / "run.json").read_bytes() == run_before
    not_dir = tmp_path / "file"
    not_dir.write_text("x")
    _one_error_line(_invoke("--dir", str(not_dir)), "not a directory")


def test_the_portfolio_takes_its_lanes_as_json(tmp_path):
    lanes = '[{"width": 3, "lookaheads": 2, "periods": [10]}, {"width": 2, "max_children": 1}]'
    ok = _invoke(
        "--dir", str(tmp_path / "d"), "--method", "portfolio", "--updates", "20000",
        "--param", f"lanes={lanes}",
        "--no-progress", "--json",
    )  # fmt: skip
    assert ok.exit_code == 0, ok.output
    line = json.loads(ok.output.strip().splitlines()[-1])
    saved = json.loads((tmp_path / "d" / "run.json").read_text())
    assert saved["method"] == "portfolio" and len(saved["settings"]["params"]["lanes"]) == 2
    assert saved["settings"]["params"]["lanes"][1]["max_children"] == 1
    assert line["engine_updates"] >= 20_000 and line["distance"] > 0


def test_a_search_from_a_late_click_plays_that_game_and_its_run_says_so(tmp_path):
    d = tmp_path / "d"
    beam = ("--method", "beam", "--updates", "3000", "--param", "width=3", "--no-progress")
    ok = _invoke("--dir", str(d), *beam, "--pre-click", "4")
    assert ok.exit_code == 0, ok.output
    run = load_gait(d / "run.json")
    assert run.pre_click_updates == 4
    saved = json.loads((d / "run.json").read_text())
    assert saved["settings"]["pre_click_updates"] == 4
    # The run is the late game's: replayed with its start it ends as the file says, and
    # the same keys from a game clicked at once are another game.
    keys = run.schedule.masks
    late = rollout([keys], len(keys), loop=False, pre_click_updates=4)
    assert float(late.distance[0]) == saved["distance"]
    late_trace = rollout([keys], len(keys), loop=False, trace=True, pre_click_updates=4).trace
    at_once = rollout([keys], len(keys), loop=False, trace=True).trace
    assert not np.array_equal(late_trace, at_once)
    # A checkpoint of one start does not resume another.
    _one_error_line(_invoke("--dir", str(d), *beam), "pre_click_updates")
    # Nor does a start file of one start seed a search from another.
    other = _invoke("--dir", str(tmp_path / "e"), *beam, "--start-from", str(d / "run.json"),
                    "--start-seconds", "1")  # fmt: skip
    _one_error_line(other, "clicked after 4 updates", "--pre-click 4")


FINISHING_RUN = Path(__file__).parents[1] / "data" / "finishing-run.json"
#: A polish of edits only, in small batches.
POLISH = ("--method", "polish", "--param", "batch=24", "--no-progress", "--json")


def test_a_polish_that_finds_nothing_faster_says_so_and_writes_nothing(tmp_path):
    before = FINISHING_RUN.read_bytes()
    d = tmp_path / "d"
    result = _invoke("--dir", str(d), *POLISH, "--start-from", str(FINISHING_RUN), "--updates",
                     "4000")  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "no run faster than" in result.stderr and "52.90 game s" in result.stderr
    assert "is untouched and nothing was written" in result.stderr
    line = json.loads(result.stdout.strip().splitlines()[-1])
    assert line["out"] is None and line["improvements"] == [] and line["updates"] == 1587
    assert FINISHING_RUN.read_bytes() == before and not (d / "run.json").exists()


def _run_file(path: Path, keys, **fields) -> Path:
    from totter.gaits.files import save_run

    save_run(path, keys)
    obj = json.loads(path.read_text())
    obj.update(fields)
    path.write_text(json.dumps(obj))
    return path


def test_a_polish_refuses_what_is_not_a_finished_run_of_this_game(tmp_path):
    keys = load_gait(FINISHING_RUN).schedule.masks
    start = ("--dir", str(tmp_path / "d"), *POLISH, "--start-from")
    short = _run_file(tmp_path / "short.json", keys[:900])
    _one_error_line(_invoke(*start, str(short)), "short.json does not finish", "needs a finished")
    other = _run_file(tmp_path / "old.json", keys, game_version="QWOP-v0")
    _one_error_line(_invoke(*start, str(other)), "old.json is a run of game version QWOP-v0")
    gait = _gait_file(tmp_path / "gait.json")
    _one_error_line(_invoke(*start, str(gait)), "gait.json is a looping gait, not a run")
    _one_error_line(_invoke("--dir", str(tmp_path / "d"), *POLISH), "needs --start-from RUN")
    _one_error_line(
        _invoke(*start, str(FINISHING_RUN), "--start-seconds", "3"), "--start-seconds does not"
    )
    assert not (tmp_path / "d").exists()


def _gait_file(path: Path) -> Path:
    from totter.gaits import save_gait

    return save_gait(path, "bitmask", ["B", "D", "F", "H"])


def test_first_stops_at_the_first_finish_and_the_default_goes_on(tmp_path):
    near = ("--start-from", str(FINISHING_RUN), "--start-seconds", "51", "--no-progress",
            "--json", "--param", "width=3", "--param", "lookaheads=2",
            "--param", "lookahead_updates=15", "--param", "periods=[10]")  # fmt: skip
    first = _invoke("--dir", str(tmp_path / "a"), *near, "--first", "--updates", "200000")
    assert first.exit_code == 0, first.output
    a = json.loads(first.stdout.strip().splitlines()[-1])
    assert a["complete"] and a["finished"] and len(a["improvements"]) == 1
    assert a["engine_updates"] < 200_000
    more = _invoke("--dir", str(tmp_path / "b"), *near, "--updates", "200000")
    assert more.exit_code == 0, more.output
    b = json.loads(more.stdout.strip().splitlines()[-1])
    assert not b["complete"] and b["engine_updates"] >= 200_000
    assert b["improvements"][0] == {**a["improvements"][0], "wall_seconds": ANY}
    assert b["updates"] <= a["updates"]
    assert "budget spent" in more.stderr


def test_a_polish_will_not_write_over_the_run_it_polishes(tmp_path):
    d = tmp_path / "d"
    d.mkdir()
    inside = d / "run.json"
    inside.write_bytes(FINISHING_RUN.read_bytes())
    result = _invoke("--dir", str(d), *POLISH, "--start-from", str(inside))
    _one_error_line(result, "this command reads")
    assert inside.read_bytes() == FINISHING_RUN.read_bytes()
    assert sorted(p.name for p in d.iterdir()) == ["run.json"]
