//! Built-in Rust bots: reference solutions and opponents, written against the
//! same robot API (and so the same robot-time costs) as student programs.

use super::{Brain, BrainStatus, ProgramFailure};
use crate::api::{ApiError, RobotApi};
use crate::events::ErrorCode;

use super::soccer_bots::{Chaser, Goalie, Striker};
use super::soccer_sense::FieldMap;

/// `(name, description)` of every built-in bot, sorted by name.
pub const BUILTIN_BOTS: &[(&str, &str)] = &[
    (
        "beacon",
        "soccer-japan-2001: a two-wheeled robot with a light seeker and compass; pushes the glowing ball at the attacked goal's beacon",
    ),
    ("chaser", "soccer: runs straight at the ball and kicks when it is close in front"),
    (
        "dancer",
        "dance: a 32-beat phrase of steps, spins and arcs on the beat with LED colours; turns away from things close ahead",
    ),
    ("goalie", "soccer: guards its goal, sliding sideways to stay between ball and goal"),
    (
        "greyscale",
        "soccer-2000: a two-wheeled robot with IR seeker and compass; drives at the ball, goes round it when facing its own goal",
    ),
    ("idle", "does nothing"),
    ("level1", "soccer ladder, level 1: a slow chaser that never kicks and often touches the wall"),
    ("level2", "soccer ladder, level 2: a careful striker (gets behind the ball, kicks, keeps off the walls)"),
    ("level3", "soccer ladder, level 3: a team: a faster striker, and a goalie in slot 2 (yellow2, blue2)"),
    (
        "line-basic",
        "Rescue Line: two floor sensors either side of the line, steers to the darker side, straight on over gaps",
    ),
    ("line-follower", "follows the left edge of a black line with floor sensor 0 (proportional steering)"),
    ("line-pro", "Rescue Line (lego-rescue kit): five floor sensors; sharp corners, green markers, bricks and ramps"),
    (
        "line-sumo",
        "line sumo: follows its line to the blue circle, waits near the middle and pushes the other robot out",
    ),
    (
        "sim-chaser",
        "Soccer Simulation (sim-cube): turns to the ball and drives at it, coming round behind it to push it at the goal",
    ),
    ("striker", "soccer: gets behind the ball (between it and the goal it attacks) before pushing and kicking"),
    ("wanderer", "drives around, turning away from walls it sees or bumps into"),
];

/// The built-in bot called `name`, for the robot in `slot` (a soccer team bot plays
/// goalie in slot 2 of its team, e.g. `yellow2`).
pub fn builtin_bot(name: &str, slot: &str) -> Option<Box<dyn Brain>> {
    let second_of_team = slot.ends_with('2');
    match name {
        "idle" => Some(Box::new(super::IdleBrain)),
        "chaser" => {
            Some(Box::new(LoopBrain(Chaser { speed: 60.0, kicks: true, avoids_walls: true, round_beyond_deg: 90.0 })))
        }
        "dancer" => Some(Box::new(LoopBrain(super::dance_bot::Dancer::new()))),
        "goalie" => Some(Box::new(LoopBrain(Goalie { map: FieldMap::default() }))),
        "greyscale" => Some(Box::new(LoopBrain(super::classic_bot::ClassicChaser { beacons: false }))),
        "beacon" => Some(Box::new(LoopBrain(super::classic_bot::ClassicChaser { beacons: true }))),
        "striker" => Some(Box::new(LoopBrain(Striker {
            speed: 70.0,
            has_goalie: true,
            defends: false,
            map: FieldMap::default(),
        }))),
        "level1" => Some(Box::new(LoopBrain(Chaser {
            speed: 45.0,
            kicks: false,
            avoids_walls: false,
            round_beyond_deg: 160.0,
        }))),
        "level2" => Some(Box::new(LoopBrain(Striker {
            speed: 50.0,
            has_goalie: false,
            defends: second_of_team,
            map: FieldMap::default(),
        }))),
        "level3" if second_of_team => Some(Box::new(LoopBrain(Goalie { map: FieldMap::default() }))),
        "level3" => Some(Box::new(LoopBrain(Striker {
            speed: 60.0,
            has_goalie: true,
            defends: false,
            map: FieldMap::default(),
        }))),
        "line-follower" => Some(Box::new(LoopBrain(LineFollower))),
        "line-basic" => Some(Box::new(LoopBrain(LineBasic))),
        "line-pro" => Some(Box::new(LoopBrain(super::rescue_bots::LinePro::new()))),
        "sim-chaser" => Some(Box::new(LoopBrain(super::sim_soccer_bot::SimChaser))),
        "line-sumo" => Some(Box::new(LoopBrain(super::sumo_bot::LineSumo::new()))),
        "wanderer" => Some(Box::new(LoopBrain(Wanderer { turn_until_ms: 0, turns: 0 }))),
        _ => None,
    }
}

/// One pass of a bot's main loop.
pub(super) trait Controller: Send {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError>;
}

/// Runs a [`Controller`]'s loop until the requested robot time.
struct LoopBrain<C>(C);

impl<C: Controller> Brain for LoopBrain<C> {
    fn run_until(&mut self, api: &mut RobotApi<'_>, until_us: u64) -> Result<BrainStatus, ProgramFailure> {
        while api.clock_us() < until_us {
            let before = api.clock_us();
            self.0
                .think(api)
                .map_err(|err| ProgramFailure::without_line(ErrorCode::MissingHardware, err.to_string()))?;
            if api.clock_us() == before {
                // A controller that made no call would spin forever at one instant.
                api.wait(1.0).map_err(|err| ProgramFailure::without_line(ErrorCode::Runtime, err.to_string()))?;
            }
        }
        Ok(BrainStatus::Running)
    }
}

/// Proportional edge follower on floor sensor 0: keeps the sensor at the
/// grey value halfway between black and white, on the line's left edge.
struct LineFollower;

impl Controller for LineFollower {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let error = api.light(0)? as f64 - 48.0;
        api.motors(30.0 + 0.6 * error, 30.0 - 0.6 * error)?;
        api.wait(10.0)
    }
}

/// Rescue Line's first reference bot: two floor sensors either side of the line. The darker side is where the line
/// went, so it steers that way, harder the bigger the difference; with white under both it drives straight on, which
/// carries it across gaps and straight over crossing lines. (`examples/rescue/line_basic.py` is the same in Python.)
struct LineBasic;

impl Controller for LineBasic {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        // Sensor 0 is left of the line, sensor 1 right of it.
        let (left, right) = (api.light(0)? as f64, api.light(1)? as f64);
        let turn = (right - left) * 0.45;
        api.motors(28.0 - turn, 28.0 + turn)?;
        api.wait(10.0)
    }
}

/// Drives forward; backs off and turns when it sees or feels an obstacle.
struct Wanderer {
    turn_until_ms: i64,
    turns: u32,
}

impl Controller for Wanderer {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let now = api.time_ms();
        if now < self.turn_until_ms {
            api.wait(10.0)?;
            return Ok(());
        }
        let blocked = api.distance(0)? < 25.0 || api.touch(0)?;
        if blocked {
            self.turns += 1;
            // Always spin right, for a different time each turn, so it explores instead of rocking in a corner.
            api.motors(40.0, -40.0)?;
            self.turn_until_ms = now + 400 + i64::from(self.turns % 5) * 150;
        } else {
            api.motors(50.0, 50.0)?;
        }
        api.wait(10.0)
    }
}
