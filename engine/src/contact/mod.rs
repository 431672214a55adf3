//! Contacts: the record of two bodies whose fat bounds overlap, how the world
//! brings the list up to date each step (narrow phase, warm-start impulses
//! carried over by feature key, begin-contact events), and the constraint
//! solver of touching contacts (`solver.rs`).
//!
//! The world owns the list (newest first, the order the solver visits a
//! body's contacts in); this module says what happens to it. The box-box
//! geometry itself is in [`crate::collide`].

mod solver;

pub(crate) use solver::ContactConstraint;
pub use solver::{CONTACT_BAUMGARTE, MAX_LINEAR_CORRECTION, VELOCITY_THRESHOLD};

use serde::{Deserialize, Serialize};

use crate::body::Body;
use crate::collide::{collide_boxes, world_manifold, Manifold};
use crate::math::game_max;

/// A contact between two bodies whose fat bounds overlap.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Contact {
    /// The lower proxy (earlier-created body) is A.
    pub(crate) a: usize,
    pub(crate) b: usize,
    /// Creation sequence: lists run newest first.
    pub(crate) seq: u64,
    pub(crate) manifold: Manifold,
    pub(crate) touching: bool,
    pub(crate) island: bool,
}

/// A begin-contact event, with the largest x of its world points (an unused
/// second point counts as x = 0, as in the game).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct BeginContact {
    pub(crate) a: usize,
    pub(crate) b: usize,
    pub(crate) max_x: f64,
}

/// Whether bodies `a < b` have a contact.
pub(crate) fn exists(contacts: &[Contact], a: usize, b: usize) -> bool {
    contacts.iter().any(|c| c.a == a && c.b == b)
}

/// Adds a contact between bodies `a < b`, which have none, at the front of
/// `contacts` (the newest first). `next_seq` numbers contacts in creation
/// order.
pub(crate) fn create(contacts: &mut Vec<Contact>, next_seq: &mut u64, a: usize, b: usize) {
    debug_assert!(!exists(contacts, a, b), "the pair has a contact");
    let seq = *next_seq;
    *next_seq += 1;
    contacts.insert(
        0,
        Contact {
            a,
            b,
            seq,
            manifold: Manifold::default(),
            touching: false,
            island: false,
        },
    );
}

/// Updates every contact: destroys those whose fat bounds have parted,
/// recomputes manifolds, matches warm-start impulses by feature key, wakes
/// both bodies when a contact starts or stops touching, and records
/// begin-contact events in `events`.
pub(crate) fn update(
    contacts: &mut Vec<Contact>,
    bodies: &mut [Body],
    events: &mut Vec<BeginContact>,
) {
    let mut i = 0;
    while i < contacts.len() {
        let (a, b) = (contacts[i].a, contacts[i].b);
        let (ba, bb) = (&bodies[a], &bodies[b]);
        if !ba.awake && !bb.awake {
            i += 1;
            continue;
        }
        if !ba.fat_aabb.overlaps(&bb.fat_aabb) {
            contacts.remove(i);
            continue;
        }
        let was_touching = contacts[i].touching;
        let old = contacts[i].manifold;
        let mut m = Manifold::default();
        if ba.aabb.overlaps(&bb.aabb) {
            m = collide_boxes(&ba.shape, &ba.xf, &bb.shape, &bb.xf);
            carry_impulses(&mut m, &old);
        }
        let touching = m.count > 0;
        if touching != was_touching {
            bodies[a].set_awake(true);
            bodies[b].set_awake(true);
        }
        if touching && !was_touching {
            let (ba, bb) = (&bodies[a], &bodies[b]);
            let (_, pts) = world_manifold(&m, &ba.xf, ba.shape.radius, &bb.xf, bb.shape.radius);
            let max_x = game_max(pts[0].x, pts[1].x);
            events.push(BeginContact { a, b, max_x });
        }
        let c = &mut contacts[i];
        c.manifold = m;
        c.touching = touching;
        i += 1;
    }
}

/// Gives each point of a new manifold the impulses of the old manifold's
/// point with the same feature key (0 when none has it), for warm starting.
fn carry_impulses(m: &mut Manifold, old: &Manifold) {
    for k in 0..m.count {
        m.points[k].normal_impulse = 0.0;
        m.points[k].tangent_impulse = 0.0;
        let key = m.points[k].key;
        for j in 0..old.count {
            if old.points[j].key == key {
                m.points[k].normal_impulse = old.points[j].normal_impulse;
                m.points[k].tangent_impulse = old.points[j].tangent_impulse;
                break;
            }
        }
    }
}
