import math
import sqlite3

import pytest

from totter.experiments.store import (
    SCHEMA_VERSION,
    STORE_NAME,
    EvaluationRow,
    MemoEntry,
    Store,
    StoreError,
    run_lock,
)

STUDY = {"name": "s", "title": "s", "trials": 1, "seed": 0, "arms": {}, "experiments": []}


def _row(i, fitness=1.0, phase="budget"):
    return EvaluationRow(phase, i, f'["A","{i}"]', "fallen", 10 + i, 0.5, 0.3, fitness, None)


def _sql(path, *statements):
    """Change the SQLite file at ``path`` behind the store's back."""
    con = sqlite3.connect(path)
    for statement in statements:
        con.execute(statement)
    con.commit()
    con.close()


def test_create_open_roundtrip(tmp_path):
    st = Store.create(tmp_path / "run", "QWOP-v1", STUDY)
    st.add_trials([("arm", 0, 42, '{"x": 1}')], "QWOP-v1")
    (t,) = st.trials()
    assert (t.arm, t.trial_index, t.seed, t.config, t.status) == ("arm", 0, 42, {"x": 1}, "pending")
    st.add_evaluations(t.id, [_row(0), _row(1, math.nan), _row(0, phase="seed")])
    st.close()
    with Store.open(tmp_path / "run", game_version="QWOP-v1") as st:
        meta = st.meta()
        assert meta["schema_version"] == str(SCHEMA_VERSION)
        assert meta["game_version"] == "QWOP-v1" and meta["code_version"]
        rows = st.evaluations(t.id, "budget")
        assert [r.idx for r in rows] == [0, 1] and math.isnan(rows[1].fitness)
        assert len(st.evaluations(t.id)) == 3
        st.finish_trial(t.id, [1.0, 2.0], [0.5, 1.0], {"best_fitness": 2.0}, 1.5)
        assert st.history(t.id) == ([1.0, 2.0], [0.5, 1.0])
        assert st.trial(t.id).status == "done"
        assert st.progress() == {t.id: (3, 1.0)}


def test_batches_are_transactional(tmp_path):
    st = Store.create(tmp_path, "QWOP-v1", STUDY)
    st.add_trials([("arm", 0, 1, "{}")], "QWOP-v1")
    st.add_evaluations(1, [_row(0)])
    with pytest.raises(sqlite3.IntegrityError):
        st.add_evaluations(1, [_row(1, 5.0), _row(0)])  # the duplicate fails the whole batch
    assert [r.idx for r in st.evaluations(1)] == [0]
    assert st.progress() == {1: (1, 1.0)}  # the failed batch left no trace in progress


def _fill(st):
    """Batches over three trials and both phases, with NaN and non-finite fitness."""
    st.add_trials([("a", 0, 1, "{}"), ("a", 1, 2, "{}"), ("b", 0, 1, "{}")], "QWOP-v1")
    st.add_evaluations(1, [_row(i, phase="seed", fitness=9.0 + i) for i in range(3)])
    assert st.progress() == {1: (3, None)}  # seeding fitness is not budget fitness
    st.add_evaluations(1, [_row(0, math.nan), _row(1, -2.0)])
    st.add_evaluations(1, [_row(2, 3.5), _row(3, math.nan), _row(4, 1.0)])
    st.add_evaluations(2, [_row(0, math.nan)])
    st.add_evaluations(2, [_row(1, -math.inf), _row(0, 4.0, phase="seed")])
    st.add_evaluations(3, [_row(0, -1000.0), _row(1, 0.25)])
    st.add_evaluations(3, [_row(2, 0.125)])


def test_progress_table_equals_the_group_by(tmp_path, grouped_progress):
    st = Store.create(tmp_path, "QWOP-v1", STUDY)
    _fill(st)
    st.add_trials([("z", 0, 1, "{}")], "QWOP-v1")  # a trial without evaluations
    expected = {1: (8, 3.5), 2: (3, -math.inf), 3: (3, 0.25)}
    assert st.progress() == grouped_progress(tmp_path) == expected
    st.close()
    with Store.open(tmp_path) as st:
        assert st.progress() == grouped_progress(tmp_path)


def test_schema_1_store_is_upgraded_in_place(tmp_path, grouped_progress):
    with Store.create(tmp_path, "QWOP-v1", STUDY) as st:
        _fill(st)
        expected = st.progress()
        dump = st.dump()
    _sql(
        tmp_path / STORE_NAME,
        "DROP TABLE progress",
        "DROP TABLE memo",
        "UPDATE meta SET value = '1' WHERE key = 'schema_version'",
    )
    with Store.open(tmp_path, game_version="QWOP-v1") as st:
        assert st.meta()["schema_version"] == str(SCHEMA_VERSION) == "2"
        assert st.progress() == expected == grouped_progress(tmp_path)
        assert st.dump() == dump
        assert st.memo_lookup([b"k" * 16]) == {}
        st.add_evaluations(2, [_row(2, 7.0)])  # the upgraded store is written as usual
        assert st.progress() == grouped_progress(tmp_path)
        assert st.progress()[2] == (4, 7.0)
    with Store.open(tmp_path) as st:  # opening again does not upgrade (or refill) again
        assert st.progress() == grouped_progress(tmp_path)


