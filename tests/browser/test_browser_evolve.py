"""Evolution in the browser: `totter evolve --evaluator browser` and a study's browser arm."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("typer")

#: A tiny steady-state GA whose runs last 0.3 s: its evaluations take a second or two each.
TINY = """\
representation = "keystroke"
init = "random"
population = 2
evaluations = 6
time_limit_seconds = 0.3
options = { replacement_k = 1 }
"""


def cli(*args, **kwargs):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    return [sys.executable, "-m", "totter.cli", *args], {"env": env, "text": True, **kwargs}


def budget_rows(run_dir):
    from totter.experiments.store import Store

    with Store.open(run_dir) as store:
        (trial,) = store.trials()
        return [(r.idx, r.genome, r.status, r.distance) for r in store.evaluations(trial.id)]


def stored(run_dir):
    """Evaluations stored so far (0 while the store is still being made)."""
    from totter.experiments.store import StoreError

    try:
        return len(budget_rows(run_dir))
    except StoreError:
        return 0


def needs_browser():
    from totter.browser.interface import missing_requirement

    if (reason := missing_requirement()) is not None:
        pytest.skip(reason)


@pytest.mark.browser
def test_browser_evolve_stores_every_evaluation_and_resumes_after_kill_9(tmp_path):
    needs_browser()
    (tmp_path / "tiny.toml").write_text(TINY)
    run_dir, out = tmp_path / "run", tmp_path / "best.json"
    args = ["evolve", "--config", str(tmp_path / "tiny.toml"), "--evaluator", "browser"]
    args += ["--page", "totter", "--dir", str(run_dir), "--out", str(out), "--json"]
    argv, kw = cli(*args)
    proc = subprocess.Popen(
        argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, **kw
    )
    try:
        deadline = time.monotonic() + 60
        while stored(run_dir) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no evaluation stored within 60 s"
            time.sleep(0.1)
        os.kill(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=10)
    finally:  # the browser it left behind, if any (its own session)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    before = budget_rows(run_dir)
    assert 2 <= len(before) < 6 and not out.exists()

    # The same command again finishes the run; what was stored stays as it was.
    res = subprocess.run(argv, capture_output=True, timeout=90, **kw)
    assert res.returncode == 0, res.stderr
    assert f"resuming {run_dir}: {len(before)} evaluations stored" in res.stderr
    after = budget_rows(run_dir)
    assert [r[0] for r in after] == list(range(6)) and after[: len(before)] == before
    assert all(r[2] in ("fallen", "timeout") for r in after)  # played and read, no errors
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    assert summary["evaluations"] == 6 and summary["evaluator"] == "browser"
    assert summary["best_fitness"] == max(r[3] for r in after)  # the paper's F below 10 m
    gait = json.loads(out.read_text())
    assert gait["config"]["evaluator"] == "browser" and gait["distance"] == summary["best_distance"]


@pytest.mark.browser
def test_study_arm_plays_in_the_browser_one_trial_at_a_time(tmp_path):
    needs_browser()
    arm = TINY.replace("evaluations = 6", "evaluations = 2")
    study = "[study]\nname = 'web'\ntrials = 1\n\n[arms.web]\nevaluator = 'browser'\n"
    study += arm + "\n[experiments.1]\narms = { Web = 'web' }\n"
    (tmp_path / "web.toml").write_text(study)
    argv, kw = cli(
        "experiment",
        "run",
        str(tmp_path / "web.toml"),
        "--dir",
        str(tmp_path / "run"),
        "--workers",
        "2",
        "--no-progress",
        "--json",
    )
    res = subprocess.run(argv, capture_output=True, timeout=90, **kw)
    assert res.returncode == 0, res.stderr
    assert "trials run one at a time" in res.stderr
    rows = budget_rows(tmp_path / "run")
    assert len(rows) == 2 and all(r[2] in ("fallen", "timeout") for r in rows)
    assert json.loads(res.stdout.strip().splitlines()[-1])["done"] == 1


@pytest.mark.browser
def test_exact_browser_evolve_stores_the_engines_evaluations(tmp_path):
    """The paper's loop played exactly on the /qwop-layout page: every stored evaluation is
    the engine's evaluation of the same genome, to the bit."""
    needs_browser()
    toml = TINY.replace("evaluations = 6", "evaluations = 4")
    toml = toml.replace("time_limit_seconds = 0.3", "time_limit_seconds = 2.0")
    (tmp_path / "tiny.toml").write_text(toml)
    common = ["evolve", "--config", str(tmp_path / "tiny.toml"), "--seed", "3", "--json"]
    argv, kw = cli(*common, "--evaluator", "browser", "--exact", "--dir", str(tmp_path / "b"),
                   "--out", str(tmp_path / "b.json"))  # fmt: skip
    res = subprocess.run(argv, capture_output=True, timeout=300, **kw)
    assert res.returncode == 0, res.stderr
    argv, kw = cli(*common, "--dir", str(tmp_path / "e"), "--out", str(tmp_path / "e.json"))
    ref = subprocess.run(argv, capture_output=True, timeout=120, **kw)
    assert ref.returncode == 0, ref.stderr
    browser, engine = budget_rows(tmp_path / "b"), budget_rows(tmp_path / "e")
    assert len(browser) == 4 and browser == engine
    assert json.loads(res.stdout.strip().splitlines()[-1])["evaluator"] == "browser"


