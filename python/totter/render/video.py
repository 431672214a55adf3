"""Frames with their durations, written as GIF or MP4 at game speed.

A :class:`Clip` is frames and how long each shows, in seconds. GIF stores delays in
hundredths of a second, so :func:`gif_delays` rounds the frames' *start times* (not each
delay on its own): the delays vary by one hundredth where needed and add up to the clip's
length within one hundredth. An MP4 has a fixed frame rate, so each frame is repeated for
the slots its time covers, rounded the same way.

A :class:`Reel` is a clip whose frames are drawn one at a time as a writer takes them (its
durations are known before any is drawn): an MP4 keeps none of them, a GIF only the
palette copy Pillow keeps of each until the file is written. :func:`video_memory_bytes`
is that model of a video's peak memory.
"""

from __future__ import annotations

import collections
import itertools
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from totter.atomic import atomic_path
from totter.errors import InputError, MissingDependencyError
from totter.game import UPDATES_PER_SECOND

#: GIF delays are counted in these (seconds).
GIF_TICK = 0.01


class VideoWriterMissingError(MissingDependencyError, RuntimeError):
    """An MP4 was asked for without imageio-ffmpeg (the message names the extra)."""


@dataclass(frozen=True)
class Clip:
    """Frames and how long each is shown (seconds), with the frame rate they were drawn at.

    Attributes:
        frames: ``PIL.Image.Image`` frames.
        durations: Seconds each frame shows, one per frame.
        fps: Frames per second of the drawing (an MP4's rate).
    """

    frames: list
    durations: list[float]
    fps: float

    def __post_init__(self) -> None:
        if len(self.frames) != len(self.durations):
            raise InputError(f"{len(self.frames)} frames but {len(self.durations)} durations")
        if not self.frames:
            raise InputError("no frames")

    def __len__(self) -> int:
        return len(self.frames)

    def __iter__(self) -> Iterator[object]:
        return iter(self.frames)

    @property
    def seconds(self) -> float:
        """How long the clip plays."""
        return float(sum(self.durations))

    @classmethod
    def at_updates(
        cls,
        frames: Sequence[object],
        updates: Sequence[int],
        *,
        hold: float | Sequence[float],
        stride: int,
    ) -> Clip:
        """Frames drawn at these updates, each shown until the next one's, at game speed.

        Args:
            frames: The frames: one per update, then any extra frames (a race's card).
            updates: The update each of the first frames shows, ascending.
            hold: Seconds the last drawn frame shows; a list gives the last drawn frame's
                and then each extra frame's.
            stride: Updates between frames (for the clip's frame rate).
        """
        durations = durations_at(updates, hold)
        if len(frames) != len(durations):
            raise InputError("need one frame per update and one per extra hold")
        return cls(list(frames), durations, UPDATES_PER_SECOND / stride)


@dataclass(frozen=True)
class Reel:
    """A clip drawn as it is written: each frame is drawn when the writer takes it.

    Its durations (and so its length) are known before any frame is drawn.

    Attributes:
        draw: Makes the frames, in order, one per duration (a fresh iterator each call).
        durations: Seconds each frame shows, one per frame.
        fps: Frames per second of the drawing (an MP4's rate).
    """

    draw: Callable[[], Iterable[object]]
    durations: list[float]
    fps: float

    def __post_init__(self) -> None:
        if not self.durations:
            raise InputError("no frames")

    def __len__(self) -> int:
        return len(self.durations)

    def __iter__(self) -> Iterator[object]:
        count = 0
        for frame in self.draw():
            count += 1
            if count > len(self.durations):
                raise InputError(f"more frames drawn than the {len(self.durations)} durations")
            yield frame
        if count != len(self.durations):
            raise InputError(f"{count} frames drawn but {len(self.durations)} durations")

    @property
    def seconds(self) -> float:
        """How long the reel plays."""
        return float(sum(self.durations))

    def clip(self) -> Clip:
        """Every frame drawn and kept: the :class:`Clip` of this reel."""
        return Clip(list(self), list(self.durations), self.fps)


def durations_at(updates: Sequence[int], hold: float | Sequence[float]) -> list[float]:
    """Durations of frames drawn at these updates, each shown until the next one's.

    Args:
        updates: The update each drawn frame shows, ascending.
        hold: Seconds the last drawn frame shows; a list gives the last drawn frame's
            and then each extra frame's (a race's card).
    """
    holds = [float(hold)] if isinstance(hold, (int, float)) else [float(h) for h in hold]
    if not holds:
        raise InputError("need the last frame's hold")
    steps = np.diff(np.asarray(updates, dtype=np.int64)) / UPDATES_PER_SECOND
    return [float(t) for t in steps] + holds


def frame_indices(n_updates: int, stride: int = 1) -> list[int]:
    """State indices drawn for a run of ``n_updates`` updates: 0, stride, ..., and the end.

    A trace holds ``n_updates + 1`` states (index 0 = spawn); the last state is always
    included so the final pose is shown.
    """
    if stride < 1:
        raise InputError(f"stride must be at least 1, got {stride}")
    if n_updates < 0:
        raise InputError(f"n_updates must be at least 0, got {n_updates}")
    idx = list(range(0, n_updates + 1, stride))
    if idx[-1] != n_updates:
        idx.append(n_updates)
    return idx


def _slots(durations: Sequence[float], per_second: float) -> list[int]:
    """Whole slots per frame: the rounded start times' differences (they add up right)."""
    starts = np.concatenate([[0.0], np.cumsum(np.asarray(durations, dtype=np.float64))])
    edges = np.floor(starts * per_second + 0.5 + 1e-9).astype(np.int64)
    return np.diff(edges).tolist()


