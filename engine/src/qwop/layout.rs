//! The QWOP world as the game builds it: track, back wall, hurdle, the 12
//! runner parts and 11 joints, with every number from the tables of the game
//! spec (shared/spec/qwop.md, sections 4, 6 and 7).

use serde::{Deserialize, Serialize};

use crate::body::{BodyDef, BodyType, Filter, Tag};
use crate::math::Vec2;
use crate::revolute::{LimitState, RevoluteJoint};
use crate::world::{World, WorldDef};

/// Part names in the public order (the order of `bodies` arrays).
pub const PART_NAMES: [&str; 12] = [
    "torso",
    "head",
    "leftArm",
    "leftForearm",
    "leftThigh",
    "leftCalf",
    "leftFoot",
    "rightArm",
    "rightForearm",
    "rightThigh",
    "rightCalf",
    "rightFoot",
];

pub const TORSO: usize = 0;
pub const HEAD: usize = 1;
pub const LEFT_ARM: usize = 2;
pub const LEFT_FOREARM: usize = 3;
pub const LEFT_FOOT: usize = 6;
pub const RIGHT_ARM: usize = 7;
pub const RIGHT_FOREARM: usize = 8;

/// Parts whose touching the track is a fall.
pub const FALL_PARTS: [usize; 5] = [HEAD, LEFT_ARM, RIGHT_ARM, LEFT_FOREARM, RIGHT_FOREARM];

// The scene: where things are in the game's world (world units, +y down). The
// game places some of them in pixels; those are written as the game writes
// them, in pixels, and divided by the scale here, once. Python reads them
// through the bindings' `SCENE` (`totter.scene` keeps a copy for drawing,
// tied to this one by `tests/test_scene.py`).

/// The game's drawing scale: world units are pixels / 20.
pub const PIXELS_PER_UNIT: f64 = 20.0;
/// The game's screen (its canvas), in pixels.
pub const SCREEN_WIDTH_PX: f64 = 640.0;
pub const SCREEN_HEIGHT_PX: f64 = 400.0;

/// Centre y of the track's boxes, and their half-extents.
pub const TRACK_Y: f64 = 10.74275;
pub const TRACK_HALF_WIDTH: f64 = 16.0;
pub const TRACK_HALF_HEIGHT: f64 = 1.6;
/// The track is boxes one screen wide, moved along under the camera.
pub const TRACK_SEGMENT_WIDTH: f64 = SCREEN_WIDTH_PX / PIXELS_PER_UNIT;
pub const TRACK_SEGMENTS: usize = 3;
/// The back wall ("block"): centre x, centre y, half-width, half-height.
pub const WALL: [f64; 4] = [-39.99625, 2.10625, 6.275, 7.475];
/// The hurdle's base and top at rest: centre x, centre y, half-width,
/// half-height. The game places the top in pixels and divides by the scale
/// at run time: 10017.3 / 20 is 500.86499999999995, one ulp below the
/// literal 500.865 (the first hurdle contact showed the difference).
pub const HURDLE_BASE: [f64; 4] = [500.0, 8.775, 1.675, 0.3];
pub const HURDLE_TOP: [f64; 4] = [
    10017.3 / PIXELS_PER_UNIT,
    101.15 / PIXELS_PER_UNIT,
    0.5375,
    3.65,
];
/// The lines the left foot lands past, in pixels, as the game tests them
/// (`x * 20 > line`): the jump (98.9 m), then the finish (100 m).
pub const JUMP_LINE_PX: f64 = 19780.0;
pub const FINISH_LINE_PX: f64 = 20000.0;
/// The camera (pixels): its x is `(torso.x - CAMERA_LEAD) * 20`, kept in
/// `CAMERA_MIN_PX..=CAMERA_MAX_PX`, while the runner stands; once the torso
/// rises above `CAMERA_RISE_Y`, its y follows it, `CAMERA_Y_OFFSET_PX` above.
pub const CAMERA_LEAD: f64 = 14.0;
pub const CAMERA_MIN_PX: f64 = -1200.0;
pub const CAMERA_MAX_PX: f64 = 20933.0;
pub const CAMERA_RISE_Y: f64 = -5.0;
pub const CAMERA_Y_OFFSET_PX: f64 = 210.0;

