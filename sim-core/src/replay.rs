//! Replays: everything needed to re-simulate a run (scenario, programs, seed,
//! engine version) plus the recorded frames for viewers and the expected
//! outcome for verification.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::brain::{Program, PythonLimits};
use crate::data::scenario::Scenario;
use crate::events::{ErrorCode, Event};
use crate::physics::BodyPose;
use crate::world::{World, WorldError};

/// The `format` field of every replay file.
pub const REPLAY_FORMAT: &str = "junior-arena-replay";
/// Version of the replay layout; bumped when fields change meaning.
pub const REPLAY_FORMAT_VERSION: u32 = 1;

/// Poses of every body at every tick, quantised to integers:
/// x and y in 0.1 mm (cm × 100), angle in 0.01° (counter-clockwise from +x).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameRecorder {
    /// Bodies per frame: robots in scenario order, then balls, then props.
    pub bodies: u32,
    /// `3 × bodies` integers per frame.
    pub data: Vec<i32>,
}

impl FrameRecorder {
    /// An empty recording of `bodies` bodies per frame.
    pub fn new(bodies: usize) -> Self {
        Self { bodies: u32::try_from(bodies).unwrap_or(u32::MAX), data: Vec::new() }
    }

    /// Appends one frame.
    pub fn push(&mut self, poses: &[BodyPose]) {
        for pose in poses {
            self.data.push(libm::roundf(pose.position_cm.x * 100.0) as i32);
            self.data.push(libm::roundf(pose.position_cm.y * 100.0) as i32);
            self.data.push(libm::roundf(pose.angle_rad.to_degrees() * 100.0) as i32);
        }
    }

    /// Number of frames recorded.
    pub fn frame_count(&self) -> usize {
        if self.bodies == 0 { 0 } else { self.data.len() / (3 * self.bodies as usize) }
    }

    /// Where body `body` (robots first, in scenario order, then the balls) was in frame `frame`, in cm; `None` past
    /// the recording.
    pub fn position_cm(&self, frame: usize, body: usize) -> Option<(f32, f32)> {
        self.pose(frame, body).map(|(x, y, _)| (x, y))
    }

    /// Where body `body` was in frame `frame` and which way it faced: `(x cm, y cm, degrees counter-clockwise from
    /// +x)`; `None` past the recording.
    pub fn pose(&self, frame: usize, body: usize) -> Option<(f32, f32, f32)> {
        if body >= self.bodies as usize {
            return None; // not the next frame's first body
        }
        let at = (frame * self.bodies as usize + body) * 3;
        let value = |i: usize| self.data.get(at + i).map(|v| *v as f32 / 100.0);
        Some((value(0)?, value(1)?, value(2)?))
    }
}

/// A replay file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Replay {
    /// Always [`REPLAY_FORMAT`].
    pub format: String,
    /// [`REPLAY_FORMAT_VERSION`] when written.
    pub format_version: u32,
    /// Engine that recorded it ([`crate::ENGINE_VERSION`]).
    pub engine_version: String,
    /// The scenario as run (with seed and duration filled in).
    pub scenario: Scenario,
    /// Programs by slot.
    pub programs: BTreeMap<String, Program>,
    /// Final state hash of the recorded run.
    pub state_hash: String,
    /// Ticks that ran.
    pub ticks: u64,
    /// Events of the recorded run.
    pub events: Vec<Event>,
    /// Body poses at every tick (frame 0 = the start).
    pub frames: FrameRecorder,
}

/// Why a replay could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// Not a replay file, or a broken one.
    #[error("{file}: not a Junior Arena replay: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// Written by a newer format.
    #[error(
        "{file}: replay format version {found} is newer than this program understands ({REPLAY_FORMAT_VERSION}); update Junior Arena"
    )]
    TooNew {
        /// The file.
        file: String,
        /// The version found.
        found: u32,
    },
    /// Its scenario or programs no longer build a world.
    #[error("{file}: {source}")]
    World {
        /// The file.
        file: String,
        /// The reason.
        source: Box<WorldError>,
    },
}

/// The result of re-simulating a replay.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Verification {
    /// Hash stored in the replay.
    pub expected_hash: String,
    /// Hash of the re-simulation.
    pub actual_hash: String,
    /// First frame where the recorded and re-simulated poses differ, if any.
    pub first_differing_frame: Option<usize>,
    /// Whether the replay came from this engine version.
    pub same_engine: bool,
    /// Ticks the replay claims, and ticks the re-simulation ran.
    pub ticks: (u64, u64),
    /// The first event that differs (or is missing, or extra): its index, the recorded one and the re-simulated
    /// one, each as a short sentence.
    pub first_differing_event: Option<(usize, String, String)>,
    /// Events in the replay, and in the re-simulation.
    pub event_counts: (usize, usize),
    /// The interpreter's clock stopped a program in the re-simulation ([`ErrorCode::ComputingTime`]): where
    /// depends on the machine's speed, so a difference proves no edit.
    pub stopped_by_clock: bool,
}

impl Verification {
    /// Whether the re-simulation matched exactly: state, every frame, every event and the length.
    pub fn matches(&self) -> bool {
        self.expected_hash == self.actual_hash
            && self.first_differing_frame.is_none()
            && self.first_differing_event.is_none()
            && self.ticks.0 == self.ticks.1
    }
}

