"""The quick paths of validation and decoding agree with the careful ones."""

import numpy as np
import pytest

from totter.gaits import REPRESENTATIONS, KeySchedule, get_representation
from totter.gaits.base import sample_segments, schedule_from_segments

NAMES = [n for n, c in REPRESENTATIONS.items() if not getattr(c, "real_valued", False)]


def reference_samples(masks, durations_ms, start, stop):
    """Update k plays the segment whose looped window holds k * 100 / 3 ms (exact)."""
    total3 = 3 * sum(durations_ms)
    out = []
    for k in range(start, stop):
        pos3 = (100 * k) % total3
        end3 = 0
        for mask, d in zip(masks, durations_ms, strict=True):
            end3 += 3 * d
            if pos3 < end3:
                out.append(mask)
                break
    return out


def test_sample_segments_matches_the_definition_for_many_durations():
    rng = np.random.default_rng(5)
    for _ in range(200):
        n = int(rng.integers(1, 12))
        masks = [int(m) for m in rng.integers(0, 16, n)]
        durations = [int(d) for d in rng.integers(50, 400, n)]
        start = int(rng.integers(0, 50))
        stop = start + int(rng.integers(1, 300))
        got = sample_segments(masks, durations, start, stop)
        assert got.dtype == np.uint8
        assert got.tolist() == reference_samples(masks, durations, start, stop)
        # The same durations again (a cache hit) with other masks.
        other = [15 - m for m in masks]
        assert sample_segments(other, durations, start, stop).tolist() == reference_samples(
            other, durations, start, stop
        )


def test_cached_index_cannot_be_changed_through_a_result():
    first = sample_segments([1, 2], [100, 200], 0, 30)
    first[:] = 0  # the result is the caller's own array
    assert sample_segments([1, 2], [100, 200], 0, 30).tolist() == reference_samples(
        [1, 2], [100, 200], 0, 30
    )


def test_decoded_schedules_equal_public_construction_and_are_read_only():
    rng = np.random.default_rng(9)
    for name in NAMES:
        rep = get_representation(name)
        for _ in range(20):
            schedule = rep.decode(rep.random(rng))
            rebuilt = KeySchedule(schedule.masks, intro=schedule.intro, passes=schedule.passes)
            assert schedule == rebuilt
            assert schedule.masks.dtype == np.uint8 and schedule.intro.dtype == np.uint8
            with pytest.raises(ValueError):
                schedule.masks[0] = 1
            if schedule.intro.size:
                with pytest.raises(ValueError):
                    schedule.intro[0] = 1


def test_schedule_from_segments_takes_numpy_masks():
    masks, first = np.array([9, 6], np.int64), np.array([8, 6], np.int64)
    listed = schedule_from_segments([9, 6], [150, 150], first_pass_masks=[8, 6])
    assert schedule_from_segments(masks, [150, 150], first_pass_masks=first) == listed
    assert schedule_from_segments(masks, np.array([150, 150])) == schedule_from_segments(
        [9, 6], [150, 150]
    )


@pytest.mark.parametrize("bad", [[16], [-1], [3, 99]])
def test_schedule_from_segments_rejects_masks_out_of_range(bad):
    with pytest.raises(ValueError, match="0-15"):
        schedule_from_segments(bad, [150] * len(bad))
    with pytest.raises(ValueError, match="0-15"):
        schedule_from_segments([1] * len(bad), [150] * len(bad), first_pass_masks=bad)


class Letter(str):
    """A str subclass: valid, but not the plain type the quick check takes."""


def test_validate_quick_check_accepts_exactly_what_the_careful_one_does():
    letters = get_representation("bitmask")
    letters.validate(["A", "P"] * 10)
    letters.validate([Letter("A")] * 20)  # careful path
    for bad in (["A", "Z"], ["A", 1], ["A", None], ["A", ["A"]], ("A",) * 20):
        with pytest.raises(ValueError):
            letters.validate(bad)

    pairs = get_representation("bitmask-duration")
    pairs.validate([("A", 150)] * 20)
    pairs.validate([("A", np.int64(150))] * 20)  # careful path: numpy integers are fine
    pairs.validate([(Letter("B"), 60_000)] * 20)
    for bad in (
        [("A", 150), ("A", True)],
        [("A", 150), ("A", 49)],
        [("A", 150), ("A", 60_001)],
        [("A", 150), ("A", 150.0)],
        [("A", 150), ("Z", 150)],
        [("A", 150), (["A"], 150)],
        [("A", 150), ("A", 150, 1)],
        [("A", 150), ["A", 150]],
    ):
        with pytest.raises(ValueError):
            pairs.validate(bad)
