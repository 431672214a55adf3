//! The world and one step, in the order of the game's engine:
//! collide (update contacts, begin-contact events) → islands: integrate
//! velocities, warm start, velocity iterations (joints, then contacts),
//! integrate positions, position iterations (contacts, then joints), sleep →
//! synchronise fixtures → find new contacts.

use serde::{Deserialize, Serialize};

use crate::body::{Body, BodyDef};
use crate::broadphase::DynamicTree;
use crate::contact::{self, BeginContact, Contact, ContactConstraint, CONTACT_BAUMGARTE};
use crate::math::{game_min, Aabb, Vec2};
use crate::revolute::RevoluteJoint;
use crate::step::{StepInfo, LINEAR_SLOP};
use std::sync::Arc;

pub const AABB_EXTENSION: f64 = 0.1;
pub const AABB_MULTIPLIER: f64 = 2.0;
pub const MAX_TRANSLATION: f64 = 2.0;
pub const MAX_ROTATION: f64 = 0.5 * std::f64::consts::PI;
pub const TIME_TO_SLEEP: f64 = 0.5;
pub const LINEAR_SLEEP_TOLERANCE: f64 = 0.01;
pub const ANGULAR_SLEEP_TOLERANCE: f64 = 2.0 / 180.0 * std::f64::consts::PI;

#[derive(Debug, Serialize, Deserialize)]
pub struct World {
    pub gravity: Vec2,
    pub bodies: Vec<Body>,
    pub joints: Vec<RevoluteJoint>,
    /// Contacts in the world list's order: newest first.
    pub contacts: Vec<Contact>,
    next_seq: u64,
    move_buffer: Vec<usize>,
    tree: DynamicTree,
    /// The joints of each body, newest first. Fixed once the world is built,
    /// so copies of a world share it.
    joint_edges: Arc<Vec<Vec<usize>>>,
    /// Proxy (tree leaf) of each body.
    proxies: Vec<usize>,
    #[serde(skip)]
    query_out: Vec<usize>,
    pub inv_dt0: f64,
    pub velocity_iterations: usize,
    pub position_iterations: usize,
    pub allow_sleep: bool,
    pub events: Vec<BeginContact>,
    // Scratch space reused by every step.
    #[serde(skip)]
    island_bodies: Vec<usize>,
    #[serde(skip)]
    island_contacts: Vec<usize>,
    #[serde(skip)]
    island_joints: Vec<usize>,
    #[serde(skip)]
    stack: Vec<usize>,
    #[serde(skip)]
    pub constraints: Vec<ContactConstraint>,
}

/// A copy of the world's state. The scratch space of the step (whose contents
/// every step rebuilds before reading) starts empty, so copying a world for a
/// snapshot allocates little.
impl Clone for World {
    fn clone(&self) -> World {
        World {
            gravity: self.gravity,
            bodies: self.bodies.clone(),
            joints: self.joints.clone(),
            contacts: self.contacts.clone(),
            next_seq: self.next_seq,
            move_buffer: self.move_buffer.clone(),
            tree: self.tree.clone(),
            joint_edges: Arc::clone(&self.joint_edges),
            proxies: self.proxies.clone(),
            query_out: Vec::new(),
            inv_dt0: self.inv_dt0,
            velocity_iterations: self.velocity_iterations,
            position_iterations: self.position_iterations,
            allow_sleep: self.allow_sleep,
            events: self.events.clone(),
            island_bodies: Vec::new(),
            island_contacts: Vec::new(),
            island_joints: Vec::new(),
            stack: Vec::new(),
            constraints: Vec::new(),
        }
    }
}

impl World {
    pub fn new(gravity: Vec2) -> World {
        World {
            gravity,
            bodies: Vec::new(),
            joints: Vec::new(),
            contacts: Vec::new(),
            next_seq: 0,
            move_buffer: Vec::new(),
            tree: DynamicTree::new(),
            joint_edges: Arc::new(Vec::new()),
            proxies: Vec::new(),
            query_out: Vec::new(),
            inv_dt0: 0.0,
            velocity_iterations: 5,
            position_iterations: 5,
            allow_sleep: true,
            events: Vec::new(),
            island_bodies: Vec::new(),
            island_contacts: Vec::new(),
            island_joints: Vec::new(),
            stack: Vec::new(),
            constraints: Vec::new(),
        }
    }

