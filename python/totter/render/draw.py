"""Draw QWOP frames from game states, as the browser pages draw them.

Geometry follows the game (``totter.game``'s scene facts): 20 pixels per world unit, +y
down, angles clockwise on screen, the track's top surface at y = 9.14275, the hurdle at
x = 500 (50 m), the start line at x = 4.5 and the finish at x = 1000 (100 m); the camera
is the game's (x = (torso x - 14) * 20 pixels while the runner is up). What is drawn and in
which colours is :mod:`totter.render.look`, the rules the web pages' ``draw.js`` follows
too: the runner in kit, the track with its metre marks, the HUD with the game's score, its
clock and the keys held, and a stamp at the end of the game.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

import totter.render.look as look
from totter.errors import InputError
from totter.game import (
    CAMERA_LEAD,
    FINISH_X,
    HURDLE_BOXES,
    PARTS,
    PIXELS_PER_UNIT,
    SCREEN,
    START_X,
    TRACK_END_X,
    TRACK_TOP_Y,
    UNITS_PER_METRE,
    UPDATES_PER_SECOND,
    WALL,
)
from totter.render.film import Film, film_from_trace, shown_score
from totter.render.video import Clip, Reel, durations_at, frame_indices

_TORSO = PARTS.index("torso")
#: The game's screen, which an image of the default size is.
SCREEN_W, SCREEN_H = SCREEN["width"], SCREEN["height"]
#: The hurdle at rest (the state rows of ``Game().hurdle``: x, y, angle).
_HURDLE_AT_REST = np.array([[x, y, 0.0] for x, y, _, _ in HURDLE_BOXES])
#: Game seconds the last frame of a single run stays on screen.
END_HOLD_SECONDS = 2.0
#: Kept for callers of the earlier module: see ``look.GHOST_OPACITY``.
GHOST_OPACITY = look.GHOST_OPACITY


@dataclass(frozen=True)
class View:
    """Where the camera is: screen = ((x * 20 - cam_x) * scale, (y * 20 + y0) * scale)."""

    cam_x: float
    y0: float
    scale: float

    def to_screen(self, x: float, y: float) -> tuple[float, float]:
        """A world point on the image, in pixels."""
        s = PIXELS_PER_UNIT
        return ((x * s - self.cam_x) * self.scale, (y * s + self.y0) * self.scale)


def view_for(bodies: np.ndarray, camera_x: float | None, width: int, height: int) -> View:
    """The view of a state: the game's camera x, and the track low on the screen.

    The view rises with the torso when it is high in the air (``look.LAYOUT``).
    """
    scale = width / SCREEN_W
    torso_x, torso_y = float(bodies[_TORSO, 0]), float(bodies[_TORSO, 1])
    if camera_x is None or not math.isfinite(camera_x):
        camera_x = (torso_x - CAMERA_LEAD) * PIXELS_PER_UNIT if math.isfinite(torso_x) else -200.0
    lay = look.LAYOUT
    y0 = lay["world_y0"]
    if math.isfinite(torso_y) and torso_y < lay["follow_y"]:
        y0 = max(y0, lay["follow_at"] * height / scale - torso_y * PIXELS_PER_UNIT)
    return View(float(camera_x), float(y0), scale)


@cache
def _font(size: int) -> object:
    from PIL import ImageFont

    return ImageFont.load_default(size)


@cache
def _sky(width: int, height: int) -> object:
    from PIL import Image

    top, bottom = (np.array(look.rgb(look.COLOURS[k]), float) for k in ("sky_top", "sky_bottom"))
    t = np.linspace(0.0, 1.0, height)[:, None]
    rows = np.round(top + (bottom - top) * t).astype(np.uint8)
    return Image.fromarray(np.repeat(rows[:, None, :], width, axis=1), "RGB")


def _c(name: str) -> tuple[int, int, int]:
    return look.rgb(look.COLOURS[name])


def _background(img: object, view: View, width: int, height: int) -> None:
    """The sky and the stands behind the track (they scroll at half the track's speed)."""
    from PIL import ImageDraw

    img.paste(_sky(width, height))  # type: ignore[attr-defined]
    d = ImageDraw.Draw(img)
    s = view.scale
    par = view.cam_x * 0.5
    top = view.y0 + TRACK_TOP_Y * PIXELS_PER_UNIT - 120
    first = math.floor(par / 120)
    for i in range(-1, int(SCREEN_W / 120) + 3):
        x = first * 120 + i * 120 - par
        y = top + (10 if (i + first) % 2 else 0)
        d.rectangle([x * s, y * s, (x + 116) * s, (y + 120) * s], fill=_c("stands"))
        d.rectangle([x * s, y * s, (x + 116) * s, (y + 6) * s], fill=_c("stands_top"))
        _crowd(d, x, y, first + i, s)


def _crowd(d: object, x: float, y: float, block: int, s: float) -> None:
    """Heads and shoulders in rows in one stand, coloured in turn by place."""
    c = look.CROWD_LAYOUT
    head = _c("stands_top")  # heads in silhouette
    for row in range(int(c["rows"])):
        for col in range(int(c["columns"])):
            cx = x + c["x0"] + col * c["dx"] + (c["dx"] / 2 if row % 2 else 0)
            cy = y + c["y0"] + row * c["dy"]
            shirt = look.rgb(look.CROWD[(col * 7 + row * 3 + block * 5) % len(look.CROWD)])
            r = c["head"]
            d.rectangle(
                [(cx - 1.6 * r) * s, (cy + r) * s, (cx + 1.6 * r) * s, (cy + 3 * r) * s], fill=shirt
            )  # type: ignore[attr-defined]
            d.ellipse([(cx - r) * s, (cy - r) * s, (cx + r) * s, (cy + r) * s], fill=head)  # type: ignore[attr-defined]


def _track(d: object, view: View, width: int, height: int) -> None:
    """The track, its lines and metre marks, the start, the finish and the back wall."""
    lay, s = look.LAYOUT, view.scale
    _, top = view.to_screen(0.0, TRACK_TOP_Y)
    x0 = max(0.0, view.to_screen(WALL["x"], 0.0)[0])
    x1 = min(float(width), view.to_screen(TRACK_END_X, 0.0)[0])
    if x1 > x0:
        d.rectangle([x0, top, x1, height], fill=_c("track"))  # type: ignore[attr-defined]
        sand = view.to_screen(FINISH_X - lay["sand_before_finish"], 0.0)[0]
        if sand < x1:
            d.rectangle([max(sand, x0), top, x1, height], fill=_c("sand"))  # type: ignore[attr-defined]
        d.rectangle([x0, top, x1, top + 3 * s], fill=_c("track_line"))  # type: ignore[attr-defined]
        d.rectangle([x0, top + 28 * s, x1, top + 30 * s], fill=_c("track_line"))  # type: ignore[attr-defined]
    # A tick every metre, a long one with its label every 10 m.
    marks = lay["marks"]
    left = view.cam_x / PIXELS_PER_UNIT / UNITS_PER_METRE
    right = (view.cam_x + width / s) / PIXELS_PER_UNIT / UNITS_PER_METRE
    font = _font(max(6, round(marks["label_size"] * s)))
    for metre in range(max(0, math.floor(left) - 1), min(int(right) + 2, 111)):
        sx, _ = view.to_screen(metre * UNITS_PER_METRE, 0.0)
        major = metre % 10 == 0
        length = (marks["major"] if major else marks["minor"]) * s
        d.rectangle([sx - 1 * s, top + 3 * s, sx + 1 * s, top + 3 * s + length], fill=_c("mark"))  # type: ignore[attr-defined]
        if major:
            d.text(
                (sx + 16 * s, top + marks["label_y"] * s),
                f"{metre}m",
                fill=_c("mark"),
                font=font,
                anchor="ms",
            )  # type: ignore[attr-defined]
    start, _ = view.to_screen(START_X, 0.0)
    d.rectangle([start - 3 * s, top, start + 3 * s, height], fill=_c("start"))  # type: ignore[attr-defined]
    fin, _ = view.to_screen(FINISH_X, 0.0)
    if -40 * s < fin < width + 40 * s:
        for i in range(math.ceil((height - top) / (6 * s))):
            for j in range(2):
                colour = "finish_dark" if (i + j) % 2 else "finish_light"
                y = top + i * 6 * s
                d.rectangle(
                    [fin - 6 * s + j * 6 * s, y, fin + j * 6 * s, y + 6 * s], fill=_c(colour)
                )  # type: ignore[attr-defined]
        banner = look.LAYOUT["finish_banner"]
        d.rectangle(
            [fin - 1 * s, top - banner["height"] * s, fin + 1 * s, top], fill=_c("finish_dark")
        )  # type: ignore[attr-defined]
        d.text(
            (fin, top - (banner["height"] + 4) * s),
            "FINISH",
            fill=_c("finish_dark"),
            font=_font(max(6, round(banner["size"] * s))),
            anchor="ms",
        )  # type: ignore[attr-defined]
    wall = [
        (WALL["x"] + sx * WALL["hw"], WALL["y"] + sy * WALL["hh"])
        for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))
    ]
    d.polygon([view.to_screen(x, y) for x, y in wall], fill=_c("wall"), outline=_c("outline"))  # type: ignore[attr-defined]


