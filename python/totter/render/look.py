"""How Totter draws QWOP: the runner in kit, the track, the HUD (one set of drawing rules).

Everything here is data, the same for every renderer: the pictures and videos
(:mod:`totter.render.draw`, Pillow) and the browser pages (``totter/web/static/draw.js``,
a canvas) paint what :func:`describe` returns, which the server sends as the ``look`` of
``/api/world``. Nothing here is taken from the game's assets: the kit is drawn from the
game's bodies, each part's shapes laid out in units of its own box (the engine's
half-extents) and turned the way its joints say (the engine's joint points,
``totter.scene.RUNNER_JOINTS``).

The runner: skin-toned limbs with rounded joints, a white vest with a red sash, red
shorts, white socks and running shoes, and a head with a face and dark curly hair. The
far-side limbs (the right ones: the runner faces +x, so the viewer sees his left side)
are drawn first and darker.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

from totter.errors import InputError
from totter.game import HURDLE_BOXES, PART_HALF_EXTENTS, PARTS, RUNNER_JOINTS, Game

#: Colours of the scene and the HUD (CSS hex).
COLOURS: dict[str, str] = {
    "sky_top": "#86c5e6",
    "sky_bottom": "#e2f1f9",
    "stands": "#9aa7b3",
    "stands_top": "#7d8a96",
    "track": "#b8533c",
    "track_line": "#efe6d8",
    "sand": "#e6cf94",
    "mark": "#f6efe2",
    "start": "#ffffff",
    "finish_light": "#ffffff",
    "finish_dark": "#161616",
    "jump": "#f6efe2",
    "wall": "#8c8c8c",
    "hurdle_base": "#4a4a4a",
    "hurdle_board": "#f4f4f4",
    "hurdle_stripe": "#d8342c",
    "outline": "#2a1e1e",
    "hud_text": "#1e1e1e",
    "hud_back": "#ffffff",
    "key_on": "#ffd23f",
    "key_off": "#ffffff",
    "key_text": "#1e1e1e",
    "stamp": "#ffd23f",
    "stamp_fell": "#d8342c",
    "stamp_text": "#1e1e1e",
    "strip": "#2a1e1e",
}
#: The crowd in the stands: shirt colours, taken in turn (CSS hex).
CROWD: tuple[str, ...] = ("#b17376", "#6d90b9", "#c9b77e", "#cfd4d9", "#8a7fa9", "#74a587")
#: The crowd's layout in a stand (pixels of the 640 x 400 screen): heads in rows.
CROWD_LAYOUT: dict[str, float] = {
    "rows": 5,
    "columns": 6,
    "dx": 19.0,
    "dy": 20.0,
    "x0": 11.0,
    "y0": 20.0,
    "head": 4.0,
}
#: The kit (CSS hex): near-side colours; the far side is these darkened by FAR_SHADE.
KIT: dict[str, str] = {
    "skin": "#d49a6a",
    "skin_line": "#7a4a2c",
    "hair": "#24160e",
    "vest": "#f6f6f2",
    "vest_line": "#8a8a8a",
    "sash": "#d8342c",
    "shorts": "#c92f28",
    "trim": "#ffffff",
    "sock": "#ffffff",
    "shoe": "#f2f2f2",
    "sole": "#333333",
    "shoe_stripe": "#2d56b0",
    "eye": "#1a1a1a",
}
#: How much darker the far-side limbs are (a factor on each channel).
FAR_SHADE = 0.78
#: How much of a ghost runner shows over the scene behind it (0: none, 1: solid).
GHOST_OPACITY = 0.35
#: Where things go, in pixels of the game's 640 x 400 screen (they scale with the width).
LAYOUT: dict[str, Any] = {
    # Screen y of world y = 0; the view rises with the torso when it is above FOLLOW_Y,
    # keeping it at FOLLOW_AT of the height.
    "world_y0": 170.0,
    "follow_y": -5.0,
    "follow_at": 0.3,
    "score": {"x": 480.0, "y": 32.0, "size": 28},
    "clock": {"x": 480.0, "y": 56.0, "size": 16},
    "race": {"x": 480.0, "y": 78.0, "size": 14},
    "keys": {"x": 12.0, "y": 10.0, "size": 28.0, "gap": 5.0, "text_size": 17},
    "stamp": {"y": 128.0, "size": 28, "pad": 9.0, "gap": 8.0, "race_size": 18},
    "caption": {"x": 12.0, "y": 84.0, "size": 11},
    "strip": {"left": 14.0, "right": 137.0, "y": 60.0, "radius": 3.5},
    "marks": {"minor": 6.0, "major": 22.0, "label_size": 13, "label_y": 40.0},
    "finish_banner": {"height": 116.0, "size": 13},
    "sand_before_finish": 4.2,
    "line_width": 1.4,
}
#: Decimals of the HUD's numbers: the score as the game shows it, the clock and the stamp.
SCORE_DECIMALS = 1
CLOCK_DECIMALS = 2
#: Keys in the HUD, left to right, with their mask bits (Q = 8, W = 4, O = 2, P = 1).
HUD_KEYS: tuple[tuple[str, int], ...] = (("Q", 8), ("W", 4), ("O", 2), ("P", 1))
#: Draw order: the far-side limbs first, then the torso and head, then the near side.
DRAW_ORDER: tuple[str, ...] = (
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
_CAP_POINTS = 7


#: The HUD's and the stamps' texts: "{}" is the number, with the decimals above (the
#: browser interface reads the score and the "time" label back by OCR).
TEXTS: dict[str, str] = {
    "score": "{} metres",
    "clock": "time {} s",
    "finished": "FINISHED {} s",
    "fallen": "FELL {} m",
}


def score_text(score: float) -> str:
    """The HUD's distance: the game's score, in metres."""
    return TEXTS["score"].replace("{}", f"{score:.{SCORE_DECIMALS}f}")


def clock_text(seconds: float) -> str:
    """The HUD's clock, in game seconds."""
    return TEXTS["clock"].replace("{}", f"{seconds:.{CLOCK_DECIMALS}f}")