/// One runner part: (public index, half-extents, spawn pose, density, friction).
struct PartSpec {
    part: usize,
    hx: f64,
    hy: f64,
    x: f64,
    y: f64,
    angle: f64,
    density: f64,
    friction: f64,
}

/// In the game's creation order.
const PARTS: [PartSpec; 12] = [
    PartSpec {
        part: 0,
        hx: 3.275,
        hy: 1.425,
        x: 2.5111726226000157,
        y: -1.8709517533957938,
        angle: -1.2514497119301329,
        density: 1.0,
        friction: 0.2,
    },
    PartSpec {
        part: 1,
        hx: 1.075,
        hy: 1.325,
        x: 3.888130278719558,
        y: -5.621802929095265,
        angle: 0.06448415835225099,
        density: 1.0,
        friction: 0.2,
    },
    PartSpec {
        part: 3,
        hx: 1.75,
        hy: 0.55,
        x: 5.830008603424893,
        y: -2.8733539631159584,
        angle: -1.2049772618421237,
        density: 1.0,
        friction: 0.2,
    },
    PartSpec {
        part: 4,
        hx: 2.525,
        hy: 1.0,
        x: 2.5648987628203876,
        y: 1.648090668682522,
        angle: -2.0177234426823394,
        density: 1.0,
        friction: 0.2,
    },
    PartSpec {
        part: 2,
        hx: 1.85,
        hy: 0.625,
        x: 4.417861014480877,
        y: -2.806563606410589,
        angle: 0.9040095895272826,
        density: 1.0,
        friction: 0.2,
    },
    PartSpec {
        part: 5,
        hx: 2.5,
        hy: 0.75,
        x: 3.12585731974087,
        y: 5.525511655361298,
        angle: -1.5903971528225265,
        density: 1.0,
        friction: 0.2,
    },
    PartSpec {
        part: 6,
        hx: 1.35,
        hy: 0.675,
        x: 3.926921842806667,
        y: 8.08884032049622,
        angle: 0.12027524643408766,
        density: 3.0,
        friction: 1.5,
    },
    PartSpec {
        part: 8,
        hx: 2.225,
        hy: 0.675,
        x: 0.4078206420797428,
        y: -1.0599953233084172,
        angle: -1.7553358283857299,
        density: 1.0,
        friction: 0.2,
    },
    PartSpec {
        part: 7,
        hx: 1.95,
        hy: 0.75,
        x: 1.1812303663272852,
        y: -3.5000256518601014,
        angle: -0.5222217404634386,
        density: 1.0,
        friction: 0.2,
    },
    PartSpec {
        part: 10,
        hx: 2.5,
        hy: 0.75,
        x: -0.07253905736790486,
        y: 5.347881871063159,
        angle: -0.7588859967104447,
        density: 1.0,
        friction: 0.2,
    },
    PartSpec {
        part: 11,
        hx: 1.35,
        hy: 0.725,
        x: -1.1254742643908706,
        y: 7.567193169625567,
        angle: 0.5897605418219602,
        density: 3.0,
        friction: 1.5,
    },
    PartSpec {
        part: 9,
        hx: 2.65,
        hy: 1.0,
        x: 1.6120186135678773,
        y: 2.0615320561881516,
        angle: 1.4849422964528027,
        density: 1.0,
        friction: 0.2,
    },
];

/// Half-extents (world units) of each part's box, in the public part order:
/// the one table the renderers draw from.
pub fn part_half_extents() -> [(f64, f64); 12] {
    let mut out = [(0.0, 0.0); 12];
    for p in PARTS.iter() {
        out[p.part] = (p.hx, p.hy);
    }
    out
}

/// The runner's joints, in the game's creation order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointId {
    Neck = 0,
    RightShoulder,
    LeftShoulder,
    LeftHip,
    RightHip,
    LeftElbow,
    RightElbow,
    LeftKnee,
    RightKnee,
    LeftAnkle,
    RightAnkle,
}

struct JointSpec {
    a: usize,
    b: usize,
    pa: (f64, f64),
    pb: (f64, f64),
    reference: f64,
    lower: f64,
    upper: f64,
    motor: bool,
    max_torque: f64,
}