def test_browser_evolve_without_chromium_is_one_clear_error(tmp_path):
    from typer.testing import CliRunner

    from totter.cli.app import app

    (tmp_path / "tiny.toml").write_text(TINY)
    args = ["evolve", "--config", str(tmp_path / "tiny.toml"), "--evaluator", "browser"]
    args += ["--dir", str(tmp_path / "run"), "--out", str(tmp_path / "best.json")]
    env = {"TOTTER_CHROMIUM": str(tmp_path / "no-chromium")}
    res = CliRunner().invoke(app, args, env=env)
    assert res.exit_code == 2, res.output
    assert "browser evaluator cannot run here" in res.output and "apt-get install" in res.output
    assert not (tmp_path / "run").exists()  # nothing half made


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--evaluator", "browser", "--page", "qwop"], "needs the url of the page"),
        (["--url", "http://127.0.0.1:9/play"], 'settings of evaluator = "browser"'),
        (["--evaluator", "chrome"], "unknown evaluator 'chrome'"),
        (["--evaluator", "browser", "--page", "real"], "unknown page 'real'"),
        (["--evaluator", "browser", "--representation", "controller"], "only the engine"),
        (["--exact"], 'settings of evaluator = "browser"'),
        (
            ["--evaluator", "browser", "--exact", "--url", "http://127.0.0.1:9/play"],
            "exact play needs a page that runs the game in its own loop",
        ),
    ],
)
def test_browser_evolve_settings_are_checked(tmp_path, flags, message):
    from typer.testing import CliRunner

    from totter.cli.app import app

    res = CliRunner().invoke(app, ["evolve", *flags, "--dir", str(tmp_path / "run")])
    assert res.exit_code == 2 and message in res.output, res.output
    assert not (tmp_path / "run").exists()


def test_evolve_dir_with_other_settings_is_refused(tmp_path):
    """A stored run is resumed with its own settings; a flag that differs is an error."""
    from typer.testing import CliRunner

    from totter.cli.app import app

    (tmp_path / "tiny.toml").write_text(TINY)
    run = ["evolve", "--config", str(tmp_path / "tiny.toml"), "--dir", str(tmp_path / "run")]
    out = ["--out", str(tmp_path / "best.json"), "--json"]
    first = CliRunner().invoke(app, [*run, *out])  # the engine: quick
    assert first.exit_code == 0, first.output
    res = CliRunner().invoke(app, [*run, "--seed", "4"])
    assert res.exit_code == 2 and "holds a run with seed = 0, not 4" in res.output
    again = CliRunner().invoke(app, ["evolve", "--dir", str(tmp_path / "run"), *out])
    assert again.exit_code == 0 and "resuming" in again.output
    assert (
        json.loads(again.output.strip().splitlines()[-1])["best_fitness"]
        == (json.loads(first.output.strip().splitlines()[-1])["best_fitness"])
    )


