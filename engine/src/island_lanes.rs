//! The joint and body phases of an island's solve for `L` games at once:
//! one lane per game, whose islands have the same bodies and joints (the
//! runner's, in almost every step of every game). The contacts differ from
//! game to game: each lane solves its own, one at a time, on its own bodies,
//! which are brought up to date from the lanes before each contact and read
//! back after it. With `L = 1` this is the solve of any island of one game.
//!
//! Every formula is the scalar one of the game's engine, written once over
//! lanes ([`Lanes`]); branches on a lane's state are masks. So each lane's
//! bits equal that game solved alone.

use std::any::Any;
use std::cell::RefCell;

use crate::body::Body;
use crate::contact::{ContactConstraint, CONTACT_BAUMGARTE};
use crate::island::{MAX_ROTATION, MAX_TRANSLATION};
use crate::lanes::{Lanes, Mask};
use crate::math::{game_min, Rot, Vec2};
use crate::revolute::{LimitState, RevoluteJoint, MAX_ANGULAR_CORRECTION};
use crate::step::{pair_mut, StepInfo, ANGULAR_SLOP, LINEAR_SLOP};
use crate::trig::fma::{FusedMulAdd, Hardware, Software};
use crate::trig::lanes::sin_cos_lanes;

/// One lane's game as the solve sees it: its bodies and joints, and its
/// island's contact constraints (already prepared and warm-started).
pub(crate) struct LaneGame<'a> {
    pub(crate) bodies: &'a mut [Body],
    pub(crate) joints: &'a mut [RevoluteJoint],
    pub(crate) constraints: &'a mut [ContactConstraint],
}

/// The island's dynamic bodies (slots) and joints, the same in every lane.
/// Two layouts are equal when their slots and joints are (whatever islands
/// they were made from).
#[derive(Clone, Debug, Default)]
pub(crate) struct Layout {
    /// World index of the body in each slot.
    pub(crate) bodies: Vec<usize>,
    /// Whether each slot's body moves (a joint may hold a static body).
    pub(crate) moving: Vec<bool>,
    /// World index of each joint, in solver order, with its bodies' slots.
    pub(crate) joints: Vec<(usize, usize, usize)>,
    /// The island's bodies and joints this layout was made from: a layout
    /// depends on nothing else a game changes (which bodies move and which
    /// bodies a joint holds are fixed), so an island equal to these needs
    /// no rebuild.
    made_from: (Vec<usize>, Vec<usize>),
}

impl PartialEq for Layout {
    fn eq(&self, o: &Layout) -> bool {
        self.bodies == o.bodies && self.moving == o.moving && self.joints == o.joints
    }
}

impl Layout {
    /// Becomes the slots and joints of an island (its bodies and joints in
    /// solver order, world indices): its dynamic bodies in order, then any
    /// static body a joint holds (none of the game's joints does). Reuses its
    /// own space from step to step, and is kept as it is when the island is
    /// the one it was made from (the runner's island in most steps).
    pub(crate) fn rebuild(
        &mut self,
        island_bodies: &[usize],
        island_joints: &[usize],
        bodies: &[Body],
        joints: &[RevoluteJoint],
    ) {
        if self.made_from.0 == island_bodies && self.made_from.1 == island_joints {
            return;
        }
        let Layout {
            bodies: slotted,
            moving,
            joints: js,
            made_from,
        } = self;
        made_from.0.clear();
        made_from.0.extend_from_slice(island_bodies);
        made_from.1.clear();
        made_from.1.extend_from_slice(island_joints);
        slotted.clear();
        slotted.extend(
            island_bodies
                .iter()
                .copied()
                .filter(|&b| bodies[b].is_dynamic()),
        );
        moving.clear();
        moving.resize(slotted.len(), true);
        js.clear();
        for &j in island_joints {
            let mut slot = |b: usize| {
                slotted.iter().position(|&s| s == b).unwrap_or_else(|| {
                    slotted.push(b);
                    moving.push(false);
                    slotted.len() - 1
                })
            };
            let (a, b) = (slot(joints[j].a), slot(joints[j].b));
            js.push((j, a, b));
        }
    }

    /// Slot of each world body (`usize::MAX`: none), for `n` bodies, into
    /// `slots` (reused from step to step).
    pub(crate) fn slots_into(&self, n: usize, slots: &mut Vec<usize>) {
        slots.clear();
        slots.resize(n, usize::MAX);
        for (s, &b) in self.bodies.iter().enumerate() {
            slots[b] = s;
        }
    }
}

