"""Totter on Dask: a 2-process LocalCluster on 127.0.0.1 must give the local results.

Skipped as a whole when Dask is not installed (the ``distributed`` extra).
"""

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from totter.distributed import (
    DaskNotInstalledError,
    SchedulerUnreachableError,
    auto_batch_size,
    auto_chunks,
    check_address,
    require_distributed,
    split_evenly,
)
from totter.evaluation import EngineEvaluator, Evaluator
from totter.fitness import WORST_FITNESS
from totter.gaits import get_representation
from totter.gaits.bitmask import Bitmask


def test_missing_dask_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(DaskNotInstalledError, match=r"\[distributed\]"):
        require_distributed()


def test_addresses():
    assert check_address("tcp://127.0.0.1:8786") == "tcp://127.0.0.1:8786"
    assert check_address("127.0.0.1:8786") == "tcp://127.0.0.1:8786"
    for bad in ("127.0.0.1", "http://127.0.0.1:8786", "tcp://127.0.0.1:99999", ""):
        with pytest.raises(ValueError, match="scheduler address"):
            check_address(bad)


def test_auto_batch_size_bounds():
    assert auto_batch_size(10, 2) == 10  # one small task
    assert auto_batch_size(100, 2) == 50  # one task per worker thread
    assert auto_batch_size(150, 2) == 38  # 4 equal chunks
    assert auto_batch_size(1_000, 2) == 125  # 4 chunks per thread
    assert auto_batch_size(20_000, 2) == 250  # at most 256: 80 chunks (a multiple of 2)
    assert auto_batch_size(300, 64) == 34  # at least 32 per task: 9 tasks, not 64 tiny ones
    for n in (1, 7, 32, 33, 65, 999, 4_321, 100_000):
        for slots in (1, 2, 3, 16):
            parts = split_evenly(list(range(n)), auto_chunks(n, slots))
            assert [x for part in parts for x in part] == list(range(n))
            sizes = {len(part) for part in parts}
            assert max(sizes) - min(sizes) <= 1
            assert min(n, 32) <= min(sizes) and max(sizes) <= 256
            assert len(parts) <= slots or len(parts) % slots == 0


distributed = pytest.importorskip(
    "distributed", reason="Dask is not installed: pip install -e '.[distributed]'"
)

from totter.distributed import DaskEvaluator, connect, start_local_cluster  # noqa: E402


@pytest.fixture(scope="module")
def cluster():
    cl, client = start_local_cluster(2, threads_per_worker=1)
    yield cl, client
    client.close()
    cl.close()


@pytest.fixture(scope="module")
def client(cluster):
    return cluster[1]


def _genomes(name, n, seed=0):
    rep = get_representation(name)
    rng = np.random.default_rng(seed)
    return [rep.random(rng) for _ in range(n)]


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_cluster_listens_on_loopback_only(cluster):
    cl, client = cluster
    assert cl.scheduler_address.startswith("tcp://127.0.0.1:")
    assert all(a.startswith("tcp://127.0.0.1:") for a in client.nthreads())
    assert len(client.nthreads()) == 2


def test_unreachable_scheduler_is_a_clear_error_within_the_timeout():
    address = f"tcp://127.0.0.1:{_free_port()}"
    t0 = time.perf_counter()
    with pytest.raises(SchedulerUnreachableError, match="cannot reach a Dask scheduler at"):
        connect(address, timeout=1.5)
    assert time.perf_counter() - t0 < 10
    with pytest.raises(SchedulerUnreachableError, match="dask scheduler"):
        DaskEvaluator("bitmask", scheduler=address, timeout=1.0)


