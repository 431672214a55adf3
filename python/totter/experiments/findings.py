"""The paper's reference figures and qualitative findings, checked on a run.

:data:`PAPER_TABLES` holds the paper's Tables II-V; :func:`paper_findings` says whether
each of its qualitative findings holds on the measured figures, and
:func:`differences_text` lists the arms whose MBF differs markedly from the paper's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from totter.experiments.report_model import Finding, RunReport
from totter.experiments.statistics import ArmStats, ExperimentStats, fmt, welch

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


#: Significance level of every finding: a finding holds only when each comparison it
#: rests on has p below this.
ALPHA = 0.05

#: How the report states the rule (in the findings section).
RULE_TEXT = (
    f"A finding **holds** when the figures go the paper's way and every comparison behind "
    f"it is significant at alpha = {ALPHA:g}: Welch's t-test (two-sided) on the trials' "
    "final best fitness for a difference of MBF, a one-sided F-test of the variances for "
    "sigma_MBF. It is **not significant** when the figures go the paper's way without "
    "that, **does not hold** when they go the other way, and is **not judged** when an "
    "arm it needs has fewer than 2 trials (sigma_MBF is then n/a)."
)


def mean_p(a: ArmStats, b: ArmStats) -> float:
    """Welch's two-sided p of two arms' final best fitness (both with 2 trials or more).

    Two arms with no spread at all differ with certainty (p = 0) or not at all (p = 1).
    """
    if np.std(a.best) == 0 and np.std(b.best) == 0:
        return 0.0 if a.mbf != b.mbf else 1.0
    _, p = welch(a, b)
    return p if math.isfinite(p) else 1.0


def spread_p(low: ArmStats, high: ArmStats) -> float:
    """One-sided p of an F-test that ``low``'s final best fitness varies less than ``high``'s."""
    from scipy import stats

    var_low, var_high = float(np.var(low.best, ddof=1)), float(np.var(high.best, ddof=1))
    if var_high == 0:
        return 1.0
    return float(stats.f.cdf(var_low / var_high, low.trials - 1, high.trials - 1))


def judge(
    goes_the_papers_way: bool,
    comparisons: list[tuple[ArmStats, ArmStats]],
    p_value: Any = mean_p,
) -> tuple[str, str]:
    """The verdict of a finding and the p-values behind it, as text.

    Args:
        goes_the_papers_way: Whether the measured figures order the arms as the paper did.
        comparisons: The pairs of arms whose difference the finding rests on.
        p_value: ``p_value(a, b)`` of one pair (:func:`mean_p` or :func:`spread_p`).

    Returns:
        (verdict, figures): ``"holds"``, ``"not significant"``, ``"does not hold"`` or
        ``"not judged (N trials)"``, and the largest p of the comparisons (or why none).
    """
    few = min(a.trials for pair in comparisons for a in pair)
    if few < 2:
        trials = f"{few} trial" + ("" if few == 1 else "s")
        return f"not judged ({trials})", f"an arm has {trials}: no spread to judge by"
    ps = [p_value(a, b) for a, b in comparisons]
    worst = max(ps)
    text = f"largest p = {worst:.3f}, alpha = {ALPHA:g}"
    if not goes_the_papers_way:
        return "does not hold", text
    return ("holds" if worst < ALPHA else "not significant"), text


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
        verdict, why = judge(s.mbf > r.mbf, [(s, r)])
        out.append(
            Finding(claim, verdict, f"MBF Seeded-500 {fmt(s.mbf)} vs Random {fmt(r.mbf)} ({why})")
        )
    else:
        out.append(Finding(claim, "not measured", "arms missing"))

    claim = "Keystroke and Bitmask beat Keyup-Keydown and Bitmask-Duration (Exp. 1)"
    got = arms("1", "Keystroke", "Bitmask", "Keyup-Keydown", "Bitmask-Duration")
    if got:
        k, b, ku, bd = got
        holds = min(k.mbf, b.mbf) > max(ku.mbf, bd.mbf)
        verdict, why = judge(holds, [(x, y) for x in (k, b) for y in (ku, bd)])
        out.append(
            Finding(
                claim,
                verdict,
                f"MBF Keystroke {fmt(k.mbf)}, Bitmask {fmt(b.mbf)} vs Keyup-Keydown "
                f"{fmt(ku.mbf)}, Bitmask-Duration {fmt(bd.mbf)} ({why})",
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
        verdict, why = judge(worse and stalled, [(x, y) for x in (dr, drm) for y in (st, dm)])
        out.append(
            Finding(
                claim,
                verdict,
                f"MBF Static {fmt(st.mbf)}, Dynamic M {fmt(dm.mbf)}, Dynamic R "
                f"{fmt(dr.mbf)}, Dynamic R-M {fmt(drm.mbf)}; gain over the initial best: "
                + ", ".join(f"{k} {fmt(v)}" for k, v in gain.items())
                + f" ({why})",
            )
        )
    else:
        out.append(Finding(claim, "not measured", "arms missing"))

    claim = "The cellular GA has the lowest sigma_MBF among the seeded arms (Exp. 4)"
    got = arms("4", "SS-S", "Gen-S", "Cell-S")
    if got:
        ss, gen, cell = got
        holds = cell.sigma_mbf < min(ss.sigma_mbf, gen.sigma_mbf)
        verdict, why = judge(holds, [(cell, ss), (cell, gen)], spread_p)
        out.append(
            Finding(
                claim,
                verdict,
                f"sigma_MBF Cell-S {fmt(cell.sigma_mbf)} vs SS-S {fmt(ss.sigma_mbf)}, "
                f"Gen-S {fmt(gen.sigma_mbf)} (MBF {fmt(cell.mbf)}, {fmt(ss.mbf)}, "
                f"{fmt(gen.mbf)}; {why})",
            )
        )
    else:
        out.append(Finding(claim, "not measured", "arms missing"))

    claim = "Seeding helps whatever the GA: every -S arm beats its -R arm (Exp. 4)"
    got = arms("4", "SS-R", "SS-S", "Gen-R", "Gen-S", "Cell-R", "Cell-S")
    if got:
        pairs = [(got[i], got[i + 1]) for i in (0, 2, 4)]
        holds = all(s.mbf > r.mbf for r, s in pairs)
        verdict, why = judge(holds, [(s, r) for r, s in pairs])
        out.append(
            Finding(
                claim,
                verdict,
                "; ".join(f"{s.label} {fmt(s.mbf)} vs {r.label} {fmt(r.mbf)}" for r, s in pairs)
                + f" ({why})",
            )
        )
    else:
        out.append(Finding(claim, "not measured", "arms missing"))
    return out


def findings_text(findings: list[Finding]) -> str:
    """The findings checklist as Markdown: the rule of the verdicts, then one line each."""
    lines = [RULE_TEXT, ""]
    for f in findings:
        mark = {"holds": "[x]", "does not hold": "[ ]"}.get(f.verdict, "[-]")
        lines.append(f"- {mark} {f.claim}: **{f.verdict}**. {f.figures}")
    return "\n".join(lines) + "\n"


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
                    f"- Experiment {exp.key}, {a.label}: MBF {fmt(a.mbf)} here vs "
                    f"{p[0]:.2f} in the paper ({'higher' if gap > 0 else 'lower'} by "
                    f"{abs(gap):.2f}); initial-population best {fmt(init)} here"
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
        f"noise hid there. With {trials_text(report)} the sample is small: read the Welch "
        "p-values before the orderings.\n"
    )


def trials_text(report: RunReport) -> str:
    """The run's real trial count per arm, as the start of a sentence."""
    counts = sorted({a.trials for e in report.experiments for a in e.arms if a.trials})
    if not counts:
        return "no trials"
    if len(counts) == 1:
        n = counts[0]
        return f"{n} trial per arm" if n == 1 else f"{n} trials per arm"
    return f"{counts[0]} to {counts[-1]} trials per arm"