/// A body's state in every lane.
#[derive(Clone, Copy, Default)]
struct BodyLanes<const L: usize> {
    cx: Lanes<L>,
    cy: Lanes<L>,
    a: Lanes<L>,
    vx: Lanes<L>,
    vy: Lanes<L>,
    w: Lanes<L>,
    /// The rotation's cosine and sine (always those of `a`).
    rc: Lanes<L>,
    rs: Lanes<L>,
    inv_mass: Lanes<L>,
    inv_i: Lanes<L>,
}

/// A joint's state in every lane.
#[derive(Clone, Copy, Default)]
struct JointLanes<const L: usize> {
    la_x: Lanes<L>,
    la_y: Lanes<L>,
    lb_x: Lanes<L>,
    lb_y: Lanes<L>,
    reference: Lanes<L>,
    lower: Lanes<L>,
    upper: Lanes<L>,
    motor_speed: Lanes<L>,
    max_torque: Lanes<L>,
    enable_limit: Mask<L>,
    enable_motor: Mask<L>,
    at_lower: Mask<L>,
    at_upper: Mask<L>,
    equal: Mask<L>,
    pivot_fx: Lanes<L>,
    pivot_fy: Lanes<L>,
    motor_force: Lanes<L>,
    limit_force: Lanes<L>,
    limit_impulse: Lanes<L>,
    pm_c1x: Lanes<L>,
    pm_c1y: Lanes<L>,
    pm_c2x: Lanes<L>,
    pm_c2y: Lanes<L>,
    motor_mass: Lanes<L>,
    arm_ax: Lanes<L>,
    arm_ay: Lanes<L>,
    arm_bx: Lanes<L>,
    arm_by: Lanes<L>,
}

/// `R * v` for a rotation given by its cosine and sine (columns (c, s),
/// (-s, c)), summed as `Rot::mul`.
#[inline(always)]
fn rotate<const L: usize>(
    rc: Lanes<L>,
    rs: Lanes<L>,
    x: Lanes<L>,
    y: Lanes<L>,
) -> (Lanes<L>, Lanes<L>) {
    (rc * x + (-rs) * y, rs * x + rc * y)
}

/// The 2x2 point mass matrix `K` of a revolute joint (columns), as
/// `revolute::effective_mass` sums it.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn effective_mass<const L: usize>(
    im1: Lanes<L>,
    im2: Lanes<L>,
    ii1: Lanes<L>,
    ii2: Lanes<L>,
    r1x: Lanes<L>,
    r1y: Lanes<L>,
    r2x: Lanes<L>,
    r2y: Lanes<L>,
) -> [Lanes<L>; 4] {
    let zero = Lanes::splat(0.0);
    let k1 = im1 + im2;
    let k2_11 = ii1 * r1y * r1y;
    let k2_12 = -ii1 * r1x * r1y;
    let k2_22 = ii1 * r1x * r1x;
    let k3_11 = ii2 * r2y * r2y;
    let k3_12 = -ii2 * r2x * r2y;
    let k3_22 = ii2 * r2x * r2x;
    // c1x, c1y, c2x, c2y
    [
        k1 + k2_11 + k3_11,
        zero + k2_12 + k3_12,
        zero + k2_12 + k3_12,
        k1 + k2_22 + k3_22,
    ]
}

/// `1 / det` where the determinant is nonzero, else 0 (the game's rule for
/// a singular matrix).
#[inline(always)]
fn inverse_det<const L: usize>(det: Lanes<L>) -> Lanes<L> {
    det.ne(Lanes::splat(0.0)).select(1.0 / det, det)
}

/// The island's bodies and joints for all lanes during one solve. Each
/// thread keeps one per lane width from solve to solve ([`with_resident`]),
/// so a step allocates nothing and fills only what it reads.
#[derive(Default)]
pub(crate) struct IslandLanes<const L: usize> {
    bodies: Vec<BodyLanes<L>>,
    joints: Vec<JointLanes<L>>,
}

