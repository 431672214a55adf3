"""Reports of a run, computed from its store only (never from live objects).

For every experiment: the paper's table (MBF, MAF and sigma_MBF per arm at the end of the
budget) as Markdown and CSV; the paper's figure (mean best fitness against fitness
evaluations, with sigma bars) as PNG and SVG; and what the paper could not report: the
best gait's distance and game seconds, the share of trials whose best gait is still
standing at the time limit, a 95 % bootstrap interval of each MBF, and Welch's t-tests
between arms. For the paper's study, a checklist of the paper's qualitative findings with
the measured figures says whether each holds here.

Its parts: :mod:`~totter.experiments.statistics` (the numbers of each arm),
:mod:`~totter.experiments.findings` (the paper's tables and findings),
:mod:`~totter.experiments.tables` (Markdown and CSV) and :mod:`~totter.experiments.plots`
(the figures); this module gathers a run's report and writes it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from totter.atomic import write_text
from totter.experiments.config import game_updates
from totter.experiments.findings import (
    PAPER_TABLES,
    differences_note,
    differences_text,
    findings_text,
    paper_findings,
)
from totter.experiments.plots import plot_experiment
from totter.experiments.report_model import Finding, RunReport
from totter.experiments.statistics import (
    ArmStats,
    ExperimentStats,
    arm_numbers,
    json_number,
    trial_race_key,
    welch,
)
from totter.experiments.store import Store
from totter.experiments.tables import csv_table, csv_text, markdown, table_rows


def build_report(run: str | Path, check_integrity: bool = False) -> RunReport:
    """Read a run's store and compute its report.

    Args:
        run: The run directory (or its store file).
        check_integrity: Check the whole file first (``PRAGMA quick_check``), so that a
            page damaged in the middle is one clear error rather than one met halfway.

    Raises:
        StoreError: For a missing, corrupt or incompatible store.
    """
    with Store.open(run, check_integrity=check_integrity) as store:
        study = store.study()
        meta = store.meta()
        trials = store.trials()
        by_arm: dict[str, list[Any]] = {}
        for t in trials:
            by_arm.setdefault(t.arm, []).append(t)
        curves: dict[int, np.ndarray] = {}
        for t in trials:
            if t.status == "done":
                curves[t.id] = np.asarray(store.history(t.id)[0], dtype=np.float64)
        n_evals = sum(n for n, _ in store.progress().values())
        rep_of = {t.id: t.config.get("representation", "?") for t in trials}
        pools: dict[str, list[tuple[str, float]]] = {}
        for tid, status, dist in store.phase_outcomes("seed"):
            pools.setdefault(rep_of.get(tid, "?"), []).append((status, dist))
    random_gaits = {}
    for rep, rows in pools.items():
        d = np.array([x[1] for x in rows], dtype=np.float64)
        d = d[np.isfinite(d)]
        random_gaits[rep] = {
            "n": float(len(rows)),
            "fallen": float(np.mean([x[0] == "fallen" for x in rows])),
            "reach_1m": float(np.mean(d >= 1.0)) if d.size else math.nan,
            "reach_10m": float(np.mean(d >= 10.0)) if d.size else math.nan,
            "median": float(np.median(d)) if d.size else math.nan,
            "best": float(d.max()) if d.size else math.nan,
        }
    stats_cache: dict[str, tuple] = {}
    experiments = []
    for exp in study["experiments"]:
        arms = []
        for label, arm in exp["arms"].items():
            rows = [t for t in by_arm.get(arm, []) if t.status == "done"]
            planned = len(by_arm.get(arm, []))
            if arm not in stats_cache:
                stats_cache[arm] = arm_numbers(rows, curves)
            best, mean, init, curve, bd, bs, standing, finished, statuses = stats_cache[arm]
            arms.append(
                ArmStats(
                    label=label,
                    arm=arm,
                    trials=len(rows),
                    planned=planned,
                    best=best,
                    mean=mean,
                    initial_best=init,
                    curves=curve,
                    best_distance=bd,
                    best_game_seconds=bs,
                    standing=standing,
                    finished=finished,
                    statuses=statuses,
                )
            )
        experiments.append(ExperimentStats(exp["key"], exp["title"], exp.get("note", ""), arms))
    findings = paper_findings(experiments) if study.get("name") == "paper" else []
    return RunReport(
        study=study,
        meta=meta,
        experiments=experiments,
        findings=findings,
        done=sum(1 for t in trials if t.status == "done"),
        total=len(trials),
        wall_seconds=float(sum(t.wall_seconds or 0.0 for t in trials)),
        evaluations=n_evals,
        random_gaits=random_gaits,
    )


def write_report(
    run: str | Path, out_dir: str | Path | None = None, *, force: bool = False
) -> tuple[RunReport, Path]:
    """Compute the report of a run and write it (Markdown, CSV, JSON, PNG and SVG figures).

    The rule for outputs (:mod:`totter.outputs`) holds: no file written is the run's
    store, and a file that exists in ``out_dir`` is replaced only when it is the
    report's own (the default ``RUN/report`` folder, or a file that the ``report.json``
    there lists among the files a report wrote) or with ``force``.

    Args:
        run: The run directory (or its store file).
        out_dir: Where to write (default: ``RUN/report``).
        force: Replace files in ``out_dir`` that no report wrote.

    Returns:
        The report and the directory written.

    Raises:
        StoreError: For a missing, corrupt or incompatible store (nothing is written).
        OutputError: For a file the report would write that is its input or not its own
            (nothing is written).
    """
    from totter.outputs import Output, check_outputs

    report = build_report(run, check_integrity=True)
    run_path = Path(run)
    base = run_path if run_path.is_dir() else run_path.parent
    out = Path(out_dir) if out_dir is not None else base / "report"
    best = _best_trials(run)
    stems = {exp.key: f"experiment-{slug(exp.key)}" for exp in report.experiments}
    files = [f"{stem}{ext}" for stem in stems.values() for ext in (".png", ".svg", ".csv")]
    files += [_gait_name(arm) for arm in best]
    files += ["report.md", "tables.csv", REPORT_JSON]
    own = _report_files(out) if out_dir is not None else set(files)
    check_outputs(
        [Output("--out", out / name, own=name in own) for name in files],
        [("run store", Store.locate(run))],
        force=force,
    )
    out.mkdir(parents=True, exist_ok=True)
    figures = {}
    for exp in report.experiments:
        stem = out / stems[exp.key]
        plot_experiment(exp, stem)
        figures[exp.key] = stem.with_suffix(".png").name
        rows = table_rows(exp, report.study.get("name") == "paper")
        write_text(stem.with_suffix(".csv"), csv_table(rows))
    gaits = _export_gaits(best, out)
    write_text(out / "report.md", markdown(report, figures, gaits))
    write_text(out / "tables.csv", csv_text(report))
    full = report.table_json()
    full["findings"] = [f.__dict__ for f in report.findings]
    full["files"] = sorted(files)
    write_text(out / REPORT_JSON, json.dumps(full, indent=1) + "\n")
    return report, out


#: The report's JSON file; its ``files`` lists every file the report wrote beside it.
REPORT_JSON = "report.json"


def _report_files(out: Path) -> set[str]:
    """The files an earlier report wrote in ``out`` (by its ``report.json``), if any."""
    try:
        listed = json.loads((out / REPORT_JSON).read_text(encoding="utf-8")).get("files")
    except (OSError, ValueError, AttributeError):
        return set()
    if not isinstance(listed, list) or not all(isinstance(n, str) for n in listed):
        return set()
    return {*listed, REPORT_JSON}


def export_best_gaits(run: str | Path, out_dir: Path) -> dict[str, str]:
    """Write each arm's best gait as a gait file: of its trials' best gaits, the first in a race.

    A finished gait ranks by its finish time ahead of any that did not finish
    (:func:`totter.fitness.race_key`); the file still records its fitness.

    Returns:
        Arm name -> file name written (arms without a finished trial are left out).
    """
    return _export_gaits(_best_trials(run), out_dir)


def _gait_name(arm: str) -> str:
    return f"best-{slug(arm)}.json"


def _best_trials(run: str | Path) -> dict[str, Any]:
    """Each arm's best finished trial."""
    with Store.open(run) as store:
        trials = [t for t in store.trials() if t.status == "done" and t.summary]
    best: dict[str, Any] = {}
    for t in trials:
        cur = best.get(t.arm)
        if cur is None or trial_race_key(t.summary) < trial_race_key(cur.summary):
            best[t.arm] = t
    return best


