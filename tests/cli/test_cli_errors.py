"""Bad input to every command: one ``error:`` line naming the problem, exit 2, no
traceback, and nothing stored changed (docs: README, "Errors")."""

import hashlib
import json
import socket
import sqlite3
import time

import pytest
from tests.cli.studies import two_arm_study
from typer.testing import CliRunner

from totter.cli import app
from totter.experiments.store import STORE_NAME

runner = CliRunner()

TINY = two_arm_study("tiny", trials=1, seed=2, evaluations=20, title="Tiny")


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def one_line_error(result):
    assert result.exit_code == 2, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "Traceback" not in result.output
    return lines[0]


def tree_digest(root):
    """A digest of every file under ``root`` (names and bytes)."""
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.is_file() and not p.name.endswith(".lock"):
            h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A study file, a finished tiny run and a gait file."""
    root = tmp_path_factory.mktemp("cli-errors")
    study = root / "tiny.toml"
    study.write_text(TINY)
    run = root / "run"
    result = invoke("experiment", "run", study, "--dir", run, "--workers", "1", "--no-progress")
    assert result.exit_code == 0, result.output
    gait = root / "gait.json"
    result = invoke(
        "evolve", "--population", "9", "--pool", "9", "--evaluations", "10", "--out", gait
    )
    assert result.exit_code == 0, result.output
    (root / "folder.gif").mkdir()
    return {"root": root, "study": study, "run": run, "gait": gait}


# --------------------------------------------------------------------- markup (item 1)


def test_bracketed_user_values_are_shown_as_typed(work, tmp_path):
    msg = one_line_error(invoke("evolve", "--representation", "[/bold]x[red]"))
    assert "'[/bold]x[red]'" in msg
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.replace("[arms.ss]", "[arms.ss]\nx = 1"))
    msg = one_line_error(invoke("experiment", "run", bad, "--dir", tmp_path / "r"))
    assert "unknown parameter 'x' in [arms.ss] (valid:" in msg
    bad.write_text(TINY.split("[experiments.1]")[0])
    assert "no [experiments.*] defined" in one_line_error(invoke("experiment", "run", bad))
    gait = tmp_path / "[b]g.json"
    obj = json.loads(work["gait"].read_text())
    gait.write_text(json.dumps({**obj, "representation": "[/b]morse"}))
    msg = one_line_error(invoke("replay", gait))
    assert "[/b]morse" in msg
    assert "[/red]missing.json" in one_line_error(invoke("replay", tmp_path / "[/red]missing.json"))


def test_install_hint_keeps_its_brackets(work):
    pytest.importorskip("PIL")
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("imageio-ffmpeg is installed")
    msg = one_line_error(invoke("replay", work["gait"], "--video", work["root"] / "x.mp4"))
    assert "pip install 'totter[video]'" in msg


def test_bracketed_names_in_normal_output(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(TINY.replace('name = "tiny"', 'name = "[b]t[i]"').replace('"Tiny"', '"[/i]T"'))
    result = invoke("experiment", "list", study)
    assert result.exit_code == 0, result.output
    assert "[b]t[i]" in result.stderr and "[/i]T" in result.stderr
    run = tmp_path / "[x]run"
    result = invoke(
        "experiment", "run", study, "--dir", run, "--workers", "1", "--no-progress",
        "--experiments", "1", "--evaluations", "10",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "study [b]t[i]:" in result.stderr and f"report: totter report {run}" in result.stderr


# --------------------------------------------------------------------- every command


def bad_inputs(w):
    """(arguments, words the error must contain) for every command."""
    run, study, gait, root = w["run"], w["study"], w["gait"], w["root"]
    new = root / "never-made"
    return [
        # evolve
        (["evolve", "--threads", "0"], "--threads"),
        (["evolve", "--threads", "100000"], "--threads"),
        (["evolve", "--population", "10000000"], "population"),
        (["evolve", "--pool", "0"], "pool"),
        (["evolve", "--evaluations", "0"], "evaluations"),
        (["evolve", "--evaluations", "100000000000"], "evaluations"),
        (["evolve", "--seed", "-1"], "seed"),
        (["evolve", "--seed", "abc"], "--seed"),
        (["evolve", "--init", "[x]"], "[x]"),
        (["evolve", "--config", root / "missing.toml"], "missing.toml"),
        (["evolve", "--out", root / "no-dir" / "g.json"], "does not exist"),
        (["evolve", "--out", root], "is a folder"),
        (["evolve", "--bogus"], "--bogus"),
        # experiment run
        (["experiment", "run", study, "--dir", new, "--pool-scale", "inf"], "--pool-scale"),
        (["experiment", "run", study, "--dir", new, "--pool-scale", "nan"], "--pool-scale"),
        (["experiment", "run", study, "--dir", new, "--pool-scale", "1e300"], "--pool-scale"),
        (["experiment", "run", study, "--dir", new, "--pool-scale", "0"], "--pool-scale"),
        (["experiment", "run", study, "--dir", new, "--pool-scale", "-2"], "--pool-scale"),
        (["experiment", "run", study, "--dir", new, "--experiments", ",,"], "--experiments"),
        (["experiment", "run", study, "--dir", new, "--experiments", "9"], "unknown experiment"),
        (["experiment", "run", study, "--dir", new, "--trials", "0"], "trials"),
        (["experiment", "run", study, "--dir", new, "--trials", "1000000000"], "trials"),
        (["experiment", "run", study, "--dir", new, "--evaluations", "-5"], "evaluations"),
        (["experiment", "run", study, "--dir", new, "--seed", "-1"], "seed"),
        (["experiment", "run", study, "--dir", new, "--workers", "0"], "--workers"),
        (["experiment", "run", study, "--dir", new, "--workers", "1000000"], "--workers"),
        (["experiment", "run", study, "--dir", new, "--trials-at-once", "0"], "--trials-at-once"),
        (["experiment", "run", study, "--dir", new, "--trials-at-once", "1e9"], "--trials-at-once"),
        (["experiment", "run", study, "--dir", study], "not a folder"),
        (["experiment", "run", study, "--dir", run], "already holds a run"),
        (["experiment", "run", "no-such-preset", "--dir", new], "unknown study"),
        (["experiment", "run"], "Missing argument 'study'"),
        # experiment resume / list
        (["experiment", "resume", run, "--workers", "0"], "--workers"),
        (["experiment", "resume", run, "--workers", "nan"], "--workers"),
        (["experiment", "resume", run, "--trials-at-once", "-3"], "--trials-at-once"),
        (["experiment", "resume", root / "nothing"], "no Totter run"),
        (["experiment", "list", "[/nope]"], "[/nope]"),
        # report
        (["report", root / "nothing"], "no Totter run"),
        (["report", run, "--dir", study], "not a folder"),
        (["report"], "Missing argument 'run_dir'"),
        # replay
        (["replay", gait, "--seconds", "inf"], "--seconds"),
        (["replay", gait, "--seconds", "nan"], "--seconds"),
        (["replay", gait, "--seconds", "-1"], "--seconds"),
        (["replay", gait, "--seconds", "0"], "--seconds"),
        (["replay", gait, "--seconds", "1e300"], "--seconds"),
        (["replay", gait, "--stride", "0"], "--stride"),
        (["replay", gait, "--stride", "100000000000000000000"], "--stride"),
        (["replay", gait, "--width", "10"], "--width"),
        (["replay", gait, "--width", "1000000"], "--width"),
        (["replay", gait, "--video", root / "no-dir" / "x.gif"], "does not exist"),
        (["replay", gait, "--video", root / "folder.gif"], "is a folder"),
        (["replay", gait, "--seconds", "3600", "--stride", "1", "--video", root / "x.gif"], "GiB"),
        (["replay", gait, "--fitness", "[/x]"], "[/x]"),
        (["replay", root / "missing.json"], "missing.json"),
        # bench
        (["bench", "--gaits", "0"], "--gaits"),
        (["bench", "--gaits", "10000000000"], "--gaits"),
        (["bench", "--evaluations", "1"], "--evaluations"),
        (["bench", "--evaluations", "10000000000"], "--evaluations"),
        (["bench", "--seed", "-1"], "--seed"),
        # serve
        (["serve", "--port", "0"], "--port"),
        (["serve", "--port", "70000"], "--port"),
        (["serve", "--store", root], "no Totter run"),
        (["serve", "--store", root / "nothing"], "does not exist"),
        (["serve", "--gaits", study], "not a folder"),
        # play-in-browser (refused before any browser starts)
        (["play-in-browser", gait, "--max-updates", "100000000000"], "--max-updates"),
        (["play-in-browser", gait, "--settle", "inf"], "--settle"),
        (["play-in-browser", gait, "--over-fraction", "nan"], "--over-fraction"),
        (["play-in-browser", gait, "--click", "nan,0.5"], "--click"),
        (["play-in-browser", gait, "--over-colour", "999,0,0"], "--over-colour"),
        (["play-in-browser", gait, "--page", "[/x]"], "--page"),
        # the group
        (["no-such-command"], "no-such-command"),
    ]


def test_every_bad_input_is_one_line_and_changes_nothing(work):
    before = tree_digest(work["root"])
    failures = []
    for args, words in bad_inputs(work):
        result = invoke(*args)
        try:
            msg = one_line_error(result)
            assert words in msg, msg
        except AssertionError as exc:
            failures.append(f"{args}: {exc}")
    assert not failures, "\n".join(failures)
    assert not (work["root"] / "never-made").exists()
    assert tree_digest(work["root"]) == before


def test_serve_on_a_port_in_use(work):
    pytest.importorskip("uvicorn")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        msg = one_line_error(invoke("serve", "--port", port))
    assert f"cannot listen on 127.0.0.1:{port}" in msg


# --------------------------------------------------------------------- evolve --out (item 4)


def test_evolve_checks_out_before_the_work(tmp_path):
    start = time.monotonic()
    msg = one_line_error(
        invoke("evolve", "--evaluations", "50000000", "--out", tmp_path / "missing" / "g.json")
    )
    assert "does not exist" in msg
    assert time.monotonic() - start < 20  # 50 million evaluations would take hours


def test_evolve_replaces_the_gait_file_whole(work, tmp_path):
    out = tmp_path / "g.json"
    out.write_text("old")
    args = ("evolve", "--population", "9", "--pool", "9", "--evaluations", "10", "--out", out)
    assert "--force" in one_line_error(invoke(*args))  # a file it did not write
    assert out.read_text() == "old"
    result = invoke(*args, "--force")
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text())["format"] == "totter-gait"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json"]  # no temporary left


# --------------------------------------------------------------------- damaged store (item 3)


def damage_middle_page(db):
    """Write garbage over a page in the middle of an SQLite file."""
    page = sqlite3.connect(db).execute("PRAGMA page_size").fetchone()[0]
    pages = db.stat().st_size // page
    assert pages > 4
    with open(db, "r+b") as fh:
        fh.seek(page * (pages // 2))
        fh.write(b"\xde\xad\xbe\xef" * (page // 4))


@pytest.mark.parametrize("finished", [True, False])
def test_a_store_damaged_in_the_middle_is_one_line_and_left_as_it_is(tmp_path, finished):
    study = tmp_path / "tiny.toml"
    study.write_text(TINY.replace("evaluations = 20", "evaluations = 300"))
    run = tmp_path / "run"
    result = invoke("experiment", "run", study, "--dir", run, "--workers", "1", "--no-progress")
    assert result.exit_code == 0, result.output
    db = run / STORE_NAME
    if not finished:
        con = sqlite3.connect(db)
        con.execute("UPDATE trials SET status = 'pending' WHERE id = 1")
        con.commit()
        con.close()
    damage_middle_page(db)
    before = db.read_bytes()
    for args in (["report", run], ["report", run, "--json"], ["experiment", "resume", run]):
        msg = one_line_error(invoke(*args))
        assert "store" in msg and "left as it is" in msg, msg
        assert db.read_bytes() == before
    assert not (run / "report").exists()


# --------------------------------------------------------------------- TOML lines (item 6)


def test_a_value_of_the_wrong_type_is_reported_at_its_own_line(tmp_path):
    study = tmp_path / "s.toml"
    text = TINY.replace('algorithm = "cellular"', 'algorithm = "cellular"\nevaluations = "many"')
    study.write_text(text)
    line = text.splitlines().index('evaluations = "many"') + 1
    msg = one_line_error(invoke("experiment", "run", study, "--dir", tmp_path / "r"))
    assert f"s.toml:{line}: arm 'cell': evaluations must be an integer" in msg
    text = TINY.replace("population = 9", 'population = "nine"')
    study.write_text(text)
    line = text.splitlines().index('population = "nine"') + 1
    assert f"s.toml:{line}:" in one_line_error(invoke("experiment", "run", study))
    trial = tmp_path / "t.toml"
    trial.write_text("[trial]\nseed = 1\n\nmutation_probability = 2.0\n")
    msg = one_line_error(invoke("evolve", "--config", trial))
    assert "t.toml:4: mutation_probability must be in [0, 1]" in msg


# --------------------------------------------------------------------- videos (item 6)


@pytest.mark.parametrize("name", ["run.png", "run"])
def test_gif_is_a_gif_whatever_the_suffix(work, tmp_path, name):
    out = tmp_path / name
    result = invoke("replay", work["gait"], "--gif", out, "--stride", "30", "--width", "64")
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:6] == b"GIF89a"
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]