@pytest.mark.parametrize(
    ("name", "batch_size"), [("bitmask", None), ("bitmask", 7), ("bitmask-duration", 16)]
)
def test_same_results_as_local(client, name, batch_size):
    genomes = _genomes(name, 150, seed=3)
    local = EngineEvaluator(name, max_updates=600, threads=1).evaluate(genomes)
    ev = DaskEvaluator(name, max_updates=600, client=client, batch_size=batch_size, threads=1)
    assert isinstance(ev, Evaluator)
    assert ev.evaluate(genomes) == local
    assert ev.evaluate(genomes[::-1]) == local[::-1]
    assert ev.evaluate([]) == []
    if batch_size:
        assert ev.tasks == 2 * -(-150 // batch_size)
    seed_local = EngineEvaluator(name, max_updates=600).variant(fitness="distance", max_updates=90)
    seed_dask = ev.variant(fitness="distance", max_updates=90)
    assert seed_dask.client is client and seed_dask.max_updates == 90
    assert seed_dask.evaluate(genomes[:40]) == seed_local.evaluate(genomes[:40])


def test_raising_and_bad_genomes_are_recorded_as_failed(client):
    class Exploding(Bitmask):
        """Raises (not a ValueError) for genomes starting with "A"."""

        def decode(self, genome):
            if genome and genome[0] == "A":
                raise RuntimeError("boom in decode")
            return super().decode(genome)

    rep = Exploding()
    genomes = [["B", *g[1:]] for g in _genomes("bitmask", 40, seed=5)]
    genomes[3] = ["A", *genomes[3][1:]]
    genomes[17] = ["Z", "Z"]  # not a bitmask genome: the engine evaluator's own error path
    out = DaskEvaluator(rep, max_updates=300, client=client, batch_size=10).evaluate(genomes)
    assert len(out) == 40
    assert out[3].status == "error" and out[3].fitness == WORST_FITNESS
    assert "RuntimeError: boom in decode" in out[3].error
    assert out[17].status == "error" and out[17].fitness == WORST_FITNESS
    ok = [i for i in range(40) if i not in (3, 17)]
    ref = EngineEvaluator("bitmask", max_updates=300).evaluate([genomes[i] for i in ok])
    assert [out[i] for i in ok] == ref
    assert max(e.fitness for e in out) > WORST_FITNESS


def test_workers_on_another_game_version_are_refused(client, monkeypatch):
    import totter.distributed.evaluator as evaluator_mod
    from totter.distributed import DistributedEvaluationError, WorkerMismatchError

    with pytest.raises(WorkerMismatchError, match="game version"):
        evaluator_mod.evaluate_chunk("bitmask", "paper", 100, 1, [["A"] * 20], "QWOP-v0")
    monkeypatch.setattr(evaluator_mod, "GAME_VERSION", "QWOP-v0")  # the client's side only
    ev = DaskEvaluator("bitmask", max_updates=100, client=client, batch_size=2)
    with pytest.raises(DistributedEvaluationError, match="same Totter on every machine"):
        ev.evaluate(_genomes("bitmask", 4))


def test_sigkilled_worker_batches_are_rerun(client):
    # Long enough that the kill lands mid-batch (the engine's lanes made 100 a batch too quick).
    batches = [_genomes("bitmask", 400, seed=s) for s in range(6)]
    local = EngineEvaluator("bitmask", threads=1)
    expected = [local.evaluate(b) for b in batches]
    pids = client.run(os.getpid)
    ev = DaskEvaluator("bitmask", client=client, batch_size=20, threads=1)
    got = [ev.evaluate(batches[0])]

    victim = next(iter(pids.values()))
    killer = threading.Timer(0.3, os.kill, (victim, signal.SIGKILL))
    killer.start()
    try:
        got += [ev.evaluate(b) for b in batches[1:]]
    finally:
        killer.cancel()
    assert got == expected
    # The nanny restarted the killed worker process: a new pid.
    client.wait_for_workers(2, timeout=30)
    assert victim not in client.run(os.getpid).values()


# --------------------------------------------------------------------------- experiments

TINY = {"trials": 1, "evaluations": 100, "pool_scale": 0.1, "experiments": ["1"]}
TOTAL = 100 + 50  # evaluations per trial, seeding pool included


def _tiny_run(path, **overrides):
    from totter.experiments.config import load_study
    from totter.experiments.runner import create_run

    return create_run(load_study("paper").with_overrides(**{**TINY, **overrides}), path)


def _dump(path):
    """The store's dump without the code version (others may commit while tests run)."""
    from totter.experiments.store import Store

    with Store.open(path) as store:
        dump = store.dump()
    dump["meta"].pop("code_version", None)
    dump["trials"] = [(*t[:4], *t[5:]) for t in dump["trials"]]
    return dump


def _stored_rows(path):
    from totter.experiments.store import Store

    try:
        with Store.open(path) as store:
            return sum(n for n, _ in store.progress().values())
    except Exception:
        return 0


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny study run locally in this process, undisturbed."""
    from totter.experiments.runner import execute_run

    path = _tiny_run(tmp_path_factory.mktemp("local") / "run")
    outcome = execute_run(path, workers=1, progress=False)
    assert outcome.done == outcome.total == 4
    return _dump(path)


def test_experiment_on_dask_equals_local(client, reference, tmp_path):
    from totter.distributed.executor import _supports_hook, execute_run_dask

    assert _supports_hook()
    path = _tiny_run(tmp_path / "run")
    # seed_split=20: every seeding pool (50) is also spread over the cluster as tasks.
    with distributed.get_task_stream(client) as stream:
        outcome = execute_run_dask(path, client=client, progress=False, seed_split=20)
    names = {rec["key"].split("-")[1] for rec in stream.data if isinstance(rec["key"], str)}
    assert {"trial", "evaluate"} <= names
    # The 4 trials ran side by side in one task per worker thread (2), batches shared.
    trial_tasks = {rec["key"] for rec in stream.data if str(rec["key"]).startswith("totter-trial-")}
    assert len(trial_tasks) == 2
    assert (outcome.done, outcome.total, outcome.interrupted) == (4, 4, False)
    assert outcome.evaluations == 4 * TOTAL
    assert _dump(path) == reference


def test_trials_are_dealt_into_groups_of_equal_work():
    from types import SimpleNamespace

    from totter.distributed.executor import _groups

    def trial(i, evaluations):
        return SimpleNamespace(id=i, config={"evaluations": evaluations, "init": "random"})

    pending = [trial(0, 90), trial(1, 50), trial(2, 40), trial(3, 30), trial(4, 20)]
    groups = _groups(pending, 2)
    assert [[t.id for t in g] for g in groups] == [[0, 3], [1, 2, 4]]
    assert [[t.id for t in g] for g in _groups(pending[:1], 4)] == [[0]]


def test_sigkilled_worker_during_experiment(client, tmp_path):
    from totter.distributed.executor import execute_run_dask
    from totter.evaluation.engine import reset_shared_prefix_cache
    from totter.experiments.runner import execute_run

    # Long enough to be killed part-way now that a worker's trials share their batches.
    longer = {"evaluations": 600}
    expected = _tiny_run(tmp_path / "local", **longer)
    execute_run(expected, workers=1, progress=False)
    path = _tiny_run(tmp_path / "run", **longer)
    client.wait_for_workers(2, timeout=30)
    # Earlier tests ran the same genomes on these workers: without this their caches
    # could answer the whole run before the kill.
    client.run(reset_shared_prefix_cache)
    victim = next(iter(client.run(os.getpid).values()))
    killed = threading.Event()
    rows_at_kill = []

    def kill_when_running():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and _stored_rows(path) < 40:
            time.sleep(0.05)
        os.kill(victim, signal.SIGKILL)
        rows_at_kill.append(_stored_rows(path))
        killed.set()

    killer = threading.Thread(target=kill_when_running, daemon=True)
    killer.start()
    outcome = execute_run_dask(path, client=client, progress=False)
    killer.join(timeout=60)
    assert killed.is_set()
    assert outcome.done == outcome.total == 4
    assert rows_at_kill[0] < 4 * (600 + 50)  # killed mid-run, not after it
    assert _dump(path) == _dump(expected)
    client.wait_for_workers(2, timeout=30)
    assert victim not in client.run(os.getpid).values()


def test_cli_client_sigkilled_then_resumed_on_a_scheduler(cluster, tmp_path):
    """A real lost client: `totter experiment run --scheduler` killed with SIGKILL.

    The study is larger than the others here (3 trials an arm, 400 evaluations), so that
    the kill lands while its trials, run side by side, are still storing rows."""
    import json
    import subprocess

    from totter.evaluation.engine import reset_shared_prefix_cache

    cl, cluster_client = cluster
    cluster_client.run(reset_shared_prefix_cache)  # so the run lasts long enough to kill
    path = tmp_path / "run"
    cmd = [sys.executable, "-m", "totter.cli", "experiment"]
    flags = ["--scheduler", cl.scheduler_address, "--no-progress", "--json"]
    from totter.experiments.runner import execute_run

    size = {"trials": 3, "evaluations": 400}
    trials, total = 4 * size["trials"], size["evaluations"] + 50
    local = _tiny_run(tmp_path / "local", **size)
    assert execute_run(local, workers=1, progress=False).done == trials
    reference = _dump(local)
    tiny = ["--trials", "3", "--evaluations", "400", "--pool-scale", "0.1", "--experiments", "1"]
    run = subprocess.Popen(
        [*cmd, "run", "paper", *tiny, "--dir", str(path), *flags],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and run.poll() is None and _stored_rows(path) < 40:
        time.sleep(0.05)
    run.kill()
    _, stderr = run.communicate(timeout=30)
    assert run.returncode == -signal.SIGKILL, stderr
    partial = _stored_rows(path)
    assert 40 <= partial < trials * total

    again = subprocess.run(
        [*cmd, "resume", str(path), *flags], capture_output=True, text=True, timeout=120
    )
    assert again.returncode == 0, again.stderr
    out = json.loads(again.stdout.strip().splitlines()[-1])
    assert (out["done"], out["total"]) == (trials, trials)
    assert out["evaluations"] == trials * total - partial
    assert _dump(path) == reference

    bad = subprocess.run(
        [*cmd, "run", "paper", *tiny, "--dir", str(tmp_path / "bad"), "--scheduler", "nonsense"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2
    assert "error: bad scheduler address 'nonsense'" in bad.stderr
    assert not (tmp_path / "bad").exists()


def test_a_search_on_dask_workers_finds_the_same_run(client):
    """The search's continuations split over the workers: the same run, the same count."""
    from totter.distributed.search_engine import DaskEngine
    from totter.search import BeamConfig, LocalEngine, SearchConfig, make_search

    config = SearchConfig(
        method="beam",
        seed=5,
        params=BeamConfig(width=8, lookaheads=2, lookahead_updates=20),
        first=True,
    )
    results = []
    remote = DaskEngine(client, rows_per_task=10**6, remote_only=True)

    def not_here(*args, **kwargs):
        raise AssertionError("a remote_only engine ran a batch on the client")

    remote._local._continue = not_here  # one task a batch, sent to the workers all the same
    for engine in (LocalEngine(1), DaskEngine(client, rows_per_task=8), remote):
        search = make_search(config)
        for _ in range(4):
            search.step(engine)
        results.append((search.best.keys.tobytes(), engine.played, search.beam[0].game.to_bytes()))
    assert results[0] == results[1] == results[2]


_INTERRUPTED_GATHER = """
import gc, os, signal, threading, time
from totter.distributed.cluster import dask_client

def slow(x):
    import time
    time.sleep(x)
    return x

if __name__ == "__main__":
    try:
        with dask_client("local", 1) as client:
            futures = [client.submit(slow, 3 + i / 10, pure=False) for i in range(4)]
            threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT)).start()
            try:
                client.gather(futures)
            except KeyboardInterrupt:
                print("interrupted")
    finally:
        gc.collect()
        time.sleep(0.5)
        gc.collect()
    print("done")
"""


def test_an_interrupted_gather_leaves_no_asyncio_traceback(tmp_path):
    # Ctrl-C or SIGTERM in client.gather (as in sprint --scheduler local), then the client
    # closed: the gather's waiting tasks end with AllExit, which asyncio printed as "Task
    # exception was never retrieved" with a traceback before the command's own line.
    script = tmp_path / "gather.py"
    script.write_text(_INTERRUPTED_GATHER)
    res = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120, check=False
    )
    assert res.stdout.split() == ["interrupted", "done"], res.stderr
    assert "Task exception was never retrieved" not in res.stderr, res.stderr
    assert "Traceback" not in res.stderr, res.stderr


@pytest.mark.parametrize("batch", [24, 0], ids=["edits", "research"])
def test_a_polish_on_dask_workers_keeps_the_same_runs(client, batch):
    """A polish's rows of different lengths split over the workers: the same runs kept."""
    from totter.distributed.search_engine import DaskEngine
    from totter.gaits import load_gait
    from totter.search import LocalEngine, PolishConfig, SearchConfig, make_search

    keys = load_gait(Path(__file__).parents[1] / "data" / "finishing-run.json").schedule.masks
    params = PolishConfig(batch=batch, widths=(3,), from_seconds=(51.0,), margin_metres=1.0)
    config = SearchConfig(method="polish", seed=2, start_run=tuple(keys.tolist()), params=params)
    results = []
    for engine in (LocalEngine(1), DaskEngine(client, rows_per_task=4)):
        search = make_search(config)
        for _ in range(6):
            search.step(engine)
        results.append((search.best.keys.tobytes(), engine.played, search.kept, search.attempt))
    assert results[0] == results[1] and results[0][1] > 0