def test_memo_entries_round_trip_and_first_one_wins(tmp_path):
    st = Store.create(tmp_path, "QWOP-v1", STUDY)
    st.add_trials([("a", 0, 1, "{}")], "QWOP-v1")
    floats = [0.1 + 0.2, 5e-324, 1e308, math.inf, -math.inf, -1000.0, 2.0**60]
    entries = [
        MemoEntry(bytes([i]) * 16, "timeout", 1350 + i, x, x / 3, -x) for i, x in enumerate(floats)
    ]
    st.add_evaluations(1, [_row(0)], memo=entries)
    st.add_evaluations(1, [_row(1)], memo=[MemoEntry(entries[0].key, "fallen", 1, 0.0, 0.0, 0.0)])
    many = [bytes([9]) * 16] * 3 + [i.to_bytes(16, "big") for i in range(1200)]
    got = st.memo_lookup([e.key for e in entries] + many)
    assert got == {e.key: e for e in entries}  # exact floats; missing keys left out
    assert st.memo_lookup([]) == {}
    st.close()


def test_create_refuses_existing_run(tmp_path):
    Store.create(tmp_path, "QWOP-v1", STUDY).close()
    before = (tmp_path / STORE_NAME).read_bytes()
    with pytest.raises(StoreError, match="already holds a run"):
        Store.create(tmp_path, "QWOP-v1", STUDY)
    assert (tmp_path / STORE_NAME).read_bytes() == before


def test_newer_schema_is_a_clear_error(tmp_path):
    Store.create(tmp_path, "QWOP-v1", STUDY).close()
    _sql(
        tmp_path / STORE_NAME,
        f"UPDATE meta SET value = {SCHEMA_VERSION + 1} WHERE key = 'schema_version'",
    )
    with pytest.raises(StoreError, match="newer Totter"):
        Store.open(tmp_path)


def test_other_game_version_is_a_clear_error(tmp_path):
    Store.create(tmp_path, "QWOP-v0", STUDY).close()
    with pytest.raises(StoreError, match=r"game version QWOP-v0.*QWOP-v1"):
        Store.open(tmp_path, game_version="QWOP-v1")
    Store.open(tmp_path).close()  # reading without a version check is allowed


def test_corrupt_or_missing_store(tmp_path):
    with pytest.raises(StoreError, match="no Totter run"):
        Store.open(tmp_path / "nothing")
    (tmp_path / STORE_NAME).write_bytes(b"this is not sqlite" * 100)
    with pytest.raises(StoreError, match="not a readable Totter store"):
        Store.open(tmp_path)
    assert (tmp_path / STORE_NAME).read_bytes() == b"this is not sqlite" * 100
    other = tmp_path / "other"
    other.mkdir()
    _sql(other / STORE_NAME, "CREATE TABLE t (x)")
    with pytest.raises(StoreError, match="not a readable Totter store"):
        Store.open(other)


def test_run_lock_is_exclusive(tmp_path):
    Store.create(tmp_path, "QWOP-v1", STUDY).close()
    with run_lock(tmp_path):
        locked = run_lock(tmp_path)
        with pytest.raises(StoreError, match="another process"):
            locked.__enter__()
    with run_lock(tmp_path):
        pass


def test_stores_created_at_the_same_instant_meet_as_a_run_already_there(tmp_path):
    # Several processes creating one run at once: one store wins whole, the others are
    # told the folder holds a run (never "database is locked", never damage).
    import multiprocessing

    run = tmp_path / "run"
    with multiprocessing.get_context("spawn").Pool(4) as pool:
        outcomes = pool.map(_create_at, [(str(run), i) for i in range(8)])
    assert outcomes.count("created") == 1, outcomes
    assert all(o == "created" or "already holds a run" in o for o in outcomes), outcomes
    with Store.open(run, check_integrity=True) as store:
        assert len(store.trials()) == 1
    assert sorted(p.name for p in run.iterdir()) == [STORE_NAME]


def _create_at(args: tuple[str, int]) -> str:
    import time

    run, i = args
    time.sleep(max(0.0, 0.5 - time.time() % 0.5))  # meet at the next half second
    try:
        Store.create(run, "QWOP-v1", {"n": i}, [("a", 0, i, "{}")]).close()
    except StoreError as exc:
        return str(exc)
    return "created"