const JOINTS: [JointSpec; 11] = [
    JointSpec {
        a: 1,
        b: 0,
        pa: (3.5885141908253755, -4.526224223627244),
        pb: (3.588733341630704, -4.526434658500262),
        reference: -1.308996406363529,
        lower: -0.5,
        upper: 0.0,
        motor: false,
        max_torque: 0.0,
    },
    JointSpec {
        a: 7,
        b: 0,
        pa: (2.228476821818547, -4.086468732185028),
        pb: (2.228929993886102, -4.08707555939957),
        reference: -0.7853907065463961,
        lower: -0.5,
        upper: 1.5,
        motor: true,
        max_torque: 1000.0,
    },
    JointSpec {
        a: 2,
        b: 0,
        pa: (3.6241979856895377, -3.5334881618011442),
        pb: (3.6241778782207157, -3.533950434531982),
        reference: -2.09438311816829,
        lower: -2.0,
        upper: 0.0,
        motor: true,
        max_torque: 1000.0,
    },
    JointSpec {
        a: 4,
        b: 0,
        pa: (2.0030339754142847, 0.23737160622781284),
        pb: (2.003367181376716, 0.23802590387419476),
        reference: 0.7258477508944043,
        lower: -1.5,
        upper: 0.5,
        motor: true,
        max_torque: 6000.0,
    },
    JointSpec {
        a: 9,
        b: 0,
        pa: (1.2475900729227194, -0.011046642863645761),
        pb: (1.2470052823973599, -0.011635347168778898),
        reference: -2.719359381718199,
        lower: -1.3,
        upper: 0.7,
        motor: true,
        max_torque: 6000.0,
    },
    JointSpec {
        a: 3,
        b: 2,
        pa: (5.525375332758792, -1.63856204930891),
        pb: (5.52537532948459, -1.6385620366077662),
        reference: 2.09438311816829,
        lower: -0.1,
        upper: 0.5,
        motor: false,
        max_torque: 0.0,
    },
    JointSpec {
        a: 8,
        b: 7,
        pa: (-0.006090859076100963, -2.8004758838752157),
        pb: (-0.0060908611708438976, -2.8004758929205846),
        reference: 1.2968199012274688,
        lower: -0.1,
        upper: 0.5,
        motor: false,
        max_torque: 0.0,
    },
    JointSpec {
        a: 5,
        b: 4,
        pa: (3.384323411985692, 3.5168931240916876),
        pb: (3.3844684376952108, 3.5174122997898016),
        reference: -0.3953113764119829,
        lower: -1.6,
        upper: 0.0,
        motor: true,
        max_torque: 3000.0,
    },
    JointSpec {
        a: 10,
        b: 9,
        pa: (1.4982369235492752, 4.175600306005656),
        pb: (1.4982043532615996, 4.17493520671361),
        reference: 2.2893406247158676,
        lower: -1.3,
        upper: 0.3,
        motor: true,
        max_torque: 3000.0,
    },
    JointSpec {
        a: 6,
        b: 5,
        pa: (3.312322507818897, 7.947704853895541),
        pb: (3.3123224825088817, 7.947704836256229),
        reference: -1.7244327585010226,
        lower: -0.5,
        upper: 0.5,
        motor: false,
        max_torque: 2000.0,
    },
    JointSpec {
        a: 11,
        b: 10,
        pa: (-1.6562855402197227, 6.961551452557676),
        pb: (-1.655726670462596, 6.961493826969391),
        reference: -1.5708045825942758,
        lower: -0.5,
        upper: 0.5,
        motor: false,
        max_torque: 2000.0,
    },
];

/// Where everything sits in a built world.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Layout {
    pub(crate) track: [usize; TRACK_SEGMENTS],
    pub(crate) block: usize,
    pub hurdle_base: usize,
    pub hurdle_top: usize,
    /// Joint index of the hurdle's own joint (top to base).
    pub(crate) hurdle_joint: usize,
    /// Body index of each part, in the public part order.
    pub(crate) parts: [usize; 12],
    /// Joint index of each runner joint, in creation order.
    pub(crate) joints: [usize; 11],
}

const TRACK_FILTER: Filter = Filter {
    category: 0x0001,
    mask: 0xFFFF,
};
const PART_FILTER: Filter = Filter {
    category: 0x0002,
    mask: 0xFFFD,
};

fn static_box(x: f64, y: f64, hx: f64, hy: f64, tag: Tag) -> BodyDef {
    BodyDef {
        density: 30.0,
        filter: TRACK_FILTER,
        tag,
        ..BodyDef::boxed(BodyType::Static, Vec2::new(x, y), hx, hy)
    }
}