def _paint(d: object, shapes: Sequence[dict], states: np.ndarray, view: View) -> None:
    """Each shape moved by its body's state (x, y, angle); bodies not finite are skipped."""
    width = max(1, round(look.LAYOUT["line_width"] * view.scale))
    for shape in shapes:
        x, y, a = (float(v) for v in states[shape["part"], :3])
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(a)):
            continue
        c, s = math.cos(a), math.sin(a)
        pts = [
            view.to_screen(x + c * px - s * py, y + s * px + c * py) for px, py in shape["points"]
        ]
        outline = look.rgb(shape["outline"]) if shape["outline"] else None
        d.polygon(pts, fill=look.rgb(shape["fill"]), outline=outline, width=width)  # type: ignore[attr-defined]


def _key_caps(d: object, mask: int, scale: float) -> None:
    """Q W O P, each lit while its key is held."""
    k = look.LAYOUT["keys"]
    font = _font(max(6, round(k["text_size"] * scale)))
    for i, (letter, bit) in enumerate(look.HUD_KEYS):
        x = (k["x"] + i * (k["size"] + k["gap"])) * scale
        y = k["y"] * scale
        box = [x, y, x + k["size"] * scale, y + k["size"] * scale]
        lit = bool(mask & bit)
        d.rounded_rectangle(
            box,
            radius=4 * scale,
            fill=_c("key_on" if lit else "key_off"),
            outline=_c("outline"),
            width=max(1, round(1.5 * scale)),
        )  # type: ignore[attr-defined]
        centre = (x + k["size"] * scale / 2, y + k["size"] * scale / 2)
        d.text(centre, letter, fill=_c("key_text"), font=font, anchor="mm")  # type: ignore[attr-defined]


