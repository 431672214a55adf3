//! Physics sanity tests of the engine on small worlds of our own, plus the QWOP
//! spawn state: resting contact and sleeping, hinge motors and their torque
//! limit, joint limits, free flight, and the game's first state.
//!
//! Run with `cargo test --release --manifest-path engine/Cargo.toml`.

use totter_engine::body::{BodyDef, BodyType, Filter, Tag};
use totter_engine::island::{ANGULAR_SLEEP_TOLERANCE, LINEAR_SLEEP_TOLERANCE, TIME_TO_SLEEP};
use totter_engine::math::Vec2;
use totter_engine::qwop::{Game, PART_NAMES};
use totter_engine::revolute::{LimitState, RevoluteJoint};
use totter_engine::world::{World, WorldDef};

const DT: f64 = 0.04;
const ANGULAR_SLOP: f64 = 2.0 / 180.0 * std::f64::consts::PI;
const GROUND_TOP: f64 = 9.14275;

fn dynamic_box(x: f64, y: f64, angle: f64, hx: f64, hy: f64) -> BodyDef {
    BodyDef {
        angle,
        filter: Filter {
            category: 0x0002,
            mask: 0xFFFD,
        },
        tag: Tag::Part(0),
        ..BodyDef::boxed(BodyType::Dynamic, Vec2::new(x, y), hx, hy)
    }
}

fn static_box(x: f64, y: f64, hx: f64, hy: f64) -> BodyDef {
    BodyDef {
        density: 0.0,
        ..BodyDef::boxed(BodyType::Static, Vec2::new(x, y), hx, hy)
    }
}

/// A world of gravity `gravity` (and the game's other settings).
fn world(gravity: Vec2) -> World {
    World::new(&WorldDef {
        gravity,
        ..WorldDef::default()
    })
}

/// A world made by `def` (by default the game's: gravity 10 down) with the
/// QWOP track's first segment as ground (top at y = 9.14275).
fn world_with_ground(def: &WorldDef) -> (World, usize) {
    let mut w = World::new(def);
    let g = w.create_body(&static_box(0.0, 10.74275, 16.0, 1.6));
    (w, g)
}

/// A revolute joint between `a` and `b` at the world point `anchor`, with its
/// reference angle the current relative angle (joint angle 0 now). Built from a
/// joint of the QWOP world, so that it does not depend on every field's name.
fn hinge(world: &World, a: usize, b: usize, anchor: Vec2) -> RevoluteJoint {
    let mut j = Game::new().world.joints[0].clone();
    j.a = a;
    j.b = b;
    j.local_anchor_a = world.bodies[a].xf.apply_inv(anchor);
    j.local_anchor_b = world.bodies[b].xf.apply_inv(anchor);
    j.reference_angle = world.bodies[b].a - world.bodies[a].a;
    j.enable_limit = false;
    j.lower = 0.0;
    j.upper = 0.0;
    j.enable_motor = false;
    j.motor_speed = 0.0;
    j.max_motor_torque = 0.0;
    j.pivot_force = Vec2::ZERO;
    j.motor_force = 0.0;
    j.limit_force = 0.0;
    j.limit_position_impulse = 0.0;
    j.limit_state = LimitState::Inactive;
    j
}

/// A 2 x 0.5 bar (mass 1) centred at the origin, hinged at (`pivot_x`, 0) to a
/// far-away static anchor (so the two never touch). With the pivot at its left
/// end (-1), gravity pulls it clockwise (positive angle).
fn hinged_bar(gravity: Vec2, pivot_x: f64) -> (World, usize, usize) {
    let mut w = world(gravity);
    let anchor = w.create_body(&static_box(-50.0, -50.0, 0.5, 0.5));
    let bar = w.create_body(&dynamic_box(0.0, 0.0, 0.0, 1.0, 0.25));
    let j = hinge(&w, anchor, bar, Vec2::new(pivot_x, 0.0));
    let ji = w.add_joint(j);
    (w, bar, ji)
}

