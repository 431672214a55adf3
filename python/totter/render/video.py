"""Frames with their durations, written as GIF or MP4 at game speed.

A :class:`Clip` is frames and how long each shows, in seconds. GIF stores delays in
hundredths of a second, so :func:`gif_delays` rounds the frames' *start times* (not each
delay on its own): the delays vary by one hundredth where needed and add up to the clip's
length within one hundredth. An MP4 has a fixed frame rate, so each frame is repeated for
the slots its time covers, rounded the same way.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from totter.atomic import atomic_path
from totter.game import UPDATES_PER_SECOND

#: GIF delays are counted in these (seconds).
GIF_TICK = 0.01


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
            raise ValueError(f"{len(self.frames)} frames but {len(self.durations)} durations")
        if not self.frames:
            raise ValueError("no frames")

    def __len__(self) -> int:
        return len(self.frames)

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
        holds = [float(hold)] if isinstance(hold, (int, float)) else [float(h) for h in hold]
        if len(frames) != len(updates) + len(holds) - 1:
            raise ValueError("need one frame per update and one per extra hold")
        steps = np.diff(np.asarray(updates, dtype=np.int64)) / UPDATES_PER_SECOND
        return cls(list(frames), [float(t) for t in steps] + holds, UPDATES_PER_SECOND / stride)


def frame_indices(n_updates: int, stride: int = 1) -> list[int]:
    """State indices drawn for a run of ``n_updates`` updates: 0, stride, ..., and the end.

    A trace holds ``n_updates + 1`` states (index 0 = spawn); the last state is always
    included so the final pose is shown.
    """
    if stride < 1:
        raise ValueError(f"stride must be at least 1, got {stride}")
    if n_updates < 0:
        raise ValueError(f"n_updates must be at least 0, got {n_updates}")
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


def _as_clip(frames: Clip | Sequence[object], fps: float | None) -> Clip:
    if isinstance(frames, Clip):
        return frames
    frames = list(frames)
    if not frames:
        raise ValueError("no frames to write")
    rate = 15.0 if fps is None else float(fps)
    return Clip(frames, [1.0 / rate] * len(frames), rate)


def save_gif(frames: Clip | Sequence[object], path: str | Path, fps: float | None = None) -> Path:
    """Write a looping GIF with Pillow (a GIF whatever the file's suffix).

    A :class:`Clip` plays at its own durations; a list of frames at ``fps`` (default 15).
    Written atomically: the file is complete or not there (an old one stays as it was).
    """
    clip = _as_clip(frames, fps)
    delays = gif_delays(clip.durations)
    kept = [(f, d) for f, d in zip(clip.frames, delays, strict=True) if d > 0]
    if not kept:  # every frame shorter than a tick: show the last one
        kept = [(clip.frames[-1], 10)]
    path = Path(path)
    first, *rest = (f for f, _ in kept)
    with atomic_path(path) as tmp:
        first.save(  # type: ignore[attr-defined]
            tmp,
            format="GIF",
            save_all=True,
            append_images=list(rest),
            duration=[d for _, d in kept],
            loop=0,
            optimize=False,
        )
    return path


def save_mp4(frames: Clip | Iterable[object], path: str | Path, fps: float | None = None) -> Path:
    """Write an H.264 MP4 with imageio-ffmpeg (an optional dependency).

    A :class:`Clip` plays at its durations at its own frame rate (each frame repeated for
    the slots its time covers); a list of frames at ``fps`` (default 15) each. The file is
    an MP4 whatever its suffix, written atomically (complete or not there).

    Raises:
        RuntimeError: If imageio-ffmpeg is not installed (naming the extra to install).
    """
    try:
        import imageio_ffmpeg
    except ImportError:
        raise RuntimeError(
            "MP4 output needs imageio-ffmpeg: pip install 'totter[video]' (or write a GIF instead)"
        ) from None
    clip = _as_clip(frames if isinstance(frames, Clip) else list(frames), fps)
    rate = clip.fps if fps is None else float(fps)
    repeats = _slots(clip.durations, rate)
    path = Path(path)
    w, h = clip.frames[0].size  # type: ignore[attr-defined]
    with atomic_path(path) as tmp:
        writer = imageio_ffmpeg.write_frames(
            str(tmp),
            (w, h),
            fps=rate,
            macro_block_size=1,
            pix_fmt_in="rgb24",
            output_params=["-f", "mp4"],  # the container from the flag, not the suffix
        )
        writer.send(None)
        for f, n in zip(clip.frames, repeats, strict=True):
            data = np.asarray(f.convert("RGB")).tobytes()  # type: ignore[attr-defined]
            for _ in range(n):
                writer.send(data)
        writer.close()
    return path


def save_video(frames: Clip | Sequence[object], path: str | Path, fps: float | None = None) -> Path:
    """Write a GIF or an MP4, chosen by the file suffix (``.gif`` or ``.mp4``)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".gif":
        return save_gif(frames, path, fps)
    if suffix == ".mp4":
        return save_mp4(frames, path, fps)
    raise ValueError(f"unknown video format {suffix or '(none)'!r}: use .gif or .mp4")