def _text(d: object, key: str, text: str, scale: float, anchor: str = "ms") -> None:
    spot = look.LAYOUT[key]
    font = _font(max(6, round(spot["size"] * scale)))
    d.text(
        (spot["x"] * scale, spot["y"] * scale),
        text,
        fill=_c("hud_text"),
        font=font,
        anchor=anchor,
        stroke_width=0,
    )  # type: ignore[attr-defined]


def _stamp_size(lines: Sequence[tuple[str, str]]) -> float:
    """One stamp is large; a race's (two, each named) are smaller."""
    st = look.LAYOUT["stamp"]
    return st["size"] if len(lines) <= 1 else st["race_size"]


def stamp_boxes(
    lines: Sequence[tuple[str, str]], width: int
) -> list[tuple[float, float, float, float]]:
    """Where the stamps go: one box per line, stacked from ``look.LAYOUT["stamp"]["y"]``."""
    st, scale, size = look.LAYOUT["stamp"], width / SCREEN_W, _stamp_size(lines)
    font = _font(max(6, round(size * scale)))
    boxes = []
    y = st["y"] * scale
    for text, _ in lines:
        w = font.getlength(text)  # type: ignore[attr-defined]
        h = size * scale + 2 * st["pad"] * scale
        x0 = (width - w) / 2 - st["pad"] * scale
        boxes.append((x0, y, x0 + w + 2 * st["pad"] * scale, y + h))
        y += h + st["gap"] * scale
    return boxes


def _stamps(d: object, lines: Sequence[tuple[str, str]], width: int) -> None:
    scale = width / SCREEN_W
    font = _font(max(6, round(_stamp_size(lines) * scale)))
    for (text, kind), box in zip(lines, stamp_boxes(lines, width), strict=True):
        fill = _c("stamp_fell" if kind == "fallen" else "stamp")
        d.rounded_rectangle(
            box, radius=6 * scale, fill=fill, outline=_c("outline"), width=max(1, round(2 * scale))
        )  # type: ignore[attr-defined]
        centre = ((box[0] + box[2]) / 2, (box[1] + box[3]) / 2)
        d.text(
            centre,
            text,
            fill=_c("stamp_text"),
            font=font,
            anchor="mm",
            stroke_width=max(0, round(0.6 * scale)),
            stroke_fill=_c("stamp_text"),
        )  # type: ignore[attr-defined]