#[test]
fn box_on_ground_settles_and_sleeps_after_half_a_second() {
    let (mut w, _) = world_with_ground(&WorldDef::default());
    let hy = 0.5;
    let b = w.create_body(&dynamic_box(3.0, GROUND_TOP - hy - 0.2, 0.0, 1.0, hy));
    let mut below = Vec::new(); // per step: were the velocities under the sleep tolerances?
    let mut slept_at = None;
    for step in 1..=250 {
        w.step(DT);
        let body = &w.bodies[b];
        if !body.awake {
            slept_at = Some(step);
            break;
        }
        below.push(
            body.v.length() <= LINEAR_SLEEP_TOLERANCE && body.w.abs() <= ANGULAR_SLEEP_TOLERANCE,
        );
    }
    let slept_at = slept_at.expect("the box never fell asleep in 10 s");
    assert_eq!(slept_at, below.len() + 1);
    // It fell asleep on the step that completed 0.5 s below the tolerances.
    let need = (TIME_TO_SLEEP / DT - 1e-9).ceil() as usize; // 13 steps = 0.52 s
    let run = below.iter().rev().take_while(|&&x| x).count();
    assert_eq!(
        run + 1,
        need,
        "asleep after {} quiet steps, not {need}",
        run + 1
    );
    assert!(below.len() > need, "the box should have been moving first");
    let body = &w.bodies[b];
    assert_eq!(
        (body.v, body.w),
        (Vec2::ZERO, 0.0),
        "sleeping zeroes the velocities"
    );
    assert_eq!(
        (body.force, body.torque),
        (Vec2::ZERO, 0.0),
        "sleeping zeroes the forces"
    );
    // It rests on the ground, flat, within the contact skin and the linear slop.
    let bottom = body.c.y + hy;
    assert!(
        (bottom - GROUND_TOP).abs() < 0.015,
        "bottom {bottom} vs ground {GROUND_TOP}"
    );
    assert!(body.a.abs() < 1e-6, "angle {}", body.a);
    assert!((body.c.x - 3.0).abs() < 1e-6, "slid to x = {}", body.c.x);
    // A sleeping body stays put.
    let (c, a) = (body.c, body.a);
    for _ in 0..50 {
        w.step(DT);
    }
    assert!(!w.bodies[b].awake);
    assert_eq!((w.bodies[b].c, w.bodies[b].a), (c, a));
}

#[test]
fn tilted_box_comes_to_rest_on_a_face() {
    let (mut w, _) = world_with_ground(&WorldDef::default());
    let b = w.create_body(&dynamic_box(0.0, GROUND_TOP - 1.5, 0.4, 1.0, 0.5));
    for _ in 0..400 {
        w.step(DT);
    }
    let body = &w.bodies[b];
    assert!(!body.awake, "still awake after 16 s");
    let quarter = std::f64::consts::FRAC_PI_2;
    let off_face = (body.a / quarter - (body.a / quarter).round()).abs() * quarter;
    assert!(
        off_face < 0.02,
        "resting at angle {} (not on a face)",
        body.a
    );
    assert!(body.c.y < GROUND_TOP && body.c.y > GROUND_TOP - 1.1);
}

#[test]
fn sleeping_can_be_turned_off() {
    let (mut w, _) = world_with_ground(&WorldDef {
        allow_sleep: false,
        ..WorldDef::default()
    });
    let b = w.create_body(&dynamic_box(0.0, GROUND_TOP - 0.6, 0.0, 1.0, 0.5));
    for _ in 0..100 {
        w.step(DT);
    }
    assert!(w.bodies[b].awake);
}

#[test]
fn hinge_motor_reaches_its_speed_at_the_rate_its_torque_allows() {
    // Hinged at its centre, so that only the motor turns it.
    let (mut w, bar, ji) = hinged_bar(Vec2::ZERO, 0.0);
    let inertia = w.bodies[bar].inertia;
    let (speed, torque) = (2.0, 0.5);
    {
        let j = &mut w.joints[ji];
        j.enable_motor = true;
        j.motor_speed = speed;
        j.max_motor_torque = torque;
    }
    let per_step = torque * DT / inertia; // the most one step's impulse can add
    let mut reached = None;
    for step in 1..=200 {
        w.step(DT);
        let omega = w.bodies[bar].w;
        let j = &w.joints[ji];
        assert!(
            j.motor_force.abs() <= torque * (1.0 + 1e-12),
            "motor force {}",
            j.motor_force
        );
        let expected = (step as f64 * per_step).min(speed);
        assert!(
            (omega - expected).abs() < 1e-9,
            "step {step}: omega {omega}, expected {expected}"
        );
        if reached.is_none() && (omega - speed).abs() < 1e-9 {
            reached = Some(step);
        }
    }
    let reached = reached.expect("the motor never reached its speed");
    assert_eq!(reached, (speed / per_step).ceil() as usize);
    // Once there it holds the speed without torque (no gravity, no friction).
    assert!(w.joints[ji].motor_force.abs() < 1e-9);
}

