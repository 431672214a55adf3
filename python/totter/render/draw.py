"""Draw QWOP frames from body states, and write them as GIF or MP4.

Geometry follows the game (the game spec, shared/spec/qwop.md, sections 2, 4 and 6):
20 pixels per world unit, +y down, angles clockwise on screen, every body part a box with
the half-extents of its sprite, the track's top surface at y = 9.14275, the hurdle at
x = 500 (50 m), the start line sprite at x = 4.5 and the finish at x = 1000 (100 m). The
camera follows the torso as the game's does: x = (torso x - 14) * 20 pixels, and it rises
with the torso when the torso is high in the air (y < -5). The vertical framing (where the
track sits on screen) is ours.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from totter.game import PART_HALF_EXTENTS, PARTS

#: Pixels per world unit (the game's worldScale).
WORLD_SCALE = 20.0
#: Half-extents (world units) of every body part's box, from the game's sprite atlas.
HALF_EXTENTS: dict[str, tuple[float, float]] = PART_HALF_EXTENTS
#: Top surface of the track (world y).
GROUND_Y = 9.14275
#: Hurdle boxes at rest: (centre x, centre y, half-width, half-height).
HURDLE_BOXES = ((500.0, 8.775, 1.675, 0.3), (500.865, 5.0575, 0.5375, 3.65))
START_X = 4.5
FINISH_X = 1000.0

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
    cam_x = (torso_x - 14.0) * WORLD_SCALE if math.isfinite(torso_x) else -280.0
    cam_x = min(max(cam_x, -1200.0), 20933.0)
    # Ground top at 90% of the view height; follow the torso up when it is high.
    cam_y = GROUND_Y * WORLD_SCALE - 0.9 * view_h
    if math.isfinite(torso_y) and torso_y < -5:
        cam_y = min(cam_y, torso_y * WORLD_SCALE - 0.3 * view_h)
    del view_w
    return cam_x, cam_y


def draw_frame(
    bodies: np.ndarray,
    *,
    distance: float | None = None,
    game_seconds: float | None = None,
    width: int = 640,
    height: int = 400,
    caption: str | None = None,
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

    Returns:
        A ``PIL.Image.Image`` in RGB mode.

    Raises:
        ValueError: If ``bodies`` is not a (12, 6) array.
    """
    from PIL import Image, ImageDraw

    arr = np.asarray(bodies, dtype=np.float64)
    if arr.shape != (len(PARTS), 6):
        raise ValueError(f"bodies must have shape ({len(PARTS)}, 6), got {arr.shape}")
    scale = width / 640.0
    cam_x, cam_y = _camera(arr, width, height, scale)

    def to_screen(x: float, y: float) -> tuple[float, float]:
        return ((x * WORLD_SCALE - cam_x) * scale, (y * WORLD_SCALE - cam_y) * scale)

    img = Image.new("RGB", (width, height), _SKY)
    d = ImageDraw.Draw(img)
    # Track.
    _, ground = to_screen(0.0, GROUND_Y)
    d.rectangle([0, ground, width, height], fill=_TRACK)
    for frac in (0.35, 0.7):
        y = ground + (height - ground) * frac
        d.line([0, y, width, y], fill=(205, 120, 85), width=max(1, round(2 * scale)))
    # A tick every metre (10 world units), labelled every 10 m; the start and finish lines.
    left_x = cam_x / WORLD_SCALE
    right_x = (cam_x + width / scale) / WORLD_SCALE
    for mark in range(math.floor(left_x / 10.0) * 10, int(right_x) + 10, 10):
        sx, _ = to_screen(float(mark), GROUND_Y)
        big = mark % 100 == 0
        d.line([sx, ground, sx, ground + (8 if big else 4) * scale], fill=_LINE, width=1)
        if big:
            d.text((sx + 2, ground + 9 * scale), f"{mark // 10}m", fill=_LINE)
    for line_x in (START_X, FINISH_X):
        sx, _ = to_screen(line_x, GROUND_Y)
        if -10 <= sx <= width + 10:
            d.rectangle([sx - 2 * scale, ground, sx + 2 * scale, height], fill=_LINE)
    # Hurdle (drawn where the game places it; it is not in the bodies array).
    for cx, cy, hx, hy in HURDLE_BOXES:
        pts = [to_screen(x, y) for x, y in _box(cx, cy, 0.0, hx, hy)]
        if max(p[0] for p in pts) >= 0 and min(p[0] for p in pts) <= width:
            d.polygon(pts, fill=(250, 250, 250), outline=_OUTLINE)
    # Runner.
    for name in _DRAW_ORDER:
        x, y, angle = arr[_PART_INDEX[name], :3]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(angle)):
            continue
        hx, hy = HALF_EXTENTS[name]
        pts = [to_screen(px, py) for px, py in _box(x, y, angle, hx, hy)]
        d.polygon(pts, fill=_COLOURS[name], outline=_OUTLINE)
    # Text: the distance as the game shows it, centred at the top.
    if distance is None:
        torso_x = arr[_PART_INDEX["torso"], 0]
        distance = float(torso_x) / 10.0 if math.isfinite(torso_x) else 0.0
    text = f"{distance:.1f} metres"
    if game_seconds is not None:
        text += f"   {game_seconds:.1f} s"
    tw = d.textlength(text)
    d.text(((width - tw) / 2, 12 * scale), text, fill=(20, 20, 20))
    if caption:
        d.text((6, height - 14), caption, fill=_LINE)
    return img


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
        A list of ``PIL.Image.Image``, ``len(frame_indices(n_updates, stride))`` long.
    """
    tr = np.asarray(trace, dtype=np.float64)
    if tr.ndim != 3 or tr.shape[1:] != (len(PARTS), 6):
        raise ValueError(f"a trace must have shape (T + 1, {len(PARTS)}, 6), got {tr.shape}")
    if n_updates is None:
        finite = np.isfinite(tr[:, 0, 0])
        n_updates = int(np.nonzero(finite)[0][-1]) if finite.any() else 0
    n_updates = min(int(n_updates), tr.shape[0] - 1)
    return [
        draw_frame(tr[k], game_seconds=k / 30.0, width=width, height=height, caption=caption)
        for k in frame_indices(n_updates, stride)
    ]


def save_gif(frames: Sequence[object], path: str | Path, fps: float = 15.0) -> Path:
    """Write frames as a looping GIF with Pillow."""
    if not frames:
        raise ValueError("no frames to write")
    path = Path(path)
    duration = max(20, round(1000.0 / fps))
    first, *rest = frames
    first.save(  # type: ignore[attr-defined]
        path, save_all=True, append_images=list(rest), duration=duration, loop=0, optimize=False
    )
    return path


def save_mp4(frames: Iterable[object], path: str | Path, fps: float = 15.0) -> Path:
    """Write frames as an H.264 MP4 with imageio-ffmpeg (an optional dependency).

    Raises:
        RuntimeError: If imageio-ffmpeg is not installed (naming the extra to install).
    """
    try:
        import imageio_ffmpeg
    except ImportError:
        raise RuntimeError(
            "MP4 output needs imageio-ffmpeg: pip install 'totter[video]' (or write a GIF instead)"
        ) from None
    frames = list(frames)
    if not frames:
        raise ValueError("no frames to write")
    path = Path(path)
    w, h = frames[0].size  # type: ignore[attr-defined]
    writer = imageio_ffmpeg.write_frames(
        str(path), (w, h), fps=fps, macro_block_size=1, pix_fmt_in="rgb24"
    )
    writer.send(None)
    for f in frames:
        writer.send(np.asarray(f.convert("RGB")).tobytes())  # type: ignore[attr-defined]
    writer.close()
    return path


def save_video(frames: Sequence[object], path: str | Path, fps: float = 15.0) -> Path:
    """Write a GIF or an MP4, chosen by the file suffix (``.gif`` or ``.mp4``)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".gif":
        return save_gif(frames, path, fps)
    if suffix == ".mp4":
        return save_mp4(frames, path, fps)
    raise ValueError(f"unknown video format {suffix or '(none)'!r}: use .gif or .mp4")
