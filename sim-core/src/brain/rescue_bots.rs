//! Rescue Line's second reference bot, `bot:line-pro`, for the `lego-rescue` kit (five floor sensors across the
//! front, 0 = far left … 4 = far right; distance sensors ahead, left and right). It follows the line with the two
//! inner sensors like `bot:line-basic`, and adds:
//!
//! - **Sharp corners**: an outer sensor on black with white under the other side means the line turned: pivot
//!   that way until the middle sensor is back on the line.
//! - **Green markers**: green under the left or right sensors is remembered for a moment; at the junction that
//!   follows (an outer sensor on black) it turns that way, or round with green on both sides; no green: straight on.
//! - **Obstacles**: a brick close ahead: turn right a quarter, drive a left-hand arc round it until the line is
//!   found again, then carry on.
//! - **Ramps**: more power while the tilt sensor says it is climbing.
//!
//! `examples/rescue/line_pro.py` is the same in Python.

use crate::api::{ApiError, RobotApi};

use super::builtin_bots::Controller;
use super::zone_rescue::{ZoneRescue, ZoneStep};

/// Below this a floor sensor is on the line (green reads about 32, so it is not).
const BLACK: f64 = 20.0;
/// Forward power on the level.
const SPEED: f64 = 26.0;
/// How long a green marker is remembered, in ms.
const GREEN_MEMORY_MS: i64 = 900;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Follow,
    /// Drive straight on until `until_ms` (over a crossing line, or onto a junction before turning).
    Straight {
        until_ms: i64,
        then_turn: f64,
        min_deg: f64,
    },
    /// An outer sensor saw a line: drive on a little; if the middle sensor is then off the line, the line turned
    /// toward `side` (a corner), else it goes on (a junction to cross).
    Probe {
        until_ms: i64,
        side: f64,
    },
    /// Pivot toward `side` (+1 left, −1 right) by at least `min_deg` from `from_deg` (compass), then on until the
    /// middle sensor is on the line.
    Pivot {
        side: f64,
        from_deg: f64,
        min_deg: f64,
        until_ms: i64,
    },
    /// Going round a brick: turn right to `heading`, then arc left until the line.
    AvoidBack {
        until_ms: i64,
        heading: f64,
    },
    AvoidTurn {
        heading: f64,
    },
    AvoidArc {
        until_ms: i64,
    },
    /// In the evacuation zone (`zone_rescue.rs`).
    Zone,
    /// The line is lost: look left up to 70°, then right, then carry on straight.
    Sweep {
        from_deg: f64,
        leg: u8,
    },
}

/// `bot:line-pro`'s state.
#[derive(Clone, Debug)]
pub(super) struct LinePro {
    mode: Mode,
    green_left_ms: i64,
    green_right_ms: i64,
    /// Until then the junction rules rest: just after a turn the outer sensors still see the line it left.
    calm_until_ms: i64,
    /// When an outer sensor last saw a junction (green seen just after one belongs to it, not to the next).
    junction_ms: i64,
    zone: Option<ZoneRescue>,
    /// When a floor sensor last saw black.
    last_black_ms: i64,
}

impl LinePro {
    pub(super) fn new() -> Self {
        let never = i64::MIN / 2;
        Self {
            mode: Mode::Follow,
            green_left_ms: never,
            green_right_ms: never,
            calm_until_ms: 0,
            junction_ms: never,
            zone: None,
            last_black_ms: 0,
        }
    }
}

/// Heading difference `a − b` in degrees, wrapped to −180..180.
pub(super) fn turned_by(a: f64, b: f64) -> f64 {
    (a - b + 540.0).rem_euclid(360.0) - 180.0
}

