"""Gait representations: genomes, their key schedules, and gait files.

Four representations from the paper (one module each): :mod:`~totter.gaits.keystroke`,
:mod:`~totter.gaits.keyup_keydown`, :mod:`~totter.gaits.bitmask` and
:mod:`~totter.gaits.bitmask_duration`. Each decodes a genome to a
:class:`~totter.gaits.base.KeySchedule` (one key mask per update, looped by the engine);
:mod:`totter.gaits.base` documents the shared timing model.

Example:
    >>> import numpy as np
    >>> rep = get_representation("bitmask")
    >>> rep.decode(["A", "P"]).masks.tolist()
    [15, 15, 15, 15, 15, 0, 0, 0, 0]
"""

from totter.gaits.base import (
    KEY_BITS,
    MIN_PRESS_GAP_MS,
    Gene,
    Genome,
    KeySchedule,
    Representation,
)
from totter.gaits.bitmask import BITMASK_TABLE, Bitmask
from totter.gaits.bitmask_duration import BitmaskDuration
from totter.gaits.files import GaitFile, load_gait, save_gait
from totter.gaits.keystroke import Keystroke
from totter.gaits.keyup_keydown import KeyupKeydown
from totter.gaits.registry import REPRESENTATIONS, get_representation

__all__ = [
    "BITMASK_TABLE",
    "KEY_BITS",
    "MIN_PRESS_GAP_MS",
    "REPRESENTATIONS",
    "Bitmask",
    "BitmaskDuration",
    "GaitFile",
    "Gene",
    "Genome",
    "KeySchedule",
    "Keystroke",
    "KeyupKeydown",
    "Representation",
    "get_representation",
    "load_gait",
    "save_gait",
]
