"""How finish time scales with search: the beam at growing widths, on several seeds.

Usage::

    python benchmarks/scaling.py [--widths 32,64,128,256,512,1024] [--seeds 1,2,3]
                                 [--budget 400000000] [--first] [--dir DIR]
                                 [--plot scaling.png] [--json] [--quick]

Every (width, seed) is one ``totter sprint`` search with the default beam at that width
(``width`` and ``early_width`` both), run to its first finish and then, anytime, polished
until ``--budget`` engine updates in all (``--first``: stop at the first finish, the budget
only a cap). Engine updates are the same on any machine; wall time is this machine's.

It prints a table (width, seed, engine updates, wall time, first finish and what it cost,
best finish) and a fit of the first finishes against the updates they cost: the game
seconds each doubling of the search buys, and so what the next second costs. The plot
(``--plot``) draws each search's best finish against engine updates, one colour per
width, one line per seed, with the human record for scale.

``--dir`` keeps each search in its own run directory (``w{width}-s{seed}``), so an
interrupted benchmark resumes where it stopped and a finished search is not run again;
without it the searches run in a temporary directory. ``--quick`` is a smoke test: tiny
widths and budget, each search given the first 40 game seconds of the best run so that it
finishes within a few steps (its figures mean nothing).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

from totter.units import HUMAN_RECORD_SECONDS, UPDATES_PER_SECOND

#: The run whose first seconds give ``--quick`` searches a head start.
BEST_RUN = Path(__file__).resolve().parent / "runs" / "best-run.json"
#: Game seconds of :data:`BEST_RUN` a ``--quick`` search starts from.
QUICK_START_SECONDS = 40


@dataclass
class Row:
    """One width on one seed.

    Attributes:
        width: Games the beam keeps per step.
        seed: The search's seed.
        engine_updates: Engine updates the search played in all.
        wall_seconds: Wall time of the search here (summed over resumes).
        first_finish_seconds: Its first finish (game s), None if it did not finish.
        first_finish_updates: Engine updates played by its first finish.
        best_finish_seconds: Its best finish at the end of the budget.
        curve: Each faster run as found: (engine updates, finish game seconds).
    """

    width: int
    seed: int
    engine_updates: int
    wall_seconds: float
    first_finish_seconds: float | None
    first_finish_updates: int | None
    best_finish_seconds: float | None
    curve: list[tuple[int, float]]


def search_row(
    width: int, seed: int, budget: int, first: bool, run_dir: Path, start_keys: tuple[int, ...] = ()
) -> Row:
    """The beam ``width`` wide on ``seed``, searched in ``run_dir`` (resumed if there).

    ``start_keys`` are played from spawn before the search (the smoke test's head start).
    """
    from totter.search import BeamConfig, SearchConfig, run_search

    config = SearchConfig(
        seed=seed,
        start_keys=start_keys,
        params=BeamConfig(width=width, early_width=width),
        minutes=1e6,  # the engine-update budget decides, the same on any machine
        max_engine_updates=budget,
        first=first,
    )
    result = run_search(config, run_dir)
    curve = [(int(i["engine_updates"]), float(i["finish_seconds"])) for i in result.improvements]
    return Row(
        width=width,
        seed=seed,
        engine_updates=result.engine_updates,
        wall_seconds=result.wall_seconds,
        first_finish_seconds=curve[0][1] if curve else None,
        first_finish_updates=curve[0][0] if curve else None,
        best_finish_seconds=curve[-1][1] if curve else None,
        curve=curve,
    )


def doubling_fit(rows: list[Row]) -> tuple[float, float] | None:
    """Least squares of first finish on log2(updates): (seconds at 1 M updates, per doubling).

    The slope is negative when a wider search finishes sooner. None with fewer than two
    distinct widths that finished.
    """
    points = [
        (math.log2(r.first_finish_updates / 1e6), r.first_finish_seconds)
        for r in rows
        if r.first_finish_seconds is not None and r.first_finish_updates
    ]
    if len({r.width for r in rows if r.first_finish_seconds is not None}) < 2:
        return None
    xs, ys = zip(*points, strict=True)
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sxx
    return my - slope * mx, slope


def _cell(value: float | None, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def print_table(rows: list[Row]) -> None:
    """The rows, each width's median, and the doubling fit."""
    print(
        f"{'width':>6} {'seed':>4} {'engine updates':>15} {'wall s':>8} "
        f"{'first finish':>12} {'its updates':>13} {'best finish':>11}"
    )
    for r in rows:
        print(
            f"{r.width:>6} {r.seed:>4} {r.engine_updates:>15,} {r.wall_seconds:>8.1f} "
            f"{_cell(r.first_finish_seconds, '.2f'):>12} "
            f"{_cell(r.first_finish_updates, ',d'):>13} {_cell(r.best_finish_seconds, '.2f'):>11}"
        )
    for width in dict.fromkeys(r.width for r in rows):
        mine = [r for r in rows if r.width == width]
        firsts = [r.first_finish_seconds for r in mine if r.first_finish_seconds is not None]
        bests = [r.best_finish_seconds for r in mine if r.best_finish_seconds is not None]
        cost = [r.first_finish_updates for r in mine if r.first_finish_updates is not None]
        if not firsts:
            print(f"width {width}: no first finish on {len(mine)} seeds")
            continue
        print(
            f"width {width}: first finish median {statistics.median(firsts):.2f} s "
            f"(worst {max(firsts):.2f}) after {statistics.median(cost) / 1e6:.1f} M updates; "
            f"best median {statistics.median(bests):.2f} s; "
            f"finished on {len(firsts)}/{len(mine)} seeds"
        )
    fit = doubling_fit(rows)
    if fit is not None:
        at_1m, per_doubling = fit
        line = f"fit: first finish = {at_1m:.2f} s {per_doubling:+.2f} s per doubling of updates"
        if per_doubling < 0:
            line += f"; one game second faster costs {2 ** (-1 / per_doubling):.2f}x the updates"
        print(line)
    print(f"human world record: {HUMAN_RECORD_SECONDS} s")


def plot(rows: list[Row], path: Path) -> None:
    """Best finish against engine updates: one colour per width, one line per seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5), dpi=110)
    widths = list(dict.fromkeys(r.width for r in rows))
    colours = plt.get_cmap("viridis")
    styles = ["-", "--", ":", "-."]
    seeds = list(dict.fromkeys(r.seed for r in rows))
    for k, width in enumerate(widths):
        colour = colours(k / max(len(widths) - 1, 1))
        for r in (r for r in rows if r.width == width and r.curve):
            xs = [u for u, _ in r.curve] + [r.engine_updates]
            ys = [s for _, s in r.curve] + [r.curve[-1][1]]
            first = r.seed == next(x.seed for x in rows if x.width == width and x.curve)
            ax.step(
                xs,
                ys,
                where="post",
                color=colour,
                linestyle=styles[seeds.index(r.seed) % len(styles)],
                label=f"width {width}" if first else None,
            )
            ax.plot(xs[0], ys[0], "o", color=colour, markersize=4)
    ax.axhline(HUMAN_RECORD_SECONDS, color="grey", linewidth=1)
    ax.annotate(
        f"human record {HUMAN_RECORD_SECONDS} s",
        (0.01, HUMAN_RECORD_SECONDS),
        xycoords=("axes fraction", "data"),
        va="bottom",
        fontsize=8,
        color="grey",
    )
    ax.set_xscale("log")
    ax.set_xlabel("engine updates played (first finish: dot)")
    ax.set_ylabel("best finish (game s)")
    ax.set_title("Beam search: finish time against search (line style: seed)")
    if any(r.curve for r in rows):
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _whole_list(text: str, name: str, ap: argparse.ArgumentParser, lowest: int) -> list[int]:
    try:
        values = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        ap.error(f"--{name} must be comma-separated whole numbers, got {text!r}")
    if not values or min(values) < lowest:
        ap.error(f"--{name} must list whole numbers of {lowest} or more, got {text!r}")
    return values


def main(argv: list[str] | None = None) -> int:
    """Runs every (width, seed), then prints the table and writes the plot."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--widths", default="32,64,128,256,512,1024", help="beam widths")
    ap.add_argument("--seeds", default="1,2,3", help="comma-separated seeds")
    ap.add_argument(
        "--budget", type=int, default=400_000_000, help="engine updates per search in all"
    )
    ap.add_argument("--first", action="store_true", help="stop each search at its first finish")
    ap.add_argument("--dir", type=Path, default=None, help="keep (and resume) the searches here")
    ap.add_argument("--plot", type=Path, default=Path("scaling.png"), help="the plot's file")
    ap.add_argument("--json", action="store_true", help="end with one JSON line")
    ap.add_argument("--quick", action="store_true", help="tiny widths and budget (a smoke test)")
    args = ap.parse_args(argv)
    widths = [4, 8] if args.quick else _whole_list(args.widths, "widths", ap, 1)
    seeds = _whole_list(args.seeds, "seeds", ap, 0)
    budget = 250_000 if args.quick else args.budget
    if not 1 <= budget <= 10**15:
        ap.error(f"--budget must be a whole number of engine updates in 1..1e15, got {budget}")
    if args.plot.suffix.lower() not in {".png", ".svg", ".pdf"}:
        ap.error(f"--plot must end in .png, .svg or .pdf, got {args.plot}")
    start_keys: tuple[int, ...] = ()
    if args.quick:
        from totter.gaits import load_gait

        masks = load_gait(BEST_RUN).schedule.masks
        start_keys = tuple(int(m) for m in masks[: QUICK_START_SECONDS * UPDATES_PER_SECOND])
    rows: list[Row] = []
    from totter.errors import TotterError
    from totter.signals import Terminated, exit_code

    with tempfile.TemporaryDirectory() as tmp:
        root = args.dir if args.dir is not None else Path(tmp)
        for width in widths:
            for seed in seeds:
                try:
                    row = search_row(
                        width, seed, budget, args.first, root / f"w{width}-s{seed}", start_keys
                    )
                except (TotterError, OSError) as exc:
                    ap.exit(2, f"error: width {width} seed {seed}: {exc}\n")
                except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (Terminated)
                    again = "the same command resumes it" if args.dir else "nothing was kept"
                    ap.exit(
                        exit_code(isinstance(exc, Terminated)),
                        f"stopped at width {width} seed {seed}: {again}\n",
                    )
                rows.append(row)
                first = _cell(row.first_finish_seconds, ".2f")
                print(
                    f"  done: width {width} seed {seed}: first finish {first} s, best "
                    f"{_cell(row.best_finish_seconds, '.2f')} s, "
                    f"{row.engine_updates / 1e6:.1f} M updates, {row.wall_seconds:.0f} s wall",
                    flush=True,
                )
    print_table(rows)
    plot(rows, args.plot)
    print(f"plot: {args.plot}")
    if args.json:
        fit = doubling_fit(rows)
        print(
            json.dumps(
                {
                    "budget": budget,
                    "first": args.first,
                    "fit_seconds_per_doubling": None if fit is None else fit[1],
                    "rows": [asdict(r) for r in rows],
                }
            )
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