def _strip(d: object, runners: Sequence[tuple[float, bool, bool]], scale: float) -> None:
    """A line for the 100 m with a dot per runner (hollow: the ghost; a bar: finished)."""
    st = look.LAYOUT["strip"]
    left, right, y, r = (
        st["left"] * scale,
        st["right"] * scale,
        st["y"] * scale,
        max(2.0, st["radius"] * scale),
    )
    d.line([left, y, right, y], fill=_c("strip"), width=max(1, round(scale)))  # type: ignore[attr-defined]
    d.line([right, y - 2 * r, right, y + 2 * r], fill=_c("strip"), width=max(1, round(2 * scale)))  # type: ignore[attr-defined]
    for metres, solid, finished in runners:
        x = left + min(max(metres / 100.0, 0.0), 1.0) * (right - left)
        d.ellipse(
            [x - r, y - r, x + r, y + r],
            fill=_c("strip") if solid else _c("hud_back"),
            outline=_c("strip"),
        )  # type: ignore[attr-defined]
        if finished:
            d.rectangle([x - r, y - 3 * r, x + r, y - 2 * r], fill=_c("stamp"), outline=_c("strip"))  # type: ignore[attr-defined]


def draw_frame(
    bodies: np.ndarray,
    *,
    distance: float | None = None,
    game_seconds: float | None = None,
    width: int = SCREEN_W,
    height: int = SCREEN_H,
    caption: str | None = None,
    ghost: np.ndarray | None = None,
    hurdle: np.ndarray | None = None,
    ghost_hurdle: np.ndarray | None = None,
    camera_x: float | None = None,
    mask: int | None = None,
    stamps: Sequence[tuple[str, str]] = (),
    race: str | None = None,
    strip: Sequence[tuple[float, bool, bool]] | None = None,
) -> object:
    """Draw one frame of the game.

    Args:
        bodies: Float array (12, 6): x, y, angle, vx, vy, omega per part in
            ``totter.game.PARTS`` order (world units, +y down).
        distance: The game's score to show (metres); default: the score the game shows
            while running (torso x / 10, rounded as the game rounds).
        game_seconds: If given, the game's clock is shown too.
        width: Image width in pixels (640 = the game's screen; the view scales with it).
        height: Image height in pixels.
        caption: Extra text, under the keys.
        ghost: A second runner's bodies, drawn faded behind the first (the camera
            follows the first).
        hurdle: The hurdle's state (2, 3+): base and top; default: at rest.
        ghost_hurdle: The ghost's hurdle, drawn faded (default: none).
        camera_x: The game's camera x in pixels (default: from the torso).
        mask: The keys held (Q = 8, W = 4, O = 2, P = 1); None: no keys shown.
        stamps: ``(text, "finished" | "fallen")`` lines to stamp over the scene.
        race: A line about the race (who leads, who finished first).
        strip: ``(metres, solid, finished)`` per runner for a strip of the 100 m.

    Returns:
        A ``PIL.Image.Image`` in RGB mode.

    Raises:
        ValueError: If ``bodies`` or ``ghost`` is not a (12, 6) array.
    """
    from PIL import Image, ImageDraw

    arr = _check_bodies(bodies)
    ghost_arr = None if ghost is None else _check_bodies(ghost)
    view = view_for(arr, camera_x, width, height)
    img = Image.new("RGB", (width, height))
    _background(img, view, width, height)
    d = ImageDraw.Draw(img)
    _track(d, view, width, height)
    hurdle_state = _HURDLE_AT_REST if hurdle is None else np.asarray(hurdle, float)
    if ghost_arr is not None:
        layer = img.copy()
        ld = ImageDraw.Draw(layer)
        if ghost_hurdle is not None:
            _paint(ld, look.hurdle_shapes(), np.asarray(ghost_hurdle, float), view)
        _paint(ld, look.runner_shapes(), ghost_arr, view)
        img = Image.blend(img, layer, look.GHOST_OPACITY)
        d = ImageDraw.Draw(img)
    _paint(d, look.hurdle_shapes(), hurdle_state, view)
    _paint(d, look.runner_shapes(), arr, view)
    # The HUD: the keys, the game's score and its clock.
    scale = view.scale
    if mask is not None:
        _key_caps(d, int(mask), scale)
    if distance is None:
        distance = shown_score(float(arr[_TORSO, 0]))
    _text(d, "score", look.score_text(distance), scale)
    if game_seconds is not None:
        _text(d, "clock", look.clock_text(game_seconds), scale)
    if race:
        _text(d, "race", race, scale)
    if strip:
        _strip(d, strip, scale)
    if caption:
        _text(d, "caption", caption, scale, anchor="ls")
    if stamps:
        _stamps(d, stamps, width)
    return img


