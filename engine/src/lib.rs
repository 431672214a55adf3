//! Totter's native engine: a float64 rigid-body engine that reproduces the
//! variant of Box2D inside the HTML5 QWOP, and the QWOP game on top of it.
//!
//! The step pipeline reads top to bottom in [`world::World::step`]; the game's
//! per-update order is in [`qwop::Game::update`]; many runs at once are in
//! [`rollout`].
//!
//! Modules, by what they are for (several use one another both ways: a run
//! and its batches, the world and the game's layout):
//! - the physics: [`math`]; [`collide`] (box-box manifolds, pure geometry);
//!   [`body`]; [`step`] (what the joint and contact solvers share);
//!   [`revolute`] (the joint); [`contact`] (the contact record, the list
//!   update and the contact solver); [`broadphase`] (the AABB tree);
//!   [`island`] (one island and its solve phases); [`world`] (the step).
//! - the game: [`qwop`] (the world as the game builds it, and its rules).
//! - runs: [`run`] (outcome, spawn state, the play loop); [`prefix`] (the
//!   snapshot cache); [`lockstep`] (runs played in lanes, several games per
//!   step); [`rollout`] (schedules across threads); [`continuation`]
//!   (games continued from given states); [`policy`] (feedback controllers);
//!   [`snapshot`] (game states as bytes); [`interrupt`] (stopping a batch
//!   early when the caller asks).

pub mod body;
pub mod broadphase;
pub mod collide;
pub mod contact;
pub mod continuation;
pub mod interrupt;
pub mod island;
mod island_lanes;
pub mod lanes;
pub mod lockstep;
pub mod math;
pub mod policy;
pub mod prefix;
pub mod qwop;
pub mod revolute;
pub mod rollout;
pub mod run;
pub mod snapshot;
pub mod step;
pub mod trig;
pub mod world;

#[cfg(feature = "python")]
mod python;
#[cfg(feature = "python")]
mod python_boundary;
#[cfg(feature = "python")]
mod python_policy;