def stamp_text(status: str, seconds: float, distance: float, label: str | None = None) -> str:
    """The stamp at a game's end: ``FINISHED 42.27 s`` or ``FELL 12.3 m``; none otherwise.

    Args:
        status: ``"finished"`` or ``"fallen"`` (anything else has no stamp: ``""``).
        seconds: The game's timer at the end.
        distance: The game's score at the end.
        label: A name to put first (in a race).
    """
    if status == "finished":
        text = TEXTS["finished"].replace("{}", f"{seconds:.{CLOCK_DECIMALS}f}")
    elif status == "fallen":
        text = TEXTS["fallen"].replace("{}", f"{distance:.{SCORE_DECIMALS}f}")
    else:
        return ""
    return f"{label} {text}" if label else text


def hud_text_box() -> tuple[float, float, float, float]:
    """Where the HUD's score and clock are, as fractions of the screen (x0, y0, x1, y1).

    The browser interface reads the play page's running distance and timer there (OCR).
    """
    score, clock = LAYOUT["score"], LAYOUT["clock"]
    half = 4.0 * score["size"]  # room for "100.0 metres" either side of the centre
    bottom = clock["y"] + 0.5 * clock["size"]
    return ((score["x"] - half) / 640, 0.0, (score["x"] + half) / 640, bottom / 400)


def shade(colour: str, factor: float) -> str:
    """A CSS hex colour with each channel multiplied by ``factor``."""
    r, g, b = (int(colour[i : i + 2], 16) for i in (1, 3, 5))
    return "#" + "".join(f"{min(255, round(c * factor)):02x}" for c in (r, g, b))


def rgb(colour: str) -> tuple[int, int, int]:
    """A CSS hex colour as an (r, g, b) tuple."""
    return tuple(int(colour[i : i + 2], 16) for i in (1, 3, 5))  # type: ignore[return-value]