def _check_bodies(bodies: np.ndarray) -> np.ndarray:
    arr = np.asarray(bodies, dtype=np.float64)
    if arr.shape != (len(PARTS), 6):
        raise InputError(f"bodies must have shape ({len(PARTS)}, 6), got {arr.shape}")
    return arr


def end_stamp(film: Film, k: int, *, named: bool = False) -> tuple[str, str] | None:
    """The film's stamp at update ``k``: from its finish (or fall) to the last frame."""
    if not film.ended_by(k):
        return None
    n = film.updates
    text = look.stamp_text(
        film.status, film.seconds(n), float(film.score[n]), film.label if named else None
    )
    return (text, film.status)


def draw_film(
    film: Film, k: int, *, width: int = SCREEN_W, height: int = SCREEN_H, caption: str | None = None
) -> object:
    """The frame of ``film`` at update ``k``: its state, score, clock, keys and stamp."""
    i = film.at(k)
    stamp = end_stamp(film, k)
    return draw_frame(
        film.bodies[i],
        distance=float(film.score[i]),
        game_seconds=film.seconds(i),
        width=width,
        height=height,
        caption=caption,
        hurdle=None if film.hurdle is None else film.hurdle[i],
        camera_x=float(film.camera_x[i]),
        mask=int(film.masks[i]),
        stamps=[stamp] if stamp else (),
        strip=[(float(film.score[i]), True, film.finished_by(k))],
    )


def race_line(a: Film, b: Film, k: int) -> tuple[Film | None, str]:
    """Who leads the race at update ``k``, and the HUD's line saying so.

    Once a runner has finished, the first to finish leads for good (a later runner may
    lie or slide further on); until then the leader is the one the game scores further.
    """
    fa, fb = a.finished_by(k), b.finished_by(k)
    if fa or fb:
        if fa and fb and a.updates == b.updates:
            return None, "dead heat"
        first = a if fa and (not fb or a.updates < b.updates) else b
        return first, f"{first.label} finished first"
    lead = float(a.score[a.at(k)]) - float(b.score[b.at(k)])
    if abs(lead) < 0.05:
        return None, "level"
    leader = a if lead > 0 else b
    return leader, f"{leader.label} leads by {abs(lead):.1f} m"


def draw_race(
    a: Film,
    b: Film,
    k: int,
    *,
    width: int = SCREEN_W,
    height: int = SCREEN_H,
    caption: str | None = None,
) -> object:
    """Update ``k`` of a race: ``a`` drawn solid (the camera follows it), ``b`` faded.

    Each runner stops at its own end, stamped there; the stamps are listed in the order
    the runners finished.
    """
    i, j = a.at(k), b.at(k)
    stamps = [s for s in (end_stamp(f, k, named=True) for f in sorted((a, b), key=_end_order)) if s]
    _, line = race_line(a, b, k)
    return draw_frame(
        a.bodies[i],
        distance=float(a.score[i]),
        game_seconds=min(k, max(a.updates, b.updates)) / UPDATES_PER_SECOND,
        width=width,
        height=height,
        caption=caption,
        ghost=b.bodies[j],
        hurdle=None if a.hurdle is None else a.hurdle[i],
        ghost_hurdle=None if b.hurdle is None else b.hurdle[j],
        camera_x=float(a.camera_x[i]),
        mask=int(a.masks[i]),
        stamps=stamps,
        race=line,
        strip=[
            (float(b.score[j]), False, b.finished_by(k)),
            (float(a.score[i]), True, a.finished_by(k)),
        ],
    )


def _end_order(film: Film) -> tuple[int, int]:
    """Finishers first, in the order they finished; then the others."""
    return (0 if film.status == "finished" else 1, film.updates)


