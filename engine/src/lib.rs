//! Totter's native engine: a float64 rigid-body engine that reproduces the
//! variant of Box2D inside the HTML5 QWOP, and the QWOP game on top of it.
//!
//! The step pipeline reads top to bottom in [`world::World::step`]; the game's
//! per-update order is in [`qwop::Game::update`]; many runs at once are in
//! [`rollout`].

pub mod body;
pub mod broadphase;
pub mod collide;
pub mod contact;
pub mod continuation;
pub mod island;
pub mod math;
pub mod policy;
pub mod prefix;
pub mod qwop;
pub mod revolute;
pub mod rollout;
pub mod run;
pub mod snapshot;
pub mod step;
pub mod world;

#[cfg(feature = "python")]
mod python;
#[cfg(feature = "python")]
mod python_policy;
