//! One island: a set of awake bodies connected by touching contacts and
//! joints, found by a depth-first search from a seed body, and the phases
//! that solve it. The world (`World::solve_island_alone`) calls the phases in
//! order; each phase is one loop of the game engine's island solve, with its
//! arithmetic unchanged.

use crate::body::Body;
use crate::contact::{Contact, ContactConstraint};
use crate::math::{game_min, Vec2};
use crate::revolute::RevoluteJoint;
use crate::step::StepInfo;

/// Largest distance a body may move in one step (world units).
pub const MAX_TRANSLATION: f64 = 2.0;
/// Largest angle a body may turn in one step (radians).
pub const MAX_ROTATION: f64 = 0.5 * std::f64::consts::PI;
/// An island falls asleep once all its bodies have been slow this long (s).
pub const TIME_TO_SLEEP: f64 = 0.5;
/// "Slow": speed at most this (world units per second)...
pub const LINEAR_SLEEP_TOLERANCE: f64 = 0.01;
/// ...and angular speed at most this (radians per second).
pub const ANGULAR_SLEEP_TOLERANCE: f64 = 2.0 / 180.0 * std::f64::consts::PI;

/// The members of the island being solved, in the order the search added
/// them (the solver's order), and its contact constraints. Scratch space: the
/// world keeps one and every island of every step rebuilds it.
#[derive(Debug, Default)]
pub(crate) struct Island {
    /// World body indices.
    pub(crate) bodies: Vec<usize>,
    /// World contact indices.
    pub(crate) contacts: Vec<usize>,
    /// World joint indices.
    pub(crate) joints: Vec<usize>,
    /// The search's stack of bodies to visit.
    stack: Vec<usize>,
    /// One per island contact, in the same order.
    pub(crate) constraints: Vec<ContactConstraint>,
    /// What the members above were found from, when they are a step's first
    /// island (`None` after any other island).
    made_from: Option<MadeFrom>,
    /// The world index of each touching contact, in list order (scratch).
    touching: Vec<usize>,
}

/// A first island's search as it depends on the world: its seed and the
/// bodies of each touching contact in the world list's order (the search
/// passes over the others), and the island's contacts as ranks among the
/// touching ones.
#[derive(Debug, Default)]
struct MadeFrom {
    seed: usize,
    touching: Vec<(usize, usize)>,
    ranks: Vec<usize>,
}

impl Island {
    /// Collects the island of `seed`, marking its members. A body's contacts
    /// are visited in the world list's order (newest first), then its joints
    /// (newest first); static bodies join an island but do not extend it.
    ///
    /// `first`: this is the step's first island, so no body, contact or
    /// joint is marked yet. Then the search depends only on the seed and on
    /// the bodies of the touching contacts in list order (which bodies move
    /// and the joints are fixed), so when those are the ones the members held
    /// were found from (a runner whose contacts did not change since the last
    /// step), the members are kept (the contacts renumbered to their places
    /// in the list now) and only marked (and woken) again.
    pub(crate) fn build(
        &mut self,
        seed: usize,
        first: bool,
        bodies: &mut [Body],
        contacts: &mut [Contact],
        joints: &mut [RevoluteJoint],
        joint_edges: &[Vec<usize>],
    ) {
        self.touching.clear();
        self.touching.extend(
            contacts
                .iter()
                .enumerate()
                .filter(|(_, c)| c.touching)
                .map(|(ci, _)| ci),
        );
        let unchanged = first
            && self.made_from.as_ref().is_some_and(|m| {
                m.seed == seed
                    && m.touching.len() == self.touching.len()
                    && m.touching
                        .iter()
                        .zip(&self.touching)
                        .all(|(&(a, b), &ci)| contacts[ci].a == a && contacts[ci].b == b)
            });
        if unchanged {
            let m = self
                .made_from
                .as_ref()
                .expect("an unchanged island was made");
            self.contacts.clear();
            self.contacts
                .extend(m.ranks.iter().map(|&r| self.touching[r]));
            for &bi in &self.bodies {
                let b = &mut bodies[bi];
                b.island = true;
                if !b.awake {
                    b.set_awake(true);
                }
            }
            for &ci in &self.contacts {
                contacts[ci].island = true;
            }
            for &ji in &self.joints {
                joints[ji].island = true;
            }
            return;
        }
        self.search(seed, bodies, contacts, joints, joint_edges);
        if first {
            let m = self.made_from.get_or_insert_with(MadeFrom::default);
            m.seed = seed;
            m.touching.clear();
            m.touching.extend(
                self.touching
                    .iter()
                    .map(|&ci| (contacts[ci].a, contacts[ci].b)),
            );
            m.ranks.clear();
            for &ci in &self.contacts {
                let rank = self
                    .touching
                    .iter()
                    .position(|&t| t == ci)
                    .expect("an island's contacts touch");
                m.ranks.push(rank);
            }
        } else {
            self.made_from = None;
        }
    }

