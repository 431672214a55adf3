"""The paper's loop in a browser: evaluations per minute, played in real time and exactly.

Usage::

    python benchmarks/browser.py [--genomes 6] [--seconds 10] [--seed 0] [--url URL]
        [--pages 2] [--record RUN] [--json]

Plays the same random Keystroke genomes (the paper's representation, time limit
``--seconds``) with :class:`totter.browser.BrowserEvaluator` on a page in the real QWOP
page's layout: our ``/qwop-layout`` test page (a ``totter serve`` started here, loading for
2.5 s as the real page does) or the page at ``--url``. Once in real time (the paper's mode:
keys pressed at wall-clock moments, the panel seen by colour sampling) and once exactly
(the page's own loop under a paused browser clock, keys between updates). For each mode it
prints evaluations per minute and how many evaluations equal the engine's evaluation of
the same genome; then the ratio of the two rates, measured in the same run. With
``--pages K`` (K > 1) the exact evaluations are also played K pages at once, and the
ratio of that rate to one page's is printed. With ``--record RUN`` a run file (the
record, ``benchmarks/runs/best-run.json``) is also played exactly once, and its wall time
printed beside its game time. ``--json`` ends stdout with one JSON line of the rows.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass


@dataclass
class Row:
    """One mode's measurement."""

    mode: str
    genomes: int
    wall_seconds: float
    evaluations_per_minute: float
    equal_to_engine: int


def measure(mode: str, genomes: list, limit: int, url: str, engine: list, pages: int = 1) -> Row:
    """Play ``genomes`` in ``mode`` on the page at ``url`` (``pages`` at once)."""
    from totter.browser.evaluator import BrowserEvaluator

    exact = mode != "real-time"
    with BrowserEvaluator(
        "keystroke", max_updates=limit, page="qwop", url=url, exact=exact, pages=pages
    ) as ev:
        t0 = time.perf_counter()
        got = ev.evaluate(genomes)
        wall = time.perf_counter() - t0
    same = sum(
        (g.status, g.distance, g.updates) == (e.status, e.distance, e.updates)
        for g, e in zip(got, engine, strict=True)
    )
    return Row(mode, len(genomes), wall, 60.0 * len(genomes) / wall, same)


def main() -> None:
    """Run the benchmark and print its rows."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--genomes", type=int, default=6)
    ap.add_argument("--seconds", type=float, default=10.0, help="time limit of a run")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--url", help="a page in the QWOP layout (default: our /qwop-layout)")
    ap.add_argument("--pages", type=int, default=1, help="also play exactly on this many pages")
    ap.add_argument("--record", help="a run file to play exactly once, timed")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if not 1 <= args.pages <= 16:
        ap.error("--pages must be in 1..16")
    if args.genomes < 1:
        ap.error("--genomes must be at least 1")
    if not 0 < args.seconds <= 600:
        ap.error("--seconds must be above 0 and at most 600")

    import numpy as np

    from totter.evaluation import EngineEvaluator
    from totter.gaits import get_representation

    rng = np.random.default_rng(args.seed)
    rep = get_representation("keystroke")
    genomes = [rep.random(rng) for _ in range(args.genomes)]
    limit = round(args.seconds * 30)
    engine = EngineEvaluator("keystroke", max_updates=limit).evaluate(genomes)
    server = None
    url = args.url
    if url is None:
        from totter.web.server import ServerThread

        server = ServerThread().start()
        url = f"{server.url}/qwop-layout"
    record = None
    try:
        rows = [measure(mode, genomes, limit, url, engine) for mode in ("real-time", "exact")]
        if args.pages > 1:
            rows.append(measure(f"exact-{args.pages}", genomes, limit, url, engine, args.pages))
        if args.record:
            record = play_record(args.record, url)
    finally:
        if server is not None:
            server.stop()
    for r in rows:
        print(
            f"{r.mode:>9}: {r.genomes} evaluations of up to {args.seconds:g} s in "
            f"{r.wall_seconds:.1f} s = {r.evaluations_per_minute:.1f} evaluations/min, "
            f"{r.equal_to_engine}/{r.genomes} equal to the engine's"
        )
    ratio = rows[1].evaluations_per_minute / rows[0].evaluations_per_minute
    print(f"exact / real-time evaluations per minute: {ratio:.2f}x")
    out = {"rows": [asdict(r) for r in rows], "exact_over_real_time": ratio}
    if args.pages > 1:
        pages_ratio = rows[2].evaluations_per_minute / rows[1].evaluations_per_minute
        print(
            f"exact on {args.pages} pages / on 1 page, evaluations per minute: {pages_ratio:.2f}x"
        )
        out["pages_over_one"] = pages_ratio
    if record is not None:
        print(
            f"record: {record['updates']} updates ({record['updates'] / 30:.2f} game s), "
            f"{record['status']}, played exactly in {record['wall_seconds']:.1f} s of wall time"
            f"{'' if record['exact'] else ' (NOT the engine: ' + str(record['error']) + ')'}"
        )
        out["record"] = record
    if args.json:
        print(json.dumps(out))


def play_record(path: str, url: str) -> dict:
    """Play a run file exactly once on the page at ``url``; its outcome and wall time."""
    from totter.browser.exact import engine_prediction
    from totter.browser.interface import BrowserPlayer, PageProfile
    from totter.gaits.files import load_gait, replay_updates

    run = load_gait(path)
    limit = replay_updates(run.schedule, run.extra)
    masks = run.schedule.unrolled(limit)
    want = engine_prediction(masks, limit)
    with BrowserPlayer(PageProfile.qwop(url), exact=True) as player:
        t0 = time.perf_counter()
        got = player.play(masks, limit)
        wall = time.perf_counter() - t0
    same = (got.status, got.distance, got.updates) == (want.status, want.distance, want.updates)
    return {
        "updates": got.updates,
        "status": got.status,
        "wall_seconds": wall,
        "exact": same,
        "error": got.error,
    }


if __name__ == "__main__":
    main()