def gif_delays(durations: Sequence[float]) -> list[int]:
    """GIF delays in milliseconds (multiples of 10) for frames of these durations (s).

    Their sum is within one GIF tick of the durations' sum, and so is every partial sum.
    """
    return [10 * n for n in _slots(durations, 1.0 / GIF_TICK)]


#: Peak memory of a process that draws a video, beside its frames: Python, numpy,
#: Pillow and the engine, measured (``tests/render/test_video_memory.py``).
VIDEO_BASE_BYTES = 120 * 1024**2
#: RGB frames in flight at once while a reel is written (drawing, blending, converting).
FRAMES_IN_FLIGHT = 8


def video_memory_bytes(frames: int, width: int, height: int, *, gif: bool) -> int:
    """The peak memory of drawing and writing a :class:`Reel` of ``frames`` frames, estimated.

    Frames are drawn one at a time and streamed to the writer. An MP4 keeps none of
    them (ffmpeg encodes them as they come). A GIF's writer (Pillow) keeps every frame,
    reduced to its palette (a byte a pixel, and about an eighth more), until the file is
    written. The estimate adds a few RGB frames in flight and the process's own base;
    measured peaks are within 1.5 times of it (``tests/render/test_video_memory.py``).
    """
    pixels = width * height
    # A palette frame is a byte a pixel; Pillow's bookkeeping adds about an eighth (measured).
    kept = frames * pixels * 9 // 8 if gif else 0
    return VIDEO_BASE_BYTES + kept + FRAMES_IN_FLIGHT * pixels * 3


def _as_clip(frames: Clip | Reel | Sequence[object], fps: float | None) -> Clip | Reel:
    if isinstance(frames, (Clip, Reel)):
        return frames
    frames = list(frames)
    if not frames:
        raise InputError("no frames to write")
    rate = 15.0 if fps is None else float(fps)
    return Clip(frames, [1.0 / rate] * len(frames), rate)


def save_gif(
    frames: Clip | Reel | Sequence[object], path: str | Path, fps: float | None = None
) -> Path:
    """Write a looping GIF with Pillow (a GIF whatever the file's suffix).

    A :class:`Clip` or a :class:`Reel` plays at its own durations; a list of frames at
    ``fps`` (default 15). A reel's frames are drawn as Pillow takes them (Pillow keeps
    each one's palette copy until the file is written). Written atomically: the file is
    complete or not there (an old one stays as it was).
    """
    clip = _as_clip(frames, fps)
    delays = gif_delays(clip.durations)
    kept = [d for d in delays if d > 0]
    if kept:
        shown: Iterator[object] = (f for f, d in zip(clip, delays, strict=True) if d > 0)
    else:  # every frame shorter than a tick: show the last one
        shown, kept = iter(collections.deque(clip, maxlen=1)), [10]
    path = Path(path)
    first = next(shown)
    with atomic_path(path) as tmp:
        first.save(  # type: ignore[attr-defined]
            tmp,
            format="GIF",
            save_all=True,
            append_images=shown,
            duration=kept,
            loop=0,
            optimize=False,
        )
    return path


def save_mp4(
    frames: Clip | Reel | Iterable[object], path: str | Path, fps: float | None = None
) -> Path:
    """Write an H.264 MP4 with imageio-ffmpeg (an optional dependency).

    A :class:`Clip` or a :class:`Reel` plays at its durations at its own frame rate (each
    frame repeated for the slots its time covers); a list of frames at ``fps`` (default
    15) each. A reel's frames are drawn and encoded one at a time (none is kept). The
    file is an MP4 whatever its suffix, written atomically (complete or not there).

    Raises:
        VideoWriterMissingError: If imageio-ffmpeg is not installed (naming the extra to
            install; a ``RuntimeError`` too).
    """
    try:
        import imageio_ffmpeg
    except ImportError:
        raise VideoWriterMissingError(
            "MP4 output needs imageio-ffmpeg: pip install 'totter[video]' (or write a GIF instead)"
        ) from None
    clip = _as_clip(frames if isinstance(frames, (Clip, Reel)) else list(frames), fps)
    rate = clip.fps if fps is None else float(fps)
    repeats = _slots(clip.durations, rate)
    path = Path(path)
    with atomic_path(path) as tmp:
        shown = iter(clip)
        first = next(shown)
        w, h = first.size  # type: ignore[attr-defined]
        writer = imageio_ffmpeg.write_frames(
            str(tmp),
            (w, h),
            fps=rate,
            macro_block_size=1,
            pix_fmt_in="rgb24",
            output_params=["-f", "mp4"],  # the container from the flag, not the suffix
        )
        writer.send(None)
        for f, n in zip(itertools.chain([first], shown), repeats, strict=True):
            data = np.asarray(f.convert("RGB")).tobytes()  # type: ignore[attr-defined]
            for _ in range(n):
                writer.send(data)
        writer.close()
    return path


def save_video(
    frames: Clip | Reel | Sequence[object], path: str | Path, fps: float | None = None
) -> Path:
    """Write a GIF or an MP4, chosen by the file suffix (``.gif`` or ``.mp4``)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".gif":
        return save_gif(frames, path, fps)
    if suffix == ".mp4":
        return save_mp4(frames, path, fps)
    raise InputError(f"unknown video format {suffix or '(none)'!r}: use .gif or .mp4")