def stream_run(
    film: Film,
    *,
    stride: int = 1,
    width: int = SCREEN_W,
    height: int = SCREEN_H,
    caption: str | None = None,
    hold: float = END_HOLD_SECONDS,
) -> Reel:
    """A run's video at game speed, each frame drawn as the writer takes it.

    Every ``stride``-th update and the last; each frame lasts until the next one's update
    (1/30 s per update), the last one ``hold`` game seconds, so a finish's stamp stays
    on screen. The frames are :func:`render_run`'s.
    """
    idx = frame_indices(film.updates, stride)

    def frames() -> Iterator[object]:
        for k in idx:
            yield draw_film(film, k, width=width, height=height, caption=caption)

    return Reel(frames, durations_at(idx, hold), UPDATES_PER_SECOND / stride)


def render_run(film: Film, **options: Any) -> Clip:
    """A run's video at game speed: every ``stride``-th update and the last, held at the end.

    Each frame lasts until the next one's update (1/30 s per update); the last one lasts
    ``hold`` game seconds, so a finish's stamp stays on screen. Every frame is kept
    (:func:`stream_run`, whose keyword options it takes, draws them one at a time instead).
    """
    return stream_run(film, **options).clip()


def stream_race(
    a: Film,
    b: Film,
    *,
    card: Sequence[str],
    stride: int = 1,
    width: int = SCREEN_W,
    height: int = SCREEN_H,
    caption: str | None = None,
    card_seconds: float = 2.5,
) -> Reel:
    """:func:`render_race`'s video, each frame drawn as the writer takes it.

    Only the last race frame is kept, for the card drawn over it.
    """
    idx = frame_indices(max(a.updates, b.updates), stride)

    def frames() -> Iterator[object]:
        last = None
        for k in idx:
            last = draw_race(a, b, k, width=width, height=height, caption=caption)
            yield last
        yield _draw_card(last, card)

    holds = [END_HOLD_SECONDS / 2, card_seconds]
    return Reel(frames, durations_at(idx, holds), UPDATES_PER_SECOND / stride)


def render_race(a: Film, b: Film, **options: Any) -> Clip:
    """Two runs on one track, the second (the ghost) faded, then a card over the last frame.

    Both are drawn at the same update; each stops at its own end, stamped there, until the
    other ends. The camera follows ``a``. Every frame is kept (:func:`stream_race`, whose
    keyword options it takes, ``card`` among them, draws them one at a time instead).
    """
    return stream_race(a, b, **options).clip()


def race_frames(n_updates: int, ghost_updates: int, stride: int) -> int:
    """How many frames a race of games this long has (:func:`render_race`: and its card)."""
    return len(frame_indices(max(n_updates, ghost_updates), stride)) + 1


def render_frames(trace: np.ndarray, n_updates: int | None = None, **options: Any) -> list[object]:
    """Draw the frames of one run's bare trace (see :func:`film_from_trace`).

    Returns:
        A list of ``PIL.Image.Image``, ``len(frame_indices(n_updates, stride))`` long
        (:func:`iter_frames`, whose keyword options it takes, draws them one at a time
        instead).
    """
    return list(iter_frames(trace, n_updates, **options))


def iter_frames(
    trace: np.ndarray,
    n_updates: int | None = None,
    *,
    stride: int = 1,
    width: int = SCREEN_W,
    height: int = SCREEN_H,
    caption: str | None = None,
) -> Iterator[object]:
    """The frames of :func:`render_frames`, drawn one at a time as they are taken.

    The trace is checked at once (before the first frame is asked for).
    """
    film = film_from_trace(trace, n_updates)
    return iter(stream_run(film, stride=stride, width=width, height=height, caption=caption))


def _draw_card(frame: object, lines: Sequence[str]) -> object:
    """The frame under a box of text lines, low in the middle (clear of the stamps)."""
    from PIL import ImageDraw

    img = frame.copy()  # type: ignore[attr-defined]
    d = ImageDraw.Draw(img)
    w, h = img.size
    scale = w / SCREEN_W
    font = _font(max(6, round(14 * scale)))
    line_h = 20 * scale
    box_w = max([font.getlength(t) for t in lines] + [40.0]) + 24 * scale  # type: ignore[attr-defined]
    box_h = line_h * len(lines) + 16 * scale
    x0, y0 = (w - box_w) / 2, 0.7 * h - box_h / 2
    d.rectangle([x0, y0, x0 + box_w, y0 + box_h], fill=(30, 30, 40), outline=(255, 255, 255))
    for i, text in enumerate(lines):
        d.text(
            (w / 2, y0 + 8 * scale + (i + 0.5) * line_h),
            text,
            fill=(255, 255, 255),
            font=font,
            anchor="mm",
        )
    return img
