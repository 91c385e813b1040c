//! Built-in soccer opponents, written against the student API (`ball()`,
//! `heading()`, `distance()`, `drive()`, `kick()`) on the omni-wheel kit. Every
//! bot keeps facing the goal it attacks (the compass reads 0 there) and moves
//! sideways with `drive()`. `examples/soccer/` has each one in Python.

use super::builtin_bots::Controller;
use super::soccer_sense::{FieldMap, PENALTY_HALF_WIDTH_CM, Point, RADIUS_CM, Region, drive_to};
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
    /// A ball further round than this from straight ahead (degrees) it goes round rather than pushing it back
    /// towards its own goal.
    pub round_beyond_deg: f64,
}

impl Controller for Chaser {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let turn = face_attack(api, 0.8)?;
        match api.ball()? {
            Some((direction, strength)) => {
                // A ball behind it is not pushed back towards its own goal: it goes round it.
                let heading = if direction.abs() > self.round_beyond_deg {
                    direction + direction.signum() * 45.0
                } else {
                    direction
                };
                if self.avoids_walls {
                    drive_clear_of_walls(api, heading, self.speed, turn, Some(direction))?;
                } else {
                    api.drive(heading, self.speed, turn)?;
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

/// Plays the ball towards the goal it attacks: heads for the ball with a detour that grows as the ball gets close,
/// so it ends up behind it, then pushes and kicks. Where that heading would take it where it may not stand (a wall,
/// fully into a penalty area, or — when its team has a goalie — into its own area) it goes to the nearest place it
/// may stand instead. With the ball out of sight it
/// waits in its own half, moving a little (a robot that stands still is called damaged).
pub(super) struct Striker {
    /// Drive speed in percent.
    pub speed: f64,
    /// Whether a teammate guards the own penalty area (then this one stays out of it).
    pub has_goalie: bool,
    /// A defender: it plays the ball only in its own half (so two of a team do not crowd the opponents' area).
    pub defends: bool,
    pub map: FieldMap,
}

impl Controller for Striker {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let view = self.map.look(api)?;
        let region = Region { keep_out_of_own_area: self.has_goalie, own_half_only: self.defends };
        let Some((ball, direction, strength)) = view.ball else {
            let sway = if (api.time_ms() / 2000) % 2 == 0 { 15.0 } else { -15.0 };
            drive_to(
                api,
                &mut self.map,
                &view,
                region,
                Point::new(-view.half_length_cm * 0.35, sway),
                self.speed * 0.6,
                15.0,
            )?;
            return api.wait(20.0);
        };
        // The line it pushes the ball along: from the ball to the middle of the goal it attacks.
        let goal = Point::new(view.goal_line_x(), 0.0);
        let aim = goal.minus(ball).unit();
        let from_ball = view.at.minus(ball);
        let behind = -(from_ball.x * aim.x + from_ball.y * aim.y);
        let beside = from_ball.x * aim.y - from_ball.y * aim.x;
        let target = if behind > BALL_CONTACT_CM - 2.0 && beside.abs() < LINED_UP_CM {
            // Lined up behind the ball: through it, towards the goal.
            ball.plus(aim.times(20.0))
        } else if behind > 0.0 {
            // Behind but off the line: onto the line, a little further back.
            ball.minus(aim.times(BALL_CONTACT_CM + 4.0))
        } else {
            // Beside or in front of the ball: round it, on the side the bot is on, keeping clear of it.
            let side = if beside >= 0.0 { 1.0 } else { -1.0 };
            let round = Point::new(aim.y, -aim.x).times(side * (BALL_CONTACT_CM + 8.0));
            ball.plus(round).minus(aim.times(BALL_CONTACT_CM))
        };
        drive_to(api, &mut self.map, &view, region, target, self.speed, 4.0)?;
        if direction.abs() < 12.0 && strength > 65 && aim.x > 0.7 {
            api.kick()?;
        }
        api.wait(20.0)
    }
}

/// From the bot's middle to the ball's when they touch, in cm (its radius and the ball's).
const BALL_CONTACT_CM: f64 = RADIUS_CM + 3.7;
/// Within this of the line from the ball to the goal, in cm, a bot behind the ball pushes it.
const LINED_UP_CM: f64 = 6.0;

/// Guards its goal: stands a little in front of it — part of it outside the penalty area, as the rules want —
/// and slides sideways to stay between the ball and the goal; comes out to clear a ball that gets close.
pub(super) struct Goalie {
    pub map: FieldMap,
}

/// How far in front of its goal line the goalie's middle stands, in cm (its middle is then 5 cm outside the
/// penalty area, so a push does not put it fully inside).
const GOALIE_FROM_LINE_CM: f64 = 30.0;

impl Controller for Goalie {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let view = self.map.look(api)?;
        let region = Region { keep_out_of_own_area: false, own_half_only: true };
        let own_line = -view.goal_line_x();
        let home_x = own_line + GOALIE_FROM_LINE_CM;
        // A goalie that never moves is called damaged: it sways a little.
        let sway = if (api.time_ms() / 1500) % 2 == 0 { 6.0 } else { -6.0 };
        let Some((ball, direction, strength)) = view.ball else {
            drive_to(api, &mut self.map, &view, region, Point::new(home_x, sway), 60.0, 10.0)?;
            return api.wait(20.0);
        };
        let near_goal = ball.x < own_line + 65.0 && ball.y.abs() < PENALTY_HALF_WIDTH_CM + 20.0;
        if near_goal && ball.x > view.at.x - 5.0 {
            // Clear it: at the ball, towards the far goal, and kick.
            let target = ball.plus(Point::new(12.0, 0.0));
            drive_to(
                api,
                &mut self.map,
                &view,
                region,
                Point::new(target.x.min(own_line + 70.0), target.y),
                80.0,
                1.0,
            )?;
            if direction.abs() < 25.0 && strength > 70 {
                api.kick()?;
            }
        } else {
            // Between the ball and the middle of the goal, on its line.
            let y = (ball.y * 0.5).clamp(-24.0, 24.0) + sway * 0.3;
            drive_to(api, &mut self.map, &view, region, Point::new(home_x, y), 70.0, 10.0)?;
        }
        api.wait(20.0)
    }
}
