"""A policy's run: the keys it presses from a given start, as a run file.

Every player of gaits plays it (``replay``, the watch page, ``play-in-browser``).

The policy is deterministic and the engine exact, so the run a policy makes from a start
(its first click after ``pre_click`` updates, no late keys) is one key sequence: the engine
plays the policy update by update, reading its own state, and records the keys held. A
player that plays that sequence plays the policy: on a page played exactly in step with
the engine (``play-in-browser --exact``), the page's state is the engine's at every update,
so the policy's decisions there are the ones recorded.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from totter.gaits.files import GaitFile, gait_from_object, read_gait_json, run_object
from totter.policy.harness import JUDGE_MAX_UPDATES, Starts, run_pilots
from totter.policy.network import POLICY_FORMAT, PolicyNet, load_policy, policy_from_object
from totter.units import UPDATES_PER_SECOND


def policy_masks(
    policy: PolicyNet, pre_click: int = 0, max_updates: int = JUDGE_MAX_UPDATES
) -> tuple[np.ndarray, str, float]:
    """The policy's run from a start, without late keys.

    Returns:
        (the keys held at every update until the game ends or ``max_updates``, the run's
        status, its distance).
    """
    runs = run_pilots(
        Starts(np.array([int(pre_click)]), np.zeros(1, np.uint64), 0.0),
        policies=[policy],
        record=True,
        max_updates=max_updates,
    )
    assert runs.courses is not None
    return runs.courses[0].masks, str(runs.status[0]), float(runs.distance[0])


def policy_run(
    path: str | os.PathLike[str], pre_click: int = 0, max_updates: int = JUDGE_MAX_UPDATES
) -> GaitFile:
    """The run a policy file makes from a start, as a checked run file (not written).

    Raises:
        FileNotFoundError: If there is no file.
        InputError: For a bad policy file.
    """
    obj = policy_run_object(load_policy(path), Path(path).name, pre_click, max_updates)
    return gait_from_object(obj, path)


def load_gait_or_policy(path: str | os.PathLike[str]) -> GaitFile:
    """A gait, run or policy file, read once; a policy as its run from the reference start.

    A gait or run file is what :func:`~totter.gaits.files.load_gait` gives. A policy's run
    (:func:`policy_run`) says so: its ``extra`` has the policy's file name under ``"policy"``.

    Raises:
        FileNotFoundError: If there is no file.
        ValueError: For a bad gait, run or policy file (the message names the problem).
    """
    return gait_from_object(as_run_object(read_gait_json(path), path), path)


def as_run_object(obj: object, where: str | os.PathLike[str]) -> object:
    """A parsed policy file as the parsed run file of its run; anything else as it is.

    The run is the policy's from the reference start; ``where`` names the file.

    Raises:
        InputError: For a bad policy file.
    """
    if isinstance(obj, dict) and obj.get("format") == POLICY_FORMAT:
        return policy_run_object(policy_from_object(obj, where), Path(where).name)
    return obj


def policy_run_object(
    policy: PolicyNet, name: str, pre_click: int = 0, max_updates: int = JUDGE_MAX_UPDATES
) -> dict[str, Any]:
    """The JSON object of the run file of ``policy`` (named ``name``) from a start."""
    masks, status, distance = policy_masks(policy, pre_click, max_updates)
    finished = status == "finished"
    return run_object(
        masks,
        pre_click_updates=int(pre_click),
        policy=name,
        finished=finished,
        finish_seconds=round(len(masks) / UPDATES_PER_SECOND, 4) if finished else None,
        distance=round(distance, 3),
    )
