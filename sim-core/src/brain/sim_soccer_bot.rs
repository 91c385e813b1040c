//! The Soccer Simulation league's opponent (`bot:sim-chaser`), for rcj-soccersim's two-wheeled robot (`sim-cube`,
//! no kicker): it turns towards the ball and drives at it, aiming beside a ball that is not straight ahead so that
//! it comes round behind it, and pushes it while it faces the goal it attacks. Written against the student API
//! (`ball()`, `heading()`, `motors()`), like the other built-in bots.

use super::builtin_bots::Controller;
use crate::api::{ApiError, RobotApi};

/// Drives a two-wheeled robot at the ball, round it to push it towards the goal it attacks.
pub(super) struct SimChaser;

/// Closer than this to something in front (cm), it backs off.
const BLOCKED_CM: f64 = 4.0;

/// Full forward speed, in percent of the motors'.
const SPEED: f64 = 90.0;

impl Controller for SimChaser {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let Some((direction, strength)) = api.ball()? else {
            // Out of sight (hidden behind a robot): drive round in a wide circle until it shows up — turning on
            // the spot would travel no path, and a robot without progress is moved to a neutral spot.
            api.motors(20.0, 60.0)?;
            return api.wait(20.0);
        };
        // Where the ball is relative to the goal it attacks (heading 0 faces that goal).
        let ball_from_attack = direction + api.heading()?;
        let close = (strength as f64 / 100.0).clamp(0.0, 1.0);
        // A ball on our side of the field's middle line, or behind us: aim beside it so we pass it and come round.
        let detour = if ball_from_attack.abs() < 30.0 { 0.0 } else { ball_from_attack.signum() * 50.0 * close };
        let aim = (direction + detour).clamp(-180.0, 180.0);
        // Against a wall or a robot (the front sonar), with the ball not straight ahead: back off, turning.
        if api.distance(0)? < BLOCKED_CM && direction.abs() > 20.0 {
            let away = if aim >= 0.0 { 1.0 } else { -1.0 };
            api.motors(-SPEED * 0.6 - away * 20.0, -SPEED * 0.6 + away * 20.0)?;
            return api.wait(300.0);
        }
        let turn = (aim * 1.2).clamp(-SPEED, SPEED);
        let forward = if aim.abs() < 60.0 { SPEED * (1.0 - aim.abs() / 90.0) } else { 0.0 };
        api.motors(forward - turn, forward + turn)?;
        api.wait(20.0)
    }
}
