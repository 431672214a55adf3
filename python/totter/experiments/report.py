"""Reports of a run, computed from its store only (never from live objects).

For every experiment: the paper's table (MBF, MAF and sigma_MBF per arm at the end of the
budget) as Markdown and CSV; the paper's figure (mean best fitness against fitness
evaluations, with sigma bars) as PNG and SVG; and what the paper could not report: the
best gait's distance and game seconds, the share of trials whose best gait is still
standing at the time limit, a 95 % bootstrap interval of each MBF, and Welch's t-tests
between arms. For the paper's study, a checklist of the paper's qualitative findings with
the measured figures says whether each holds here.

Definitions (per arm, over its finished trials):
    MBF: mean over trials of the best fitness at the end of the budget.
    MAF: mean over trials of the population's mean fitness at the end of the budget.
    sigma_MBF: sample standard deviation (ddof = 1; 0 for a single trial) over trials of
        the best fitness at the end of the budget.
"""

from __future__ import annotations

import csv
import io
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from totter.atomic import atomic_path, write_text
from totter.experiments.store import Store

#: The paper's Tables II-V: experiment -> arm label -> (MBF, MAF, sigma_MBF).
PAPER_TABLES: dict[str, dict[str, tuple[float, float, float]]] = {
    "1": {
        "Keystroke": (43.90, 36.29, 1.83),
        "Keyup-Keydown": (1.0, 0.93, 0.0),
        "Bitmask": (34.92, 26.78, 20.42),
        "Bitmask-Duration": (1.32, 0.88, 0.72),
    },
    "2": {
        "Random": (1.04, 0.88, 0.09),
        "Seeded-50": (1.02, 0.90, 0.04),
        "Seeded-250": (1.0, 0.94, 0.01),
        "Seeded-500": (34.92, 26.78, 20.42),
        "Seeded-1000": (25.14, 18.24, 13.47),
    },
    "3": {
        "Static": (34.92, 26.78, 20.42),
        "Dynamic M": (31.73, 25.50, 14.04),
        "Dynamic R": (1.4, 0.51, 0.01),
        "Dynamic R-M": (1.0, 0.34, 0.02),
    },
    "4": {
        "SS-R": (1.04, 0.88, 0.09),
        "SS-S": (34.92, 26.78, 20.42),
        "Gen-R": (1.0, 0.87, 0.01),
        "Gen-S": (19.57, 14.67, 22.43),
        "Cell-R": (1.0, 0.44, 0.02),
        "Cell-S": (36.02, 7.48, 8.95),
    },
}

_BOOTSTRAP_SAMPLES = 2000


@dataclass
class ArmStats:
    """Statistics of one arm (as shown in one experiment).

    Attributes:
        label: The arm's label in the experiment (e.g. ``"Keystroke"``).
        arm: The arm's name in the study.
        trials: Finished trials.
        planned: Trials in the study.
        best: Best fitness at the end of each finished trial.
        mean: Population mean fitness at the end of each finished trial.
        initial_best: Best fitness of each trial's initial population.
        curves: (trials, evaluations) best fitness after each budget evaluation.
        best_distance: Distance of the arm's best gait (the best trial's best).
        best_game_seconds: Game seconds that run took.
        standing: Share of trials whose best gait is still standing at the time limit.
        finished: Share of trials whose best gait crossed the finish line.
    """

    label: str
    arm: str
    trials: int
    planned: int
    best: np.ndarray
    mean: np.ndarray
    initial_best: np.ndarray
    curves: np.ndarray
    best_distance: float
    best_game_seconds: float
    standing: float
    finished: float
    statuses: list[str] = field(default_factory=list)

    @property
    def mbf(self) -> float:
        """Mean best fitness."""
        return float(np.mean(self.best)) if self.trials else math.nan

    @property
    def maf(self) -> float:
        """Mean average fitness."""
        return float(np.mean(self.mean)) if self.trials else math.nan

    @property
    def sigma_mbf(self) -> float:
        """Sample standard deviation of the best fitness over trials."""
        if self.trials == 0:
            return math.nan
        return float(np.std(self.best, ddof=1)) if self.trials > 1 else 0.0

    def bootstrap_ci(self, level: float = 0.95, seed: int = 0) -> tuple[float, float]:
        """Percentile bootstrap interval of the MBF (deterministic for a given seed)."""
        if self.trials == 0:
            return math.nan, math.nan
        rng = np.random.default_rng(seed)
        idx = rng.integers(0, self.trials, size=(_BOOTSTRAP_SAMPLES, self.trials))
        means = self.best[idx].mean(axis=1)
        lo, hi = np.quantile(means, [(1 - level) / 2, 1 - (1 - level) / 2])
        return float(lo), float(hi)


