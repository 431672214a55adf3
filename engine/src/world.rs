//! The world and one step. [`World::step`] reads top to bottom in the order
//! of the game's engine: find new contacts, update the contact list (narrow
//! phase, begin-contact events), then [`World::solve`]: each island of awake
//! bodies through its solve phases (integrate velocities, prepare contacts,
//! warm start, prepare joints, velocity iterations, store impulses, integrate
//! positions, position iterations, sleep: `World::solve_island_alone` for one
//! game, the same phases over lanes in `island_lanes` for several), then
//! synchronise the fixtures' bounds and find the contacts the motion made.

use serde::{Deserialize, Serialize};

use crate::body::{Body, BodyDef};
use crate::broadphase::DynamicTree;
use crate::contact::{self, BeginContact, Contact};
use crate::island::Island;
use crate::island_lanes::{self, LaneGame, LaneStep, Layout};
use crate::math::{Aabb, Transform, Vec2};
use crate::revolute::RevoluteJoint;
use crate::step::StepInfo;
use std::sync::Arc;

/// Margin added around a body's bounds in the broad phase (world units).
pub const AABB_EXTENSION: f64 = 0.1;
/// The fat bounds also reach this many steps' displacement ahead.
pub const AABB_MULTIPLIER: f64 = 2.0;

/// The most solver iterations a world may be made with (the game uses 5).
pub const MAX_ITERATIONS: usize = 100;

/// How a world is made. The defaults are the game's.
#[derive(Clone, Copy, Debug)]
pub struct WorldDef {
    /// World units per second squared (+y down).
    pub gravity: Vec2,
    pub velocity_iterations: usize,
    pub position_iterations: usize,
    /// Whether islands that have been still for a while fall asleep.
    pub allow_sleep: bool,
}

impl Default for WorldDef {
    fn default() -> Self {
        WorldDef {
            gravity: Vec2::new(0.0, 10.0),
            velocity_iterations: 5,
            position_iterations: 5,
            allow_sleep: true,
        }
    }
}

#[derive(Debug, Serialize, Deserialize)]
pub struct World {
    pub(crate) gravity: Vec2,
    pub bodies: Vec<Body>,
    pub joints: Vec<RevoluteJoint>,
    /// Contacts in the world list's order: newest first.
    pub(crate) contacts: Vec<Contact>,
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
    pub(crate) inv_dt0: f64,
    pub(crate) velocity_iterations: usize,
    pub(crate) position_iterations: usize,
    pub(crate) allow_sleep: bool,
    pub(crate) events: Vec<BeginContact>,
    /// Scratch space of the island being solved, reused by every step.
    #[serde(skip)]
    pub(crate) island: Island,
    /// The bodies and joints of the island being solved.
    #[serde(skip)]
    layout: Layout,
    /// Slot of each body in `layout` (scratch space).
    #[serde(skip)]
    slots: Vec<usize>,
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
            island: Island::default(),
            layout: Layout::default(),
            slots: Vec::new(),
        }
    }
}

impl World {
    pub fn new(def: &WorldDef) -> World {
        World {
            gravity: def.gravity,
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
            velocity_iterations: def.velocity_iterations,
            position_iterations: def.position_iterations,
            allow_sleep: def.allow_sleep,
            events: Vec::new(),
            island: Island::default(),
            layout: Layout::default(),
            slots: Vec::new(),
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
            if !self.may_pair_anew(q) {
                #[cfg(test)]
                tests::check_skip(self, q);
                continue;
            }
            self.pair_with_overlaps(q, &mut found);
        }
        moved.clear();
        self.move_buffer = moved;
        self.query_out = found;
    }

    /// Queries the tree with moved proxy `q`'s fat bounds and mask (into the
    /// scratch `found`) and offers each leaf found to [`World::add_pair`], in
    /// the query's order.
    fn pair_with_overlaps(&mut self, q: usize, found: &mut Vec<usize>) {
        let fat = self.bodies[q].fat_aabb;
        let mask = self.bodies[q].filter.mask;
        self.tree.query(&fat, mask, found);
        for &other in found.iter() {
            if other != q {
                self.add_pair(q.min(other), q.max(other));
            }
        }
    }