def _local(part: str, point: tuple[float, float]) -> tuple[float, float]:
    """A world point at spawn, in the frame of ``part`` at spawn."""
    x, y, a = Game().bodies[PARTS.index(part), :3]
    dx, dy = point[0] - x, point[1] - y
    c, s = math.cos(a), math.sin(a)
    return (c * dx + s * dy, -s * dx + c * dy)


@cache
def joint_anchors() -> dict[str, tuple[tuple[float, float], tuple[float, float]]]:
    """Each joint's point in the frame of the part it holds and of its holder.

    Returns:
        ``{joint name: ((x, y) in the part, (x, y) in the parent)}``, world units.
    """
    return {
        name: (_local(part, point), _local(parent, point))
        for name, part, parent, point in RUNNER_JOINTS
    }


def _proximal_sign(part: str) -> float:
    """-1 if the part's joint to its holder is at its box's +x end, else +1.

    Shapes are laid out along u from -1 (the end at the body) to +1 (the free end);
    the torso's body end is its hips.
    """
    if part == "torso":
        x = joint_anchors()["leftHip"][1][0]
    elif part == "head":
        x = joint_anchors()["neck"][0][0]
    else:
        x = next(joint_anchors()[n][0][0] for n, p, _, _ in RUNNER_JOINTS if p == part)
    return -1.0 if x > 0 else 1.0


class _Part:
    """Lays shapes out in one part's box: u along it (body end -1, free end +1), v across."""

    def __init__(self, part: str) -> None:
        self.part = part
        self.hx, self.hy = PART_HALF_EXTENTS[part]
        self.sign = _proximal_sign(part)
        self.far = part.startswith("right")

    def at(self, u: float, v: float) -> list[float]:
        return [round(self.sign * u * self.hx, 5), round(v * self.hy, 5)]

    def colour(self, name: str) -> str:
        return shade(KIT[name], FAR_SHADE) if self.far else KIT[name]

    def shape(self, points: list[list[float]], fill: str, outline: str | None = None) -> dict:
        return {
            "part": PARTS.index(self.part),
            "points": points,
            "fill": self.colour(fill),
            "outline": None if outline is None else self.colour(outline),
        }

    def capsule(
        self, u0: float, u1: float, radius: float, fill: str, outline: str | None = None
    ) -> dict:
        """A rounded bar along the part from u0 to u1 (its round ends inside), radius in hy."""
        r = radius * self.hy
        x0, x1 = self.sign * u0 * self.hx, self.sign * u1 * self.hx
        if abs(x1 - x0) <= 2 * r:
            x0 = x1 = (x0 + x1) / 2
        else:
            step = math.copysign(r, x1 - x0)
            x0, x1 = x0 + step, x1 - step
        return self.shape(_capsule((x0, 0.0), (x1, 0.0), r), fill, outline)

    def band(
        self, base: dict, u: float, towards_body: bool, fill: str, outline: str | None = None
    ) -> dict:
        """The part of a shape from its body end to u (or from u to its free end)."""
        x = self.sign * u * self.hx
        keep_below = towards_body == (self.sign > 0)
        return self.shape(_clip(base["points"], x, keep_below), fill, outline)

    def disc(self, centre: tuple[float, float], radius: float, fill: str) -> dict:
        """A circle at a point of the part's frame (world units), radius in hy."""
        return self.shape(_ellipse(centre, radius * self.hy, radius * self.hy), fill)


def _capsule(a: tuple[float, float], b: tuple[float, float], r: float) -> list[list[float]]:
    """A polygon: the segment a-b thickened by r, with round ends."""
    ax, ay = a
    bx, by = b
    base = math.atan2(by - ay, bx - ax)
    pts = []
    for end, (cx, cy) in ((0, (bx, by)), (1, (ax, ay))):
        for i in range(_CAP_POINTS + 1):
            t = base - math.pi / 2 + math.pi * (i / _CAP_POINTS) + math.pi * end
            pts.append([round(cx + r * math.cos(t), 5), round(cy + r * math.sin(t), 5)])
    return pts