/// An event as a short sentence for a mismatch report: its time, kind and what it says.
fn describe(event: Option<&Event>) -> String {
    match event {
        None => "nothing".to_owned(),
        Some(event) => {
            let value = serde_json::to_value(&event.kind).unwrap_or_default();
            // The referee's or judge's own sentence where there is one, else the event's fields.
            let what = match value.get("explanation").and_then(serde_json::Value::as_str) {
                Some(sentence) => format!("{} — {sentence}", value["kind"].as_str().unwrap_or("event")),
                None => value.to_string(),
            };
            let what: String = what.chars().take(200).collect();
            format!("at {:.2} s: {what}", event.t_secs)
        }
    }
}

impl Replay {
    /// Records a finished world as a replay.
    pub fn from_world(world: &World) -> Self {
        Self {
            format: REPLAY_FORMAT.to_owned(),
            format_version: REPLAY_FORMAT_VERSION,
            engine_version: crate::ENGINE_VERSION.to_owned(),
            scenario: world.scenario().clone(),
            programs: world.programs().clone(),
            state_hash: world.state_hash(),
            ticks: world.tick(),
            events: world.events().to_vec(),
            frames: world.recorder().clone(),
        }
    }

    /// Parses a replay file; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Self, ReplayError> {
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|err| ReplayError::Invalid { file: file.to_owned(), message: err.to_string() })?;
        if value.get("format").and_then(serde_json::Value::as_str) != Some(REPLAY_FORMAT) {
            return Err(ReplayError::Invalid {
                file: file.to_owned(),
                message: format!("the \"format\" field is not \"{REPLAY_FORMAT}\""),
            });
        }
        let version = value.get("format_version").and_then(serde_json::Value::as_u64).unwrap_or(0);
        if version > u64::from(REPLAY_FORMAT_VERSION) {
            return Err(ReplayError::TooNew {
                file: file.to_owned(),
                found: u32::try_from(version).unwrap_or(u32::MAX),
            });
        }
        serde_path_to_error::deserialize(value).map_err(|err| ReplayError::Invalid {
            file: file.to_owned(),
            message: format!("at `{}`: {}", err.path(), err.inner()),
        })
    }

    /// The same replay without its frames: a few kilobytes instead of megabytes for a full match.
    /// Opening it re-simulates the run (the result is the same everywhere), and `verify` checks its hash.
    pub fn without_frames(mut self) -> Self {
        self.frames.data = Vec::new();
        self
    }

    /// Re-simulates the replay and compares hash and frames.
    pub fn verify(&self, file: &str) -> Result<Verification, ReplayError> {
        self.verify_with_limits(file, PythonLimits::default())
    }

    /// [`Replay::verify`] with the interpreter's limits given (tests shorten the time backstops).
    pub fn verify_with_limits(&self, file: &str, limits: PythonLimits) -> Result<Verification, ReplayError> {
        let mut world = World::with_limits(self.scenario.clone(), self.programs.clone(), limits)
            .map_err(|source| ReplayError::World { file: file.to_owned(), source: Box::new(source) })?;
        // A header cannot claim more than its scenario runs (an edited `ticks` of 10¹² would re-simulate forever).
        if self.ticks > world.total_ticks() {
            return Err(ReplayError::Invalid {
                file: file.to_owned(),
                message: format!(
                    "it claims {} ticks, but its scenario runs {} ({} s): the file was edited or is broken",
                    self.ticks,
                    world.total_ticks(),
                    world.total_ticks() / 100
                ),
            });
        }
        while world.tick() < self.ticks && !world.is_finished() {
            world.step();
        }
        let replayed_events = world.events().to_vec();
        let first_differing_event = (0..self.events.len().max(replayed_events.len()))
            .find(|&i| self.events.get(i) != replayed_events.get(i))
            .map(|i| (i, describe(self.events.get(i)), describe(replayed_events.get(i))));
        let recorded = &self.frames.data;
        let replayed = &world.recorder().data;
        let per_frame = 3 * self.frames.bodies.max(1) as usize;
        // A compact replay (no frames, see `without_frames`) is checked by its hash alone.
        let first_differing_frame =
            if recorded.is_empty() {
                None
            } else {
                recorded.chunks(per_frame).zip(replayed.chunks(per_frame)).position(|(a, b)| a != b).or_else(|| {
                    (recorded.len() != replayed.len()).then(|| recorded.len().min(replayed.len()) / per_frame)
                })
            };
        Ok(Verification {
            expected_hash: self.state_hash.clone(),
            actual_hash: world.state_hash(),
            first_differing_frame,
            same_engine: self.engine_version == crate::ENGINE_VERSION,
            ticks: (self.ticks, world.tick()),
            event_counts: (self.events.len(), replayed_events.len()),
            first_differing_event,
            stopped_by_clock: world.errors().iter().any(|e| e.code == ErrorCode::ComputingTime),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec2;

    #[test]
    fn a_recorded_pose_reads_back_in_cm_and_degrees_and_nothing_past_the_end() {
        let mut frames = FrameRecorder::new(2);
        let at = |x: f32, y: f32, deg: f32| BodyPose { position_cm: Vec2::new(x, y), angle_rad: deg.to_radians() };
        frames.push(&[at(1.5, -2.25, 90.0), at(10.0, 20.0, -45.0)]);
        frames.push(&[at(3.0, 0.0, 0.0), at(0.0, 0.0, 0.0)]);
        assert_eq!(frames.frame_count(), 2);
        assert_eq!(frames.pose(0, 0), Some((1.5, -2.25, 90.0)));
        assert_eq!(frames.position_cm(0, 1), Some((10.0, 20.0)));
        assert_eq!(frames.pose(0, 1).map(|p| p.2), Some(-45.0));
        assert_eq!(frames.pose(2, 0), None, "past the recording");
        assert_eq!(frames.pose(0, 2), None, "no such body (not the next frame's first)");
    }
}