#[test]
fn strong_motor_reaches_its_speed_in_one_step() {
    let (mut w, bar, ji) = hinged_bar(Vec2::ZERO, 0.0);
    let j = &mut w.joints[ji];
    j.enable_motor = true;
    j.motor_speed = -1.5;
    j.max_motor_torque = 1e6;
    w.step(DT);
    assert!(
        (w.bodies[bar].w + 1.5).abs() < 1e-9,
        "omega {}",
        w.bodies[bar].w
    );
}

/// Runs the bar of `hinged_bar` under gravity with a braking motor (speed 0) of
/// `max_torque` for `steps` steps; returns the largest joint angle seen and the
/// largest |motor force|.
fn braked_bar(max_torque: f64, steps: usize) -> (f64, f64) {
    let (mut w, _, ji) = hinged_bar(Vec2::new(0.0, 10.0), -1.0);
    let j = &mut w.joints[ji];
    j.enable_motor = true;
    j.motor_speed = 0.0;
    j.max_motor_torque = max_torque;
    let (mut max_angle, mut max_force) = (0.0f64, 0.0f64);
    for _ in 0..steps {
        w.step(DT);
        let j = &w.joints[ji];
        max_angle = max_angle.max(j.angle(&w.bodies).abs());
        max_force = max_force.max(j.motor_force.abs());
    }
    (max_angle, max_force)
}

#[test]
fn braking_motor_holds_only_with_enough_torque() {
    // Gravity's torque about the hinge: m g r = 1 * 10 * 1 = 10.
    let (angle, force) = braked_bar(30.0, 50);
    assert!(
        angle < 0.02,
        "a 30 motor should hold the bar; it sagged to {angle}"
    );
    assert!(
        force <= 30.0 && force > 9.0,
        "holding needs about 10, used {force}"
    );
    let (angle, force) = braked_bar(5.0, 50);
    assert!(
        angle > 0.5,
        "a 5 motor cannot hold 10 against gravity; angle {angle}"
    );
    assert!(
        force <= 5.0 * (1.0 + 1e-12),
        "motor force {force} over its maximum 5"
    );
}

/// A limited bar hinged at one end, under `gravity` (optionally with a motor
/// pushing into a limit); returns every step's joint angle and the largest
/// angular speed seen.
fn limited_bar(
    gravity: Vec2,
    lower: f64,
    upper: f64,
    motor: Option<(f64, f64)>,
) -> (Vec<f64>, f64) {
    let (mut w, bar, ji) = hinged_bar(gravity, -1.0);
    let j = &mut w.joints[ji];
    j.enable_limit = true;
    j.lower = lower;
    j.upper = upper;
    if let Some((speed, torque)) = motor {
        j.enable_motor = true;
        j.motor_speed = speed;
        j.max_motor_torque = torque;
    }
    let mut max_speed = 0.0f64;
    let angles = (0..150)
        .map(|_| {
            w.step(DT);
            max_speed = max_speed.max(w.bodies[bar].w.abs());
            w.joints[ji].angle(&w.bodies)
        })
        .collect();
    (angles, max_speed)
}

fn assert_within((angles, max_speed): &(Vec<f64>, f64), lower: f64, upper: f64, what: &str) {
    // The 2.0-style limit engages at the start of the step after the crossing,
    // so up to one step of travel past it is allowed while it first engages;
    // once settled the angle is within the angular slop.
    let transient = max_speed * DT + 2.0 * ANGULAR_SLOP;
    for (k, &a) in angles.iter().enumerate() {
        assert!(
            a >= lower - transient && a <= upper + transient,
            "{what}: step {}: angle {a} outside [{lower}, {upper}]",
            k + 1
        );
    }
    for (k, &a) in angles.iter().enumerate().skip(50) {
        assert!(
            a >= lower - 2.0 * ANGULAR_SLOP && a <= upper + 2.0 * ANGULAR_SLOP,
            "{what}: settled step {}: angle {a} outside [{lower}, {upper}] + slop",
            k + 1
        );
    }
}

