//! `bot:line-sumo`, the reference robot for the `line-sumo` scenario: follows
//! its line to the blue circle, drives in to near the middle and turns on the
//! spot looking for the other robot; when it sees it within 60 cm it charges
//! at full power. Pushed off the circle, it turns back to the
//! heading it came in on (compass) and drives in again. (`examples/sumo/line_sumo.py` is the same in Python.)

use super::builtin_bots::Controller;
use crate::api::{ApiError, RobotApi};

/// How long it creeps into the circle before it stops and waits, in ms.
const CREEP_MS: i64 = 1400;
/// The other robot is this close in front (cm): charge.
const CHARGE_WITHIN_CM: f64 = 60.0;

pub(super) struct LineSumo {
    /// When it first saw the circle (robot time, ms) and its compass heading then (the way into the circle).
    entered: Option<(i64, f64)>,
}

impl LineSumo {
    pub(super) fn new() -> Self {
        Self { entered: None }
    }
}

impl Controller for LineSumo {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let on_blue = [api.color(0)? == "blue", api.color(1)? == "blue"];
        let now = api.time_ms();
        let Some((entered, inward_deg)) = self.entered else {
            if on_blue.contains(&true) {
                self.entered = Some((now, api.heading()?));
                return Ok(());
            }
            // Follow the line: the darker side is where it went.
            let (left, right) = (api.light(0)? as f64, api.light(1)? as f64);
            let turn = (right - left) * 0.45;
            api.motors(35.0 - turn, 35.0 + turn)?;
            return api.wait(10.0);
        };
        let in_sight = api.distance(0)? < CHARGE_WITHIN_CM || api.touch(0)?;
        if in_sight && on_blue.contains(&true) {
            api.motors(100.0, 100.0)?;
        } else if !on_blue.contains(&true) && now - entered > 300 {
            // Off the circle: face the way in again, then drive in.
            let heading = api.heading()?;
            if super::zone_rescue::turn_toward(api, heading, inward_deg)? {
                api.motors(35.0, 35.0)?;
            }
        } else if now - entered < CREEP_MS {
            api.motors(30.0, 30.0)?;
        } else {
            // Look round for the other robot, turning on the spot.
            api.motors(-18.0, 18.0)?;
        }
        api.wait(10.0)
    }
}
