"""The representation registry: name -> class."""

from __future__ import annotations

from totter.errors import InputError
from totter.gaits.base import Representation
from totter.gaits.bitmask import Bitmask
from totter.gaits.bitmask_duration import BitmaskDuration
from totter.gaits.controller import Controller, MLPController
from totter.gaits.keystroke import Keystroke
from totter.gaits.keyup_keydown import KeyupKeydown

#: Registry of gait representations, keyed by their config name.
REPRESENTATIONS: dict[str, type[Representation]] = {
    cls.name: cls
    for cls in (Keystroke, KeyupKeydown, Bitmask, BitmaskDuration, Controller, MLPController)
}


def get_representation(name: str | Representation) -> Representation:
    """The representation called ``name`` (default options); an instance passes through.

    Raises:
        ValueError: For an unknown name, listing the valid ones.
    """
    if isinstance(name, Representation):
        return name
    try:
        cls = REPRESENTATIONS[name]
    except (KeyError, TypeError):
        raise InputError(
            f"unknown representation {name!r} (valid: {', '.join(REPRESENTATIONS)})"
        ) from None
    return cls()
