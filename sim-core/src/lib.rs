//! Deterministic 2D RoboCupJunior simulator: world, robots, sensors, brains, referees and replays.
//!
//! `sim-core` knows nothing of files, network, clocks, threads or UI. It takes
//! a [`Scenario`] (data) and [`Program`]s (source text) and steps a [`World`]
//! at a fixed timestep ([`SimParams`]). Same scenario + programs + seed ⇒ same
//! events, score and [`Outcome::state_hash`], natively and in wasm.
//!
//! Coordinates: see [`data::arena`].

#![forbid(unsafe_code)]

pub mod api;
pub mod brain;
pub mod dance;
pub mod data;
mod drive;
pub mod events;
pub mod floor;
pub mod geometry;
mod hash;
pub mod incline;
mod judge;
mod noise;
pub mod outcome;
pub mod physics;
mod props;
pub mod radio;
pub mod replay;
pub mod rescue;
mod robot;
pub mod schema;
mod scoring;
pub mod soccer;
mod sumo;
pub mod telemetry;
pub mod world;

pub use brain::Program;
pub use data::scenario::Scenario;
pub use data::{builtin, tiles};
pub use outcome::Outcome;
pub use physics::SimParams;
pub use world::{World, WorldError};

/// Version of the simulation engine; part of every replay. Results are only
/// guaranteed identical between runs of the same engine version.
pub const ENGINE_VERSION: &str = env!("CARGO_PKG_VERSION");
