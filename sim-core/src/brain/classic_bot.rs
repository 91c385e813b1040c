//! The opponents of the seed's classic events. `bot:greyscale` plays RoboCupJunior 2000's soccer (`soccer-2000`): a
//! two-wheeled robot with an IR ball seeker and a compass, as robots were then. It turns towards the ball and drives
//! at it; with the ball close but its back to the goal it attacks, it swings round the ball instead of pushing it
//! into its own goal; with the ball out of sight it turns on the spot to look for it. `bot:beacon` plays the Japan
//! Open 2001's (`soccer-japan-2001`) the same way with a light seeker, and with the ball close in front it steers
//! for the beacon of the goal it attacks, so it pushes the ball at the middle of the goal.

use super::builtin_bots::Controller;
use crate::api::{ApiError, RobotApi};

/// Drive power, %.
const SPEED: f64 = 55.0;
/// Steering per degree the ball is off the nose.
const STEER_PER_DEG: f64 = 0.7;
/// How hard it steers at most, % of wheel power.
const MAX_TURN: f64 = 45.0;
/// A ball this strong is close: push it only when facing the way it attacks.
const CLOSE_STRENGTH: i64 = 55;

/// The ball this close ahead (degrees off the nose) is at the robot's front: it can aim the push.
const AHEAD_DEG: f64 = 20.0;

/// `bot:greyscale` (`beacons: false`) and `bot:beacon` (`beacons: true`).
pub(super) struct ClassicChaser {
    /// Aim the push at the attacked goal's beacon (a light seeker's `beacon(color)`).
    pub beacons: bool,
}

impl Controller for ClassicChaser {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let Some((direction, strength)) = api.ball()? else {
            api.motors(-25.0, 25.0)?;
            return api.wait(20.0);
        };
        // The compass reads 0 facing the goal it attacks (the referee sets it at each kick-off).
        let heading = api.heading()?;
        let facing_attack = heading.abs() < 90.0;
        let close = strength >= CLOSE_STRENGTH;
        let aim = if close && !facing_attack {
            // Round the ball: aim past its side, so it ends up behind the ball.
            direction + if direction >= 0.0 { 70.0 } else { -70.0 }
        } else if close && self.beacons && direction.abs() < AHEAD_DEG {
            // The ball at its front: push it towards the middle of the goal it attacks, whose beacon is the one
            // seen where the compass says that goal is (−heading from the nose).
            match attacked_beacon(api, -heading)? {
                Some(beacon) => direction * 0.5 + beacon * 0.5,
                None => direction,
            }
        } else {
            direction
        };
        let turn = (aim * STEER_PER_DEG).clamp(-MAX_TURN, MAX_TURN);
        api.motors(SPEED - turn, SPEED + turn)?;
        api.wait(20.0)
    }
}

/// The direction of the beacon of the goal that lies towards `attack_deg` (from the robot's nose), if it is seen.
fn attacked_beacon(api: &mut RobotApi<'_>, attack_deg: f64) -> Result<Option<f64>, ApiError> {
    for color in ["yellow", "blue"] {
        if let Some((beacon, _)) = api.beacon(color)? {
            let off = (beacon - attack_deg + 540.0).rem_euclid(360.0) - 180.0;
            if off.abs() < 60.0 {
                return Ok(Some(beacon));
            }
        }
    }
    Ok(None)
}