thread_local! {
    /// This thread's lane state, one [`IslandLanes`] per lane width used.
    static RESIDENT: RefCell<Vec<Box<dyn Any>>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` on this thread's resident [`IslandLanes`] of width `L`.
#[inline(always)]
fn with_resident<const L: usize, R>(f: impl FnOnce(&mut IslandLanes<L>) -> R) -> R {
    RESIDENT.with(|cell| {
        let mut all = cell.borrow_mut();
        let k = match all.iter().position(|b| b.is::<IslandLanes<L>>()) {
            Some(k) => k,
            None => {
                all.push(Box::new(IslandLanes::<L>::default()));
                all.len() - 1
            }
        };
        let lanes = all[k]
            .downcast_mut::<IslandLanes<L>>()
            .expect("the buffer found has this width");
        f(lanes)
    })
}

impl<const L: usize> IslandLanes<L> {
    /// Reads every lane's bodies and joints of `layout`; saves each body's
    /// pose as the start pose of this step's position integration (the
    /// velocity phases do not move bodies). Each lane's game is read once,
    /// slot by slot; an empty lane reads the first present game (its numbers
    /// are computed and never stored). The joints' arms, masses and motor
    /// mass are not read: [`IslandLanes::prepare_joints`] sets them before
    /// anything reads them (what the buffer held there is never used).
    #[inline(always)]
    pub(crate) fn load(&mut self, layout: &Layout, games: &mut [Option<LaneGame<'_>>; L]) {
        for g in games.iter_mut().flatten() {
            for (&b, _) in layout.bodies.iter().zip(&layout.moving).filter(|(_, &m)| m) {
                let body = &mut g.bodies[b];
                body.c0 = body.c;
                body.a0 = body.a;
                body.r0 = body.xf.r;
            }
        }
        self.bodies
            .resize(layout.bodies.len(), BodyLanes::default());
        self.joints
            .resize(layout.joints.len(), JointLanes::default());
        for (i, g) in lanes_of(games).into_iter().enumerate() {
            for (l, &b) in self.bodies.iter_mut().zip(&layout.bodies) {
                let x = &g.bodies[b];
                l.cx.0[i] = x.c.x;
                l.cy.0[i] = x.c.y;
                l.a.0[i] = x.a;
                l.vx.0[i] = x.v.x;
                l.vy.0[i] = x.v.y;
                l.w.0[i] = x.w;
                l.rc.0[i] = x.xf.r.c1x;
                l.rs.0[i] = x.xf.r.c1y;
                l.inv_mass.0[i] = x.inv_mass;
                l.inv_i.0[i] = x.inv_i;
            }
            for (l, &(j, _, _)) in self.joints.iter_mut().zip(&layout.joints) {
                let x = &g.joints[j];
                l.la_x.0[i] = x.local_anchor_a.x;
                l.la_y.0[i] = x.local_anchor_a.y;
                l.lb_x.0[i] = x.local_anchor_b.x;
                l.lb_y.0[i] = x.local_anchor_b.y;
                l.reference.0[i] = x.reference_angle;
                l.lower.0[i] = x.lower;
                l.upper.0[i] = x.upper;
                l.motor_speed.0[i] = x.motor_speed;
                l.max_torque.0[i] = x.max_motor_torque;
                l.enable_limit.set(i, x.enable_limit);
                l.enable_motor.set(i, x.enable_motor);
                l.at_lower.set(i, x.limit_state == LimitState::AtLower);
                l.at_upper.set(i, x.limit_state == LimitState::AtUpper);
                l.equal.set(i, x.limit_state == LimitState::Equal);
                l.pivot_fx.0[i] = x.pivot_force.x;
                l.pivot_fy.0[i] = x.pivot_force.y;
                l.motor_force.0[i] = x.motor_force;
                l.limit_force.0[i] = x.limit_force;
                l.limit_impulse.0[i] = x.limit_position_impulse;
            }
        }
    }

    /// Writes every lane's bodies and joints back.
    #[inline(always)]
    pub(crate) fn store(&self, layout: &Layout, games: &mut [Option<LaneGame<'_>>; L]) {
        for (i, g) in games.iter_mut().enumerate() {
            let Some(g) = g else { continue };
            for (s, &b) in layout.bodies.iter().enumerate() {
                let l = &self.bodies[s];
                let body = &mut g.bodies[b];
                body.c = Vec2::new(l.cx.0[i], l.cy.0[i]);
                body.v = Vec2::new(l.vx.0[i], l.vy.0[i]);
                body.w = l.w.0[i];
                body.set_pose(l.a.0[i], rot_of(l.rc.0[i], l.rs.0[i]));
            }
            for (k, &(j, _, _)) in layout.joints.iter().enumerate() {
                let l = &self.joints[k];
                let joint = &mut g.joints[j];
                joint.pivot_force = Vec2::new(l.pivot_fx.0[i], l.pivot_fy.0[i]);
                joint.motor_force = l.motor_force.0[i];
                joint.limit_force = l.limit_force.0[i];
                joint.limit_position_impulse = l.limit_impulse.0[i];
                joint.limit_state = if l.equal.get(i) {
                    LimitState::Equal
                } else if l.at_lower.get(i) {
                    LimitState::AtLower
                } else if l.at_upper.get(i) {
                    LimitState::AtUpper
                } else {
                    LimitState::Inactive
                };
                joint.pivot_mass.c1x = l.pm_c1x.0[i];
                joint.pivot_mass.c1y = l.pm_c1y.0[i];
                joint.pivot_mass.c2x = l.pm_c2x.0[i];
                joint.pivot_mass.c2y = l.pm_c2y.0[i];
                joint.motor_mass = l.motor_mass.0[i];
                joint.arm_a = Vec2::new(l.arm_ax.0[i], l.arm_ay.0[i]);
                joint.arm_b = Vec2::new(l.arm_bx.0[i], l.arm_by.0[i]);
            }
        }
    }

    /// Copies lane `i`'s state of the slotted bodies among `pair` into its
    /// game's bodies (before a contact reads them).
    #[inline]
    fn to_game(
        &self,
        slots: &[usize],
        i: usize,
        bodies: &mut [Body],
        pair: [usize; 2],
        pose: bool,
    ) {
        for b in pair {
            let s = slots[b];
            if s == usize::MAX {
                continue;
            }
            let l = &self.bodies[s];
            let body = &mut bodies[b];
            body.v = Vec2::new(l.vx.0[i], l.vy.0[i]);
            body.w = l.w.0[i];
            if pose {
                body.c = Vec2::new(l.cx.0[i], l.cy.0[i]);
                body.set_pose(l.a.0[i], rot_of(l.rc.0[i], l.rs.0[i]));
            }
        }
    }

    /// Reads lane `i`'s slotted bodies among `pair` back (after a contact).
    #[inline]
    fn read_back(
        &mut self,
        slots: &[usize],
        i: usize,
        bodies: &[Body],
        pair: [usize; 2],
        pose: bool,
    ) {
        for b in pair {
            let s = slots[b];
            if s == usize::MAX {
                continue;
            }
            let l = &mut self.bodies[s];
            let body = &bodies[b];
            l.vx.0[i] = body.v.x;
            l.vy.0[i] = body.v.y;
            l.w.0[i] = body.w;
            if pose {
                l.cx.0[i] = body.c.x;
                l.cy.0[i] = body.c.y;
                l.a.0[i] = body.a;
                l.rc.0[i] = body.xf.r.c1x;
                l.rs.0[i] = body.xf.r.c1y;
            }
        }
    }

    /// The joints' anchors and masses for this step, and their warm start
    /// (`RevoluteJoint` order: arms, masses, limit state, stored forces).
    #[inline(always)]
    pub(crate) fn prepare_joints(&mut self, layout: &Layout, step: &StepInfo) {
        let zero = Lanes::splat(0.0);
        for (k, &(_, s1, s2)) in layout.joints.iter().enumerate() {
            let (b1, b2) = (self.bodies[s1], self.bodies[s2]);
            let j = &mut self.joints[k];
            let (r1x, r1y) = rotate(b1.rc, b1.rs, j.la_x, j.la_y);
            let (r2x, r2y) = rotate(b2.rc, b2.rs, j.lb_x, j.lb_y);
            (j.arm_ax, j.arm_ay, j.arm_bx, j.arm_by) = (r1x, r1y, r2x, r2y);
            let (im1, im2, ii1, ii2) = (b1.inv_mass, b2.inv_mass, b1.inv_i, b2.inv_i);
            let [a, c, b, d] = effective_mass(im1, im2, ii1, ii2, r1x, r1y, r2x, r2y);
            let det = inverse_det(a * d - b * c);
            j.pm_c1x = det * d;
            j.pm_c2x = -det * b;
            j.pm_c1y = -det * c;
            j.pm_c2y = det * a;
            j.motor_mass = 1.0 / (ii1 + ii2);
            j.motor_force = j.enable_motor.select(j.motor_force, zero);
            let el = j.enable_limit;
            let angle = b2.a - b1.a - j.reference;
            let eq = el
                & (j.upper - j.lower)
                    .abs()
                    .lt(Lanes::splat(2.0 * ANGULAR_SLOP));
            let lo = el & !eq & angle.le(j.lower);
            let hi = el & !eq & !lo & angle.ge(j.upper);
            let inactive = el & !eq & !lo & !hi;
            let reset = (lo & !j.at_lower) | (hi & !j.at_upper) | inactive | !el;
            j.limit_force = reset.select(zero, j.limit_force);
            j.equal = eq | (!el & j.equal);
            j.at_lower = lo | (!el & j.at_lower);
            j.at_upper = hi | (!el & j.at_upper);
            let (fx, fy) = (j.pivot_fx, j.pivot_fy);
            let b1 = &mut self.bodies[s1];
            b1.vx -= step.dt * im1 * fx;
            b1.vy -= step.dt * im1 * fy;
            b1.w -= step.dt * ii1 * ((r1x * fy - r1y * fx) + j.motor_force + j.limit_force);
            let b2 = &mut self.bodies[s2];
            b2.vx += step.dt * im2 * fx;
            b2.vy += step.dt * im2 * fy;
            b2.w += step.dt * ii2 * ((r2x * fy - r2y * fx) + j.motor_force + j.limit_force);
            j.limit_impulse = zero;
        }
    }

    /// One velocity pass over the joints (point, then motor, then limit).
    #[inline(always)]
    fn joint_velocities(&mut self, layout: &Layout, step: &StepInfo) {
        let zero = Lanes::splat(0.0);
        for (k, &(_, s1, s2)) in layout.joints.iter().enumerate() {
            let j = &mut self.joints[k];
            let (p1, p2) = pair_mut(&mut self.bodies, s1, s2);
            let (mut b1, mut b2) = (*p1, *p2);
            let (r1x, r1y, r2x, r2y) = (j.arm_ax, j.arm_ay, j.arm_bx, j.arm_by);
            let cdot_x = b2.vx + (-b2.w * r2y) - b1.vx - (-b1.w * r1y);
            let cdot_y = b2.vy + (b2.w * r2x) - b1.vy - (b1.w * r1x);
            let fx = -step.inv_dt * (j.pm_c1x * cdot_x + j.pm_c2x * cdot_y);
            let fy = -step.inv_dt * (j.pm_c1y * cdot_x + j.pm_c2y * cdot_y);
            j.pivot_fx += fx;
            j.pivot_fy += fy;
            let px = step.dt * fx;
            let py = step.dt * fy;
            b1.vx -= b1.inv_mass * px;
            b1.vy -= b1.inv_mass * py;
            b1.w -= b1.inv_i * (r1x * py - r1y * px);
            b2.vx += b2.inv_mass * px;
            b2.vy += b2.inv_mass * py;
            b2.w += b2.inv_i * (r2x * py - r2y * px);

            let motor_on = j.enable_motor & !j.equal;
            if motor_on.any() {
                let cdot = b2.w - b1.w - j.motor_speed;
                let force = -step.inv_dt * j.motor_mass * cdot;
                let old = j.motor_force;
                let new = (j.motor_force + force).clamp(-j.max_torque, j.max_torque);
                let force = new - old;
                j.motor_force = motor_on.select(new, j.motor_force);
                b1.w = motor_on.select(b1.w - b1.inv_i * step.dt * force, b1.w);
                b2.w = motor_on.select(b2.w + b2.inv_i * step.dt * force, b2.w);
            }

            let limit_on = j.enable_limit & (j.equal | j.at_lower | j.at_upper);
            if limit_on.any() {
                let cdot = b2.w - b1.w;
                let force = -step.inv_dt * j.motor_mass * cdot;
                let old = j.limit_force;
                let sum = j.limit_force + force;
                let clamped = j.at_lower.select(sum.game_max(zero), sum.game_min(zero));
                let new = j.equal.select(sum, clamped);
                let applied = j.equal.select(force, new - old);
                j.limit_force = limit_on.select(new, j.limit_force);
                b1.w = limit_on.select(b1.w - b1.inv_i * step.dt * applied, b1.w);
                b2.w = limit_on.select(b2.w + b2.inv_i * step.dt * applied, b2.w);
            }
            // Only the velocities change here (the copies' other fields are
            // left unread, so the compiler does not load them).
            (p1.vx, p1.vy, p1.w) = (b1.vx, b1.vy, b1.w);
            (p2.vx, p2.vy, p2.w) = (b2.vx, b2.vy, b2.w);
        }
    }

    /// `iterations` passes over the joints, then each lane's contacts.
    #[inline(always)]
    pub(crate) fn solve_velocities(
        &mut self,
        layout: &Layout,
        slots: &[usize],
        games: &mut [Option<LaneGame<'_>>; L],
        step: &StepInfo,
        iterations: usize,
    ) {
        for _ in 0..iterations {
            self.joint_velocities(layout, step);
            for (i, g) in games.iter_mut().enumerate() {
                let Some(g) = g else { continue };
                for cc in g.constraints.iter_mut() {
                    let pair = [cc.a, cc.b];
                    self.to_game(slots, i, g.bodies, pair, false);
                    cc.solve_velocity(g.bodies);
                    self.read_back(slots, i, g.bodies, pair, false);
                }
            }
        }
    }

    /// Moves every body by its (limited) velocity over `dt` (the start pose
    /// was saved by `load`).
    #[inline(always)]
    pub(crate) fn integrate_positions<F: FusedMulAdd>(&mut self, layout: &Layout, step: &StepInfo) {
        let max_translation_sq = MAX_TRANSLATION * MAX_TRANSLATION;
        let max_rotation_sq = MAX_ROTATION * MAX_ROTATION;
        for (b, _) in self
            .bodies
            .iter_mut()
            .zip(&layout.moving)
            .filter(|(_, &m)| m)
        {
            let tx = step.dt * b.vx;
            let ty = step.dt * b.vy;
            let fast = (tx * tx + ty * ty).gt(Lanes::splat(max_translation_sq));
            if fast.any() {
                let len = (b.vx * b.vx + b.vy * b.vy).sqrt();
                let inv = 1.0 / len;
                let scale = MAX_TRANSLATION * step.inv_dt;
                b.vx = fast.select(b.vx * inv * scale, b.vx);
                b.vy = fast.select(b.vy * inv * scale, b.vy);
            }
            let rot = step.dt * b.w;
            let spin = (rot * rot).gt(Lanes::splat(max_rotation_sq));
            if spin.any() {
                let limit = b.w.lt(Lanes::splat(0.0)).select(
                    Lanes::splat(-MAX_ROTATION * step.inv_dt),
                    Lanes::splat(MAX_ROTATION * step.inv_dt),
                );
                b.w = spin.select(limit, b.w);
            }
            b.cx += step.dt * b.vx;
            b.cy += step.dt * b.vy;
            b.a += step.dt * b.w;
            (b.rs, b.rc) = sin_cos_lanes::<F, L>(b.a);
        }
    }

    /// One position pass over the joints for the lanes in `active`; returns
    /// the lanes whose joints are all within tolerance.
    #[inline(always)]
    fn joint_positions<F: FusedMulAdd>(&mut self, layout: &Layout, active: Mask<L>) -> Mask<L> {
        let zero = Lanes::splat(0.0);
        let mut all_ok = Mask::splat(true);
        for (k, &(_, s1, s2)) in layout.joints.iter().enumerate() {
            let j = &mut self.joints[k];
            let (p1, p2) = pair_mut(&mut self.bodies, s1, s2);
            let (mut b1, mut b2) = (*p1, *p2);
            let (r1x, r1y) = rotate(b1.rc, b1.rs, j.la_x, j.la_y);
            let (r2x, r2y) = rotate(b2.rc, b2.rs, j.lb_x, j.lb_y);
            let cx = (b2.cx + r2x) - (b1.cx + r1x);
            let cy = (b2.cy + r2y) - (b1.cy + r1y);
            let position_error = (cx * cx + cy * cy).sqrt();
            let [a11, a21, a12, a22] = effective_mass(
                b1.inv_mass,
                b2.inv_mass,
                b1.inv_i,
                b2.inv_i,
                r1x,
                r1y,
                r2x,
                r2y,
            );
            let (bx, by) = (-cx, -cy);
            let det = inverse_det(a11 * a22 - a12 * a21);
            let ix = det * (a22 * bx - a12 * by);
            let iy = det * (a11 * by - a21 * bx);
            b1.cx -= b1.inv_mass * ix;
            b1.cy -= b1.inv_mass * iy;
            b1.a -= b1.inv_i * (r1x * iy - r1y * ix);
            b2.cx += b2.inv_mass * ix;
            b2.cy += b2.inv_mass * iy;
            b2.a += b2.inv_i * (r2x * iy - r2y * ix);

            let mut angular_error = zero;
            let limit_on = j.enable_limit & (j.equal | j.at_lower | j.at_upper);
            if limit_on.any() {
                let angle = b2.a - b1.a - j.reference;
                let mac = Lanes::splat(MAX_ANGULAR_CORRECTION);
                // Equal.
                let ce = angle.clamp(-mac, mac);
                let imp_e = -j.motor_mass * ce;
                let err_e = ce.abs();
                // At the lower limit.
                let cl = angle - j.lower;
                let err_l = (-cl).game_max(zero);
                let cl = (cl + ANGULAR_SLOP).clamp(-mac, zero);
                let sum_l = j.limit_impulse + -j.motor_mass * cl;
                let acc_l = sum_l.game_max(zero);
                // At the upper limit.
                let cu = angle - j.upper;
                let err_u = cu.game_max(zero);
                let cu = (cu - ANGULAR_SLOP).clamp(zero, mac);
                let sum_u = j.limit_impulse + -j.motor_mass * cu;
                let acc_u = sum_u.game_min(zero);
                let acc = j.at_lower.select(acc_l, acc_u);
                let impulse = j.equal.select(imp_e, acc - j.limit_impulse);
                let err = j.equal.select(err_e, j.at_lower.select(err_l, err_u));
                angular_error = limit_on.select(err, zero);
                let keep = limit_on & !j.equal & active;
                j.limit_impulse = keep.select(acc, j.limit_impulse);
                b1.a = limit_on.select(b1.a - b1.inv_i * impulse, b1.a);
                b2.a = limit_on.select(b2.a + b2.inv_i * impulse, b2.a);
            }
            (b1.rs, b1.rc) = sin_cos_lanes::<F, L>(b1.a);
            (b2.rs, b2.rc) = sin_cos_lanes::<F, L>(b2.a);
            let ok = position_error.le(Lanes::splat(LINEAR_SLOP))
                & angular_error.le(Lanes::splat(ANGULAR_SLOP));
            all_ok = all_ok & ok;
            keep_active(active, p1, &b1);
            keep_active(active, p2, &b2);
        }
        all_ok
    }

    /// Up to `iterations` passes over each lane's contacts, then the joints,
    /// each lane stopping after its first pass that finds everything within
    /// tolerance.
    #[inline(always)]
    pub(crate) fn solve_positions<F: FusedMulAdd>(
        &mut self,
        layout: &Layout,
        slots: &[usize],
        games: &mut [Option<LaneGame<'_>>; L],
        iterations: usize,
    ) {
        // An empty lane is never active (its numbers are never stored).
        let mut active = Mask::from_bools(std::array::from_fn(|i| games[i].is_some()));
        for _ in 0..iterations {
            let mut contacts_ok = Mask::splat(true);
            for (i, g) in games.iter_mut().enumerate() {
                let Some(g) = g else {
                    contacts_ok.set(i, true);
                    continue;
                };
                if !active.get(i) {
                    continue;
                }
                let mut min_sep = 0.0f64;
                for cc in g.constraints.iter() {
                    let pair = [cc.a, cc.b];
                    self.to_game(slots, i, g.bodies, pair, true);
                    let s = cc.solve_position(g.bodies, CONTACT_BAUMGARTE);
                    self.read_back(slots, i, g.bodies, pair, true);
                    min_sep = game_min(min_sep, s);
                }
                contacts_ok.set(i, min_sep > -1.5 * LINEAR_SLOP);
            }
            let joints_ok = self.joint_positions::<F>(layout, active);
            active = active & !(contacts_ok & joints_ok);
            if !active.any() {
                break;
            }
        }
    }
}

/// Every lane's game, an empty lane standing in with the first present one
/// (its numbers are computed and never stored).
fn lanes_of<'s, 'a, const L: usize>(games: &'s [Option<LaneGame<'a>>; L]) -> [&'s LaneGame<'a>; L] {
    let first = games
        .iter()
        .flatten()
        .next()
        .expect("a lane group has a game");
    std::array::from_fn(|i| games[i].as_ref().unwrap_or(first))
}

/// The pose of `new` in the active lanes into `body` (whose other lanes
/// keep theirs; a position pass changes nothing else).
#[inline(always)]
fn keep_active<const L: usize>(active: Mask<L>, body: &mut BodyLanes<L>, new: &BodyLanes<L>) {
    body.cx = active.select(new.cx, body.cx);
    body.cy = active.select(new.cy, body.cy);
    body.a = active.select(new.a, body.a);
    body.rc = active.select(new.rc, body.rc);
    body.rs = active.select(new.rs, body.rs);
}

/// The rotation whose first column is (c, s).
#[inline(always)]
fn rot_of(c: f64, s: f64) -> Rot {
    Rot {
        c1x: c,
        c1y: s,
        c2x: -s,
        c2y: c,
    }
}

/// What every lane of one lock-step solve shares: the island's layout and
/// the slot of each world body in it, the step's timing and the solver's
/// iterations.
pub(crate) struct LaneStep<'s> {
    pub(crate) layout: &'s Layout,
    pub(crate) slots: &'s [usize],
    pub(crate) step: &'s StepInfo,
    pub(crate) velocity_iterations: usize,
    pub(crate) position_iterations: usize,
}

/// The joint and body phases of one island for `L` games sharing a layout
/// (each game's contacts already prepared and warm-started): prepare the
/// joints, the velocity iterations, integrate the positions and the position
/// iterations, with the fused multiply-add `F` in the sine and cosine.
#[inline(always)]
fn solve_lanes<F: FusedMulAdd, const L: usize>(
    job: &LaneStep<'_>,
    games: &mut [Option<LaneGame<'_>>; L],
    lanes: &mut IslandLanes<L>,
) {
    let (layout, slots, step) = (job.layout, job.slots, job.step);
    lanes.load(layout, games);
    lanes.prepare_joints(layout, step);
    lanes.solve_velocities(layout, slots, games, step, job.velocity_iterations);
    lanes.integrate_positions::<F>(layout, step);
    lanes.solve_positions::<F>(layout, slots, games, job.position_iterations);
    lanes.store(layout, games);
}

/// Defines `$name`, [`solve_lanes`] with the hardware multiply-add compiled
/// for the target features `$features` (the caller checks at run time that
/// the processor has them; calling it is unsafe for that reason alone).
#[cfg(target_arch = "x86_64")]
macro_rules! solve_compiled_for {
    ($name:ident, $features:literal) => {
        #[target_feature(enable = $features)]
        unsafe fn $name<const L: usize>(
            job: &LaneStep<'_>,
            games: &mut [Option<LaneGame<'_>>; L],
            lanes: &mut IslandLanes<L>,
        ) {
            solve_lanes::<Hardware, L>(job, games, lanes);
        }
    };
}

#[cfg(target_arch = "x86_64")]
solve_compiled_for!(with_avx2, "avx2,fma");
#[cfg(target_arch = "x86_64")]
solve_compiled_for!(with_avx512, "avx512f,avx512vl,avx512dq,avx2,fma");

/// [`solve_lanes`] compiled for the processor: with its vector and fused
/// multiply-add instructions when it has them (AVX-512 for eight lanes or
/// more, else AVX2), else for any x86-64 (or other) processor with the exact
/// emulated multiply-add. The same bits either way.
pub(crate) fn solve<const L: usize>(job: &LaneStep<'_>, games: &mut [Option<LaneGame<'_>>; L]) {
    with_resident(|lanes| solve_compiled(job, games, lanes))
}

#[inline(always)]
fn solve_compiled<const L: usize>(
    job: &LaneStep<'_>,
    games: &mut [Option<LaneGame<'_>>; L],
    lanes: &mut IslandLanes<L>,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if L >= 8 && wide_vector_units() {
            // SAFETY: the processor has every feature the function is
            // compiled for (asked at run time).
            unsafe { with_avx512(job, games, lanes) };
            return;
        }
        if vector_units() {
            // SAFETY: the processor has both features the function is
            // compiled for (asked at run time).
            unsafe { with_avx2(job, games, lanes) };
            return;
        }
    }
    #[cfg(target_arch = "aarch64")]
    return solve_lanes::<Hardware, L>(job, games, lanes);
    #[allow(unreachable_code)]
    solve_lanes::<Software, L>(job, games, lanes)
}

/// The vector units [`solve`] uses for eight lanes or more: `"avx512"`,
/// `"avx2"` or `"none"`.
#[cfg(feature = "python")]
pub(crate) fn units_in_use() -> &'static str {
    if wide_vector_units() {
        "avx512"
    } else if vector_units() {
        "avx2"
    } else {
        "none"
    }
}

/// Whether this processor has AVX2 and fused multiply-add (asked once).
#[cfg(not(target_arch = "x86_64"))]
pub(crate) fn vector_units() -> bool {
    false
}

/// Whether this processor also has AVX-512 (F, VL, DQ): eight doubles a
/// register (asked once).
#[cfg(not(target_arch = "x86_64"))]
pub(crate) fn wide_vector_units() -> bool {
    false
}

/// The widest vector units the lane solver may use: the environment variable
/// `TOTTER_VECTOR_UNITS` set to `avx2` leaves AVX-512 unused and `none` both
/// (the portable code with the emulated multiply-add), so that one machine
/// can run, time and test every compiled path; unset or any other value
/// leaves the choice to the processor. Asked once. The bits are the same
/// whichever path runs.
#[cfg(target_arch = "x86_64")]
fn allowed_vector_units() -> u8 {
    use std::sync::OnceLock;
    static ALLOWED: OnceLock<u8> = OnceLock::new();
    *ALLOWED.get_or_init(|| {
        match std::env::var("TOTTER_VECTOR_UNITS")
            .as_deref()
            .map(str::trim)
        {
            Ok("none") => 0,
            Ok("avx2") => 1,
            _ => 2,
        }
    })
}

/// Whether this processor also has AVX-512 (F, VL, DQ), and the lane solver
/// may use it: eight doubles a register (asked once).
#[cfg(target_arch = "x86_64")]
pub(crate) fn wide_vector_units() -> bool {
    use std::sync::OnceLock;
    static HAS: OnceLock<bool> = OnceLock::new();
    *HAS.get_or_init(|| {
        allowed_vector_units() >= 2
            && vector_units()
            && std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512dq")
    })
}

/// Whether this processor has AVX2 and fused multiply-add, and the lane
/// solver may use them (asked once).
#[cfg(target_arch = "x86_64")]
pub(crate) fn vector_units() -> bool {
    use std::sync::OnceLock;
    static HAS: OnceLock<bool> = OnceLock::new();
    *HAS.get_or_init(|| {
        allowed_vector_units() >= 1
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
    })
}