fn joint(world: &World, a: usize, b: usize, pa: Vec2, pb: Vec2, reference: f64) -> RevoluteJoint {
    RevoluteJoint {
        a,
        b,
        local_anchor_a: world.bodies[a].xf.apply_inv(pa),
        local_anchor_b: world.bodies[b].xf.apply_inv(pb),
        reference_angle: reference,
        enable_limit: true,
        lower: 0.0,
        upper: 0.0,
        enable_motor: false,
        motor_speed: 0.0,
        max_motor_torque: 0.0,
        pivot_force: Vec2::ZERO,
        motor_force: 0.0,
        limit_force: 0.0,
        limit_position_impulse: 0.0,
        limit_state: LimitState::Inactive,
        pivot_mass: crate::math::Mat22 {
            c1x: 0.0,
            c1y: 1.0,
            c2x: 0.0,
            c2y: 1.0,
        },
        motor_mass: 0.0,
        island: false,
        arm_a: Vec2::ZERO,
        arm_b: Vec2::ZERO,
    }
}

/// Builds the world of the first game after a page load.
pub fn build_world() -> (World, Layout) {
    let mut world = World::new(&WorldDef::default());
    let mut track = [0; TRACK_SEGMENTS];
    for (i, t) in track.iter_mut().enumerate() {
        *t = world.create_body(&static_box(
            i as f64 * TRACK_SEGMENT_WIDTH,
            TRACK_Y,
            TRACK_HALF_WIDTH,
            TRACK_HALF_HEIGHT,
            Tag::Track,
        ));
    }
    let [wx, wy, whx, why] = WALL;
    let block = world.create_body(&static_box(wx, wy, whx, why, Tag::Block));
    let hurdle = |x: f64, y: f64, hx: f64, hy: f64, mask: u16| BodyDef {
        filter: Filter {
            category: 0x0004,
            mask,
        },
        awake: false,
        tag: Tag::Hurdle,
        ..BodyDef::boxed(BodyType::Dynamic, Vec2::new(x, y), hx, hy)
    };
    let [bx, by, bhx, bhy] = HURDLE_BASE;
    let hurdle_base = world.create_body(&hurdle(bx, by, bhx, bhy, 0xFFF9));
    let [tx, ty, thx, thy] = HURDLE_TOP;
    let hurdle_top = world.create_body(&hurdle(tx, ty, thx, thy, 0xFFFB));
    let mut hj = joint(
        &world,
        hurdle_top,
        hurdle_base,
        Vec2::new(501.045, 8.7875),
        Vec2::new(501.045, 8.7875),
        0.0,
    );
    // The top's anchor is stored as the difference of the world y values
    // (8.7875 - 5.0575 = 3.7299999999999995, not the literal 3.73).
    hj.local_anchor_a = Vec2::new(0.18, 8.7875 - 5.0575);
    hj.local_anchor_b = Vec2::new(1.045, 0.0125);
    let hurdle_joint = world.add_joint(hj);

    let mut parts = [0; 12];
    for p in PARTS.iter() {
        let id = world.create_body(&BodyDef {
            kind: BodyType::Dynamic,
            position: Vec2::new(p.x, p.y),
            angle: p.angle,
            hx: p.hx,
            hy: p.hy,
            density: p.density,
            friction: p.friction,
            restitution: 0.0,
            filter: PART_FILTER,
            awake: true,
            tag: Tag::Part(p.part),
        });
        parts[p.part] = id;
    }
    let mut joints = [0; 11];
    for (k, s) in JOINTS.iter().enumerate() {
        let (a, b) = (parts[s.a], parts[s.b]);
        let mut j = joint(
            &world,
            a,
            b,
            Vec2::new(s.pa.0, s.pa.1),
            Vec2::new(s.pb.0, s.pb.1),
            s.reference,
        );
        j.lower = s.lower;
        j.upper = s.upper;
        j.enable_motor = s.motor;
        j.max_motor_torque = s.max_torque;
        joints[k] = world.add_joint(j);
    }
    (
        world,
        Layout {
            track,
            block,
            hurdle_base,
            hurdle_top,
            hurdle_joint,
            parts,
            joints,
        },
    )
}
