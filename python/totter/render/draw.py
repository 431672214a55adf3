"""Draw QWOP frames from body states, and write them as GIF or MP4.

Geometry follows the game (``totter.game``'s scene facts): 20 pixels per world unit, +y down,
angles clockwise on screen, every body part a box with the half-extents of its sprite,
the track's top surface at y = 9.14275, the hurdle at x = 500 (50 m), the start line
sprite at x = 4.5 and the finish at x = 1000 (100 m). The camera follows the torso as the
game's does: x = (torso x - 14) * 20 pixels, and it rises with the torso when the torso is
high in the air (y < -5). The vertical framing (where the track sits on screen) is ours.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path

import numpy as np

from totter.atomic import atomic_path
from totter.game import (
    FINISH_X,
    HURDLE_BOXES,
    PART_HALF_EXTENTS,
    PARTS,
    PIXELS_PER_UNIT,
    START_X,
    TRACK_TOP_Y,
)
from totter.units import UPDATES_PER_SECOND

# Far-side limbs first, then the torso and head, then the near side (as the game layers).
_DRAW_ORDER = (
    "rightArm",
    "rightForearm",
    "rightThigh",
    "rightCalf",
    "rightFoot",
    "torso",
    "head",
    "leftThigh",
    "leftCalf",
    "leftFoot",
    "leftArm",
    "leftForearm",
)
_SKIN = (236, 190, 150)
_SKIN_FAR = (205, 160, 125)
_COLOURS: dict[str, tuple[int, int, int]] = {
    "torso": (245, 245, 245),
    "head": _SKIN,
    "leftArm": _SKIN,
    "leftForearm": _SKIN,
    "rightArm": _SKIN_FAR,
    "rightForearm": _SKIN_FAR,
    "leftThigh": (40, 70, 160),
    "rightThigh": (30, 52, 125),
    "leftCalf": _SKIN,
    "rightCalf": _SKIN_FAR,
    "leftFoot": (250, 250, 250),
    "rightFoot": (215, 215, 215),
}
_SKY = (226, 232, 240)
_TRACK = (181, 83, 44)
_LINE = (255, 255, 255)
_OUTLINE = (40, 30, 30)

_PART_INDEX = {name: i for i, name in enumerate(PARTS)}
#: How much of the ghost runner shows over the scene behind it (0: none, 1: solid).
GHOST_OPACITY = 0.35


def _box(cx: float, cy: float, angle: float, hx: float, hy: float) -> list[tuple[float, float]]:
    c, s = math.cos(angle), math.sin(angle)
    pts = []
    for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        x, y = sx * hx, sy * hy
        pts.append((cx + c * x - s * y, cy + s * x + c * y))
    return pts


def _camera(bodies: np.ndarray, width: int, height: int, scale: float) -> tuple[float, float]:
    """Top-left corner of the view in world pixels (before the output scale)."""
    torso_x, torso_y = (
        float(bodies[_PART_INDEX["torso"], 0]),
        float(bodies[_PART_INDEX["torso"], 1]),
    )
    view_w, view_h = width / scale, height / scale
    cam_x = (torso_x - 14.0) * PIXELS_PER_UNIT if math.isfinite(torso_x) else -280.0
    cam_x = min(max(cam_x, -1200.0), 20933.0)
    # Ground top at 90% of the view height; follow the torso up when it is high.
    cam_y = TRACK_TOP_Y * PIXELS_PER_UNIT - 0.9 * view_h
    if math.isfinite(torso_y) and torso_y < -5:
        cam_y = min(cam_y, torso_y * PIXELS_PER_UNIT - 0.3 * view_h)
    del view_w
    return cam_x, cam_y


def _check_bodies(bodies: np.ndarray) -> np.ndarray:
    arr = np.asarray(bodies, dtype=np.float64)
    if arr.shape != (len(PARTS), 6):
        raise ValueError(f"bodies must have shape ({len(PARTS)}, 6), got {arr.shape}")
    return arr


def draw_frame(
    bodies: np.ndarray,
    *,
    distance: float | None = None,
    game_seconds: float | None = None,
    width: int = 640,
    height: int = 400,
    caption: str | None = None,
    ghost: np.ndarray | None = None,
) -> object:
    """Draw one frame of the game.

    Args:
        bodies: Float array (12, 6): x, y, angle, vx, vy, omega per part in
            ``totter.game.PARTS`` order (world units, +y down).
        distance: The distance to print (metres); default: torso x / 10.
        game_seconds: If given, the game timer is printed too.
        width: Image width in pixels (640 = the game's screen; the view scales with it).
        height: Image height in pixels.
        caption: Extra text for the bottom-left corner.
        ghost: A second runner's bodies, drawn faded behind the first (the camera
            follows the first); its lead or lag in metres is printed beside the distance.

    Returns:
        A ``PIL.Image.Image`` in RGB mode.

    Raises:
        ValueError: If ``bodies`` or ``ghost`` is not a (12, 6) array.
    """
    from PIL import Image, ImageDraw

    arr = _check_bodies(bodies)
    ghost_arr = None if ghost is None else _check_bodies(ghost)
    scale = width / 640.0
    cam_x, cam_y = _camera(arr, width, height, scale)

    def to_screen(x: float, y: float) -> tuple[float, float]:
        return ((x * PIXELS_PER_UNIT - cam_x) * scale, (y * PIXELS_PER_UNIT - cam_y) * scale)

    img = Image.new("RGB", (width, height), _SKY)
    d = ImageDraw.Draw(img)
    # Track.
    _, ground = to_screen(0.0, TRACK_TOP_Y)
    d.rectangle([0, ground, width, height], fill=_TRACK)
    for frac in (0.35, 0.7):
        y = ground + (height - ground) * frac
        d.line([0, y, width, y], fill=(205, 120, 85), width=max(1, round(2 * scale)))
    # A tick every metre (10 world units), labelled every 10 m; the start and finish lines.
    left_x = cam_x / PIXELS_PER_UNIT
    right_x = (cam_x + width / scale) / PIXELS_PER_UNIT
    for mark in range(math.floor(left_x / 10.0) * 10, int(right_x) + 10, 10):
        sx, _ = to_screen(float(mark), TRACK_TOP_Y)
        big = mark % 100 == 0
        d.line([sx, ground, sx, ground + (8 if big else 4) * scale], fill=_LINE, width=1)
        if big:
            d.text((sx + 2, ground + 9 * scale), f"{mark // 10}m", fill=_LINE)
    for line_x in (START_X, FINISH_X):
        sx, _ = to_screen(line_x, TRACK_TOP_Y)
        if -10 <= sx <= width + 10:
            d.rectangle([sx - 2 * scale, ground, sx + 2 * scale, height], fill=_LINE)
    # Hurdle (drawn where the game places it; it is not in the bodies array).
    for cx, cy, hx, hy in HURDLE_BOXES:
        pts = [to_screen(x, y) for x, y in _box(cx, cy, 0.0, hx, hy)]
        if max(p[0] for p in pts) >= 0 and min(p[0] for p in pts) <= width:
            d.polygon(pts, fill=(250, 250, 250), outline=_OUTLINE)
    # The ghost, faded: drawn on its own layer and blended in, behind the runner.
    if ghost_arr is not None:
        layer = img.copy()
        _draw_runner(ImageDraw.Draw(layer), ghost_arr, to_screen)
        img = Image.blend(img, layer, GHOST_OPACITY)
        d = ImageDraw.Draw(img)
    _draw_runner(d, arr, to_screen)
    # Text: the distance as the game shows it, centred at the top.
    if distance is None:
        distance = _torso_metres(arr)
    text = f"{distance:.1f} metres"
    if game_seconds is not None:
        text += f"   {game_seconds:.1f} s"
    if ghost_arr is not None:
        text += f"   ghost {_torso_metres(ghost_arr) - _torso_metres(arr):+.1f} m"
        _draw_track_strip(d, arr, ghost_arr, width, scale)
    tw = d.textlength(text)
    d.text(((width - tw) / 2, 12 * scale), text, fill=(20, 20, 20))
    if caption:
        d.text((6, height - 14), caption, fill=_LINE)
    return img


def _torso_metres(bodies: np.ndarray) -> float:
    torso_x = bodies[_PART_INDEX["torso"], 0]
    return float(torso_x) / 10.0 if math.isfinite(torso_x) else 0.0


def _draw_runner(d: object, bodies: np.ndarray, to_screen: Callable) -> None:
    """The 12 parts as rotated boxes, far side first (parts with NaN state are skipped)."""
    for name in _DRAW_ORDER:
        x, y, angle = bodies[_PART_INDEX[name], :3]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(angle)):
            continue
        hx, hy = PART_HALF_EXTENTS[name]
        pts = [to_screen(px, py) for px, py in _box(x, y, angle, hx, hy)]
        d.polygon(pts, fill=_COLOURS[name], outline=_OUTLINE)  # type: ignore[attr-defined]


def _draw_track_strip(
    d: object, bodies: np.ndarray, ghost: np.ndarray, width: int, scale: float
) -> None:
    """A line for the 100 m under the text, with a dot for each runner (the ghost's hollow).

    The camera follows the first runner, so a ghost metres ahead or behind is off the
    view; the strip shows where it is.
    """
    left, right, y = 20 * scale, width - 20 * scale, 12 * scale + 20
    r = max(2.0, 3 * scale)
    d.line([left, y, right, y], fill=_OUTLINE, width=1)  # type: ignore[attr-defined]
    for arr, fill in ((ghost, None), (bodies, _OUTLINE)):
        frac = min(max(_torso_metres(arr) / 100.0, 0.0), 1.0)
        x = left + frac * (right - left)
        box = [x - r, y - r, x + r, y + r]
        d.ellipse(box, fill=fill, outline=_OUTLINE)  # type: ignore[attr-defined]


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


def render_frames(
    trace: np.ndarray,
    n_updates: int | None = None,
    *,
    stride: int = 1,
    width: int = 640,
    height: int = 400,
    caption: str | None = None,
) -> list[object]:
    """Draw the frames of one run's trace.

    Args:
        trace: Float array (T + 1, 12, 6) of states (index 0 = spawn; NaN after the end).
        n_updates: Updates the run lasted (default: the last finite state).
        stride: Draw every ``stride``-th state (see :func:`frame_indices`).
        width: Image width.
        height: Image height.
        caption: Text for every frame's bottom-left corner.

    Returns:
        A list of ``PIL.Image.Image``, ``len(frame_indices(n_updates, stride))`` long
        (:func:`iter_frames` draws them one at a time instead).
    """
    return list(
        iter_frames(trace, n_updates, stride=stride, width=width, height=height, caption=caption)
    )


def iter_frames(
    trace: np.ndarray,
    n_updates: int | None = None,
    *,
    stride: int = 1,
    width: int = 640,
    height: int = 400,
    caption: str | None = None,
) -> Iterator[object]:
    """The frames of :func:`render_frames`, drawn one at a time as they are taken.

    The trace is checked at once (before the first frame is asked for).
    """
    tr = np.asarray(trace, dtype=np.float64)
    if tr.ndim != 3 or tr.shape[1:] != (len(PARTS), 6):
        raise ValueError(f"a trace must have shape (T + 1, {len(PARTS)}, 6), got {tr.shape}")
    if n_updates is None:
        finite = np.isfinite(tr[:, 0, 0])
        n_updates = int(np.nonzero(finite)[0][-1]) if finite.any() else 0
    n_updates = min(int(n_updates), tr.shape[0] - 1)
    return (
        draw_frame(
            tr[k], game_seconds=k / UPDATES_PER_SECOND, width=width, height=height, caption=caption
        )
        for k in frame_indices(n_updates, stride)
    )


def render_race(
    trace: np.ndarray,
    n_updates: int,
    ghost_trace: np.ndarray,
    ghost_updates: int,
    *,
    card: Sequence[str],
    stride: int = 1,
    width: int = 640,
    height: int = 400,
    caption: str | None = None,
    card_frames: int = 1,
) -> list[object]:
    """Two runs on one track, the ghost faded, then a card over the last frame.

    Both runs are drawn at the same update; a run that has ended stays in its last
    pose until the other ends. The camera follows the first run.

    Args:
        trace: The first run's trace, (T + 1, 12, 6).
        n_updates: Updates the first run lasted.
        ghost_trace: The ghost's trace.
        ghost_updates: Updates the ghost lasted.
        card: Lines of text for the card on the last frame (each run's finish time).
        stride: Draw every ``stride``-th update (see :func:`frame_indices`).
        width: Image width.
        height: Image height.
        caption: Text for every frame's bottom-left corner.
        card_frames: Times the card frame is repeated (how long it shows).

    Returns:
        A list of ``PIL.Image.Image``: the race, then the card (:func:`iter_race` draws
        them one at a time instead).
    """
    return list(
        iter_race(
            trace,
            n_updates,
            ghost_trace,
            ghost_updates,
            card=card,
            stride=stride,
            width=width,
            height=height,
            caption=caption,
            card_frames=card_frames,
        )
    )


def iter_race(
    trace: np.ndarray,
    n_updates: int,
    ghost_trace: np.ndarray,
    ghost_updates: int,
    *,
    card: Sequence[str],
    stride: int = 1,
    width: int = 640,
    height: int = 400,
    caption: str | None = None,
    card_frames: int = 1,
) -> Iterator[object]:
    """The frames of :func:`render_race`, drawn one at a time (traces checked at once)."""
    tr, gt = (np.asarray(t, dtype=np.float64) for t in (trace, ghost_trace))
    for t in (tr, gt):
        if t.ndim != 3 or t.shape[1:] != (len(PARTS), 6):
            raise ValueError(f"a trace must have shape (T + 1, {len(PARTS)}, 6), got {t.shape}")
    n = min(int(n_updates), tr.shape[0] - 1)
    ng = min(int(ghost_updates), gt.shape[0] - 1)

    def frames() -> Iterator[object]:
        last = None
        for k in frame_indices(max(n, ng), stride):
            last = draw_frame(
                tr[min(k, n)],
                ghost=gt[min(k, ng)],
                game_seconds=k / UPDATES_PER_SECOND,
                width=width,
                height=height,
                caption=caption,
            )
            yield last
        closing = _draw_card(last, card)
        for _ in range(max(1, card_frames)):
            yield closing

    return frames()


def race_frames(n_updates: int, ghost_updates: int, stride: int, card_frames: int) -> int:
    """How many frames :func:`render_race` gives."""
    return len(frame_indices(max(n_updates, ghost_updates), stride)) + max(1, card_frames)


#: Peak memory of a process that draws a video, beside its frames: Python, numpy,
#: Pillow and the engine, measured (``tests/render/test_video_memory.py``).
VIDEO_BASE_BYTES = 120 * 1024**2


def video_memory_bytes(frames: int, width: int, height: int, *, gif: bool) -> int:
    """The peak memory of drawing and writing a video of ``frames`` frames, estimated.

    Frames are drawn one at a time and streamed to the writer. An MP4 keeps none of
    them (ffmpeg encodes as they come). A GIF's writer (Pillow) keeps every frame,
    reduced to its palette (a byte a pixel, and about an eighth more), until the file
    is written; the estimate
    adds a few RGB frames in flight and the process's own base. Measured peaks are
    within 1.5 times of it (``tests/render/test_video_memory.py``).
    """
    pixels = width * height
    # A palette frame is a byte a pixel; Pillow's bookkeeping adds about an eighth (measured).
    kept = frames * pixels * 9 // 8 if gif else 0
    return VIDEO_BASE_BYTES + kept + 8 * pixels * 3


def _draw_card(frame: object, lines: Sequence[str]) -> object:
    """The frame, darkened under a centred box of text lines."""
    from PIL import ImageDraw

    img = frame.copy()  # type: ignore[attr-defined]
    d = ImageDraw.Draw(img)
    w, h = img.size
    line_h = 16
    box_w = max([d.textlength(t) for t in lines] + [40.0]) + 24
    box_h = line_h * len(lines) + 16
    x0, y0 = (w - box_w) / 2, (h - box_h) / 2
    d.rectangle([x0, y0, x0 + box_w, y0 + box_h], fill=(30, 30, 40), outline=_LINE)
    for i, text in enumerate(lines):
        tw = d.textlength(text)
        d.text(((w - tw) / 2, y0 + 8 + i * line_h), text, fill=_LINE)
    return img


def save_gif(frames: Iterable[object], path: str | Path, fps: float = 15.0) -> Path:
    """Write frames as a looping GIF with Pillow (a GIF whatever the file's suffix).

    ``frames`` may be a generator: each frame is drawn as the writer takes it (Pillow
    still keeps each one, as palette indices, until the file is written). Written
    atomically: the file is complete or not there (an old one stays as it was).
    """
    it = iter(frames)
    first = next(it, None)
    if first is None:
        raise ValueError("no frames to write")
    path = Path(path)
    duration = max(20, round(1000.0 / fps))
    with atomic_path(path) as tmp:
        first.save(  # type: ignore[attr-defined]
            tmp,
            format="GIF",
            save_all=True,
            append_images=it,
            duration=duration,
            loop=0,
            optimize=False,
        )
    return path


def save_mp4(frames: Iterable[object], path: str | Path, fps: float = 15.0) -> Path:
    """Write frames as an H.264 MP4 with imageio-ffmpeg (an optional dependency).

    The file is an MP4 whatever its suffix, written atomically (complete or not there).

    Raises:
        RuntimeError: If imageio-ffmpeg is not installed (naming the extra to install).
    """
    try:
        import imageio_ffmpeg
    except ImportError:
        raise RuntimeError(
            "MP4 output needs imageio-ffmpeg: pip install 'totter[video]' (or write a GIF instead)"
        ) from None
    it = iter(frames)  # a generator is encoded as it is drawn: no frame is kept
    first = next(it, None)
    if first is None:
        raise ValueError("no frames to write")
    path = Path(path)
    w, h = first.size  # type: ignore[attr-defined]
    with atomic_path(path) as tmp:
        writer = imageio_ffmpeg.write_frames(
            str(tmp),
            (w, h),
            fps=fps,
            macro_block_size=1,
            pix_fmt_in="rgb24",
            output_params=["-f", "mp4"],  # the container from the flag, not the suffix
        )
        writer.send(None)
        for f in itertools.chain([first], it):
            writer.send(np.asarray(f.convert("RGB")).tobytes())  # type: ignore[attr-defined]
        writer.close()
    return path


def save_video(frames: Iterable[object], path: str | Path, fps: float = 15.0) -> Path:
    """Write a GIF or an MP4, chosen by the file suffix (``.gif`` or ``.mp4``)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".gif":
        return save_gif(frames, path, fps)
    if suffix == ".mp4":
        return save_mp4(frames, path, fps)
    raise ValueError(f"unknown video format {suffix or '(none)'!r}: use .gif or .mp4")
