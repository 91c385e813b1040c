//! What happened during a run: events, console lines and program errors.

use serde::{Deserialize, Serialize};

/// Something that happened at one instant of simulated time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Simulated time in seconds since the start.
    pub t_secs: f64,
    /// What happened.
    #[serde(flatten)]
    pub kind: EventKind,
}

/// The kinds of event.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventKind {
    /// A robot's program ran to its end.
    ProgramFinished {
        /// Robot slot.
        slot: String,
    },
    /// A robot's program stopped with an error; the robot stops moving.
    ProgramError {
        /// Robot slot.
        slot: String,
        /// Line of the program, when known.
        line: Option<u32>,
        /// Friendly explanation.
        message: String,
    },
    /// A robot's LED changed colour.
    Led {
        /// Robot slot.
        slot: String,
        /// New colour name ("off" when switched off).
        color: String,
    },
    /// A robot played a tone.
    Sound {
        /// Robot slot.
        slot: String,
        /// Pitch in Hz.
        freq_hz: f32,
        /// Length in ms.
        duration_ms: f32,
    },
    /// A robot fired its kicker.
    Kick {
        /// Robot slot.
        slot: String,
        /// Whether a ball was in reach.
        hit_ball: bool,
    },
    /// A robot completed a lap (line-follow scoring).
    Lap {
        /// Robot slot.
        slot: String,
        /// How many laps it has completed now.
        laps: u32,
    },
    /// Soccer: the referee's call (kick-off, goal, out of bounds, …).
    #[serde(untagged)]
    Referee(RefereeCall),
    /// Rescue Line: points earned or lost on a tile, and why (checkpoint, gap, lack of progress, …).
    #[serde(untagged)]
    Rescue(RescueCall),
    /// Line sumo: who holds the circle now.
    #[serde(untagged)]
    Sumo(SumoCall),
    /// Dance: a beat of the music, a robot's change of move or LED, leaving the stage, the end of the routine.
    #[serde(untagged)]
    Dance(DanceCall),
}

/// Something the Dance judge noticed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DanceCall {
    /// What (the event's `kind`).
    pub kind: DanceRule,
    /// The robot, when it is about one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slot: Option<String>,
    /// The music's beat at that moment (beat 4.5 = half a beat after beat 4).
    pub beat: f64,
    /// For a change of move or LED: whether it fell on a beat (within the tolerance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_beat: Option<bool>,
    /// The new move (`forward`, `spin_left`, …) or LED colour.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<String>,
    /// A sentence for the console, for the calls a student should read (leaving the stage, the end).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub explanation: Option<String>,
}

/// What a Dance call is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DanceRule {
    /// A whole beat of the music.
    Beat,
    /// A robot's program changed what it asks the motors for.
    MoveChange,
    /// A robot's LED changed colour.
    LedChange,
    /// A robot's centre left the stage.
    LeftStage,
    /// The routine is over (the music ended, or every robot stood still for a while).
    RoutineEnd,
}

/// A line-sumo call: the circle changed hands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SumoCall {
    /// What happened (the event's `kind`).
    pub kind: SumoRule,
    /// The robot that holds the circle now, if one does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slot: Option<String>,
    /// Where `[x_cm, y_cm]`: the robot, or the circle's centre.
    pub at_cm: [f32; 2],
    /// What the judge says, in English; the page translates by `kind`.
    pub explanation: String,
}

/// What a line-sumo call is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SumoRule {
    /// One robot is in the circle and the other is not: its seconds count.
    CircleHeld,
    /// Both robots are in the circle: nobody scores.
    CircleContested,
    /// Nobody is in the circle.
    CircleEmpty,
}

/// A Rescue Line scoring call: what, on which tile, how many points, and a sentence a student can read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RescueCall {
    /// What happened, e.g. `checkpoint` or `lack_of_progress` (the event's `kind`).
    pub kind: RescueRule,
    /// The robot.
    pub slot: String,
    /// The tile `[column, row]` of the course (rows count downward).
    pub tile: [i32; 2],
    /// Points earned now (0 when the points come later, e.g. a tile's at the next checkpoint).
    pub points: i32,
    /// Where the robot was `[x_cm, y_cm]`.
    pub at_cm: [f32; 2],
    /// What the referee says, in English; the page translates by `kind`.
    pub explanation: String,
}

/// What a Rescue Line call is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RescueRule {
    /// The robot reached the next tile along the path (its points come at the next checkpoint).
    Tile,
    /// The robot reached a checkpoint: the tiles since the last one score.
    Checkpoint,
    /// The robot crossed a gap in the line.
    Gap,
    /// The robot took an intersection or dead end the right way.
    Intersection,
    /// The robot got round an obstacle.
    Obstacle,
    /// The robot crossed a speed bump.
    SpeedBump,
    /// The robot climbed a ramp.
    Ramp,
    /// The robot crossed a seesaw.
    Seesaw,
    /// The robot lost the line or took a wrong turn: it restarts at the last checkpoint.
    LackOfProgress,
    /// After three lacks of progress in a section the robot skips to the next checkpoint.
    Skip,
    /// A victim was put on an evacuation point.
    VictimRescued,
    /// The robot reached the exit: the exit bonus and the last tiles score, the run ends.
    Exit,
    /// The time limit is over.
    TimeUp,
}