impl Controller for LinePro {
    fn think(&mut self, api: &mut RobotApi<'_>) -> Result<(), ApiError> {
        let now = api.time_ms();
        if self.mode == Mode::Zone {
            let zone = self.zone.get_or_insert_with(|| ZoneRescue::new(now));
            if zone.think(api, now)? == ZoneStep::Out {
                self.zone = None;
                self.calm_until_ms = now + 1500;
                self.mode = Mode::Follow;
            }
            return Ok(());
        }
        let light: Vec<f64> = (0..5).map(|i| api.light(i).map(|v| v as f64)).collect::<Result<_, _>>()?;
        if light.iter().any(|v| *v < BLACK) {
            self.last_black_ms = now;
        }
        match self.mode {
            Mode::Zone => {}
            Mode::Sweep { from_deg, leg } => {
                let turned = turned_by(api.heading()?, from_deg);
                if light[2] < BLACK + 7.0 {
                    self.calm_until_ms = now + 600;
                    self.mode = Mode::Follow;
                } else {
                    let (side, done) = match leg {
                        0 => (1.0, turned >= 70.0),
                        1 => (-1.0, turned <= -70.0),
                        _ => (1.0, turned >= 0.0),
                    };
                    api.motors(-20.0 * side, 20.0 * side)?;
                    if done {
                        self.mode = if leg >= 2 {
                            self.last_black_ms = now;
                            Mode::Follow
                        } else {
                            Mode::Sweep { from_deg, leg: leg + 1 }
                        };
                    }
                }
            }
            Mode::Follow => self.follow(api, now, &light)?,
            Mode::Straight { until_ms, then_turn, min_deg } => {
                api.motors(SPEED, SPEED)?;
                if now >= until_ms {
                    self.mode = if then_turn == 0.0 {
                        self.calm_until_ms = now + 400;
                        Mode::Follow
                    } else {
                        Mode::Pivot { side: then_turn, from_deg: api.heading()?, min_deg, until_ms: now + 4000 }
                    };
                }
            }
            Mode::Probe { until_ms, side } => {
                api.motors(SPEED, SPEED)?;
                if now >= until_ms {
                    if light[2] < BLACK || side == 0.0 {
                        self.calm_until_ms = now + 500;
                        self.mode = Mode::Follow;
                    } else {
                        self.mode = Mode::Pivot { side, from_deg: api.heading()?, min_deg: 20.0, until_ms: now + 4000 };
                    }
                }
            }
            Mode::Pivot { side, from_deg, min_deg, until_ms } => {
                api.motors(-22.0 * side, 22.0 * side)?;
                // Next to green markers the middle sensor sees black and green mixed: a little more lenient.
                let on_line = light[2] < BLACK + 7.0;
                let turned = turned_by(api.heading()?, from_deg).abs();
                // A turn told by green markers is a quarter (or a half) turn: done at that angle even where the
                // markers hide the line from the middle sensor.
                let told = min_deg >= 55.0 && turned >= min_deg + 30.0;
                if (turned >= min_deg && on_line) || told || now >= until_ms {
                    self.calm_until_ms = now + 1200;
                    self.mode = Mode::Follow;
                }
            }
            Mode::AvoidTurn { heading } => {
                api.motors(25.0, -25.0)?;
                if turned_by(api.heading()?, heading).abs() < 5.0 {
                    self.mode = Mode::AvoidArc { until_ms: now + 12_000 };
                }
            }
            Mode::AvoidBack { until_ms, heading } => {
                api.motors(-25.0, -25.0)?;
                if now >= until_ms {
                    self.mode = Mode::AvoidTurn { heading };
                }
            }
            Mode::AvoidArc { until_ms } => {
                api.motors(25.0, 55.0)?;
                // Past the brick the arc meets the line again: turn right onto it and follow.
                if (light[3] < BLACK || light[4] < BLACK) && now > until_ms - 11_000 || now >= until_ms {
                    self.mode = Mode::Straight { until_ms: now + 250, then_turn: -1.0, min_deg: 15.0 };
                }
            }
        }
        api.wait(10.0)
    }
}

impl LinePro {
    fn follow(&mut self, api: &mut RobotApi<'_>, now: i64, light: &[f64]) -> Result<(), ApiError> {
        // Green just after a junction is that junction's far side, not a marker for the next one.
        let markers_count = now - self.junction_ms > 700;
        let colours = [api.color(0)?, api.color(1)?, api.color(3)?, api.color(4)?];
        if colours.contains(&"silver") {
            // The silver tape across the way into the evacuation zone.
            self.zone = Some(ZoneRescue::new(now));
            self.mode = Mode::Zone;
            return Ok(());
        }
        if markers_count && colours[..2].contains(&"green") {
            self.green_left_ms = now;
        }
        if markers_count && colours[2..].contains(&"green") {
            self.green_right_ms = now;
        }
        // A brick ahead (just after a turn or the zone, that is more likely a wall end: no detour then).
        if now >= self.calm_until_ms && (api.distance(0)? < 6.0 || api.touch(0)?) {
            let heading = api.heading()?;
            self.mode = Mode::AvoidBack { until_ms: now + 400, heading: turned_by(heading - 90.0, 0.0) };
            return Ok(());
        }
        let (far_left, far_right) = (light[0] < BLACK, light[4] < BLACK);
        if (far_left || far_right) && now < self.calm_until_ms {
            self.junction_ms = now;
        } else if far_left || far_right {
            self.junction_ms = now;
            let green_left = now - self.green_left_ms < GREEN_MEMORY_MS;
            let green_right = now - self.green_right_ms < GREEN_MEMORY_MS;
            if green_left || green_right {
                self.green_left_ms = i64::MIN / 2;
                self.green_right_ms = i64::MIN / 2;
                // Onto the middle of the junction first, then turn (round, for a dead end: green on both sides).
                let side = if green_left { 1.0 } else { -1.0 };
                let until_ms = now + if green_left && green_right { 0 } else { 450 };
                self.mode = Mode::Straight { until_ms, then_turn: side, min_deg: 60.0 };
                if green_left && green_right {
                    self.mode = Mode::Pivot { side, from_deg: api.heading()?, min_deg: 150.0, until_ms: now + 6000 };
                }
                return Ok(());
            }
            // No green: a crossing to drive over, or a corner to turn.
            let side = match (far_left, far_right) {
                (true, true) => 0.0,
                (true, false) => 1.0,
                _ => -1.0,
            };
            self.mode = Mode::Probe { until_ms: now + 250, side };
            return Ok(());
        }
        // White under every sensor for longer than any gap: the line is lost.
        if now - self.last_black_ms > 2600 {
            self.mode = Mode::Sweep { from_deg: api.heading()?, leg: 0 };
            return Ok(());
        }
        let climbing = api.tilt()? > 5.0;
        let speed = if climbing { SPEED * 1.6 } else { SPEED };
        let turn = (light[3] - light[1]) * 0.45;
        api.motors(speed - turn, speed + turn)
    }
}
