"""A small study of several GA kinds, and what of a run's store two runs are compared by."""

from totter.experiments.store import Store


def mixed_study(name: str, evaluations: int, more_arms: str, experiment_arms: str) -> str:
    """A study TOML of two trials per arm from seed 11 (population 9, pool 18).

    Its arms are ``ss-seeded`` (the defaults), ``cell-random`` (cellular, random start),
    ``gen-keystroke`` (generational, Keystroke) and those of ``more_arms`` (TOML tables);
    its one experiment ``x`` has the arms of ``experiment_arms`` (``LABEL = "arm"`` lines).
    """
    return f"""\
[study]
name = "{name}"
trials = 2
seed = 11

[defaults]
population = 9
pool = 18
evaluations = {evaluations}

[arms.ss-seeded]

[arms.cell-random]
algorithm = "cellular"
init = "random"

[arms.gen-keystroke]
algorithm = "generational"
representation = "keystroke"

{more_arms}
[experiments.x.arms]
{experiment_arms}
"""


def comparable(store: Store) -> dict:
    """A store's dump and its memo rows (sorted by key), without the code version.

    The code version is left out because other commits may land while a test runs.
    """
    dump = store.dump()
    meta = {k: v for k, v in dump["meta"].items() if k != "code_version"}
    trials = [t[:4] + t[5:] for t in dump["trials"]]
    return {**dump, "meta": meta, "trials": trials, "memo": memo_rows(store)}


def memo_rows(store: Store) -> list:
    """Every memo entry, sorted by key."""
    return store._conn.execute("SELECT * FROM memo ORDER BY key").fetchall()