def _clip(points: list[list[float]], x_cut: float, keep_below: bool) -> list[list[float]]:
    """The part of a polygon with x <= x_cut (or >= when not ``keep_below``)."""

    def inside(p: list[float]) -> bool:
        return p[0] <= x_cut if keep_below else p[0] >= x_cut

    out: list[list[float]] = []
    for i, cur in enumerate(points):
        prev = points[i - 1]
        if inside(cur) != inside(prev):
            t = (x_cut - prev[0]) / (cur[0] - prev[0])
            out.append([round(x_cut, 5), round(prev[1] + t * (cur[1] - prev[1]), 5)])
        if inside(cur):
            out.append(cur)
    return out


def _ellipse(centre: tuple[float, float], rx: float, ry: float, n: int = 20) -> list[list[float]]:
    cx, cy = centre
    return [
        [
            round(cx + rx * math.cos(2 * math.pi * i / n), 5),
            round(cy + ry * math.sin(2 * math.pi * i / n), 5),
        ]
        for i in range(n)
    ]


def _limb(part: str) -> list[dict]:
    p = _Part(part)
    kind = part.removeprefix("left").removeprefix("right")
    joint = next(n for n, child, _, _ in RUNNER_JOINTS if child == part)
    knob = joint_anchors()[joint][0]
    if kind == "Arm":
        return [p.capsule(-1, 1, 0.92, "skin", "skin_line"), p.disc(knob, 0.9, "skin")]
    if kind == "Forearm":
        hand = (p.sign * (p.hx - 0.55 * p.hy), 0.0)
        return [
            p.capsule(-1, 1, 0.82, "skin", "skin_line"),
            p.disc(knob, 0.85, "skin"),
            p.shape(_ellipse(hand, 1.05 * p.hy, 1.0 * p.hy), "skin", "skin_line"),
        ]
    if kind == "Thigh":
        leg = p.capsule(-1, 1, 1.0, "skin", "skin_line")
        wide = p.capsule(-1, 1, 1.08, "shorts")
        return [
            leg,
            p.band(wide, 0.2, True, "shorts"),
            p.band(p.band(wide, 0.2, True, "trim"), 0.08, False, "trim"),
        ]
    if kind == "Calf":
        return [
            p.capsule(-1, 1, 0.95, "skin", "skin_line"),
            p.disc(knob, 1.0, "skin"),
            p.band(p.capsule(-1, 1, 0.97, "sock"), 0.6, False, "sock"),
        ]
    raise InputError(f"no limb drawing for {part}")


def _foot(part: str) -> list[dict]:
    p = _Part(part)
    upper = [(-1, 0.5), (-1, -0.35), (-0.75, -0.95), (0.05, -0.95), (0.6, -0.6), (1, -0.15)]
    upper += [(1, 0.5)]
    stripe = [(-0.55, -0.9), (-0.3, -0.9), (0.1, 0.45), (-0.15, 0.45)]
    sole = [(-1, 0.45), (1, 0.45), (1, 0.85), (0.85, 1), (-0.9, 1), (-1, 0.85)]
    return [
        p.shape([p.at(u, v) for u, v in upper], "shoe", "sole"),
        p.shape([p.at(u, v) for u, v in stripe], "shoe_stripe"),
        p.shape([p.at(u, v) for u, v in sole], "sole"),
    ]


def _torso() -> list[dict]:
    p = _Part("torso")
    # The chest is the box's +y side (the runner faces +x at spawn).
    sash = [p.at(-0.35, -1.0), p.at(0.0, -1.0), p.at(0.5, 1.0), p.at(0.15, 1.0)]
    vest = p.capsule(-1, 1, 0.98, "vest", "vest_line")
    return [vest, p.shape(sash, "sash"), p.band(vest, -0.62, True, "shorts", "skin_line")]