    /// The depth-first search of [`Island::build`].
    fn search(
        &mut self,
        seed: usize,
        bodies: &mut [Body],
        contacts: &mut [Contact],
        joints: &mut [RevoluteJoint],
        joint_edges: &[Vec<usize>],
    ) {
        self.bodies.clear();
        self.contacts.clear();
        self.joints.clear();
        self.stack.clear();
        self.stack.push(seed);
        bodies[seed].island = true;
        while let Some(bi) = self.stack.pop() {
            self.bodies.push(bi);
            if !bodies[bi].awake {
                bodies[bi].set_awake(true);
            }
            if !bodies[bi].is_dynamic() {
                continue;
            }
            for (ci, c) in contacts.iter_mut().enumerate() {
                if c.a != bi && c.b != bi {
                    continue;
                }
                if c.island || !c.touching {
                    continue;
                }
                let other = if c.a == bi { c.b } else { c.a };
                self.contacts.push(ci);
                c.island = true;
                if bodies[other].island {
                    continue;
                }
                self.stack.push(other);
                bodies[other].island = true;
            }
            let edges: &[usize] = joint_edges.get(bi).map_or(&[], |e| e);
            for &ji in edges {
                let j = &mut joints[ji];
                if j.island {
                    continue;
                }
                let other = if j.a == bi { j.b } else { j.a };
                self.joints.push(ji);
                j.island = true;
                if bodies[other].island {
                    continue;
                }
                self.stack.push(other);
                bodies[other].island = true;
            }
        }
    }

    /// Lets static bodies join the next island too (a dynamic body belongs
    /// to one island only).
    pub(crate) fn release_static(&self, bodies: &mut [Body]) {
        for &bi in &self.bodies {
            if !bodies[bi].is_dynamic() {
                bodies[bi].island = false;
            }
        }
    }

    /// Gravity and the accumulated force and torque, over `dt`.
    pub(crate) fn integrate_velocities(&self, bodies: &mut [Body], g: Vec2, step: &StepInfo) {
        for &bi in &self.bodies {
            let b = &mut bodies[bi];
            if !b.is_dynamic() {
                continue;
            }
            b.v.x += step.dt * (g.x + b.inv_mass * b.force.x);
            b.v.y += step.dt * (g.y + b.inv_mass * b.force.y);
            b.w += step.dt * b.inv_i * b.torque;
        }
    }

    /// One constraint per contact: its world points, masses and restitution
    /// bias, from the bodies' state after velocity integration.
    pub(crate) fn prepare_contacts(&mut self, contacts: &[Contact], bodies: &[Body]) {
        self.constraints.clear();
        for &ci in &self.contacts {
            let c = &contacts[ci];
            let cc = ContactConstraint::new(ci, c.a, c.b, &c.manifold, bodies);
            self.constraints.push(cc);
        }
    }

    /// Applies the contacts' impulses of the last step (scaled by the step
    /// ratio).
    pub(crate) fn warm_start_contacts(&mut self, bodies: &mut [Body], step: &StepInfo) {
        for cc in self.constraints.iter_mut() {
            cc.warm_start(bodies, step);
        }
    }

    /// Keeps the contacts' impulses in their manifolds for the next step's
    /// warm start.
    pub(crate) fn store_impulses(&self, contacts: &mut [Contact]) {
        for cc in &self.constraints {
            let m = &mut contacts[cc.contact].manifold;
            for k in 0..cc.count {
                m.points[k].normal_impulse = cc.points[k].normal_impulse;
                m.points[k].tangent_impulse = cc.points[k].tangent_impulse;
            }
        }
    }

    /// Adds `dt` to the sleep time of every slow body (and resets it for the
    /// others); puts the island to sleep when all have been slow long enough.
    pub(crate) fn update_sleep(&self, bodies: &mut [Body], step: &StepInfo) {
        let mut min_sleep = f64::MAX;
        let lin_tol_sq = LINEAR_SLEEP_TOLERANCE * LINEAR_SLEEP_TOLERANCE;
        let ang_tol_sq = ANGULAR_SLEEP_TOLERANCE * ANGULAR_SLEEP_TOLERANCE;
        for &bi in &self.bodies {
            let b = &mut bodies[bi];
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
            for &bi in &self.bodies {
                bodies[bi].set_awake(false);
            }
        }
    }
}