#[test]
fn limits_hold() {
    let down = Vec2::new(0.0, 10.0);
    let up = Vec2::new(0.0, -10.0);
    let a = limited_bar(down, -0.3, 0.3, None);
    assert_within(&a, -0.3, 0.3, "gravity into the upper limit");
    assert!(
        a.0[149] > 0.3 - 2.0 * ANGULAR_SLOP,
        "the bar should rest on its upper limit"
    );
    let a = limited_bar(up, -0.3, 0.3, None);
    assert_within(&a, -0.3, 0.3, "gravity into the lower limit");
    assert!(
        a.0[149] < -0.3 + 2.0 * ANGULAR_SLOP,
        "the bar should rest on its lower limit"
    );
    let a = limited_bar(Vec2::ZERO, -0.2, 0.4, Some((5.0, 1000.0)));
    assert_within(&a, -0.2, 0.4, "a strong motor into the upper limit");
    let a = limited_bar(down, -1.0, 0.0, Some((-3.0, 1000.0)));
    assert_within(
        &a,
        -1.0,
        0.0,
        "a motor against gravity into the lower limit",
    );
}

#[test]
fn free_body_keeps_its_momentum() {
    let mut w = world(Vec2::ZERO);
    let b = w.create_body(&dynamic_box(0.0, 0.0, 0.3, 1.2, 0.4));
    let (v, omega) = (Vec2::new(3.0, -2.0), 1.5);
    w.bodies[b].v = v;
    w.bodies[b].w = omega;
    for _ in 0..100 {
        w.step(DT);
    }
    let body = &w.bodies[b];
    assert!(body.awake);
    assert_eq!(
        (body.v, body.w),
        (v, omega),
        "no damping: velocities unchanged"
    );
    let t = 100.0 * DT;
    assert!((body.c.x - v.x * t).abs() < 1e-9 && (body.c.y - v.y * t).abs() < 1e-9);
    assert!((body.a - (0.3 + omega * t)).abs() < 1e-9);
}

#[test]
fn free_body_under_gravity_gains_g_dt_per_step() {
    let mut w = world(Vec2::new(0.0, 10.0));
    let b = w.create_body(&dynamic_box(0.0, -500.0, 0.0, 1.0, 1.0));
    w.bodies[b].v = Vec2::new(2.0, -30.0);
    w.bodies[b].w = -0.7;
    let mut y = -500.0;
    let mut vy = -30.0;
    for _ in 0..100 {
        w.step(DT);
        vy += 10.0 * DT;
        y += vy * DT; // semi-implicit Euler: position from the new velocity
    }
    let body = &w.bodies[b];
    assert_eq!(body.v.x, 2.0);
    assert_eq!(body.w, -0.7);
    assert!((body.v.y - vy).abs() < 1e-9, "vy {} vs {vy}", body.v.y);
    assert!((body.c.y - y).abs() < 1e-9, "y {} vs {y}", body.c.y);
}

#[test]
fn hinged_pair_in_flight_keeps_its_linear_momentum() {
    let mut w = world(Vec2::ZERO);
    let a = w.create_body(&dynamic_box(0.0, 0.0, 0.0, 1.0, 0.3));
    let mut def = dynamic_box(2.2, 0.0, 0.5, 1.2, 0.2);
    def.density = 2.5;
    let b = w.create_body(&def);
    let j = hinge(&w, a, b, Vec2::new(1.0, 0.0));
    w.add_joint(j);
    w.bodies[a].v = Vec2::new(1.0, 0.5);
    w.bodies[a].w = 2.0;
    w.bodies[b].v = Vec2::new(-0.5, 1.0);
    w.bodies[b].w = -1.0;
    let momentum = |w: &World| {
        let (ba, bb) = (&w.bodies[a], &w.bodies[b]);
        Vec2::new(
            ba.mass * ba.v.x + bb.mass * bb.v.x,
            ba.mass * ba.v.y + bb.mass * bb.v.y,
        )
    };
    let p0 = momentum(&w);
    for _ in 0..100 {
        w.step(DT);
        let p = momentum(&w);
        assert!(
            (p.x - p0.x).abs() < 1e-9 && (p.y - p0.y).abs() < 1e-9,
            "{p:?} vs {p0:?}"
        );
    }
}

