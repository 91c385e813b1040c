//! Remote control ("drive it yourself"): a robot driven by a person with the keyboard, a gamepad or on-screen
//! buttons instead of a program. What the driver did is a list of [`RemoteInput`]s, each taking effect at the start
//! of a tick, so a driven run is stored in a replay like a program and re-simulates to the same hash: the page
//! appends inputs while it plays ([`crate::World::remote_input`]); a replay gives them all at the start.

use serde::{Deserialize, Serialize};

use super::{Brain, BrainStatus, ProgramFailure};
use crate::api::RobotApi;
use crate::events::ErrorCode;

/// Most inputs one driven robot may have in a run: a gamepad stick moved all the time changes a few times a
/// second (the page sends changes only, in steps of 5 %), so a 20-minute match stays far below it.
pub const MAX_REMOTE_INPUTS: usize = 200_000;

/// What the driver holds from `at_us` on, until the next input.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RemoteInput {
    /// Simulation time the input takes effect, in µs (the start of a tick).
    pub at_us: u64,
    /// Forward (+) or backward (−) power, −100 … 100 %.
    pub forward: i32,
    /// Sideways power for omni robots, left (+) or right (−), −100 … 100 %; differential robots ignore it.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub strafe: i32,
    /// Turning power, left (+, anticlockwise) or right (−), −100 … 100 %.
    pub turn: i32,
    /// The kick button went down at this input (one kick; robots without a kicker ignore it).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub kick: bool,
}

fn is_zero(value: &i32) -> bool {
    *value == 0
}

impl RemoteInput {
    /// Whether the driver holds the same as in `other` (the time aside).
    pub fn same_hold(&self, other: &Self) -> bool {
        (self.forward, self.strafe, self.turn, self.kick) == (other.forward, other.strafe, other.turn, other.kick)
    }
}

/// Checks a driven robot's inputs: at most [`MAX_REMOTE_INPUTS`], in time order, each power within ±100 %.
/// The message names the input (`inputs[12].turn`).
pub fn check_inputs(inputs: &[RemoteInput]) -> Result<(), String> {
    if inputs.len() > MAX_REMOTE_INPUTS {
        return Err(format!("{} inputs are more than the {MAX_REMOTE_INPUTS} a driven robot may have", inputs.len()));
    }
    let mut previous = None;
    for (i, input) in inputs.iter().enumerate() {
        check_input(i, input, previous)?;
        previous = Some(input);
    }
    Ok(())
}

/// Checks input number `i`, which follows `previous`: powers within ±100 %, not before `previous`.
pub fn check_input(i: usize, input: &RemoteInput, previous: Option<&RemoteInput>) -> Result<(), String> {
    for (name, value) in [("forward", input.forward), ("strafe", input.strafe), ("turn", input.turn)] {
        if !(-100..=100).contains(&value) {
            return Err(format!("inputs[{i}].{name} is {value}: powers go from -100 to 100"));
        }
    }
    match previous {
        Some(previous) if input.at_us < previous.at_us => Err(format!(
            "inputs[{i}].at_us is {} µs, before inputs[{}] at {} µs: inputs must be in time order",
            input.at_us,
            i.saturating_sub(1),
            previous.at_us
        )),
        _ => Ok(()),
    }
}

/// Drives a robot from its inputs.
pub(crate) struct RemoteBrain {
    inputs: Vec<RemoteInput>,
    /// The first input not applied yet.
    next: usize,
}

impl RemoteBrain {
    /// A brain for checked inputs (see [`check_inputs`]).
    pub(crate) fn new(inputs: Vec<RemoteInput>) -> Self {
        Self { inputs, next: 0 }
    }
}

impl Brain for RemoteBrain {
    fn run_until(&mut self, api: &mut RobotApi<'_>, until_us: u64) -> Result<BrainStatus, ProgramFailure> {
        let mut latest = None;
        let mut kick = false;
        while let Some(input) = self.inputs.get(self.next).filter(|input| input.at_us < until_us) {
            kick |= input.kick;
            latest = Some(*input);
            self.next += 1;
        }
        if let Some(input) = latest {
            hold(api, &input).map_err(|message| ProgramFailure::without_line(ErrorCode::Runtime, message))?;
        }
        if kick && api.robot.kit.kicker.is_some() {
            api.kick().map_err(|err| ProgramFailure::without_line(ErrorCode::MissingHardware, err.to_string()))?;
        }
        let now = api.clock_us();
        if now < until_us {
            // Exactly to the end of the tick: `wait` rounds to whole µs.
            api.wait((until_us - now) as f64 / 1000.0)
                .map_err(|err| ProgramFailure::without_line(ErrorCode::Runtime, err.to_string()))?;
        }
        Ok(BrainStatus::Running)
    }

    fn accept_remote(&mut self, input: RemoteInput) -> bool {
        self.inputs.push(input);
        true
    }
}

/// Sets the motors for what the driver holds: omni robots move in any direction, differential ones drive and turn.
fn hold(api: &mut RobotApi<'_>, input: &RemoteInput) -> Result<(), String> {
    let (forward, strafe, turn) = (f64::from(input.forward), f64::from(input.strafe), f64::from(input.turn));
    if api.robot.drive.is_omni() {
        let speed = libm::hypot(forward, strafe).min(100.0);
        let direction_deg = if speed == 0.0 { 0.0 } else { libm::atan2(strafe, forward).to_degrees() };
        api.drive(direction_deg, speed, turn).map_err(|err| err.to_string())
    } else {
        api.motors(forward - turn, forward + turn).map_err(|err| err.to_string())
    }
}
