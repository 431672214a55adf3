"""Exact play on the real HTML5 QWOP page, as a black box: served from the folder that
``TOTTER_REAL_QWOP`` names (the game's ``public`` folder), loaded, clicked, keyed and
looked at, never read. Skipped without it (CI does not have the game)."""

from __future__ import annotations

import functools
import http.server
import json
import os
import threading
from pathlib import Path

import pytest
from tests.browser.conftest import run_totter

pytestmark = pytest.mark.browser

DATA = Path(__file__).resolve().parents[1] / "data"
RUNS = Path(__file__).resolve().parents[2] / "benchmarks" / "runs"


@pytest.fixture(scope="module")
def real_page():
    """The real page's URL on 127.0.0.1, served from ``TOTTER_REAL_QWOP``."""
    folder = os.environ.get("TOTTER_REAL_QWOP")
    if not folder:
        pytest.skip("TOTTER_REAL_QWOP is not set (the real QWOP page's public folder)")
    if not (Path(folder) / "index.html").is_file():
        pytest.skip(f"TOTTER_REAL_QWOP={folder} has no index.html")
    from totter.browser.interface import missing_requirement

    if (reason := missing_requirement()) is not None:
        pytest.skip(reason)
    handler = functools.partial(QuietHandler, directory=folder)
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()
    server.server_close()


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args: object) -> None:
        pass


def play(real_page: str, run_file: Path, *extra: str) -> dict:
    res = run_totter(
        "play-in-browser", str(run_file), "--page", "qwop", "--url", real_page, "--json",
        *extra, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stdout + res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    "run_file", [DATA / "finishing-run.json", RUNS / "best-run.json"], ids=lambda p: p.name
)
def test_a_finishing_run_finishes_on_the_real_page_exactly(real_page, run_file):
    out = play(real_page, run_file)  # --page qwop plays exactly by default
    sim = out["simulated"]
    assert out["mode"] == "exact" and out["exact"] is True, out
    assert (out["status"], out["distance"], out["updates"]) == (
        sim["status"], sim["distance"], sim["updates"],
    )  # fmt: skip
    assert out["status"] == "finished"


def test_hold_o_and_an_evolved_gait_are_the_engines_on_the_real_page(real_page, tmp_path):
    from totter.gaits.files import save_gait

    hold = save_gait(tmp_path / "hold.json", "bitmask-duration", [("N", 10_000)], max_updates=300)
    out = play(real_page, hold)
    assert (out["status"], out["distance"], out["updates"], out["exact"]) == (
        "fallen", 0.6, 48, True,
    )  # fmt: skip
    gait = tmp_path / "gait.json"
    argv = [
        "evolve", "--representation", "bitmask", "--algorithm", "steady-state",
        "--population", "8", "--init", "random", "--evaluations", "40", "--seed", "5",
        "--time-limit", "6", "--out", str(gait),
    ]  # fmt: skip
    res = run_totter(*argv, timeout=300)
    assert res.returncode == 0, res.stderr
    out = play(real_page, gait)
    assert out["exact"] is True and out["status"] == out["simulated"]["status"], out


def test_the_landed_policy_plays_on_the_real_page_as_in_the_engine(real_page):
    """A learned policy, played exactly in step: the page's run is the engine's."""
    from totter.policy import load_policy
    from totter.policy.runs import policy_masks

    policy_file = (
        Path(__file__).resolve().parents[2] / "benchmarks" / "policies" / "best-policy.json"
    )
    masks, status, distance = policy_masks(load_policy(policy_file))
    out = play(real_page, policy_file)
    assert out["mode"] == "exact" and out["exact"] is True, out
    assert (out["status"], out["distance"], out["updates"]) == (status, distance, len(masks))


def test_evolve_on_the_real_page_stores_the_engines_trial(real_page, tmp_path):
    """The paper's loop, exactly, on two pages at once: the same rows as the engine's."""
    from tests.browser.test_browser_evolve import TINY, budget_rows

    toml = TINY.replace("evaluations = 6", "evaluations = 4")
    toml = toml.replace("time_limit_seconds = 0.3", "time_limit_seconds = 2.0")
    (tmp_path / "tiny.toml").write_text(toml)
    common = ["evolve", "--config", str(tmp_path / "tiny.toml"), "--seed", "3", "--json"]
    res = run_totter(
        *common, "--evaluator", "browser", "--page", "qwop", "--url", real_page,
        "--pages", "2", "--dir", str(tmp_path / "b"), "--out", str(tmp_path / "b.json"),
        timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    ref = run_totter(
        *common, "--dir", str(tmp_path / "e"), "--out", str(tmp_path / "e.json"), timeout=120
    )
    assert ref.returncode == 0, ref.stderr
    browser, engine = budget_rows(tmp_path / "b"), budget_rows(tmp_path / "e")
    assert len(browser) == 4 and browser == engine


def test_the_environment_names_the_folder():
    """The variable the tests read is the one the docs name (a check on the docs)."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "browser.md").read_text()
    assert "TOTTER_REAL_QWOP" in text