/// A soccer referee's call: which rule, who, where, and a sentence a student can read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RefereeCall {
    /// The rule, e.g. `goal` or `out_of_bounds` (the event's `kind`).
    pub kind: RefereeRule,
    /// The robot concerned, if one is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slot: Option<String>,
    /// The team concerned (`yellow` or `blue`), if one is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub team: Option<String>,
    /// Where it happened `[x_cm, y_cm]` (the ball or the robot).
    pub at_cm: [f32; 2],
    /// What the referee says, in English; the page translates by `kind`.
    pub explanation: String,
}

/// The soccer rules a referee's call can come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RefereeRule {
    /// Play (re)starts from the centre.
    Kickoff,
    /// The ball touched the back wall of a goal.
    Goal,
    /// A goal that does not count (e.g. a teammate of the scorer was out).
    GoalDisallowed,
    /// End of the first half; teams swap sides.
    HalfTime,
    /// End of the match.
    FullTime,
    /// A robot touched the wall or went fully into the opponents' penalty area: one minute off.
    OutOfBounds,
    /// A robot that was off comes back on a neutral spot.
    BackInPlay,
    /// The ball did not move for too long: it goes to the nearest free neutral spot.
    LackOfProgress,
    /// A robot stopped working (program crashed, or it has not moved for too long).
    Damaged,
    /// Two robots of one team in their own penalty area.
    MultipleDefence,
    /// Pushing an opponent in a penalty area while at the ball.
    Pushing,
    /// A robot pushed out of bounds by an opponent: no penalty ("pushed out").
    PushedOut,
    /// Too long in a penalty area (Simulation rules): moved to a neutral spot.
    PenaltyAreaStay,
    /// The ball left the field (flew over a wall): the robot that moved it is damaged.
    BallOut,
}

impl RefereeRule {
    /// Every rule, in the order above (for tools that count calls by rule, e.g. a lesson's expression check).
    pub const ALL: [RefereeRule; 14] = [
        Self::Kickoff,
        Self::Goal,
        Self::GoalDisallowed,
        Self::HalfTime,
        Self::FullTime,
        Self::OutOfBounds,
        Self::BackInPlay,
        Self::LackOfProgress,
        Self::Damaged,
        Self::MultipleDefence,
        Self::Pushing,
        Self::PushedOut,
        Self::PenaltyAreaStay,
        Self::BallOut,
    ];

    /// The rule's name as events write it (`out_of_bounds`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Kickoff => "kickoff",
            Self::Goal => "goal",
            Self::GoalDisallowed => "goal_disallowed",
            Self::HalfTime => "half_time",
            Self::FullTime => "full_time",
            Self::OutOfBounds => "out_of_bounds",
            Self::BackInPlay => "back_in_play",
            Self::LackOfProgress => "lack_of_progress",
            Self::Damaged => "damaged",
            Self::MultipleDefence => "multiple_defence",
            Self::Pushing => "pushing",
            Self::PushedOut => "pushed_out",
            Self::PenaltyAreaStay => "penalty_area_stay",
            Self::BallOut => "ball_out",
        }
    }
}

/// One line a program printed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConsoleLine {
    /// Robot slot.
    pub slot: String,
    /// Simulated time in seconds when it was printed.
    pub t_secs: f64,
    /// The text, without the trailing newline.
    pub text: String,
}

/// Why a program stopped early, in a form translations and the editor can use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// The program is not valid Python.
    Syntax,
    /// A name that is neither a robot function nor a variable.
    UnknownName,
    /// A value of the wrong type, e.g. text where a number belongs.
    WrongType,
    /// A value outside what the function accepts.
    BadValue,
    /// The robot does not have the sensor or actuator asked for.
    MissingHardware,
    /// The program computed for too long without calling a robot function.
    NoRobotCall,
    /// The program computed too much for the robot time that passed (between many robot calls): the whole run's
    /// computing budget is spent.
    TooMuchComputing,
    /// The interpreter's clock stopped the program (its whole run, or one stretch between robot calls, took too
    /// long): single steps so heavy that the step count did not see them (a list of a million numbers made again
    /// and again). When the clock fires depends on the machine's speed, so graders give no points for such a run
    /// and replays of it cannot be verified.
    ComputingTime,
    /// A function called itself too deeply.
    Recursion,
    /// The program used too much memory.
    Memory,
    /// The program printed too much.
    TooMuchOutput,
    /// A Python feature the robot's interpreter does not have.
    Unsupported,
    /// Any other Python error.
    Runtime,
}

/// A program error with its line and friendly message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgramError {
    /// Robot slot.
    pub slot: String,
    /// Simulated time in seconds when it happened.
    pub t_secs: f64,
    /// Line of the program (1-based), when known.
    pub line: Option<u32>,
    /// Machine-readable reason.
    pub code: ErrorCode,
    /// Friendly explanation with a hint.
    pub message: String,
    /// The interpreter's own traceback, for advanced students.
    pub detail: String,
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::RefereeRule;

    /// `name()` is what the events say, for every rule: an expression counting `calls.out_of_bounds.…` counts the
    /// calls the replay shows.
    #[test]
    fn every_rules_name_is_its_event_kind() {
        for rule in RefereeRule::ALL {
            assert_eq!(serde_json::to_value(rule).unwrap(), serde_json::json!(rule.name()));
        }
        let mut names: Vec<_> = RefereeRule::ALL.iter().map(|r| r.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), RefereeRule::ALL.len());
    }
}