@dataclass
class ExperimentStats:
    """One experiment's arms.

    Attributes:
        key: The experiment's key (``"1"`` ...).
        title: Its title.
        note: Its note (which paper table it reproduces).
        arms: Arm statistics in table order.
    """

    key: str
    title: str
    note: str
    arms: list[ArmStats]

    def arm(self, label: str) -> ArmStats | None:
        """The arm with this label, if present."""
        for a in self.arms:
            if a.label == label:
                return a
        return None


@dataclass
class Finding:
    """One of the paper's qualitative findings, checked on the run.

    Attributes:
        claim: The paper's claim.
        verdict: ``"holds"``, ``"does not hold"`` or ``"not measured"``.
        figures: The measured figures behind the verdict.
    """

    claim: str
    verdict: str
    figures: str


@dataclass
class RunReport:
    """Everything the report shows, computed from a store.

    Attributes:
        study: The stored study dict.
        meta: The store's meta (versions).
        experiments: Per experiment statistics.
        findings: The paper's findings checklist (empty for other studies).
        done: Finished trials.
        total: Trials in the study.
        wall_seconds: Sum of the trials' wall time.
        evaluations: Evaluations stored (both phases).
        random_gaits: Per representation, outcomes of the random gaits of the seeding
            pools (20 s limit): count, share fallen, share reaching 1 m and 10 m, median
            and best distance.
    """

    study: dict[str, Any]
    meta: dict[str, str]
    experiments: list[ExperimentStats]
    findings: list[Finding]
    done: int
    total: int
    wall_seconds: float
    evaluations: int
    random_gaits: dict[str, dict[str, float]] = field(default_factory=dict)

    def table_json(self) -> dict[str, Any]:
        """``{"experiments": {KEY: {LABEL: {"MBF", "MAF", "sigma_MBF"}}}}`` (NaN -> null)."""
        return {
            "experiments": {
                e.key: {
                    a.label: {
                        "MBF": _num(a.mbf),
                        "MAF": _num(a.maf),
                        "sigma_MBF": _num(a.sigma_mbf),
                    }
                    for a in e.arms
                }
                for e in self.experiments
            }
        }


def _num(x: float) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), 6)


def _fmt(x: float, digits: int = 2) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


# --------------------------------------------------------------------------- gathering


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
                stats_cache[arm] = _arm_numbers(rows, curves)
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


def _arm_numbers(rows: list[Any], curves: dict[int, np.ndarray]) -> tuple:
    if not rows:
        empty = np.zeros(0)
        return empty, empty, empty, np.zeros((0, 0)), math.nan, math.nan, math.nan, math.nan, []
    s = [r.summary for r in rows]
    best = np.array([x["best_fitness"] for x in s], dtype=np.float64)
    mean = np.array([x["mean_fitness"] for x in s], dtype=np.float64)
    init = np.array([x["initial_best_fitness"] for x in s], dtype=np.float64)
    length = min(len(curves[r.id]) for r in rows)
    curve = np.stack([curves[r.id][:length] for r in rows]) if length else np.zeros((len(rows), 0))
    top = int(np.argmax(best))
    statuses = [str(x["best_status"]) for x in s]
    standing = float(np.mean([st == "timeout" for st in statuses]))
    finished = float(np.mean([st == "finished" for st in statuses]))
    return (
        best,
        mean,
        init,
        curve,
        float(s[top]["best_distance"]),
        float(s[top]["best_game_seconds"]),
        standing,
        finished,
        statuses,
    )