/// Spec §4: spawn (x, y, angle) per part, in the public part order.
const SPAWN: [(&str, f64, f64, f64); 12] = [
    (
        "torso",
        2.5111726226000157,
        -1.8709517533957938,
        -1.2514497119301329,
    ),
    (
        "head",
        3.888130278719558,
        -5.621802929095265,
        0.06448415835225099,
    ),
    (
        "leftArm",
        4.417861014480877,
        -2.806563606410589,
        0.9040095895272826,
    ),
    (
        "leftForearm",
        5.830008603424893,
        -2.8733539631159584,
        -1.2049772618421237,
    ),
    (
        "leftThigh",
        2.5648987628203876,
        1.648090668682522,
        -2.0177234426823394,
    ),
    (
        "leftCalf",
        3.12585731974087,
        5.525511655361298,
        -1.5903971528225265,
    ),
    (
        "leftFoot",
        3.926921842806667,
        8.08884032049622,
        0.12027524643408766,
    ),
    (
        "rightArm",
        1.1812303663272852,
        -3.5000256518601014,
        -0.5222217404634386,
    ),
    (
        "rightForearm",
        0.4078206420797428,
        -1.0599953233084172,
        -1.7553358283857299,
    ),
    (
        "rightThigh",
        1.6120186135678773,
        2.0615320561881516,
        1.4849422964528027,
    ),
    (
        "rightCalf",
        -0.07253905736790486,
        5.347881871063159,
        -0.7588859967104447,
    ),
    (
        "rightFoot",
        -1.1254742643908706,
        7.567193169625567,
        0.5897605418219602,
    ),
];

#[test]
fn game_spawn_state_matches_the_spec() {
    let g = Game::new();
    let s = g.state();
    for (p, &(name, x, y, a)) in SPAWN.iter().enumerate() {
        assert_eq!(PART_NAMES[p], name);
        let row = s[p];
        assert!((row[0] - x).abs() <= 1e-12, "{name} x {} vs {x}", row[0]);
        assert!((row[1] - y).abs() <= 1e-12, "{name} y {} vs {y}", row[1]);
        assert!(
            (row[2] - a).abs() <= 1e-12,
            "{name} angle {} vs {a}",
            row[2]
        );
        assert_eq!(&row[3..], &[0.0, 0.0, 0.0], "{name} velocities");
        assert!(g.part(p).awake, "{name} starts awake");
    }
    assert!(
        !g.world.bodies[g.layout.hurdle_base].awake,
        "the hurdle starts asleep"
    );
    assert!(
        !g.world.bodies[g.layout.hurdle_top].awake,
        "the hurdle starts asleep"
    );
    assert_eq!(
        g.world.joints.len(),
        12,
        "11 runner joints and the hurdle's"
    );
    assert_eq!(
        (g.updates, g.fallen, g.finished, g.ended),
        (0, false, false, false)
    );
    assert_eq!(g.score, 0.3, "spawn torso x 2.51 shows 0.3 m");
    assert_eq!(g.head_torque(), 0.0);
}

#[test]
fn head_torque_accumulates_and_is_never_cleared() {
    let mut g = Game::new();
    let head = 1; // public index of the head
    let mut sum = 0.0;
    for _ in 0..30 {
        let before = g.part(head).a;
        g.update(0);
        sum += -4.0 * (before + 0.2);
        assert_eq!(g.head_torque(), sum);
    }
}

#[test]
fn games_are_deterministic_and_clones_independent() {
    let masks: Vec<u8> = (0..200u32).map(|k| ((k * 7 + k / 9) % 16) as u8).collect();
    let mut a = Game::new();
    for &m in &masks[..100] {
        a.update(m);
    }
    let mut b = a.clone();
    for &m in &masks[100..] {
        a.update(m);
        b.update(m);
    }
    assert_eq!(a.state(), b.state());
    let mut c = Game::new();
    for &m in &masks {
        c.update(m);
    }
    assert_eq!(a.state(), c.state());
    assert_eq!(a.score, c.score);
}
