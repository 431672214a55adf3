"""A policy everywhere a gait goes: train-policy at the command line, replay, the watch
page's loaders, the Gymnasium environment, and benchmarks/policies.py."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from totter.policy import PolicyNet, load_policy, reference_starts, run_pilots, save_policy
from totter.policy.runs import policy_masks, policy_run

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / "tests" / "data" / "best-run.json"


def _policies_benchmark(*args: str) -> subprocess.CompletedProcess:
    script = str(ROOT / "benchmarks" / "policies.py")
    return subprocess.run(
        [sys.executable, script, *args], capture_output=True, text=True, timeout=300, check=False
    )


def _cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "totter.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
        cwd=ROOT,
    )


@pytest.fixture(scope="module")
def policy_file(tmp_path_factory) -> Path:
    p = PolicyNet.random((16,), np.random.default_rng(3), interval=5)
    p.layers()[-1][1][:] = [0.5, -0.3, 0.2, -0.1]
    return save_policy(p, tmp_path_factory.mktemp("pol") / "policy.json")


def test_train_policy_at_a_smoke_budget_writes_a_policy_and_resumes(tmp_path):
    out = tmp_path / "p.json"
    args = (
        "train-policy",
        "--recipe",
        "dagger",
        "--minutes",
        "0.01",
        "--expert-runs",
        "0",
        "--from-run",
        str(RUN),
        "--hidden",
        "8",
        "--expert",
        "rollout",
        "--out",
        str(out),
        "--no-progress",
        "--json",
    )
    proc = _cli(*args)
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert res["out"] == str(out) and res["hidden"] == [8] and res["labels"] > 100
    p = load_policy(out)
    assert p.training["engine_updates"] == res["engine_updates"] >= 150_000
    assert (tmp_path / "p.training" / "checkpoint.npz").is_file()
    again = _cli(*args)
    assert again.returncode == 0, again.stderr
    assert "resuming the training" in again.stderr
    np.testing.assert_array_equal(load_policy(out).params, p.params)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (("--hidden", "8,x"), "--hidden"),
        (("--hidden", "0"), "--hidden"),
        (("--minutes", "0"), "--minutes"),
        (("--from-run", "no-such-run.json"), "no such file"),
        (("--recipe", "ppo"), "--recipe must be one of rhythm, dagger"),
    ],
)
def test_train_policy_refuses_bad_options_in_one_line(tmp_path, extra, message):
    proc = _cli("train-policy", "--out", str(tmp_path / "p.json"), "--no-progress", *extra)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr


def test_a_policy_replays_as_its_run(policy_file, tmp_path):
    masks, _status, distance = policy_masks(load_policy(policy_file))
    run = policy_run(policy_file)
    np.testing.assert_array_equal(run.schedule.masks, masks)
    assert not run.loop and run.extra["distance"] == pytest.approx(distance, abs=1e-3)
    proc = _cli("replay", str(policy_file), "--ghost", str(RUN), "--json")
    assert proc.returncode == 0, proc.stderr
    assert "is a policy" in proc.stderr
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert res["distance"] == pytest.approx(distance, abs=0.05)
    gif = tmp_path / "p.gif"
    proc = _cli("replay", str(policy_file), "--video", str(gif), "--seconds", "2")
    assert proc.returncode == 0, proc.stderr
    assert gif.read_bytes()[:3] == b"GIF"


def test_the_landed_policy_plays_as_the_run_file_of_a_finish():
    """The landed policy's run from the reference start is a run file (every key state
    held at least a gene's 2 updates) that finishes, as its README says."""
    landed = ROOT / "benchmarks" / "policies" / "best-policy.json"
    masks, status, _ = policy_masks(load_policy(landed))
    run = policy_run(landed)
    np.testing.assert_array_equal(run.schedule.masks, masks)
    assert status == "finished" and run.extra["finished"] is True


def test_the_watch_page_loads_a_policy_as_its_run(policy_file):
    from totter.web.replay import gait_from_json, load_gait_file

    masks, _, _ = policy_masks(load_policy(policy_file))
    from_file = load_gait_file(policy_file)
    picked = gait_from_json(json.loads(policy_file.read_text()), "policy.json")
    for g in (from_file, picked):
        np.testing.assert_array_equal(g.schedule.masks, masks)
        assert not g.schedule.loop


def test_the_environment_snippet_plays_the_policy_as_the_engine_does(policy_file):
    gymnasium = pytest.importorskip("gymnasium")
    import totter.envs  # noqa: F401  (registers totter/QWOP-v1)

    policy = load_policy(policy_file)
    env = gymnasium.make("totter/QWOP-v1", frame_skip=policy.interval, max_game_seconds=20)
    env.reset(seed=0)
    done = False
    while not done:
        _obs, _reward, term, trunc, _info = env.step(policy.act(env.unwrapped.game))
        done = term or trunc
    native = run_pilots(reference_starts(), policies=[policy], max_updates=600)
    assert env.unwrapped.game.distance == native.distance[0]
    assert env.unwrapped.game.updates == native.updates[0]


def test_policies_benchmark_prints_the_check_interface(policy_file, tmp_path):
    plot = tmp_path / "policies.png"
    proc = _policies_benchmark(
        "--policy", str(policy_file), "--starts", "6", "--seed", "3",
        "--controller-evaluations", "0", "--plot", str(plot), "--json",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    for key in ("success_rate", "median_finish_seconds", "best_finish_seconds"):
        assert key in res
    assert res["starts"] == 6 and 0.0 <= res["success_rate"] <= 1.0
    assert res["pilots"]["open-loop record"]["starts"] == 6
    assert "open-loop record" in proc.stderr and plot.read_bytes()[:4] == b"\x89PNG"
    bad = _policies_benchmark(
        "--policy", str(RUN), "--starts", "2", "--controller-evaluations", "0"
    )
    assert bad.returncode == 2 and "not a policy file" in bad.stderr


def test_sigterm_stops_train_policy_with_its_checkpoint_and_the_same_command_resumes(tmp_path):
    import signal
    import time

    out = tmp_path / "p.json"
    args = [
        sys.executable, "-m", "totter.cli", "train-policy", "--recipe", "dagger",
        "--minutes", "0.2", "--expert-runs", "0", "--from-run", str(RUN), "--hidden", "8",
        "--expert", "rollout",
        "--out", str(out), "--no-progress",
    ]  # fmt: skip
    proc = subprocess.Popen(args, cwd=ROOT, stderr=subprocess.PIPE, text=True)
    checkpoint = tmp_path / "p.training" / "checkpoint.npz"
    deadline = time.monotonic() + 120
    while not checkpoint.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert checkpoint.exists()
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 143, stderr
    assert "interrupted" in stderr and "the same command resumes it" in stderr
    assert "Traceback" not in stderr
    again = _cli(*args[3:])
    assert again.returncode == 0, again.stderr
    assert "resuming the training" in again.stderr