    /// Whether the tree query of moved proxy `q` could make a contact: some
    /// other body's leaf passes the query's test (the leaves a query returns
    /// are among these) and [`World::add_pair`] would keep the pair. Most
    /// steps the answer is no (a moved part overlaps nothing it may touch, or
    /// only bodies it already has contacts with), and the query, which would
    /// add nothing, is skipped: the leaves are read in a row, not down the
    /// tree.
    fn may_pair_anew(&self, q: usize) -> bool {
        let (fat, mask) = (&self.bodies[q].fat_aabb, self.bodies[q].filter.mask);
        self.proxies.iter().enumerate().any(|(o, &proxy)| {
            o != q && self.tree.passes(proxy, fat, mask) && self.pair_wanted(q.min(o), q.max(o))
        })
    }

    /// Whether two overlapping proxies (`a < b`) get a contact: one of them
    /// moves, their filters accept each other, no joint connects them, and
    /// they have none yet.
    fn pair_wanted(&self, a: usize, b: usize) -> bool {
        let (ba, bb) = (&self.bodies[a], &self.bodies[b]);
        (ba.is_dynamic() || bb.is_dynamic())
            && ba.filter.collides(&bb.filter)
            && !self.joint_edges.get(a).is_some_and(|edges| {
                edges
                    .iter()
                    .any(|&ji| self.joints[ji].a == b || self.joints[ji].b == b)
            })
            && !contact::exists(&self.contacts, a, b)
    }

    /// Makes a contact for a pair of overlapping proxies (`a < b`) that
    /// [`World::pair_wanted`] keeps.
    fn add_pair(&mut self, a: usize, b: usize) {
        if self.pair_wanted(a, b) {
            contact::create(&mut self.contacts, &mut self.next_seq, a, b);
        }
    }

