"""The RL baseline: PPO (Stable-Baselines3) on the perturbed starts, distance against steps.

Usage::

    pip install -e '.[rl]'     # Stable-Baselines3 and PyTorch (not in the default install)
    python benchmarks/ppo.py [--steps 1000000] [--seed 1] [--out ppo-policy.json]
                             [--starts 200] [--start-seed 5] [--json] [--quick]

Trains PPO (:func:`totter.policy.ppo.train_ppo`: an actor and a critic of two ``tanh``
layers of 64, four Bernoulli keys held 5 updates, episodes from perturbed starts of up to
60 game seconds) for ``--steps`` decisions, printing every judgement of its deterministic
actor on 16 fixed perturbed starts (mean metres and finishes against steps: the learning
curve). The actor is written as a policy file (``--out``; it plays everywhere a policy
goes), then judged on ``--starts`` perturbed starts of ``--start-seed``, natively, as
``benchmarks/policies.py`` judges the learner (the same starts for the same seed), and
printed in that table's columns. ``--json`` ends stdout with one JSON line of the
figures and the curve. ``--quick``: a smoke run of 2,048 steps on 8 starts.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _fmt(v: float) -> str:
    return "none" if not math.isfinite(v) else f"{v:.2f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("ppo-policy.json"))
    ap.add_argument("--starts", type=int, default=200)
    ap.add_argument("--start-seed", type=int, default=5)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)

    from totter.errors import InputError
    from totter.policy import MAX_PRE_CLICK, judge, perturbed_starts, run_pilots, save_policy
    from totter.policy.ppo import PPOConfig, train_ppo

    steps, n_starts = (2048, 8) if args.quick else (args.steps, args.starts)
    try:
        config = PPOConfig(
            steps=steps,
            seed=args.seed,
            check_every=1024 if args.quick else max(1, min(100_000, steps // 10)),
            check_starts=4 if args.quick else 16,
        )
        starts = perturbed_starts(args.start_seed, n_starts)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"PPO: {steps:,} steps, seed {args.seed}; judged every {config.check_every:,} steps")
    print(f"{'steps':>10}  {'mean m':>7}  {'finished':>8}  {'median s':>8}")

    def show(p) -> None:
        print(
            f"{p.steps:>10,}  {p.mean_distance:>7.1f}  {p.success_rate:>8.1%}  "
            f"{_fmt(p.median_finish_seconds):>8}",
            flush=True,
        )

    try:
        t0 = time.monotonic()
        policy, _, _ = train_ppo(config, on_check=show, threads=args.threads)
        trained = time.monotonic() - t0
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    save_policy(policy, args.out)
    j = judge(run_pilots(starts, policies=[policy], threads=args.threads))
    print(f"wrote {args.out}")
    print(
        f"{n_starts} perturbed starts from seed {args.start_seed}: first click after "
        f"0-{MAX_PRE_CLICK} updates, key changes late with p={starts.delay_prob}"
    )
    print(f"{'pilot':>8}  {'success':>7}  {'median s':>8}  {'best s':>7}  {'mean m':>6}  trained s")
    print(
        f"{'ppo':>8}  {j.success_rate:>7.1%}  {_fmt(j.median_finish_seconds):>8}  "
        f"{_fmt(j.best_finish_seconds):>7}  {j.mean_distance:>6.1f}  {trained:>9.0f}"
    )
    if args.json:
        out = {
            **j.as_json(),
            "steps": steps,
            "seed": args.seed,
            "start_seed": args.start_seed,
            "trained_seconds": round(trained, 1),
            "curve": policy.training["curve"],  # as the policy file holds it
        }
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