# --------------------------------------------------------------------------- statistics


def welch(a: ArmStats, b: ArmStats) -> tuple[float, float]:
    """Welch's t statistic and two-sided p-value of the arms' final best fitness.

    Returns NaNs when either arm has fewer than two trials or both have zero variance.
    """
    from scipy import stats

    if a.trials < 2 or b.trials < 2:
        return math.nan, math.nan
    if np.std(a.best) == 0 and np.std(b.best) == 0:
        return math.nan, math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # near-identical samples
        res = stats.ttest_ind(a.best, b.best, equal_var=False)
    return float(res.statistic), float(res.pvalue)


def _p(a: ArmStats | None, b: ArmStats | None) -> str:
    if a is None or b is None:
        return "p n/a"
    _, p = welch(a, b)
    return "Welch p n/a" if not math.isfinite(p) else f"Welch p = {p:.3f}"


def paper_findings(experiments: list[ExperimentStats]) -> list[Finding]:
    """Check the paper's qualitative findings against the measured figures."""
    exps = {e.key: e for e in experiments}
    out: list[Finding] = []

    def arms(key: str, *labels: str) -> list[ArmStats] | None:
        e = exps.get(key)
        if e is None:
            return None
        found = [e.arm(label) for label in labels]
        if any(a is None or a.trials == 0 for a in found):
            return None
        return found  # type: ignore[return-value]

    claim = "Seeding with M = 500 beats random initialisation (Exp. 2)"
    got = arms("2", "Seeded-500", "Random")
    if got:
        s, r = got
        out.append(
            Finding(
                claim,
                "holds" if s.mbf > r.mbf else "does not hold",
                f"MBF Seeded-500 {_fmt(s.mbf)} vs Random {_fmt(r.mbf)} ({_p(s, r)})",
            )
        )
    else:
        out.append(Finding(claim, "not measured", "arms missing"))

    claim = "Keystroke and Bitmask beat Keyup-Keydown and Bitmask-Duration (Exp. 1)"
    got = arms("1", "Keystroke", "Bitmask", "Keyup-Keydown", "Bitmask-Duration")
    if got:
        k, b, ku, bd = got
        holds = min(k.mbf, b.mbf) > max(ku.mbf, bd.mbf)
        out.append(
            Finding(
                claim,
                "holds" if holds else "does not hold",
                f"MBF Keystroke {_fmt(k.mbf)}, Bitmask {_fmt(b.mbf)} vs Keyup-Keydown "
                f"{_fmt(ku.mbf)}, Bitmask-Duration {_fmt(bd.mbf)}",
            )
        )
    else:
        out.append(Finding(claim, "not measured", "arms missing"))

    claim = (
        "Dynamic replacement fails (Exp. 3): Dynamic R and Dynamic R-M end below Static and "
        "Dynamic M, having gained less than half as much over their initial best as Static"
    )
    got = arms("3", "Static", "Dynamic M", "Dynamic R", "Dynamic R-M")
    if got:
        st, dm, dr, drm = got
        gain = {a.label: a.mbf - float(np.mean(a.initial_best)) for a in got}
        worse = max(dr.mbf, drm.mbf) < min(st.mbf, dm.mbf)
        stalled = max(gain["Dynamic R"], gain["Dynamic R-M"]) < 0.5 * gain["Static"]
        out.append(
            Finding(
                claim,
                "holds" if worse and stalled else "does not hold",
                f"MBF Static {_fmt(st.mbf)}, Dynamic M {_fmt(dm.mbf)}, Dynamic R "
                f"{_fmt(dr.mbf)}, Dynamic R-M {_fmt(drm.mbf)}; gain over the initial best: "
                + ", ".join(f"{k} {_fmt(v)}" for k, v in gain.items())
                + f" ({_p(dr, st)} Dynamic R vs Static)",
            )
        )
    else:
        out.append(Finding(claim, "not measured", "arms missing"))

    claim = "The cellular GA has the lowest sigma_MBF among the seeded arms (Exp. 4)"
    got = arms("4", "SS-S", "Gen-S", "Cell-S")
    if got:
        ss, gen, cell = got
        holds = cell.sigma_mbf < min(ss.sigma_mbf, gen.sigma_mbf)
        out.append(
            Finding(
                claim,
                "holds" if holds else "does not hold",
                f"sigma_MBF Cell-S {_fmt(cell.sigma_mbf)} vs SS-S {_fmt(ss.sigma_mbf)}, "
                f"Gen-S {_fmt(gen.sigma_mbf)} (MBF {_fmt(cell.mbf)}, {_fmt(ss.mbf)}, "
                f"{_fmt(gen.mbf)})",
            )
        )
    else:
        out.append(Finding(claim, "not measured", "arms missing"))

    claim = "Seeding helps whatever the GA: every -S arm beats its -R arm (Exp. 4)"
    got = arms("4", "SS-R", "SS-S", "Gen-R", "Gen-S", "Cell-R", "Cell-S")
    if got:
        pairs = [(got[i], got[i + 1]) for i in (0, 2, 4)]
        holds = all(s.mbf > r.mbf for r, s in pairs)
        out.append(
            Finding(
                claim,
                "holds" if holds else "does not hold",
                "; ".join(f"{s.label} {_fmt(s.mbf)} vs {r.label} {_fmt(r.mbf)}" for r, s in pairs),
            )
        )
    else:
        out.append(Finding(claim, "not measured", "arms missing"))
    return out


