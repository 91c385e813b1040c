//! Built-in soccer opponents, written against the student API (`ball()`,
//! `heading()`, `distance()`, `drive()`, `kick()`) on the omni-wheel kit. Every
//! bot keeps facing the goal it attacks (the compass reads 0 there) and moves
//! sideways with `drive()`. `examples/soccer/` has each one in Python.

use super::builtin_bots::Controller;
use crate::api::{ApiError, RobotApi};

/// Turn command that keeps the robot facing the goal it attacks (heading 0).
fn face_attack(api: &mut RobotApi<'_>, gain: f64) -> Result<f64, ApiError> {
    Ok((-api.heading()? * gain).clamp(-60.0, 60.0))
}

/// Closer than this to a wall (distance sensors at front, left, back, right), a bot backs away from it.
const WALL_CM: f64 = 14.0;

/// A distance sensor pointing within this many degrees of the ball sees the ball, not a wall.
const SENSOR_SEES_BALL_DEG: f64 = 30.0;

/// With more than this behind it (back distance sensor, facing the goal it attacks), a bot moves no further
/// forward: a robot fully inside the opponents' penalty area is out of bounds. (The back of a 21 cm robot is then
/// about 185 cm from its own end wall, its middle some 75 cm past the centre line: 10 cm short of the area.)
const PENALTY_AREA_BACK_CM: f64 = 185.0;

/// The smallest difference between two angles in degrees.
fn angle_between(a: f64, b: f64) -> f64 {
    let d = libm::fmod(a - b + 540.0, 360.0) - 180.0;
    d.abs()
}

/// Drives towards `direction_deg` at `speed`, bent away from any wall closer than [`WALL_CM`] (touching the wall is
/// out of bounds) and not forward into the opponents' penalty area. A sensor pointing at the ball (`ball_deg`, when
/// seen) is not read as a wall: the ball is what it sees.
fn drive_clear_of_walls(
    api: &mut RobotApi<'_>,
    direction_deg: f64,
    speed: f64,
    turn: f64,
    ball_deg: Option<f64>,
) -> Result<(), ApiError> {
    let (mut x, mut y) = (libm::cos(direction_deg.to_radians()) * speed, libm::sin(direction_deg.to_radians()) * speed);
    for (sensor, facing_deg) in [(0, 0.0f64), (1, 90.0), (2, 180.0), (3, -90.0)] {
        if ball_deg.is_some_and(|ball| angle_between(ball, facing_deg) < SENSOR_SEES_BALL_DEG) {
            continue;
        }
        let gap = api.distance(sensor)?;
        if gap < WALL_CM {
            let push = (WALL_CM - gap) / WALL_CM * 100.0;
            x -= libm::cos(facing_deg.to_radians()) * push;
            y -= libm::sin(facing_deg.to_radians()) * push;
        }
    }
    if x > 0.0 && api.distance(2)? > PENALTY_AREA_BACK_CM {
        x = 0.0;
    }
    api.drive(libm::atan2(y, x).to_degrees(), libm::hypot(x, y).min(100.0), turn)
}

/// With the ball out of sight (too far, or hidden behind a robot): back off towards the own goal, then sweep from
/// side to side until it shows up again. (A robot that stands still for 15 s is called damaged.)
fn look_for_ball(api: &mut RobotApi<'_>, speed: f64, turn: f64) -> Result<(), ApiError> {
    if api.distance(2)? > 45.0 {
        return drive_clear_of_walls(api, 180.0, speed, turn, None);
    }
    let sweep = if (api.time_ms() / 2000) % 2 == 0 { 90.0 } else { -90.0 };
    drive_clear_of_walls(api, sweep, speed, turn, None)
}

/// Runs straight at the ball and kicks when it is close in front.
pub(super) struct Chaser {
    /// Drive speed in percent.
    pub speed: f64,
    /// Whether it uses the kicker.
    pub kicks: bool,
    /// Whether it keeps clear of the walls (touching one is out of bounds).
    pub avoids_walls: bool,
}

impl Controller for Chaser {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let turn = face_attack(api, 0.8)?;
        match api.ball()? {
            Some((direction, strength)) => {
                if self.avoids_walls {
                    drive_clear_of_walls(api, direction, self.speed, turn, Some(direction))?;
                } else {
                    api.drive(direction, self.speed, turn)?;
                }
                if self.kicks && direction.abs() < 15.0 && strength > 70 {
                    api.kick()?;
                }
            }
            None if self.avoids_walls => look_for_ball(api, self.speed * 0.5, turn)?,
            None => api.drive(180.0, self.speed * 0.5, turn)?,
        }
        api.wait(20.0)
    }
}

/// Gets behind the ball (between it and the goal it attacks) before pushing it forward.
pub(super) struct Striker {
    /// Drive speed in percent.
    pub speed: f64,
}

impl Controller for Striker {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let turn = face_attack(api, 0.8)?;
        match api.ball()? {
            Some((direction, strength)) => {
                // The closer the ball, the wider the detour round it, so the robot ends up behind it.
                let closeness = (strength as f64 / 100.0).clamp(0.0, 1.0);
                let detour =
                    if direction.abs() < 20.0 { direction * 0.5 } else { direction.signum() * 60.0 * closeness };
                drive_clear_of_walls(api, direction + detour, self.speed, turn, Some(direction))?;
                if direction.abs() < 12.0 && strength > 65 {
                    api.kick()?;
                }
            }
            None => look_for_ball(api, self.speed * 0.5, turn)?,
        }
        api.wait(20.0)
    }
}

/// Guards its goal: stays a little in front of it and slides sideways to stay between ball and goal;
/// rushes out to clear a ball that comes close.
pub(super) struct Goalie {
    /// Distance to keep from the wall behind (back distance sensor), in cm.
    pub keep_back_cm: f64,
}

impl Controller for Goalie {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let turn = face_attack(api, 0.8)?;
        let back = api.distance(2)?;
        let (left, right) = (api.distance(1)?, api.distance(3)?);
        let ball = api.ball()?;
        if let Some((direction, strength)) = ball
            && strength > 75
            && direction.abs() < 35.0
        {
            api.drive(direction, 80.0, turn)?;
            api.kick()?;
            return api.wait(20.0);
        }
        // Forward/back to hold the line in front of the goal; sideways towards the ball, within the goal's width.
        let forward = ((self.keep_back_cm - back) * 3.0).clamp(-60.0, 60.0);
        // With the ball straight ahead it patrols a little (a robot that never moves is called damaged).
        let patrol = if (api.time_ms() / 1500) % 2 == 0 { 12.0 } else { -12.0 };
        let mut sideways = ball.map_or(patrol, |(direction, _)| {
            let towards = (libm::sin(direction.to_radians()) * 70.0).clamp(-60.0, 60.0);
            if towards.abs() < 8.0 { patrol } else { towards }
        });
        // Not into the side walls: patrol back towards the middle instead.
        let blocked = |sideways: f64| (sideways > 0.0 && left < 55.0) || (sideways < 0.0 && right < 55.0);
        if blocked(sideways) {
            sideways = if blocked(patrol) { -patrol } else { patrol };
        }
        let speed = libm::hypot(forward, sideways);
        let direction = libm::atan2(sideways, forward).to_degrees();
        api.drive(direction, speed.min(80.0), turn)?;
        api.wait(20.0)
    }
}