    /// One physics step of `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        if let Some(step) = self.begin_step(dt) {
            self.solve(&step);
            self.inv_dt0 = step.inv_dt;
        }
    }

    /// The start of a step: new contacts, the contact list brought up to
    /// date; the step's timing when bodies move (`dt > 0`).
    fn begin_step(&mut self, dt: f64) -> Option<StepInfo> {
        self.find_new_contacts();
        let step = StepInfo {
            dt,
            inv_dt: if dt > 0.0 { 1.0 / dt } else { 0.0 },
            dt_ratio: self.inv_dt0 * dt,
        };
        contact::update(&mut self.contacts, &mut self.bodies, &mut self.events);
        (dt > 0.0).then_some(step)
    }

    /// One physics step of `dt` seconds for each present one of `L` worlds,
    /// the same as [`World::step`] on each: each world's first island (the
    /// runner's, in the game) is solved in lock-step with the other worlds
    /// whose first island has the same bodies and joints and whose step has
    /// the same timing and iterations; everything else each world does alone.
    pub fn step_lanes<const L: usize>(worlds: &mut [Option<&mut World>; L], dt: f64) {
        let mut steps: [Option<StepInfo>; L] = std::array::from_fn(|_| None);
        let mut next: [Option<usize>; L] = [None; L];
        for (i, w) in worlds.iter_mut().enumerate() {
            let Some(w) = w else { continue };
            steps[i] = w.begin_step(dt);
            if let Some(step) = &steps[i] {
                w.clear_island_flags();
                next[i] = w.next_seed(w.bodies.len());
                if let Some(seed) = next[i] {
                    w.begin_island(seed, true, step);
                }
            }
        }
        // The lanes whose first island goes with the first such lane's.
        let lead = (0..L).find(|&i| next[i].is_some());
        let mut together = [false; L];
        if let Some(k) = lead {
            let w = worlds[k]
                .as_deref()
                .expect("a lane with an island has a world");
            let step = steps[k].as_ref().expect("a lane with an island steps");
            for i in 0..L {
                together[i] = i == k
                    || (next[i].is_some()
                        && worlds[i].as_deref().is_some_and(|v| {
                            v.layout == w.layout
                                && v.bodies.len() == w.bodies.len()
                                && v.velocity_iterations == w.velocity_iterations
                                && v.position_iterations == w.position_iterations
                        })
                        && steps[i].as_ref().is_some_and(|s| s.same_as(step)));
            }
        }
        if let Some(k) = lead.filter(|_| together.iter().filter(|&&t| t).count() > 1) {
            let lw = worlds[k].as_deref_mut().expect("the lead lane has a world");
            let layout = std::mem::take(&mut lw.layout);
            let mut slots = std::mem::take(&mut lw.slots);
            layout.slots_into(lw.bodies.len(), &mut slots);
            let (vi, pi) = (lw.velocity_iterations, lw.position_iterations);
            let step = steps[k].take().expect("the lead lane steps");
            let mut games: [Option<LaneGame<'_>>; L] = std::array::from_fn(|_| None);
            for ((g, w), &t) in games.iter_mut().zip(worlds.iter_mut()).zip(&together) {
                if let (true, Some(w)) = (t, w.as_deref_mut()) {
                    *g = Some(LaneGame {
                        bodies: &mut w.bodies,
                        joints: &mut w.joints,
                        constraints: &mut w.island.constraints,
                    });
                }
            }
            let job = LaneStep {
                layout: &layout,
                slots: &slots,
                step: &step,
                velocity_iterations: vi,
                position_iterations: pi,
            };
            island_lanes::solve(&job, &mut games);
            let lw = worlds[k].as_deref_mut().expect("the lead lane has a world");
            lw.layout = layout;
            lw.slots = slots;
            steps[k] = Some(step);
        } else {
            together = [false; L];
        }
        for (i, w) in worlds.iter_mut().enumerate() {
            let (Some(w), Some(step)) = (w.as_deref_mut(), &steps[i]) else {
                continue;
            };
            if let Some(seed) = next[i] {
                if !together[i] {
                    w.solve_island_alone(step);
                }
                w.end_island(step);
                w.solve_from(seed, false, step);
            } else {
                w.finish_solve();
            }
            w.inv_dt0 = step.inv_dt;
        }
    }

    /// Whether every index the world holds is in range, every number of its
    /// state finite and its broad phase a well-formed tree (used to vet a
    /// decoded snapshot, so that a bad one is refused instead of panicking
    /// or looping later). The structure a game never changes (bodies'
    /// shapes, joints' bodies) is compared with the game's in
    /// [`crate::qwop::Game::check_consistent`].
    pub fn check_consistent(&self) -> Result<(), &'static str> {
        let n = self.bodies.len();
        if n == 0 || self.proxies.len() != n {
            return Err("bodies and broad-phase proxies disagree");
        }
        if !(self.gravity.x.is_finite() && self.gravity.y.is_finite() && self.inv_dt0.is_finite()) {
            return Err("the world's gravity or step ratio is not finite");
        }
        if !(1..=MAX_ITERATIONS).contains(&self.velocity_iterations)
            || !(1..=MAX_ITERATIONS).contains(&self.position_iterations)
        {
            return Err("solver iteration count out of range");
        }
        if self.bodies.iter().any(|b| !b.state_is_finite()) {
            return Err("a body's state is not finite");
        }
        if self
            .joints
            .iter()
            .any(|j| j.a >= n || j.b >= n || j.a == j.b)
        {
            return Err("a joint names a missing body");
        }
        if self.joints.iter().any(|j| !j.state_is_finite()) {
            return Err("a joint's state is not finite");
        }
        let mut pairs: Vec<(usize, usize)> = Vec::with_capacity(self.contacts.len());
        for c in &self.contacts {
            if c.a >= c.b || c.b >= n {
                return Err("a contact names a missing body");
            }
            if !c.manifold.is_valid() {
                return Err("a contact's manifold is out of range or not finite");
            }
            pairs.push((c.a, c.b));
        }
        pairs.sort_unstable();
        if pairs.windows(2).any(|w| w[0] == w[1]) {
            return Err("two contacts for one pair of bodies");
        }
        if self.move_buffer.len() > n
            || self.move_buffer.iter().any(|&b| b >= n)
            || self.events.len() > self.contacts.len()
            || self
                .events
                .iter()
                .any(|e| e.a >= n || e.b >= n || !e.max_x.is_finite())
        {
            return Err("a pending body index is out of range");
        }
        if self.joint_edges.len() > n
            || self.joint_edges.iter().enumerate().any(|(body, edges)| {
                edges.iter().any(|&ji| {
                    self.joints
                        .get(ji)
                        .is_none_or(|j| j.a != body && j.b != body)
                })
            })
        {
            return Err("a body's joint list names a missing joint");
        }
        let categories: Vec<u16> = self.bodies.iter().map(|b| b.filter.category).collect();
        self.tree.check_consistent(&self.proxies, &categories)
    }

    /// Whether `other` has this world's fixed structure: the same bodies
    /// (kind, tag, shape, material, filter, mass), the same joints between
    /// the same bodies with the same anchors, the same joint lists and the
    /// same constants. A game's world never changes these, so a decoded
    /// game must match a freshly built one.
    pub fn same_structure(&self, other: &World) -> bool {
        self.bodies.len() == other.bodies.len()
            && self.joints.len() == other.joints.len()
            && self
                .bodies
                .iter()
                .zip(&other.bodies)
                .all(|(a, b)| a.same_structure(b))
            && self
                .joints
                .iter()
                .zip(&other.joints)
                .all(|(a, b)| a.same_structure(b))
            && *self.joint_edges == *other.joint_edges
            && self.gravity == other.gravity
            && self.velocity_iterations == other.velocity_iterations
            && self.position_iterations == other.position_iterations
            && self.allow_sleep == other.allow_sleep
    }

    /// The bodies, contacts (world contact indices) and joints of the last
    /// island solved, in solver order (empty after a copy until the next step).
    pub fn last_island(&self) -> (&[usize], &[usize], &[usize]) {
        (
            &self.island.bodies,
            &self.island.contacts,
            &self.island.joints,
        )
    }

    /// Solves every island of awake bodies, seeded newest body first (the
    /// order of the world's body list), then brings the broad phase up to
    /// date with the motion.
    fn solve(&mut self, step: &StepInfo) {
        self.clear_island_flags();
        self.solve_from(self.bodies.len(), true, step);
    }

    /// The newest body below `below` that seeds an island: awake, dynamic
    /// and in no island yet.
    fn next_seed(&self, below: usize) -> Option<usize> {
        (0..below).rev().find(|&b| {
            let sb = &self.bodies[b];
            !sb.island && sb.awake && sb.is_dynamic()
        })
    }

    /// Solves the islands seeded below `below`, then brings the broad phase
    /// up to date; `first`: no island of this step has been solved yet.
    fn solve_from(&mut self, below: usize, first: bool, step: &StepInfo) {
        let (mut below, mut first) = (below, first);
        while let Some(seed) = self.next_seed(below) {
            self.begin_island(seed, first, step);
            first = false;
            self.solve_island_alone(step);
            self.end_island(step);
            below = seed;
        }
        self.finish_solve();
    }

    fn finish_solve(&mut self) {
        self.synchronize_fixtures();
        self.find_new_contacts();
    }

    fn clear_island_flags(&mut self) {
        for b in self.bodies.iter_mut() {
            b.island = false;
        }
        for c in self.contacts.iter_mut() {
            c.island = false;
        }
        for j in self.joints.iter_mut() {
            j.island = false;
        }
    }

    /// Builds the island of `seed` and runs the phases of the game's island
    /// solve that each game does alone before the joints: integrate
    /// velocities, prepare and warm-start the contacts; and finds the
    /// island's layout (its bodies and joints) for the lane solver. `first`:
    /// the step's first island (nothing is marked as in an island yet).
    fn begin_island(&mut self, seed: usize, first: bool, step: &StepInfo) {
        let (island, bodies) = (&mut self.island, &mut self.bodies);
        island.build(
            seed,
            first,
            bodies,
            &mut self.contacts,
            &mut self.joints,
            &self.joint_edges,
        );
        island.integrate_velocities(bodies, self.gravity, step);
        island.prepare_contacts(&self.contacts, bodies);
        island.warm_start_contacts(bodies, step);
        self.layout
            .rebuild(&island.bodies, &island.joints, bodies, &self.joints);
    }

    /// The joint and body phases of the island as one lane: prepare the
    /// joints, the velocity iterations, integrate positions, the position
    /// iterations.
    fn solve_island_alone(&mut self, step: &StepInfo) {
        let mut slots = std::mem::take(&mut self.slots);
        self.layout.slots_into(self.bodies.len(), &mut slots);
        let (velocity_iterations, position_iterations) =
            (self.velocity_iterations, self.position_iterations);
        let mut game = [Some(LaneGame {
            bodies: &mut self.bodies,
            joints: &mut self.joints,
            constraints: &mut self.island.constraints,
        })];
        let job = LaneStep {
            layout: &self.layout,
            slots: &slots,
            step,
            velocity_iterations,
            position_iterations,
        };
        island_lanes::solve(&job, &mut game);
        self.slots = slots;
    }

    /// The island's last phases: keep the contact impulses, update sleep,
    /// and let its static bodies join the next island.
    fn end_island(&mut self, step: &StepInfo) {
        self.island.store_impulses(&mut self.contacts);
        if self.allow_sleep {
            self.island.update_sleep(&mut self.bodies, step);
        }
        self.island.release_static(&mut self.bodies);
    }

    /// Each moving body's bounds become the union of its bounds at the start
    /// and the end of the step (newest body first), and its proxy moves if
    /// they left its fat bounds.
    fn synchronize_fixtures(&mut self) {
        for id in (0..self.bodies.len()).rev() {
            let b = &self.bodies[id];
            if !b.awake || !b.is_dynamic() {
                continue;
            }
            let xf1 = Transform { p: b.c0, r: b.r0 };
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
    }
}