# --------------------------------------------------------------------------- output


def _table_rows(exp: ExperimentStats, paper: bool) -> list[dict[str, Any]]:
    rows = []
    ref = PAPER_TABLES.get(exp.key, {}) if paper else {}
    for a in exp.arms:
        lo, hi = a.bootstrap_ci()
        row: dict[str, Any] = {
            "arm": a.label,
            "trials": f"{a.trials}/{a.planned}",
            "MBF": _fmt(a.mbf),
            "MAF": _fmt(a.maf),
            "sigma_MBF": _fmt(a.sigma_mbf),
            "MBF 95% CI": f"[{_fmt(lo)}, {_fmt(hi)}]",
            "initial best": _fmt(float(np.mean(a.initial_best)) if a.trials else math.nan),
            "best gait's distance (m)": _fmt(a.best_distance),
            "its game s": _fmt(a.best_game_seconds, 1),
            "standing at limit": _fmt(a.standing * 100, 0) + " %" if a.trials else "n/a",
            "finished": _fmt(a.finished * 100, 0) + " %" if a.trials else "n/a",
        }
        if paper:
            p = ref.get(a.label)
            row["paper MBF / MAF / sigma"] = f"{p[0]:.2f} / {p[1]:.2f} / {p[2]:.2f}" if p else "n/a"
        rows.append(row)
    return rows


def _markdown_table(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return "(no arms)\n"
    cols = list(rows[0])
    out = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    out += ["| " + " | ".join(str(r[c]) for c in cols) + " |" for r in rows]
    return "\n".join(out) + "\n"


def _welch_table(exp: ExperimentStats) -> str:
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
        f"stored; {report.wall_seconds:.1f} s of trial wall time."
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
        "of the best fitness over trials. 'Standing at limit': share of trials whose best "
        "gait is still up when the time limit ends its run."
    )
    for exp in report.experiments:
        out += [
            "",
            f"## Experiment {exp.key}: {exp.title}" + (f" ({exp.note})" if exp.note else ""),
        ]
        out += ["", _markdown_table(_table_rows(exp, paper))]
        w = _welch_table(exp)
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
        out += ["", "## Best gaits (replay with `totter replay FILE --gif run.gif`)", ""]
        out += [f"- {arm}: `{name}`" for arm, name in gaits.items()]
    if report.random_gaits:
        out += ["", "## Random gaits in this simulation (the seeding pools, 20 s limit)", ""]
        out += [
            "| representation | gaits | fallen | reach 1 m | reach 10 m | median m | best m |",
            "|---|---|---|---|---|---|---|",
        ]
        for rep, g in report.random_gaits.items():
            out.append(
                f"| {rep} | {int(g['n'])} | {_fmt(100 * g['fallen'], 0)} % | "
                f"{_fmt(100 * g['reach_1m'], 0)} % | {_fmt(100 * g['reach_10m'], 1)} % | "
                f"{_fmt(g['median'])} | {_fmt(g['best'])} |"
            )
    return "\n".join(out).rstrip() + "\n"


