"""A run's report as text: Markdown tables and the whole Markdown report, and CSV."""

from __future__ import annotations

import csv
import io
import math
from typing import Any

import numpy as np

from totter.experiments.findings import (
    PAPER_TABLES,
    differences_note,
    differences_text,
    findings_text,
    trials_text,
)
from totter.experiments.report_model import RunReport
from totter.experiments.statistics import ExperimentStats, fmt, welch


def table_rows(exp: ExperimentStats, paper: bool) -> list[dict[str, Any]]:
    """One experiment's table: a row of formatted figures per arm (with the paper's)."""
    rows = []
    ref = PAPER_TABLES.get(exp.key, {}) if paper else {}
    for a in exp.arms:
        lo, hi = a.bootstrap_ci()
        row: dict[str, Any] = {
            "arm": a.label,
            "trials": f"{a.trials}/{a.planned}",
            "MBF": fmt(a.mbf),
            "MAF": fmt(a.maf),
            "sigma_MBF": fmt(a.sigma_mbf),
            "MBF 95% CI": f"[{fmt(lo)}, {fmt(hi)}]",
            "initial best": fmt(float(np.mean(a.initial_best)) if a.trials else math.nan),
            "best gait's distance (m)": fmt(a.best_distance),
            "its game s": fmt(a.best_game_seconds, 1),
            "standing at limit": fmt(a.standing * 100, 0) + " %" if a.trials else "n/a",
            "finished": fmt(a.finished * 100, 0) + " %" if a.trials else "n/a",
        }
        if paper:
            p = ref.get(a.label)
            row["paper MBF / MAF / sigma"] = f"{p[0]:.2f} / {p[1]:.2f} / {p[2]:.2f}" if p else "n/a"
        rows.append(row)
    return rows


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """Rows as a Markdown table (their keys as its header)."""
    if not rows:
        return "(no arms)\n"
    cols = list(rows[0])
    out = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    out += ["| " + " | ".join(str(r[c]) for c in cols) + " |" for r in rows]
    return "\n".join(out) + "\n"


def welch_table(exp: ExperimentStats) -> str:
    """Welch p-values between every two arms with trials, as a Markdown table."""
    arms = [a for a in exp.arms if a.trials]
    if len(arms) < 2:
        return ""
    lines = [
        "| Welch p (final best fitness) | " + " | ".join(a.label for a in arms) + " |",
        "|---" * (len(arms) + 1) + "|",
    ]
    for a in arms:
        cells = []
        for b in arms:
            if a is b:
                cells.append("-")
            else:
                _, p = welch(a, b)
                cells.append("n/a" if not math.isfinite(p) else f"{p:.3f}")
        lines.append(f"| {a.label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def markdown(
    report: RunReport,
    figures: dict[str, str] | None = None,
    gaits: dict[str, str] | None = None,
) -> str:
    """The whole report as Markdown (with links to figures and best-gait files if given)."""
    paper = report.study.get("name") == "paper"
    out = [f"# Report: {report.study.get('title', report.study.get('name', 'run'))}", ""]
    out.append(
        f"Game version {report.meta.get('game_version')}, code {report.meta.get('code_version')}; "
        f"{report.done}/{report.total} trials finished; {report.evaluations} evaluations "
        f"stored; {report.wall_seconds:.1f} s of trial wall time. "
        f"{trials_text(report)} finished."
    )
    if report.done < report.total:
        out.append("")
        out.append(
            "**Incomplete run**: the tables use the finished trials only "
            "(finish it with `totter experiment resume RUN`)."
        )
    out.append("")
    out.append(
        "MBF: mean over trials of the best fitness at the end of the budget; MAF: mean over "
        "trials of the population's mean fitness then; sigma_MBF: sample standard deviation "
        "of the best fitness over trials (n/a with fewer than 2 trials). An arm's best gait "
        "is the first of its trials' best gaits in a race: a finish by its finish time, "
        "ahead of any gait that did not finish (then by distance), whatever their fitness. "
        "'Standing at limit': share of trials whose best gait is still up when the time "
        "limit ends its run."
    )
    for exp in report.experiments:
        out += [
            "",
            f"## Experiment {exp.key}: {exp.title}" + (f" ({exp.note})" if exp.note else ""),
        ]
        out += ["", markdown_table(table_rows(exp, paper))]
        w = welch_table(exp)
        if w:
            out += [w]
        if figures and exp.key in figures:
            out += [f"![Experiment {exp.key}]({figures[exp.key]})", ""]
    if report.findings:
        out += ["", "## The paper's findings, checked", ""]
        out += [findings_text(report.findings)]
    if paper:
        diff = differences_text(report)
        if diff:
            out += ["", "## Where our figures differ from the paper's tables", "", diff]
            note = differences_note(report)
            if note:
                out += [note]
    if gaits:
        out += ["", "## Best gaits (replay with `totter replay FILE --video run.gif`)", ""]
        out += [f"- {arm}: `{name}`" for arm, name in gaits.items()]
    if report.random_gaits:
        out += ["", "## Random gaits in this simulation (the seeding pools, 20 s limit)", ""]
        out += [
            "| representation | gaits | fallen | reach 1 m | reach 10 m | median m | best m |",
            "|---|---|---|---|---|---|---|",
        ]
        for rep, g in report.random_gaits.items():
            out.append(
                f"| {rep} | {int(g['n'])} | {fmt(100 * g['fallen'], 0)} % | "
                f"{fmt(100 * g['reach_1m'], 0)} % | {fmt(100 * g['reach_10m'], 1)} % | "
                f"{fmt(g['median'])} | {fmt(g['best'])} |"
            )
    return "\n".join(out).rstrip() + "\n"


def csv_text(report: RunReport) -> str:
    """All experiments' tables as one CSV (raw numbers, one row per experiment arm)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        [
            "experiment",
            "arm",
            "arm_name",
            "trials",
            "MBF",
            "MAF",
            "sigma_MBF",
            "MBF_ci_low",
            "MBF_ci_high",
            "initial_best_mean",
            "best_distance",
            "best_game_seconds",
            "standing_share",
            "finished_share",
        ]
    )
    for exp in report.experiments:
        for a in exp.arms:
            lo, hi = a.bootstrap_ci()
            init = float(np.mean(a.initial_best)) if a.trials else math.nan
            w.writerow(
                [
                    exp.key,
                    a.label,
                    a.arm,
                    a.trials,
                    *(
                        "" if not math.isfinite(v) else repr(round(v, 6))
                        for v in (
                            a.mbf,
                            a.maf,
                            a.sigma_mbf,
                            lo,
                            hi,
                            init,
                            a.best_distance,
                            a.best_game_seconds,
                            a.standing,
                            a.finished,
                        )
                    ),
                ]
            )
    return buf.getvalue()


def csv_table(rows: list[dict[str, Any]]) -> str:
    """Rows of one table as CSV, with a header of their keys (empty without rows)."""
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return buf.getvalue()
