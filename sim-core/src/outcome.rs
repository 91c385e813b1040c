//! The result of a run: score, events, console, errors, final robot states and the state hash.

use serde::{Deserialize, Serialize};

use crate::events::{ConsoleLine, Event, ProgramError};

/// Everything a run produced, as the CLI's `--json` prints it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Scenario name.
    pub scenario: String,
    /// Seed used.
    pub seed: u64,
    /// Simulated seconds that ran.
    pub sim_secs: f64,
    /// Ticks that ran.
    pub ticks: u64,
    /// Digest of the final world state (16 hex digits).
    pub state_hash: String,
    /// The scorer's result.
    pub score: serde_json::Value,
    /// Everything that happened, in time order.
    pub events: Vec<Event>,
    /// Final state of every robot.
    pub robots: Vec<RobotSummary>,
    /// Everything the programs printed.
    pub console: Vec<ConsoleLine>,
    /// Program errors (each also appears as an event).
    pub errors: Vec<ProgramError>,
}

/// A robot at the end of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotSummary {
    /// Slot name.
    pub slot: String,
    /// Kit name.
    pub kit: String,
    /// Final x in cm.
    pub x_cm: f32,
    /// Final y in cm.
    pub y_cm: f32,
    /// Final compass heading in degrees (0 = north, positive = left).
    pub heading_deg: f32,
    /// Path length in cm.
    pub distance_travelled_cm: f32,
    /// What its program did: `running`, `finished`, `error` or `none`.
    pub program: String,
}