    /// Creates a body at the origin with its fixture's proxy, then moves it
    /// to its pose with a position and an angle change, as the game does.
    pub fn create_body(&mut self, def: &BodyDef) -> usize {
        let body = Body::new(def);
        let id = self.bodies.len();
        // The proxy is created at the origin, fattened by the extension.
        let mut b = body;
        b.fat_aabb = Aabb {
            lo: Vec2::new(b.aabb.lo.x - AABB_EXTENSION, b.aabb.lo.y - AABB_EXTENSION),
            hi: Vec2::new(b.aabb.hi.x + AABB_EXTENSION, b.aabb.hi.y + AABB_EXTENSION),
        };
        let proxy = self.tree.create_proxy(b.fat_aabb, id, b.filter.category);
        self.bodies.push(b);
        self.proxies.push(proxy);
        self.move_buffer.push(id);
        self.set_position_and_angle(id, def.position, 0.0);
        self.set_position_and_angle(id, def.position, def.angle);
        id
    }

    /// Teleports a body (used for spawning and for the camera-driven floor).
    pub fn set_position_and_angle(&mut self, id: usize, p: Vec2, angle: f64) {
        {
            let b = &mut self.bodies[id];
            b.c = p;
            b.c0 = p;
            b.a = angle;
            b.a0 = angle;
            b.synchronize_transform();
            b.r0 = b.xf.r;
            let aabb = b.shape.aabb(&b.xf);
            b.aabb = aabb;
        }
        self.move_proxy(id, Vec2::ZERO);
        self.find_new_contacts();
    }

    pub fn add_joint(&mut self, j: RevoluteJoint) -> usize {
        let id = self.joints.len();
        // Each body's joint list runs newest first, as the game's engine links it.
        for body in [j.a, j.b] {
            let edges = Arc::make_mut(&mut self.joint_edges);
            if edges.len() <= body {
                edges.resize(body + 1, Vec::new());
            }
            edges[body].insert(0, id);
        }
        self.joints.push(j);
        id
    }

    fn move_proxy(&mut self, id: usize, displacement: Vec2) {
        let b = &mut self.bodies[id];
        if b.fat_aabb.contains(&b.aabb) {
            return;
        }
        let ex = AABB_EXTENSION + AABB_MULTIPLIER * displacement.x.abs();
        let ey = AABB_EXTENSION + AABB_MULTIPLIER * displacement.y.abs();
        b.fat_aabb = Aabb {
            lo: Vec2::new(b.aabb.lo.x - ex, b.aabb.lo.y - ey),
            hi: Vec2::new(b.aabb.hi.x + ex, b.aabb.hi.y + ey),
        };
        let fat = b.fat_aabb;
        self.tree.move_proxy(self.proxies[id], fat);
        self.move_buffer.push(id);
    }

    /// Creates the contacts of every moved proxy with the proxies its fat
    /// bounds overlap.
    fn find_new_contacts(&mut self) {
        let mut moved = std::mem::take(&mut self.move_buffer);
        let mut found = std::mem::take(&mut self.query_out);
        for &q in &moved {
            let fat = self.bodies[q].fat_aabb;
            let mask = self.bodies[q].filter.mask;
            self.tree.query(&fat, mask, &mut found);
            for &other in &found {
                if other == q {
                    continue;
                }
                self.add_pair(q.min(other), q.max(other));
            }
        }
        moved.clear();
        self.move_buffer = moved;
        self.query_out = found;
    }

    /// Makes a contact for a pair of overlapping proxies (`a < b`), unless
    /// the two cannot collide: neither moves, their filters reject each
    /// other, or a joint connects them.
    fn add_pair(&mut self, a: usize, b: usize) {
        let (ba, bb) = (&self.bodies[a], &self.bodies[b]);
        if !ba.is_dynamic() && !bb.is_dynamic() {
            return;
        }
        if !ba.filter.collides(&bb.filter) {
            return;
        }
        if self.joint_edges.get(a).is_some_and(|edges| {
            edges
                .iter()
                .any(|&ji| self.joints[ji].a == b || self.joints[ji].b == b)
        }) {
            return;
        }
        contact::create(&mut self.contacts, &mut self.next_seq, a, b);
    }

