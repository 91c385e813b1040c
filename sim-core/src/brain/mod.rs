//! Brains: what decides a robot's actions. One trait for every kind — Python
//! programs run by the embedded interpreter and built-in Rust bots used as
//! references and opponents.

mod builtin_bots;
mod classic_bot;
mod dance_bot;
pub mod dance_moves;
mod messages;
mod python;
pub mod remote;
mod rescue_bots;
mod sim_soccer_bot;
mod soccer_bots;
mod soccer_sense;
mod sumo_bot;
mod zone_rescue;

use serde::{Deserialize, Serialize};

pub use builtin_bots::{BUILTIN_BOTS, builtin_bot};
pub use python::{PythonBrain, PythonLimits, too_deeply_nested};

use crate::api::RobotApi;
use crate::events::ErrorCode;

/// A robot's program as given to the simulator (and stored in replays).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Program {
    /// Python source text.
    Python {
        /// Name shown in tracebacks, e.g. `line_follower.py`.
        file_name: String,
        /// The program text.
        source: String,
    },
    /// A built-in bot, e.g. `line-follower`.
    Builtin {
        /// Bot name (see [`BUILTIN_BOTS`]).
        name: String,
    },
    /// Driven by a person (remote control): what they held, in time order.
    Remote {
        /// The driver's inputs (the page adds to them while the robot is driven).
        #[serde(default)]
        inputs: Vec<remote::RemoteInput>,
    },
}

impl Program {
    /// Parses a command-line style program reference: `bot:NAME` is a built-in bot.
    pub fn builtin_from_ref(reference: &str) -> Option<Self> {
        reference.strip_prefix("bot:").map(|name| Self::Builtin { name: name.to_owned() })
    }

    /// A scenario's `default_program`: a built-in bot (`bot:NAME`), or `remote` for a robot driven by hand.
    pub fn from_default(reference: &str) -> Option<Self> {
        if reference == "remote" {
            return Some(Self::Remote { inputs: Vec::new() });
        }
        Self::builtin_from_ref(reference)
    }
}

/// Whether a brain has more to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BrainStatus {
    /// It has reached the requested time and will continue.
    Running,
    /// The program ended normally.
    Finished,
}

/// A program stopped by an error.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgramFailure {
    /// Line (1-based), when known.
    pub line: Option<u32>,
    /// Machine-readable reason.
    pub code: ErrorCode,
    /// Friendly explanation with a hint.
    pub message: String,
    /// The interpreter's own traceback.
    pub detail: String,
}

impl ProgramFailure {
    /// A failure of a brain with no source lines (a built-in bot, a drive by hand): no line, no traceback.
    pub(crate) fn without_line(code: ErrorCode, message: impl Into<String>) -> Self {
        Self { line: None, code, message: message.into(), detail: String::new() }
    }
}

/// Decides what a robot does. Implementations call the robot API through
/// `api`; every call moves the robot's clock on (see [`crate::api::CALL_COST_US`]).
pub trait Brain: Send {
    /// Runs the program until the robot's clock reaches `until_us` (or it ends).
    fn run_until(&mut self, api: &mut RobotApi<'_>, until_us: u64) -> Result<BrainStatus, ProgramFailure>;

    /// Takes what a driver holds from now on; `false` for a brain that is not driven by hand.
    fn accept_remote(&mut self, _input: remote::RemoteInput) -> bool {
        false
    }
}

/// A brain that does nothing (a robot without a program).
pub struct IdleBrain;

impl Brain for IdleBrain {
    fn run_until(&mut self, _api: &mut RobotApi<'_>, _until_us: u64) -> Result<BrainStatus, ProgramFailure> {
        Ok(BrainStatus::Finished)
    }
}

/// Why a program could not be made into a brain.
#[derive(Debug, thiserror::Error)]
pub enum ProgramError {
    /// `bot:NAME` with an unknown name.
    #[error("there is no built-in bot called '{name}' (built-in: {known})")]
    UnknownBot {
        /// The unknown name.
        name: String,
        /// Names that exist.
        known: String,
    },
}