def _head() -> list[dict]:
    p = _Part("head")
    rx, ry = p.hx, p.hy
    # The face looks along the box's +x (forward at spawn), the crown is at -y.
    face = p.shape(_ellipse((0.0, 0.0), rx, ry * 0.98), "skin", "skin_line")
    hair = []
    for i in range(25):  # curls over the crown and the back of the head
        t = math.radians(150 + 200 * i / 24)
        bump = 1.13 + 0.07 * math.cos(9 * (t - math.radians(150)))
        hair.append([round(rx * bump * math.cos(t), 5), round(ry * bump * math.sin(t) - 0.05, 5)])
    for i in range(12):
        t = math.radians(350 - 200 * i / 11)
        inner = 0.62 if math.cos(t) > 0 else 0.45
        hair.append(
            [
                round(rx * inner * math.cos(t) - 0.1 * rx, 5),
                round(ry * 0.55 * math.sin(t) - 0.25 * ry, 5),
            ]
        )
    nose = [[0.9 * rx, -0.1 * ry], [1.12 * rx, 0.12 * ry], [0.93 * rx, 0.2 * ry]]
    mouth = [
        [0.55 * rx, 0.5 * ry],
        [0.85 * rx, 0.47 * ry],
        [0.85 * rx, 0.53 * ry],
        [0.55 * rx, 0.56 * ry],
    ]
    return [
        face,
        p.shape(nose, "skin", "skin_line"),
        p.shape(hair, "hair"),
        p.shape(_ellipse((-0.2 * rx, 0.1 * ry), 0.2 * rx, 0.24 * ry, 12), "skin", "skin_line"),
        p.shape(_ellipse((0.55 * rx, -0.05 * ry), 0.11 * rx, 0.11 * ry, 10), "eye"),
        p.shape(mouth, "eye"),
    ]


@cache
def runner_shapes() -> tuple[dict, ...]:
    """The runner as filled polygons, in drawing order.

    Returns:
        Dicts with ``part`` (its index in ``totter.game.PARTS``), ``points`` (the
        polygon in that part's frame, world units: a renderer turns and moves them by the
        part's state), ``fill`` and ``outline`` (CSS hex, or None).
    """
    shapes: list[dict] = []
    for part in DRAW_ORDER:
        if part == "torso":
            shapes += _torso()
        elif part == "head":
            shapes += _head()
        elif part.endswith("Foot"):
            shapes += _foot(part)
        else:
            shapes += _limb(part)
    return tuple(shapes)


def _rect(hx: float, hy: float, y0: float = -1.0, y1: float = 1.0) -> list[list[float]]:
    return [[-hx, y0 * hy], [hx, y0 * hy], [hx, y1 * hy], [-hx, y1 * hy]]


@cache
def hurdle_shapes() -> tuple[dict, ...]:
    """The hurdle as polygons in its bodies' frames (``part`` 0: the base, 1: the top).

    Same form as :func:`runner_shapes`: a renderer moves them by the hurdle's state.
    """
    (_, _, bx, by), (_, _, tx, ty) = HURDLE_BOXES
    shapes = [
        {"part": 0, "points": _rect(bx, by), "fill": COLOURS["hurdle_base"], "outline": None},
        {
            "part": 1,
            "points": _rect(tx, ty),
            "fill": COLOURS["hurdle_board"],
            "outline": COLOURS["outline"],
        },
    ]
    for i in range(5):  # red bands down the board
        y0 = -1.0 + (2 * i + 0.5) / 5.0
        shapes.append(
            {
                "part": 1,
                "points": _rect(tx, ty, y0, y0 + 0.2),
                "fill": COLOURS["hurdle_stripe"],
                "outline": None,
            }
        )
    return tuple(shapes)


def describe() -> dict[str, Any]:
    """The whole look as JSON-ready data (the ``look`` of ``/api/world``)."""
    return {
        "colours": dict(COLOURS),
        "layout": LAYOUT,
        "runner": list(runner_shapes()),
        "hurdle": list(hurdle_shapes()),
        "ghost_opacity": GHOST_OPACITY,
        "score_decimals": SCORE_DECIMALS,
        "clock_decimals": CLOCK_DECIMALS,
        "texts": dict(TEXTS),
        "crowd": list(CROWD),
        "crowd_layout": dict(CROWD_LAYOUT),
        "keys": [{"key": k, "bit": b} for k, b in HUD_KEYS],
    }