    /// One physics step of `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        self.find_new_contacts();
        let step = StepInfo {
            dt,
            inv_dt: if dt > 0.0 { 1.0 / dt } else { 0.0 },
            dt_ratio: self.inv_dt0 * dt,
        };
        contact::update(&mut self.contacts, &mut self.bodies, &mut self.events);
        if dt > 0.0 {
            self.solve(&step);
            self.inv_dt0 = step.inv_dt;
        }
    }

    /// Whether every index the world holds is in range (used to vet a decoded
    /// snapshot, so that a bad one is refused instead of panicking later).
    pub fn check_consistent(&self) -> Result<(), &'static str> {
        let n = self.bodies.len();
        if n == 0 || self.proxies.len() != n {
            return Err("bodies and broad-phase proxies disagree");
        }
        if self
            .joints
            .iter()
            .any(|j| j.a >= n || j.b >= n || j.a == j.b)
        {
            return Err("a joint names a missing body");
        }
        if self
            .contacts
            .iter()
            .any(|c| c.a >= n || c.b >= n || c.a == c.b || c.manifold.count > 2)
        {
            return Err("a contact names a missing body");
        }
        if self.move_buffer.iter().any(|&b| b >= n)
            || self.events.iter().any(|e| e.a >= n || e.b >= n)
        {
            return Err("a pending body index is out of range");
        }
        if self.joint_edges.len() > n
            || self
                .joint_edges
                .iter()
                .any(|edges| edges.iter().any(|&j| j >= self.joints.len()))
        {
            return Err("a body's joint list names a missing joint");
        }
        if self.proxies.iter().any(|&p| !self.tree.is_leaf_proxy(p)) {
            return Err("a body's proxy is not a broad-phase leaf");
        }
        self.tree.check_consistent(n)
    }

    /// The bodies, contacts (world contact indices) and joints of the last
    /// island solved, in solver order (empty after a copy until the next step).
    pub fn last_island(&self) -> (&[usize], &[usize], &[usize]) {
        (
            &self.island_bodies,
            &self.island_contacts,
            &self.island_joints,
        )
    }

    fn solve(&mut self, step: &StepInfo) {
        for b in self.bodies.iter_mut() {
            b.island = false;
        }
        for c in self.contacts.iter_mut() {
            c.island = false;
        }
        for j in self.joints.iter_mut() {
            j.island = false;
        }
        let n = self.bodies.len();
        // The world's body list runs newest first.
        for seed in (0..n).rev() {
            let sb = &self.bodies[seed];
            if sb.island || !sb.awake || !sb.is_dynamic() {
                continue;
            }
            self.island_bodies.clear();
            self.island_contacts.clear();
            self.island_joints.clear();
            self.stack.clear();
            self.stack.push(seed);
            self.bodies[seed].island = true;
            while let Some(bi) = self.stack.pop() {
                self.island_bodies.push(bi);
                if !self.bodies[bi].awake {
                    self.bodies[bi].set_awake(true);
                }
                if !self.bodies[bi].is_dynamic() {
                    continue;
                }
                // Contacts of this body, newest first (the list order).
                for ci in 0..self.contacts.len() {
                    let c = &self.contacts[ci];
                    if c.a != bi && c.b != bi {
                        continue;
                    }
                    if c.island || !c.touching {
                        continue;
                    }
                    let other = if c.a == bi { c.b } else { c.a };
                    self.island_contacts.push(ci);
                    self.contacts[ci].island = true;
                    if self.bodies[other].island {
                        continue;
                    }
                    self.stack.push(other);
                    self.bodies[other].island = true;
                }
                // Joints of this body, newest first.
                let n_edges = self.joint_edges.get(bi).map_or(0, Vec::len);
                for e in 0..n_edges {
                    let ji = self.joint_edges[bi][e];
                    let j = &self.joints[ji];
                    if j.island {
                        continue;
                    }
                    let other = if j.a == bi { j.b } else { j.a };
                    self.island_joints.push(ji);
                    self.joints[ji].island = true;
                    if self.bodies[other].island {
                        continue;
                    }
                    self.stack.push(other);
                    self.bodies[other].island = true;
                }
            }
            self.solve_island(step);
            for k in 0..self.island_bodies.len() {
                let bi = self.island_bodies[k];
                if !self.bodies[bi].is_dynamic() {
                    self.bodies[bi].island = false;
                }
            }
        }
        // Synchronise fixtures of the moving bodies, newest first.
        for id in (0..n).rev() {
            let b = &self.bodies[id];
            if !b.awake || !b.is_dynamic() {
                continue;
            }
            let xf1 = crate::math::Transform { p: b.c0, r: b.r0 };
            // The bounds at the start pose were the end bounds of the last
            // step (or teleport) unless the body has moved in between.
            let a1 = if b.end_aabb_xf.same_bits(&xf1) {
                b.end_aabb
            } else {
                b.shape.aabb(&xf1)
            };
            let a2 = b.shape.aabb(&b.xf);
            let xf2 = b.xf;
            let displacement = Vec2::new(b.xf.p.x - xf1.p.x, b.xf.p.y - xf1.p.y);
            let bm = &mut self.bodies[id];
            bm.aabb = a1.union(&a2);
            bm.end_aabb = a2;
            bm.end_aabb_xf = xf2;
            self.move_proxy(id, displacement);
        }
        self.find_new_contacts();
    }

    fn solve_island(&mut self, step: &StepInfo) {
        let g = self.gravity;
        for &bi in &self.island_bodies {
            let b = &mut self.bodies[bi];
            if !b.is_dynamic() {
                continue;
            }
            b.v.x += step.dt * (g.x + b.inv_mass * b.force.x);
            b.v.y += step.dt * (g.y + b.inv_mass * b.force.y);
            b.w += step.dt * b.inv_i * b.torque;
        }
        self.constraints.clear();
        for &ci in &self.island_contacts {
            let c = &self.contacts[ci];
            self.constraints.push(ContactConstraint::new(
                ci,
                c.a,
                c.b,
                &c.manifold,
                &self.bodies,
            ));
        }
        for cc in self.constraints.iter_mut() {
            cc.warm_start(&mut self.bodies, step);
        }
        for &ji in &self.island_joints {
            self.joints[ji].init_velocity(&mut self.bodies, step);
        }
        for _ in 0..self.velocity_iterations {
            for &ji in &self.island_joints {
                self.joints[ji].solve_velocity(&mut self.bodies, step);
            }
            for cc in self.constraints.iter_mut() {
                cc.solve_velocity(&mut self.bodies);
            }
        }
        // Store impulses for warm starting.
        for cc in &self.constraints {
            let m = &mut self.contacts[cc.contact].manifold;
            for k in 0..cc.count {
                m.points[k].normal_impulse = cc.points[k].normal_impulse;
                m.points[k].tangent_impulse = cc.points[k].tangent_impulse;
            }
        }
        let max_translation_sq = MAX_TRANSLATION * MAX_TRANSLATION;
        let max_rotation_sq = MAX_ROTATION * MAX_ROTATION;
        for &bi in &self.island_bodies {
            let b = &mut self.bodies[bi];
            if !b.is_dynamic() {
                continue;
            }
            let tx = step.dt * b.v.x;
            let ty = step.dt * b.v.y;
            if tx * tx + ty * ty > max_translation_sq {
                let len = b.v.length();
                let inv = 1.0 / len;
                b.v.x *= inv;
                b.v.y *= inv;
                b.v.x *= MAX_TRANSLATION * step.inv_dt;
                b.v.y *= MAX_TRANSLATION * step.inv_dt;
            }
            let rot = step.dt * b.w;
            if rot * rot > max_rotation_sq {
                b.w = if b.w < 0.0 {
                    -MAX_ROTATION * step.inv_dt
                } else {
                    MAX_ROTATION * step.inv_dt
                };
            }
            b.c0 = b.c;
            b.a0 = b.a;
            b.r0 = b.xf.r;
            b.c.x += step.dt * b.v.x;
            b.c.y += step.dt * b.v.y;
            b.a += step.dt * b.w;
            b.synchronize_transform();
        }
        for _ in 0..self.position_iterations {
            let mut min_sep = 0.0f64;
            for cc in &self.constraints {
                let s = cc.solve_position(&mut self.bodies, CONTACT_BAUMGARTE);
                min_sep = game_min(min_sep, s);
            }
            let contacts_ok = min_sep > -1.5 * LINEAR_SLOP;
            let mut joints_ok = true;
            for &ji in &self.island_joints {
                let ok = self.joints[ji].solve_position(&mut self.bodies);
                joints_ok = joints_ok && ok;
            }
            if contacts_ok && joints_ok {
                break;
            }
        }
        if self.allow_sleep {
            let mut min_sleep = f64::MAX;
            let lin_tol_sq = LINEAR_SLEEP_TOLERANCE * LINEAR_SLEEP_TOLERANCE;
            let ang_tol_sq = ANGULAR_SLEEP_TOLERANCE * ANGULAR_SLEEP_TOLERANCE;
            for &bi in &self.island_bodies {
                let b = &mut self.bodies[bi];
                if !b.is_dynamic() {
                    continue;
                }
                if b.w * b.w > ang_tol_sq || b.v.dot(b.v) > lin_tol_sq {
                    b.sleep_time = 0.0;
                    min_sleep = 0.0;
                } else {
                    b.sleep_time += step.dt;
                    min_sleep = game_min(min_sleep, b.sleep_time);
                }
            }
            if min_sleep >= TIME_TO_SLEEP {
                for &bi in &self.island_bodies {
                    self.bodies[bi].set_awake(false);
                }
            }
        }
    }
}
