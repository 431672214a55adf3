"""Closed-loop policies against the open-loop record and the evolved controllers, on
perturbed starts.

Usage::

    python benchmarks/policies.py [--policy FILE] [--starts 200] [--seed K]
                                  [--record RUN] [--controller-evaluations 1000]
                                  [--plot PNG] [--threads N] [--json]

Every pilot plays the same ``--starts`` perturbed starts drawn from ``--seed``
(:func:`totter.policy.perturbed_starts`: the first click after 0-90 updates, each key
change one update late with probability 0.05), natively, up to 180 game seconds (the
judge's limit, :data:`totter.policy.JUDGE_MAX_UPDATES`). Pilots:

- ``policy``: the learned policy file (default ``benchmarks/policies/best-policy.json``);
- ``open-loop record``: the ``--record`` run file (default ``benchmarks/runs/best-run.json``),
  a fixed key sequence;
- ``controller-cma`` and ``mlp-cma``: the feedback controllers of
  ``benchmarks/controllers.py``, evolved here with CMA-ES for ``--controller-evaluations``
  evaluations on seed 100 (0: left out).

For each it prints the success rate (the share of starts that finish 100 m), the median
finish (a start that does not finish counts as slower than any finish, so the median is
``none`` when half or more do not finish), the best finish, the mean distance and the
training time (the policy's from its file; the controllers' measured here). ``--plot``
writes finish time over the starts (sorted), one line per pilot. ``--json`` ends stdout
with one JSON line whose ``success_rate``, ``median_finish_seconds`` and
``best_finish_seconds`` are the policy's (``null`` for none), the other pilots under
``pilots``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
DEFAULT_POLICY = HERE / "policies" / "best-policy.json"
DEFAULT_RECORD = HERE / "runs" / "best-run.json"


def _fmt(v: float | None) -> str:
    return "none" if v is None or not math.isfinite(v) else f"{v:.2f}"


def judge_file_policy(path: Path, starts: Any, threads: int | None) -> tuple[Any, float | None]:
    """(judgement, training seconds or None) of a policy file."""
    from totter.policy import judge, load_policy, run_pilots

    policy = load_policy(path)
    wall = policy.training.get("wall_seconds")
    return judge(run_pilots(starts, policies=[policy], threads=threads)), wall


def judge_record(path: Path, starts: Any, threads: int | None) -> Any:
    """The judgement of an open-loop run file."""
    from totter.gaits.files import load_gait
    from totter.policy import JUDGE_MAX_UPDATES, judge, run_pilots

    gait = load_gait(path)
    masks = gait.masks_for(JUDGE_MAX_UPDATES)
    return judge(run_pilots(starts, schedules=[masks], threads=threads))


def judge_controllers(
    evaluations: int, starts: Any, threads: int | None
) -> list[tuple[str, Any, float]]:
    """Evolve each controller arm once and judge its best genome: (arm, judgement, s)."""
    sys.path.insert(0, str(HERE))
    from controllers import ARMS, run_trial
    from totter.gaits import get_representation
    from totter.policy import judge, run_pilots

    out = []
    for arm in ("controller-cma", "mlp-cma"):
        t0 = time.perf_counter()
        trial = run_trial(arm, 100, evaluations, pool=500, population=25, threads=threads)
        wall = time.perf_counter() - t0
        rep = get_representation(ARMS[arm][0])
        assert trial.best_genome is not None
        runs = run_pilots(
            starts, controller=rep, controller_genomes=[trial.best_genome], threads=threads
        )
        out.append((arm, judge(runs), wall))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", type=Path, default=DEFAULT_POLICY)
    ap.add_argument("--starts", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--record", type=Path, default=DEFAULT_RECORD)
    ap.add_argument("--controller-evaluations", type=int, default=1000)
    ap.add_argument("--plot", type=Path, default=None)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    from totter.errors import InputError
    from totter.policy import perturbed_starts

    try:
        if args.starts < 1:
            raise InputError(f"--starts must be >= 1, got {args.starts}")
        if args.seed < 0:
            raise InputError(f"--seed must be >= 0, got {args.seed}")
        if args.controller_evaluations < 0:
            raise InputError("--controller-evaluations must be >= 0")
        starts = perturbed_starts(args.seed, args.starts)
        t0 = time.perf_counter()
        policy, policy_wall = judge_file_policy(args.policy, starts, args.threads)
        judged_s = time.perf_counter() - t0
        rows: list[tuple[str, Any, float | None]] = [("policy", policy, policy_wall)]
        rows.append(("open-loop record", judge_record(args.record, starts, args.threads), None))
        if args.controller_evaluations:
            rows.extend(judge_controllers(args.controller_evaluations, starts, args.threads))
    except (InputError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    pre = starts.pre_click
    print(
        f"{args.starts} perturbed starts from seed {args.seed}: first click after "
        f"{pre.min()}-{pre.max()} updates, key changes late with p={starts.delay_prob}",
        file=sys.stderr,
    )
    print(
        f"{'pilot':>18} {'success':>8} {'median s':>9} {'best s':>8} {'mean m':>7} "
        f"{'trained s':>10}",
        file=sys.stderr,
    )
    for name, j, wall in rows:
        print(
            f"{name:>18} {j.success_rate:8.1%} {_fmt(j.median_finish_seconds):>9} "
            f"{_fmt(j.best_finish_seconds):>8} {j.mean_distance:7.1f} "
            f"{'-' if wall is None else f'{wall:.0f}':>10}",
            file=sys.stderr,
        )
    print(f"policy judged in {judged_s:.1f} s wall", file=sys.stderr)
    if args.plot is not None:
        _plot(rows, args.plot, args.starts, args.seed)
        print(f"wrote {args.plot}", file=sys.stderr)
    if args.json:
        out = dict(policy.as_json())
        out["training_seconds"] = policy_wall
        out["pilots"] = {name: j.as_json() for name, j, _ in rows[1:]}
        print(json.dumps(out))
    return 0


def _plot(rows: list[tuple[str, Any, float | None]], path: Path, n: int, seed: int) -> None:
    """Two panels over the starts: finish times (sorted) and metres reached (sorted)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from totter.policy import JUDGE_MAX_UPDATES
    from totter.units import HUMAN_RECORD_SECONDS, UPDATES_PER_SECOND

    limit = JUDGE_MAX_UPDATES / UPDATES_PER_SECOND
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    for name, j, _ in rows:
        t = np.sort(j.finish_seconds)
        finite = np.isfinite(t)
        share = np.arange(1, len(t) + 1) / len(t)
        label = f"{name} ({j.success_rate:.0%} finish)"
        if finite.any():
            ax.step(t[finite], share[finite], where="post", label=label)
        else:
            ax.plot([], [], label=label)
        d = np.sort(j.distance)[::-1]
        bx.step(np.arange(1, len(d) + 1) / len(d), d, where="post", label=name)
    ax.axvline(HUMAN_RECORD_SECONDS, color="grey", ls=":", lw=1)
    ax.text(HUMAN_RECORD_SECONDS + 0.1, 0.02, "human record", color="grey", fontsize=8)
    ax.set_xlim(35, limit)
    ax.set_xlabel("finish time (game s)")
    ax.set_ylabel("share of starts finished by then")
    ax.set_ylim(0, 1)
    ax.legend(loc="upper left", fontsize=8)
    bx.axhline(100, color="grey", ls=":", lw=1)
    bx.set_xlabel("share of starts (best first)")
    bx.set_ylabel(f"metres reached ({limit:g} game s at most)")
    bx.set_ylim(0, 105)
    bx.legend(loc="lower left", fontsize=8)
    fig.suptitle(
        f"{n} perturbed starts (seed {seed}): first click 0-90 updates late, 5% of key changes late"
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
