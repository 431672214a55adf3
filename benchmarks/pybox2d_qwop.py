"""The QWOP world on stock pybox2d (``box2d==2.3.10``), driven from Python: the speed
baseline of ``benchmarks/engine.py``.

It builds the same world as the native engine from the engine's layout tables (12 box parts, 11
revolute joints, three camera-driven track segments, the back wall and the hurdle),
applies keys to motor speeds and the sticky hip limits, accumulates the head torque,
takes ``Step(0.04, 5, 5)`` per update and detects falls through a contact listener.

It is a *workload* baseline, not a faithful replica: stock Box2D 2.3 has a different
revolute joint, Baumgarte factor and fixture order, so its runs do not match the real
game. Only what it costs per update matters here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

try:
    import Box2D
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError(
        "the pybox2d baseline needs Box2D: pip install 'box2d==2.3.10' (the 'bench' extra)"
    ) from e

DT = 0.04
VELOCITY_ITERATIONS = 5
POSITION_ITERATIONS = 5
GRAVITY = 10.0
TRACK_Y = 10.74275
TRACK_HALF = (16.0, 1.6)
SEGMENT = 32.0
PART_CATEGORY, PART_MASK = 0x0002, 0xFFFD
FALL_PARTS = frozenset({"head", "leftArm", "rightArm", "leftForearm", "rightForearm"})

# name: (half-extents x, y, spawn x, y, angle, density, friction), in creation order.
PARTS: dict[str, tuple[float, float, float, float, float, float, float]] = {
    "torso": (3.275, 1.425, 2.5111726226000157, -1.8709517533957938, -1.2514497119301329, 1, 0.2),
    "head": (1.075, 1.325, 3.888130278719558, -5.621802929095265, 0.06448415835225099, 1, 0.2),
    "leftForearm": (
        1.75,
        0.55,
        5.830008603424893,
        -2.8733539631159584,
        -1.2049772618421237,
        1,
        0.2,
    ),
    "leftThigh": (2.525, 1.0, 2.5648987628203876, 1.648090668682522, -2.0177234426823394, 1, 0.2),
    "leftArm": (1.85, 0.625, 4.417861014480877, -2.806563606410589, 0.9040095895272826, 1, 0.2),
    "leftCalf": (2.5, 0.75, 3.12585731974087, 5.525511655361298, -1.5903971528225265, 1, 0.2),
    "leftFoot": (1.35, 0.675, 3.926921842806667, 8.08884032049622, 0.12027524643408766, 3, 1.5),
    "rightForearm": (
        2.225,
        0.675,
        0.4078206420797428,
        -1.0599953233084172,
        -1.7553358283857299,
        1,
        0.2,
    ),
    "rightArm": (1.95, 0.75, 1.1812303663272852, -3.5000256518601014, -0.5222217404634386, 1, 0.2),
    "rightCalf": (
        2.5,
        0.75,
        -0.07253905736790486,
        5.347881871063159,
        -0.7588859967104447,
        1,
        0.2,
    ),
    "rightFoot": (1.35, 0.725, -1.1254742643908706, 7.567193169625567, 0.5897605418219602, 3, 1.5),
    "rightThigh": (2.65, 1.0, 1.6120186135678773, 2.0615320561881516, 1.4849422964528027, 1, 0.2),
}

# name: (bodyA, bodyB, world point for A, world point for B, reference angle, lower, upper,
# motor on, max motor torque), in creation order.
JOINTS: dict[str, tuple] = {
    "neck": (
        "head",
        "torso",
        (3.5885141908253755, -4.526224223627244),
        (3.588733341630704, -4.526434658500262),
        -1.308996406363529,
        -0.5,
        0.0,
        False,
        0.0,
    ),
    "rightShoulder": (
        "rightArm",
        "torso",
        (2.228476821818547, -4.086468732185028),
        (2.228929993886102, -4.08707555939957),
        -0.7853907065463961,
        -0.5,
        1.5,
        True,
        1000.0,
    ),
    "leftShoulder": (
        "leftArm",
        "torso",
        (3.6241979856895377, -3.5334881618011442),
        (3.6241778782207157, -3.533950434531982),
        -2.09438311816829,
        -2.0,
        0.0,
        True,
        1000.0,
    ),
    "leftHip": (
        "leftThigh",
        "torso",
        (2.0030339754142847, 0.23737160622781284),
        (2.003367181376716, 0.23802590387419476),
        0.7258477508944043,
        -1.5,
        0.5,
        True,
        6000.0,
    ),
    "rightHip": (
        "rightThigh",
        "torso",
        (1.2475900729227194, -0.011046642863645761),
        (1.2470052823973599, -0.011635347168778898),
        -2.719359381718199,
        -1.3,
        0.7,
        True,
        6000.0,
    ),
    "leftElbow": (
        "leftForearm",
        "leftArm",
        (5.525375332758792, -1.63856204930891),
        (5.52537532948459, -1.6385620366077662),
        2.09438311816829,
        -0.1,
        0.5,
        False,
        0.0,
    ),
    "rightElbow": (
        "rightForearm",
        "rightArm",
        (-0.006090859076100963, -2.8004758838752157),
        (-0.0060908611708438976, -2.8004758929205846),
        1.2968199012274688,
        -0.1,
        0.5,
        False,
        0.0,
    ),
    "leftKnee": (
        "leftCalf",
        "leftThigh",
        (3.384323411985692, 3.5168931240916876),
        (3.3844684376952108, 3.5174122997898016),
        -0.3953113764119829,
        -1.6,
        0.0,
        True,
        3000.0,
    ),
    "rightKnee": (
        "rightCalf",
        "rightThigh",
        (1.4982369235492752, 4.175600306005656),
        (1.4982043532615996, 4.17493520671361),
        2.2893406247158676,
        -1.3,
        0.3,
        True,
        3000.0,
    ),
    "leftAnkle": (
        "leftFoot",
        "leftCalf",
        (3.312322507818897, 7.947704853895541),
        (3.3123224825088817, 7.947704836256229),
        -1.7244327585010226,
        -0.5,
        0.5,
        False,
        2000.0,
    ),
    "rightAnkle": (
        "rightFoot",
        "rightCalf",
        (-1.6562855402197227, 6.961551452557676),
        (-1.655726670462596, 6.961493826969391),
        -1.5708045825942758,
        -0.5,
        0.5,
        False,
        2000.0,
    ),
}


def _box(half: tuple[float, float], **fixture: Any) -> Box2D.b2FixtureDef:
    """A box fixture of these half sides, with the fixture settings given."""
    return Box2D.b2FixtureDef(shape=Box2D.b2PolygonShape(box=half), **fixture)


class _RuleListener(Box2D.b2ContactListener):
    """Begin-contact callback: a fall (head, arms, forearms on the track) or a finish."""

    def __init__(self, game: QwopBox2D) -> None:
        super().__init__()
        self.game = game

    def BeginContact(self, contact: Box2D.b2Contact) -> None:  # noqa: N802 (Box2D's name)
        a = contact.fixtureA.body.userData
        b = contact.fixtureB.body.userData
        if a == "track":
            part = b
        elif b == "track":
            part = a
        else:
            return
        g = self.game
        if part in FALL_PARTS and not g.fallen:
            g.fallen = True
        elif part == "leftFoot" and not g.fallen and not g.finished:
            xs = [p[0] for p in contact.worldManifold.points]
            x = max(xs) if xs else 0.0
            if x > 989.0:
                g.jumped = True
            if g.jumped and x > 1000.0:
                g.finished = True


class QwopBox2D:
    """One QWOP game on stock pybox2d, from the spawn state."""

    def __init__(self) -> None:
        world = Box2D.b2World(gravity=(0.0, GRAVITY), doSleep=True)
        # Stock 2.3 clears forces after every step; the game never does, so keep them.
        world.autoClearForces = False
        world.continuousPhysics = False
        self.world = world
        self.track = [
            world.CreateStaticBody(
                position=(i * SEGMENT, TRACK_Y),
                userData="track",
                fixtures=_box(TRACK_HALF, friction=0.2, categoryBits=0x0001, maskBits=0xFFFF),
            )
            for i in range(3)
        ]
        world.CreateStaticBody(
            position=(-39.99625, 2.10625),
            fixtures=_box((6.275, 7.475), friction=0.2),
        )
        base = self._hurdle((500.0, 8.775), (1.675, 0.3), 0xFFF9)
        top = self._hurdle((500.865, 5.0575), (0.5375, 3.65), 0xFFFB)
        world.CreateRevoluteJoint(
            bodyA=top,
            bodyB=base,
            localAnchorA=(0.18, 3.73),
            localAnchorB=(1.045, 0.0125),
            enableLimit=True,
            lowerAngle=0.0,
            upperAngle=0.0,
        )
        self.parts: dict[str, Box2D.b2Body] = {}
        for name, (hx, hy, x, y, angle, density, friction) in PARTS.items():
            self.parts[name] = world.CreateDynamicBody(
                position=(x, y),
                angle=angle,
                userData=name,
                fixtures=_box(
                    (hx, hy),
                    density=density,
                    friction=friction,
                    restitution=0.0,
                    categoryBits=PART_CATEGORY,
                    maskBits=PART_MASK,
                ),
            )
        self.joints: dict[str, Box2D.b2RevoluteJoint] = {}
        for name, (a, b, pa, pb, ref, lo, hi, motor, torque) in JOINTS.items():
            ba, bb = self.parts[a], self.parts[b]
            self.joints[name] = world.CreateRevoluteJoint(
                bodyA=ba,
                bodyB=bb,
                localAnchorA=ba.GetLocalPoint(pa),
                localAnchorB=bb.GetLocalPoint(pb),
                referenceAngle=ref,
                enableLimit=True,
                lowerAngle=lo,
                upperAngle=hi,
                enableMotor=motor,
                maxMotorTorque=torque,
                motorSpeed=0.0,
                collideConnected=False,
            )
        self._listener = _RuleListener(self)
        world.contactListener = self._listener
        self.head = self.parts["head"]
        self.torso = self.parts["torso"]
        self.cam_x = -200.0
        self.fallen = False
        self.jumped = False
        self.finished = False
        self.ended = False
        self.updates = 0
        self.score_time = 0.0
        self.distance = round(self.torso.position[0]) / 10.0

    def _hurdle(self, pos: tuple[float, float], half: tuple[float, float], mask: int):
        return self.world.CreateDynamicBody(
            position=pos,
            awake=False,
            userData="hurdle",
            fixtures=_box(half, density=1.0, friction=0.2, categoryBits=0x0004, maskBits=mask),
        )

    def _keys(self, mask: int) -> None:
        j = self.joints
        if mask & 8:
            hip, shoulder = 2.5, 2.0
        elif mask & 4:
            hip, shoulder = -2.5, -2.0
        else:
            hip, shoulder = 0.0, 0.0
        j["rightHip"].motorSpeed = hip
        j["leftHip"].motorSpeed = -hip
        j["rightShoulder"].motorSpeed = -shoulder
        j["leftShoulder"].motorSpeed = shoulder
        if mask & 2:
            j["rightKnee"].motorSpeed = 2.5
            j["leftKnee"].motorSpeed = -2.5
            j["leftHip"].limits = (-1.0, 1.0)
            j["rightHip"].limits = (-1.3, 0.7)
        elif mask & 1:
            j["rightKnee"].motorSpeed = -2.5
            j["leftKnee"].motorSpeed = 2.5
            j["leftHip"].limits = (-1.5, 0.5)
            j["rightHip"].limits = (-0.8, 1.2)
        else:
            j["rightKnee"].motorSpeed = 0.0
            j["leftKnee"].motorSpeed = 0.0

    def _end_game(self) -> None:
        self.ended = True
        for name in ("leftHip", "rightHip"):
            self.joints[name].motorSpeed = 0.0
            self.joints[name].motorEnabled = False
        for name in ("leftKnee", "rightKnee", "leftShoulder", "rightShoulder"):
            self.joints[name].limitEnabled = False
            self.joints[name].motorEnabled = False

    def update(self, mask: int) -> None:
        """One game update: timer, floor, head torque, keys, one step, camera, rules."""
        if not self.ended:
            self.score_time += 1.0 / 30.0
        k = math.floor(self.cam_x / 640.0)
        for i, seg in enumerate(self.track):
            x = (k + i) * SEGMENT
            if seg.position[0] != x:
                seg.transform = ((x, TRACK_Y), 0.0)
        if not self.fallen:
            self.head.ApplyTorque(-4.0 * (self.head.angle + 0.2), True)
        self._keys(mask)
        self.world.Step(DT, VELOCITY_ITERATIONS, POSITION_ITERATIONS)
        self.updates += 1
        tx, ty = self.torso.position
        if ty < -5.0:
            pass  # the camera follows in y only; x and the floor stay
        elif not self.fallen:
            self.cam_x = min(max((tx - 14.0) * 20.0, -1200.0), 20933.0)
        if not self.finished:
            self.distance = round(tx) / 10.0
        if (self.finished or self.fallen) and not self.ended:
            self._end_game()

    @property
    def status(self) -> str:
        """``finished``, ``fallen`` or ``timeout`` (still running)."""
        if self.finished:
            return "finished"
        return "fallen" if self.fallen else "timeout"


def run_schedule(masks: np.ndarray, max_updates: int) -> tuple[str, int, float]:
    """Runs one schedule (looped) until the game ends or ``max_updates`` pass.

    Returns:
        (status, updates simulated, final distance in metres).
    """
    g = QwopBox2D()
    seq = [int(m) for m in masks]
    n = len(seq)
    for u in range(max_updates):
        g.update(seq[u % n])
        if g.ended:
            break
    return g.status, g.updates, g.distance


def run_many(schedules: Sequence[np.ndarray], max_updates: int) -> int:
    """Runs every schedule; returns the number of updates actually simulated."""
    return sum(run_schedule(s, max_updates)[1] for s in schedules)
