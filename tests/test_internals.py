"""The engine's solver state, update by update, against the real game's recorded internals.

``shared/reference/internals`` holds the real solver's joint forces and contact manifolds
(feature keys, local points, accumulated impulses) after each of the first 60 updates of 16
schedules. Matching them bit for bit pins the joint solver, the contact solver and warm
starting directly, not only through the body states they produce.
"""

from __future__ import annotations

import functools
import gzip
import json
import os
from pathlib import Path

import numpy as np
import pytest

from totter import _engine

REFERENCE = Path(
    os.environ.get(
        "TOTTER_REFERENCE_DIR", Path(__file__).resolve().parents[2] / "shared" / "reference"
    )
)
INTERNALS = REFERENCE / "internals" / "internals.jsonl.gz"
DEV = REFERENCE / "dev" / "dev.npz"

pytestmark = pytest.mark.skipif(
    not (INTERNALS.exists() and DEV.exists()),
    reason=f"reference internals not found under {REFERENCE} (set TOTTER_REFERENCE_DIR)",
)

#: World body indices: track segments, back wall, hurdle, then the parts in creation order.
BODY_NAMES = [
    "track", "track", "track", "block", "hurdleBase", "hurdleTop",
    "torso", "head", "leftForearm", "leftThigh", "leftArm", "leftCalf", "leftFoot",
    "rightForearm", "rightArm", "rightCalf", "rightFoot", "rightThigh",
]  # fmt: skip


@functools.cache
def _lines_by_schedule() -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    with gzip.open(INTERNALS, "rt") as f:
        for line in f:
            rec = json.loads(line)
            out.setdefault(rec["schedule"], []).append(rec)
    return out


def _masks(name: str) -> np.ndarray:
    d = np.load(DEV)
    return d["masks"][list(d["names"]).index(name)]


def _schedules() -> list[str]:
    if not INTERNALS.exists():
        return []
    return list(_lines_by_schedule())


@pytest.mark.parametrize("schedule", _schedules())
def test_joint_forces_and_contacts_match_the_real_solver(schedule):
    lines = _lines_by_schedule()[schedule]
    masks = _masks(schedule)
    game = _engine.NativeGame()
    for rec in lines[1:]:
        k = rec["k"]
        assert rec["mask"] == masks[k - 1]
        game.step(int(masks[k - 1]), 1)
        # Joints, in creation order (the reference lists the hurdle joint last).
        for ours, ref in zip(game.joint_internals(), rec["joints"][:11], strict=True):
            assert ours["pivotForce"] == ref["pivotForce"], (schedule, k, ref["name"])
            assert ours["motorForce"] == [ref["motorForce"]], (schedule, k, ref["name"])
            assert ours["limitForce"] == [ref["limitForce"]], (schedule, k, ref["name"])
            assert ours["limitPositionImpulse"] == [ref["limitPositionImpulse"]], (schedule, k)
        # Touching contacts, in the world list's order (newest first).
        ours_c = game.contact_internals()
        assert len(ours_c) == len(rec["contacts"]), (schedule, k)
        for (a, b, points), ref in zip(ours_c, rec["contacts"], strict=True):
            assert BODY_NAMES[a] == ref["fixtureA"]["name"], (schedule, k)
            assert BODY_NAMES[b] == ref["fixtureB"]["name"], (schedule, k)
            ref_points = ref["manifold"]["points"]
            assert len(points) == len(ref_points), (schedule, k)
            for p, rp in zip(points, ref_points, strict=True):
                assert p[:2] == rp["localPoint"], (schedule, k, "local point")
                assert p[2] == rp["normalImpulse"], (schedule, k, "normal impulse")
                assert p[3] == rp["tangentImpulse"], (schedule, k, "tangent impulse")
                assert int(p[4]) == rp["id"]["key"], (schedule, k, "feature key")