def differences_text(report: RunReport) -> str:
    """Markdown lines for the arms whose MBF differs markedly from the paper's table.

    Markedly: by more than 5 fitness points and more than a quarter of the paper's MBF.
    Each line gives both figures and our initial-population best, which shows how much of
    the final figure the GA added.
    """
    lines = []
    for exp in report.experiments:
        ref = PAPER_TABLES.get(exp.key, {})
        for a in exp.arms:
            p = ref.get(a.label)
            if p is None or a.trials == 0:
                continue
            gap = a.mbf - p[0]
            if abs(gap) > max(5.0, 0.25 * p[0]):
                init = float(np.mean(a.initial_best))
                lines.append(
                    f"- Experiment {exp.key}, {a.label}: MBF {_fmt(a.mbf)} here vs "
                    f"{p[0]:.2f} in the paper ({'higher' if gap > 0 else 'lower'} by "
                    f"{abs(gap):.2f}); initial-population best {_fmt(init)} here"
                )
    return "\n".join(lines) + ("\n" if lines else "")


def differences_note(report: RunReport) -> str:
    """A paragraph reading the differences with the run's own figures (paper study only)."""
    rnd = [
        a
        for e in report.experiments
        for a in e.arms
        if a.label in ("Random", "SS-R", "Gen-R", "Cell-R") and a.trials
    ]
    pools = report.random_gaits
    n = sum(g["n"] for g in pools.values())
    if not rnd or n == 0:
        return ""
    up = sum(g["n"] * (1 - g["fallen"]) for g in pools.values()) / n
    one = sum(g["n"] * g["reach_1m"] for g in pools.values()) / n
    init = float(np.mean([np.mean(a.initial_best) for a in rnd]))
    final = float(np.mean([a.mbf for a in rnd]))
    return (
        "\nReading the differences. In the paper, random and weakly seeded populations "
        "never got past about 1 m (MBF near 1), and seeding with M = 500 was what made "
        f"evolution start. Here the randomly initialised arms start from an initial best of "
        f"{init:.2f} on average and end at {final:.2f}: in this simulation "
        f"{100 * up:.0f} % of random gaits are still up after 20 s and {100 * one:.0f} % "
        "reach 1 m, and a gait that shuffles past 10 m within the 45 s limit collects the "
        "speed bonus (fitness at least 23.3), so selection has a foothold from the first "
        "generation whatever the initialisation. The paper's evaluations were also real-time "
        "browser runs, whose outcome for one gait may vary from run to run, while every "
        "evaluation here is deterministic; that may let weak signals be selected here that "
        "noise hid there. Five trials per arm are few: read the Welch p-values before the "
        "orderings.\n"
    )


def findings_text(findings: list[Finding]) -> str:
    """The findings checklist as Markdown lines."""
    lines = []
    for f in findings:
        mark = {"holds": "[x]", "does not hold": "[ ]"}.get(f.verdict, "[-]")
        lines.append(f"- {mark} {f.claim}: **{f.verdict}**. {f.figures}")
    return "\n".join(lines) + "\n"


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


