"""The engine's solver state, update by update, against the real game's recorded internals.

``shared/reference/internals`` holds the real solver's joint forces and contact manifolds
(feature keys, local points, accumulated impulses) after each of the first 60 updates of 16
schedules; ``shared/reference/far`` holds the same for the 8 updates before and after the
first hurdle contact of 3 whole runs, with the hurdle's bodies and joint and the solver's
island order. Matching them bit for bit pins the joint solver, the contact solver, warm
starting and the island build directly, not only through the body states they produce.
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
FAR_INTERNALS = REFERENCE / "far" / "internals.jsonl.gz"
FAR = REFERENCE / "far" / "far.npz"

#: World body indices: track segments, back wall, hurdle, then the parts in creation order.
BODY_NAMES = [
    "track", "track", "track", "block", "hurdleBase", "hurdleTop",
    "torso", "head", "leftForearm", "leftThigh", "leftArm", "leftCalf", "leftFoot",
    "rightForearm", "rightArm", "rightCalf", "rightFoot", "rightThigh",
]  # fmt: skip
#: World joint indices: the hurdle's joint is created first, then the runner's 11.
JOINT_NAMES = [
    "hurdle", "neck", "rightShoulder", "leftShoulder", "leftHip", "rightHip",
    "leftElbow", "rightElbow", "leftKnee", "rightKnee", "leftAnkle", "rightAnkle",
]  # fmt: skip


@functools.cache
def _lines(path: Path, key: str) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    with gzip.open(path, "rt") as f:
        for line in f:
            rec = json.loads(line)
            out.setdefault(rec[key], []).append(rec)
    return out


def _masks(npz: Path, name: str) -> np.ndarray:
    d = np.load(npz)
    return d["masks"][list(d["names"]).index(name)]


def _names(path: Path, key: str) -> list[str]:
    return list(_lines(path, key)) if path.exists() else []


def _check_joints(game, rec: dict, where: tuple) -> None:
    # The engine lists the runner's joints in creation order, then the hurdle's, as the
    # reference does.
    for ours, ref in zip(game.joint_internals(), rec["joints"], strict=True):
        at = (*where, ref["name"])
        assert ours["pivotForce"] == ref["pivotForce"], at
        assert ours["motorForce"] == [ref["motorForce"]], at
        assert ours["limitForce"] == [ref["limitForce"]], at
        assert ours["limitPositionImpulse"] == [ref["limitPositionImpulse"]], at
        assert ours["localAnchorA"] == ref["localAnchorA"], at
        assert ours["localAnchorB"] == ref["localAnchorB"], at


def _check_contacts(game, rec: dict, where: tuple) -> None:
    ours_c = game.contact_internals()
    assert len(ours_c) == len(rec["contacts"]), where
    for (a, b, points), ref in zip(ours_c, rec["contacts"], strict=True):
        assert BODY_NAMES[a] == ref["fixtureA"]["name"], where
        assert BODY_NAMES[b] == ref["fixtureB"]["name"], where
        ref_points = ref["manifold"]["points"]
        assert len(points) == len(ref_points), where
        for p, rp in zip(points, ref_points, strict=True):
            assert p[:2] == rp["localPoint"], (*where, "local point")
            assert p[2] == rp["normalImpulse"], (*where, "normal impulse")
            assert p[3] == rp["tangentImpulse"], (*where, "tangent impulse")
            assert int(p[4]) == rp["id"]["key"], (*where, "feature key")


def _check_bodies(game, rec: dict, where: tuple) -> None:
    world = game.world_bodies()
    for ref in rec["bodies"]:
        ours = world[BODY_NAMES.index(ref["name"])]
        at = (*where, ref["name"])
        assert list(ours[:6]) == ref["state"], at
        assert bool(ours[6]) == ref["awake"], (*at, "awake")
        assert ours[7] == ref["sleepTime"], (*at, "sleep time")


def _check_island(game, rec: dict, where: tuple) -> None:
    bodies, contacts, joints = game.island_internals()
    island = rec["world"]["island"]
    assert [BODY_NAMES[b] for b in bodies] == island["bodies"], (*where, "island bodies")
    assert contacts == island["contacts"], (*where, "island contacts")
    assert [JOINT_NAMES[j] for j in joints] == island["joints"], (*where, "island joints")


@pytest.mark.skipif(
    not (INTERNALS.exists() and DEV.exists()),
    reason=f"reference internals not found under {REFERENCE} (set TOTTER_REFERENCE_DIR)",
)
@pytest.mark.parametrize("schedule", _names(INTERNALS, "schedule"))
def test_joint_forces_and_contacts_match_the_real_solver(schedule):
    lines = _lines(INTERNALS, "schedule")[schedule]
    masks = _masks(DEV, schedule)
    game = _engine.NativeGame()
    _check_bodies(game, lines[0], (schedule, 0))
    for rec in lines[1:]:
        k = rec["k"]
        assert rec["mask"] == masks[k - 1]
        game.step(int(masks[k - 1]), 1)
        _check_joints(game, rec, (schedule, k))
        _check_contacts(game, rec, (schedule, k))
        _check_bodies(game, rec, (schedule, k))
        _check_island(game, rec, (schedule, k))


@pytest.mark.skipif(
    not (FAR_INTERNALS.exists() and FAR.exists()),
    reason=f"far internals not found under {REFERENCE} (set TOTTER_REFERENCE_DIR)",
)
@pytest.mark.parametrize("run", _names(FAR_INTERNALS, "run"))
def test_the_first_hurdle_contact_matches_the_real_solver(run):
    """Bodies (the hurdle's too), joints (the hurdle's too), contacts and island order
    around the first touching contact with the hurdle, played from spawn."""
    lines = _lines(FAR_INTERNALS, "run")[run]
    masks = _masks(FAR, run)
    game = _engine.NativeGame()
    first = lines[0]["k"]
    for k in range(1, first + 1):
        game.step(int(masks[k - 1]), 1)
    hurdle_touched = False
    for rec in lines:
        k = rec["k"]
        if k > first:
            game.step(int(masks[k - 1]), 1)
        where = (run, k)
        _check_bodies(game, rec, where)
        _check_joints(game, rec, where)
        _check_contacts(game, rec, where)
        _check_island(game, rec, where)
        hurdle_touched |= any(
            c["fixtureA"]["name"].startswith("hurdle") or c["fixtureB"]["name"].startswith("hurdle")
            for c in rec["contacts"]
        )
    assert hurdle_touched, f"{run}: the recorded window holds no hurdle contact"
