"""`play-in-browser` refuses exact-play options that cannot apply, before opening a browser."""

from __future__ import annotations

import pytest

typer_testing = pytest.importorskip("typer.testing")


@pytest.fixture
def gait(tmp_path):
    from totter.gaits import save_gait

    return save_gait(tmp_path / "o.json", "bitmask", ["N"], max_updates=30)


def invoke(*args: str):
    from totter.cli.app import app

    return typer_testing.CliRunner().invoke(app, ["play-in-browser", *args])


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--pace", "1"], "--pace is for --exact play"),
        (["--exact", "--pace", "0"], "--pace"),
        (["--exact", "--pace", "nan"], "--pace"),
        (["--video", "v.gif"], "--video needs --exact"),
        (["--exact", "--video", "v.avi"], "give a .gif or .mp4 file"),
        (["--exact"], "exact play needs a page that runs the game in its own loop"),
        (["--exact", "--page", "totter", "--url", "http://127.0.0.1:9/play"], "our /play page"),
        (["--page", "qwop", "--url", "http://127.0.0.1:9/play"], "our /play page"),
    ],
)
def test_bad_exact_options_are_one_line(gait, tmp_path, extra, message):
    extra = [str(tmp_path / a) if a.startswith("v.") else a for a in extra]
    res = invoke(str(gait), *extra)
    assert res.exit_code == 2, res.output
    assert message in res.output and "Traceback" not in res.output
    assert not any(tmp_path.glob("v.*"))


def test_a_shot_into_a_folder_is_refused(gait, tmp_path):
    res = invoke(str(gait), "--shot", str(tmp_path), "--page", "qwop", "--url", "http://x.invalid")
    assert res.exit_code == 2 and "--shot" in res.output, res.output