def _export_gaits(best: dict[str, Any], out_dir: Path) -> dict[str, str]:
    """Write the best trials' gaits; arm name -> file name written."""
    from totter.gaits import get_representation, save_gait

    written = {}
    for arm, t in best.items():
        s = t.summary
        try:
            rep = get_representation(t.config["representation"])
            genome = rep.from_json(json.loads(s["best_genome"]))
        except (ValueError, KeyError, TypeError):
            continue
        name = _gait_name(arm)
        save_gait(
            out_dir / name,
            rep.name,
            genome,
            fitness=json_number(s["best_fitness"]),
            distance=json_number(s["best_distance"]),
            game_seconds=json_number(s["best_game_seconds"]),
            status=s["best_status"],
            arm=arm,
            trial=t.trial_index,
            seed=t.seed,
            max_updates=game_updates(t.config["time_limit_seconds"]),
        )
        written[arm] = name
    return written


def slug(text: str) -> str:
    """``text`` as a file name part (letters, digits, ``-`` and ``_``)."""
    return "".join(c if c.isalnum() or c in "-_" else "-" for c in text)


__all__ = [
    "PAPER_TABLES",
    "ArmStats",
    "ExperimentStats",
    "Finding",
    "RunReport",
    "build_report",
    "csv_text",
    "differences_note",
    "differences_text",
    "export_best_gaits",
    "findings_text",
    "markdown",
    "paper_findings",
    "plot_experiment",
    "welch",
    "write_report",
]
