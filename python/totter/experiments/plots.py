"""A run's figures: mean best fitness against fitness evaluations, with sigma bars."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from totter.atomic import atomic_path
from totter.experiments.statistics import ExperimentStats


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
