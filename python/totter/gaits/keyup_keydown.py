"""Representation 2, Keyup-Keydown: press (Q W O P), release (q w o p) and hold (+) symbols.

Timing: symbols are interpreted 150 ms apart: symbol ``i`` acts at 150i ms and the
resulting key state holds over [150i, 150(i+1)) ms, i.e. update ``k`` sees the state after
symbol ``floor(2k / 9) mod L`` (symbols last 5, 4, 5, 4, ... updates, as in Bitmask). A
capital presses its key (no change if already down), a lower-case letter releases it (no
change if up) and ``+`` keeps the current state another 150 ms. Presses are therefore
always at least 150 ms apart, above the paper's 50 ms minimum.

Looping: the first pass starts with all keys up; every later pass starts in the state
the previous one ended in (the keys are not reset between passes, as when the phenotype
is simply executed in a loop). From the second pass on the pattern is periodic, so when
the first pass differs, :class:`~totter.gaits.base.KeySchedule` carries it as ``intro``
(the updates whose time falls in the first pass) followed by the periodic loop.
"""

from __future__ import annotations

from typing import ClassVar

from totter.gaits.base import KEY_BITS, Genome, KeySchedule, Representation, schedule_from_segments

#: How long each symbol lasts, in milliseconds.
SYMBOL_MS = 150


def _states(genome: Genome, start: int) -> list[int]:
    state = start
    out = []
    for sym in genome:
        if sym in KEY_BITS:
            state |= KEY_BITS[sym]
        elif sym != "+":
            state &= ~KEY_BITS[sym.upper()] & 15
        out.append(state)
    return out


class KeyupKeydown(Representation):
    """Keyup-Keydown sequences over {Q, W, O, P, q, w, o, p, +}, 150 ms per symbol."""

    name: ClassVar[str] = "keyup-keydown"
    alphabet: ClassVar[tuple[str, ...]] = ("Q", "W", "O", "P", "q", "w", "o", "p", "+")

    def decode(self, genome: Genome) -> KeySchedule:
        """Apply each symbol 150 ms apart, in a loop that carries the key state over."""
        self.validate(genome)
        first = _states(genome, 0)
        steady = _states(genome, first[-1])
        return schedule_from_segments(steady, [SYMBOL_MS] * len(genome), first_pass_masks=first)
