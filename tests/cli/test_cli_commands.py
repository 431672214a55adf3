import json
import sqlite3

import pytest
from PIL import Image
from tests.cli.studies import two_arm_study
from typer.testing import CliRunner

from totter.cli import app
from totter.experiments.store import STORE_NAME, Store
from totter.gaits import load_gait
from totter.render import frame_indices

runner = CliRunner()

SMALL = two_arm_study("small", trials=2, seed=4, evaluations=24, title="Small")


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def last_json(text):
    line = text.strip().splitlines()[-1]
    return json.loads(line)


def one_line_error(result):
    assert result.exit_code == 2, result.output
    lines = [ln for ln in result.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "Traceback" not in result.output
    return lines[0]


@pytest.mark.parametrize(
    "command",
    [
        [],
        ["experiment"],
        ["evolve"],
        ["experiment", "run"],
        ["experiment", "resume"],
        ["experiment", "list"],
        ["report"],
        ["replay"],
        ["bench"],
    ],
)
def test_every_command_has_help_with_examples(command):
    result = invoke(*command, "--help")
    assert result.exit_code == 0, result.output
    assert "Examples" in result.output and "$ totter" in result.output


@pytest.fixture(scope="module")
def gait(tmp_path_factory):
    out = tmp_path_factory.mktemp("evolve") / "best.json"
    result = invoke(
        "evolve",
        "--representation",
        "keystroke",
        "--algorithm",
        "steady-state",
        "--population",
        "9",
        "--init",
        "seeded",
        "--pool",
        "12",
        "--evaluations",
        "30",
        "--seed",
        "3",
        "--out",
        out,
        "--json",
    )
    assert result.exit_code == 0, result.output
    return out, last_json(result.stdout)


def test_evolve_json_line_and_gait_file(gait):
    path, line = gait
    for key in (
        "best_fitness",
        "best_distance",
        "best_game_seconds",
        "best_status",
        "initial_best_fitness",
        "evaluations",
    ):
        assert key in line
    assert line["evaluations"] == 30 and line["seed_evaluations"] == 12
    assert line["best_fitness"] >= line["initial_best_fitness"]
    assert line["best_status"] in ("fallen", "finished", "timeout")
    obj = json.loads(path.read_text())
    assert obj["representation"] == "keystroke" and obj["game_version"] == "QWOP-v1"
    assert obj["genome"] and all(isinstance(m, int) and 0 <= m <= 15 for m in obj["schedule"])
    assert obj["fitness"] == line["best_fitness"]


def test_replay_matches_evolve_and_renders_a_gif(gait, tmp_path):
    path, line = gait
    gif = tmp_path / "run.gif"
    result = invoke("replay", path, "--video", gif, "--stride", "10", "--width", "160", "--json")
    assert result.exit_code == 0, result.output
    out = last_json(result.stdout)
    assert set(out) == {"status", "updates", "distance", "game_seconds", "fitness", "fitness_name"}
    assert out["status"] == line["best_status"]
    assert out["distance"] == pytest.approx(line["best_distance"])
    assert out["fitness"] == pytest.approx(line["best_fitness"])
    with Image.open(gif) as img:
        assert img.n_frames == len(frame_indices(out["updates"], 10))
        assert img.size == (160, 100)
        delays = []
        for i in range(img.n_frames):
            img.seek(i)
            delays.append(img.info["duration"])
    # At game speed (30 updates a second at any stride), then the last frame held.
    assert abs(sum(delays[:-1]) - out["updates"] * 1000 / 30) <= 10


def test_replay_races_a_ghost_and_ends_on_a_card(tmp_path):
    from totter.cli.replay import CARD_SECONDS

    best, older = "benchmarks/runs/best-run.json", "tests/data/finishing-run.json"
    gif = tmp_path / "race.gif"
    result = invoke("replay", best, "--ghost", older, "--video", gif, "--stride", "30",
                    "--width", "96", "--json")  # fmt: skip
    assert result.exit_code == 0, result.output
    out = last_json(result.stdout)
    stated = load_gait(best).extra["finish_seconds"]
    assert out["status"] == "finished" and out["updates"] == round(stated * 30) < 1587
    assert (out["ghost"]["status"], out["ghost"]["updates"]) == ("finished", 1587)
    assert "2. ghost tests/data/finishing-run.json: finished in 52.90 game s (1587 updates)" in (
        result.stderr
    )
    with Image.open(gif) as img:
        # The race lasts as long as the slower run, then the card (its repeats, one
        # frame shown for CARD_SECONDS).
        assert img.n_frames == len(frame_indices(1587, 30)) + 1
        img.seek(img.n_frames - 1)
        frame_ms = 1000  # one frame a game second at stride 30
        assert CARD_SECONDS * 1000 <= img.info["duration"] < CARD_SECONDS * 1000 + frame_ms


def test_replay_bad_input(tmp_path):
    msg = one_line_error(invoke("replay", tmp_path / "missing.json"))
    assert "missing.json" in msg
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert "not valid JSON" in one_line_error(invoke("replay", bad))
    assert bad.read_text() == "{not json"
    msg = one_line_error(invoke("replay", "tests/data/finishing-run.json", "--ghost", bad))
    assert "bad.json" in msg and "not valid JSON" in msg


def test_evolve_bad_input():
    assert "unknown representation 'morse'" in one_line_error(
        invoke("evolve", "--representation", "morse")
    )
    assert "population" in one_line_error(invoke("evolve", "--population", "1"))


def test_experiment_run_report_resume_and_list(tmp_path):
    study = tmp_path / "small.toml"
    study.write_text(SMALL)
    run = tmp_path / "run"
    result = invoke("experiment", "run", study, "--dir", run, "--workers", "2", "--json")
    assert result.exit_code == 0, result.output
    line = last_json(result.stdout)
    assert line["done"] == line["total"] == 4 and not line["interrupted"]
    result = invoke("report", run, "--json")
    assert result.exit_code == 0, result.output
    table = json.loads(result.stdout)
    assert list(table["experiments"]["1"]) == ["SS", "Cell"]
    assert set(table["experiments"]["1"]["SS"]) == {"MBF", "MAF", "sigma_MBF"}
    result = invoke("report", run)
    # The report is human text: on stderr, as every command's; stdout is for --json.
    assert result.exit_code == 0 and "## Experiment 1: Small" in result.stderr
    assert result.stdout == ""
    assert (run / "report" / "experiment-1.png").exists()
    # Resume of a finished run does nothing; a second run into the same dir is refused.
    result = invoke("experiment", "resume", run, "--workers", "1", "--trials-at-once", "2")
    assert result.exit_code == 0, result.output
    # The same study with its trials one after another stores the same rows.
    again = tmp_path / "again"
    result = invoke("experiment", "run", study, "--dir", again, "--workers", "1",
                    "--trials-at-once", "1", "--no-progress")  # fmt: skip
    assert result.exit_code == 0, result.output
    with Store.open(run) as a, Store.open(again) as b:
        assert a.dump()["evaluations"] == b.dump()["evaluations"]
    before = (run / STORE_NAME).read_bytes()
    assert "already holds a run" in one_line_error(invoke("experiment", "run", study, "--dir", run))
    assert (run / STORE_NAME).read_bytes() == before
    result = invoke("experiment", "list")
    assert result.exit_code == 0 and "paper" in result.stderr
    result = invoke("experiment", "list", study)
    assert result.exit_code == 0 and "cellular" in result.stderr


def test_paper_study_tiny_then_report_json(tmp_path):
    run = tmp_path / "paper"
    result = invoke(
        "experiment", "run", "paper", "--trials", "1", "--evaluations", "26",
        "--pool-scale", "0.01", "--dir", run, "--workers", "2", "--no-progress",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    result = invoke("report", run, "--json")
    assert result.exit_code == 0, result.output
    exps = json.loads(result.stdout)["experiments"]
    assert list(exps) == ["1", "2", "3", "4"]
    assert list(exps["1"]) == ["Keystroke", "Keyup-Keydown", "Bitmask", "Bitmask-Duration"]
    assert list(exps["2"]) == ["Random", "Seeded-50", "Seeded-250", "Seeded-500", "Seeded-1000"]
    assert list(exps["3"]) == ["Static", "Dynamic M", "Dynamic R", "Dynamic R-M"]
    assert list(exps["4"]) == ["SS-R", "SS-S", "Gen-R", "Gen-S", "Cell-R", "Cell-S"]
    for arms in exps.values():
        for v in arms.values():
            # One trial per arm: sigma_MBF is undefined (null), never 0.
            assert isinstance(v["MBF"], float) and v["sigma_MBF"] is None
    assert exps["1"]["Bitmask"] == exps["3"]["Static"] == exps["4"]["SS-S"]


def test_study_and_store_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace("[arms.ss]", "[arms.ss]\npopulaton = 3"))
    msg = one_line_error(invoke("experiment", "run", bad, "--dir", tmp_path / "r"))
    assert "bad.toml:" in msg and "'populaton'" in msg
    assert not (tmp_path / "r").exists()
    assert "unknown arm 'nope'" in one_line_error(
        invoke(
            "experiment", "run", _write(tmp_path, SMALL.replace('"Cell" = "cell"', '"C" = "nope"'))
        )
    )
    assert "unknown study" in one_line_error(invoke("experiment", "run", "no-such-study"))
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / STORE_NAME).write_bytes(b"garbage" * 100)
    assert "not a readable Totter store" in one_line_error(invoke("report", corrupt))
    assert "not a readable Totter store" in one_line_error(invoke("experiment", "resume", corrupt))
    assert (corrupt / STORE_NAME).read_bytes() == b"garbage" * 100
    assert not (corrupt / "report").exists()


def test_resume_refuses_newer_or_other_game_version(tmp_path):
    study = _write(tmp_path, SMALL)
    run = tmp_path / "run"
    result = invoke("experiment", "run", study, "--dir", run, "--workers", "1", "--trials", "1")
    assert result.exit_code == 0, result.output
    con = sqlite3.connect(run / STORE_NAME)
    con.execute("UPDATE meta SET value = 'QWOP-v9' WHERE key = 'game_version'")
    con.commit()
    assert "game version QWOP-v9" in one_line_error(invoke("experiment", "resume", run))
    con.execute("UPDATE meta SET value = '999' WHERE key = 'schema_version'")
    con.commit()
    con.close()
    assert "newer Totter" in one_line_error(invoke("experiment", "resume", run))
    assert "newer Totter" in one_line_error(invoke("report", run))


def test_bench_tiny():
    result = invoke("bench", "--gaits", "20", "--evaluations", "30", "--json")
    assert result.exit_code == 0, result.output
    line = last_json(result.stdout)
    assert line["engine_evaluations_per_second_1_thread"] > 0
    assert line["ga_evaluations_per_second"] > 0 and line["ga_over_engine"] > 0


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p