def test_study_with_a_browser_arm_that_cannot_run_is_refused_before_its_run_exists(tmp_path):
    from typer.testing import CliRunner

    from totter.cli.app import app

    study = "[study]\nname = 'web'\ntrials = 1\n\n[arms.web]\nevaluator = 'browser'\n"
    study += TINY + "\n[experiments.1]\narms = { Web = 'web' }\n"
    (tmp_path / "web.toml").write_text(study)
    args = ["experiment", "run", str(tmp_path / "web.toml"), "--dir", str(tmp_path / "run")]
    res = CliRunner().invoke(app, args, env={"TOTTER_CHROMIUM": str(tmp_path / "none")})
    assert res.exit_code == 2, res.output
    assert "arm 'web' plays in a browser" in res.output and "apt-get install" in res.output
    assert not (tmp_path / "run").exists()


def test_arm_settings_of_the_browser_evaluator_in_toml():
    from totter.experiments.config import ConfigError, parse_study

    head = "[study]\nname = 's'\n[experiments.1]\narms = ['real']\n[arms.real]\n"
    st = parse_study(head + "evaluator = 'browser'\npage = 'qwop'\nurl = 'http://h/q'\n")
    cfg = st.arms["real"]
    own = cfg.evaluator_settings
    assert (cfg.evaluator, own.page, own.url, cfg.in_process) == (
        "browser",
        "qwop",
        "http://h/q",
        True,
    )
    assert type(cfg).from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ConfigError, match=r"<toml>:5: arm 'real': page = \"qwop\" needs the url"):
        parse_study(head + "evaluator = 'browser'\npage = 'qwop'\n")
    assert "exact" not in cfg.to_dict()  # stored only when set: old stores keep their ids
    exact = parse_study(
        head + "evaluator = 'browser'\npage = 'qwop'\nurl = 'http://h/q'\nexact = true\n"
    )
    again = type(cfg).from_dict(exact.arms["real"].to_dict())
    assert exact.arms["real"].evaluator_settings.exact and again.evaluator_settings.exact
    with pytest.raises(ConfigError, match="exact must be true or false"):
        parse_study(head + "evaluator = 'browser'\npage = 'qwop'\nurl = 'http://h/q'\nexact = 1\n")
    old = {k: v for k, v in cfg.to_dict().items() if k not in ("evaluator", "page", "url")}
    assert type(cfg).from_dict(old).evaluator == "engine"  # a store from before these keys


def test_browser_evaluator_variant_shares_one_lazily_started_browser(tmp_path):
    from totter.browser.evaluator import BrowserEvaluator, BrowserFailedError

    ev = BrowserEvaluator("keystroke", max_updates=30, executable_path=str(tmp_path / "none"))
    seeding = ev.variant(fitness="distance", max_updates=15)
    assert ev._player is None and seeding._root() is ev  # nothing started yet
    assert seeding.variant()._root() is ev and seeding.max_updates == 15
    # Failed runs are errors (each retried once); three genomes in a row stop the trial.
    assert [e.status for e in seeding.evaluate([["O"], ["Q"]])] == ["error", "error"]
    assert seeding.evaluate([["nonsense"]])[0].error.startswith("decode")  # not the browser's
    with pytest.raises(BrowserFailedError, match="3 genomes in a row"):
        ev.evaluate([["W"]])
    ev.close()
    assert ev._server is None