#[cfg(test)]
mod tests {
    use crate::run::spawn_game;
    use std::cell::Cell;

    thread_local! {
        /// Queries skipped on this thread, each checked by [`check_skip`].
        static SKIPPED: Cell<usize> = const { Cell::new(0) };
    }

    /// Runs the query `find_new_contacts` skipped for moved body `q`, on a
    /// copy of the world, and checks that it would have made no contact.
    pub(super) fn check_skip(w: &super::World, q: usize) {
        let mut copy = w.clone();
        copy.pair_with_overlaps(q, &mut Vec::new());
        assert_eq!(
            copy.contacts.len(),
            w.contacts.len(),
            "the skipped query of body {q} makes a contact"
        );
        SKIPPED.with(|n| n.set(n.get() + 1));
    }

    #[test]
    fn a_skipped_query_is_one_that_would_make_no_contact() {
        let mut state = 11u64;
        let mut made = 0;
        for _ in 0..6 {
            let mut g = spawn_game();
            for _ in 0..600 {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let before = g.world.next_seq;
                g.update((state >> 60) as u8);
                made += g.world.next_seq - before;
                if g.ended {
                    break;
                }
            }
        }
        // Queries must be skipped, and contacts made, or this proves nothing.
        let skipped = SKIPPED.with(Cell::get);
        assert!(
            skipped > 1000 && made > 10,
            "{skipped} skipped, {made} made"
        );
    }
}