def plot_experiment(exp: ExperimentStats, stem: Path, bars: int = 10) -> list[Path]:
    """Draw MBF vs evaluations with sigma bars; write ``stem``.png and ``stem``.svg."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    plotted = 0
    for k, a in enumerate(exp.arms):
        if a.trials == 0 or a.curves.shape[1] == 0:
            continue
        mean = a.curves.mean(axis=0)
        sd = a.curves.std(axis=0, ddof=1) if a.trials > 1 else np.zeros_like(mean)
        x = np.arange(1, mean.size + 1)
        (line,) = ax.plot(x, mean, label=a.label, linewidth=1.6)
        step = max(1, mean.size // bars)
        idx = np.arange(step - 1 - (k * step // (2 * len(exp.arms))) % step, mean.size, step)
        idx = idx[idx >= 0]
        ax.errorbar(
            x[idx],
            mean[idx],
            yerr=sd[idx],
            fmt="none",
            ecolor=line.get_color(),
            capsize=3,
            linewidth=1,
        )
        plotted += 1
    ax.set_xlabel("fitness evaluations")
    ax.set_ylabel("mean best fitness (MBF)")
    ax.set_title(f"Experiment {exp.key}: {exp.title}")
    ax.grid(True, alpha=0.3)
    if plotted:
        ax.legend(loc="best", fontsize="small")
    else:
        ax.text(0.5, 0.5, "no finished trials", ha="center", va="center", transform=ax.transAxes)
    fig.tight_layout()
    paths = []
    for ext in ("png", "svg"):
        p = stem.with_suffix(f".{ext}")
        with atomic_path(p) as tmp:
            fig.savefig(tmp, format=ext)
        paths.append(p)
    return paths


def write_report(run: str | Path, out_dir: str | Path | None = None) -> tuple[RunReport, Path]:
    """Compute the report of a run and write it (Markdown, CSV, JSON, PNG and SVG figures).

    Args:
        run: The run directory (or its store file).
        out_dir: Where to write (default: ``RUN/report``).

    Returns:
        The report and the directory written.

    Raises:
        StoreError: For a missing, corrupt or incompatible store (nothing is written).
    """
    report = build_report(run, check_integrity=True)
    run_path = Path(run)
    base = run_path if run_path.is_dir() else run_path.parent
    out = Path(out_dir) if out_dir is not None else base / "report"
    out.mkdir(parents=True, exist_ok=True)
    figures = {}
    for exp in report.experiments:
        stem = out / f"experiment-{_slug(exp.key)}"
        plot_experiment(exp, stem)
        figures[exp.key] = stem.with_suffix(".png").name
        rows = _table_rows(exp, report.study.get("name") == "paper")
        buf = io.StringIO()
        if rows:
            w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
            w.writeheader()
            w.writerows(rows)
        write_text(stem.with_suffix(".csv"), buf.getvalue())
    gaits = export_best_gaits(run, out)
    write_text(out / "report.md", markdown(report, figures, gaits))
    write_text(out / "tables.csv", csv_text(report))
    full = report.table_json()
    full["findings"] = [f.__dict__ for f in report.findings]
    write_text(out / "report.json", json.dumps(full, indent=1) + "\n")
    return report, out


def export_best_gaits(run: str | Path, out_dir: Path) -> dict[str, str]:
    """Write each arm's best gait (its best trial's best genome) as a gait file.

    Returns:
        Arm name -> file name written (arms without a finished trial are left out).
    """
    from totter.gaits import get_representation, save_gait

    with Store.open(run) as store:
        trials = [t for t in store.trials() if t.status == "done" and t.summary]
    best: dict[str, Any] = {}
    for t in trials:
        cur = best.get(t.arm)
        if cur is None or t.summary["best_fitness"] > cur.summary["best_fitness"]:
            best[t.arm] = t
    written = {}
    for arm, t in best.items():
        s = t.summary
        try:
            rep = get_representation(t.config["representation"])
            genome = rep.from_json(json.loads(s["best_genome"]))
        except (ValueError, KeyError, TypeError):
            continue
        name = f"best-{_slug(arm)}.json"
        save_gait(
            out_dir / name,
            rep.name,
            genome,
            fitness=_num(s["best_fitness"]),
            distance=_num(s["best_distance"]),
            game_seconds=_num(s["best_game_seconds"]),
            status=s["best_status"],
            arm=arm,
            trial=t.trial_index,
            seed=t.seed,
            max_updates=round(t.config["time_limit_seconds"] * 30),
        )
        written[arm] = name
    return written


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "-" for c in text)
