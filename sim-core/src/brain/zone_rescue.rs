//! `bot:line-pro` inside the evacuation zone (the `lego-rescue` kit's camera, gripper and distance sensors):
//!
//! 1. drive in past the silver tape;
//! 2. turn on the spot until the camera sees a victim — a live one while fewer than two live victims are saved,
//!    unless a whole turn shows only a dead one;
//! 3. steer to it and `grab()` it;
//! 4. turn until the camera sees the evacuation point of its colour, drive into the corner and `release()` it,
//!    back off, and look for the next;
//! 5. with every victim saved (or after a long search), follow the walls on the right until an opening appears on
//!    the right: turn into it, and if the floor there is the black exit tape, the line goes on from there (silver
//!    is the entrance: turn back and follow on).

use super::rescue_bots::turned_by;
use crate::api::{ApiError, RobotApi};

/// Live victims in a zone by the rules (two live, one dead).
const LIVE_VICTIMS: u32 = 2;
/// All victims.
const ALL_VICTIMS: u32 = 3;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Square up with the zone's walls (they run north–south and east–west), then drive in.
    Align {
        target_deg: f64,
    },
    Enter {
        until_ms: i64,
    },
    Search {
        from_deg: f64,
        turned_deg: f64,
        last_deg: f64,
    },
    Approach {
        lost: u32,
    },
    ToCorner {
        lost: u32,
    },
    BackOff {
        until_ms: i64,
    },
    /// Drive straight to a wall, then turn left along it.
    FindWall,
    /// Turn on the spot to a compass heading, then follow the wall along it.
    Turn {
        target_deg: f64,
    },
    /// Follow the wall on the right along the compass axis `axis_deg`.
    WallFollow {
        axis_deg: f64,
        since_ms: i64,
    },
    /// The right side opened: drive on to the middle of the opening first.
    PastEdge {
        axis_deg: f64,
        until_ms: i64,
    },
    /// Turn right a quarter into an opening (squared up with the walls), then drive through it.
    IntoOpening {
        target_deg: f64,
    },
    Through {
        axis_deg: f64,
        until_ms: i64,
    },
    /// Over the black exit tape: straight on onto the line beyond it.
    Leave {
        until_ms: i64,
    },
}

/// What the zone part tells the line follower.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ZoneStep {
    /// Still in the zone.
    Busy,
    /// Out of the zone on the exit line: follow it.
    Out,
}

/// The zone part's state.
#[derive(Clone, Debug)]
pub(super) struct ZoneRescue {
    phase: Phase,
    live_saved: u32,
    saved: u32,
    entered_ms: i64,
}

/// The compass axis (a multiple of 90°) nearest to `heading_deg`.
fn axis(heading_deg: f64) -> f64 {
    (heading_deg / 90.0).round() * 90.0
}

/// Turns on the spot toward compass heading `target_deg` from `heading_deg`, slower as it gets close; `true` once
/// within 3° (then it leaves the motors alone).
pub(super) fn turn_toward(api: &mut RobotApi<'_>, heading_deg: f64, target_deg: f64) -> Result<bool, ApiError> {
    let error = turned_by(target_deg, heading_deg);
    if error.abs() < 3.0 {
        return Ok(true);
    }
    let turn = (error * 0.6).clamp(-18.0, 18.0).abs().max(8.0) * error.signum();
    api.motors(-turn, turn)?;
    Ok(false)
}

impl ZoneRescue {
    pub(super) fn new(now: i64) -> Self {
        Self { phase: Phase::Align { target_deg: f64::NAN }, live_saved: 0, saved: 0, entered_ms: now }
    }

    fn search(&self, heading: f64) -> Phase {
        Phase::Search { from_deg: heading, turned_deg: 0.0, last_deg: heading }
    }

    fn next_after_rescue(&self, api: &mut RobotApi<'_>, now: i64) -> Result<Phase, ApiError> {
        // Three minutes in the zone is enough: leave with what is saved.
        if self.saved >= ALL_VICTIMS || now - self.entered_ms > 180_000 {
            return Ok(Phase::FindWall);
        }
        Ok(self.search(api.heading()?))
    }

    /// One step in the zone.
    pub(super) fn think(&mut self, api: &mut RobotApi<'_>, now: i64) -> Result<ZoneStep, ApiError> {
        match self.phase {
            Phase::Align { target_deg } => {
                let heading = api.heading()?;
                let target = if target_deg.is_nan() { axis(heading) } else { target_deg };
                self.phase = if turn_toward(api, heading, target)? {
                    Phase::Enter { until_ms: now + 2500 }
                } else {
                    Phase::Align { target_deg: target }
                };
            }
            Phase::Enter { until_ms } => {
                api.motors(25.0, 25.0)?;
                if now >= until_ms || api.distance(0)? < 12.0 {
                    self.phase = self.search(api.heading()?);
                }
            }
            Phase::Search { from_deg, turned_deg, last_deg } => {
                api.motors(-15.0, 15.0)?;
                let heading = api.heading()?;
                let turned = turned_deg + turned_by(heading, last_deg).abs();
                let want_live = self.live_saved < LIVE_VICTIMS && turned < 360.0;
                match api.camera_victim()? {
                    Some((_, _, kind)) if !want_live || kind == "live" => self.phase = Phase::Approach { lost: 0 },
                    _ if turned > 720.0 => self.phase = Phase::FindWall,
                    _ => self.phase = Phase::Search { from_deg, turned_deg: turned, last_deg: heading },
                }
            }
            Phase::Approach { lost } => match api.camera_victim()? {
                Some((angle, distance, _)) => {
                    if distance < 7.5 && angle.abs() < 15.0 {
                        api.stop();
                        if api.grab()? {
                            self.phase = Phase::ToCorner { lost: 1000 };
                            api.wait(50.0)?;
                            return Ok(ZoneStep::Busy);
                        }
                    }
                    let speed = if distance < 20.0 { 12.0 } else { 22.0 };
                    let turn = (angle * 0.5).clamp(-15.0, 15.0);
                    api.motors(speed - turn, speed + turn)?;
                    self.phase = Phase::Approach { lost: 0 };
                }
                None if lost > 30 => self.phase = Phase::BackOff { until_ms: now + 600 },
                None => {
                    api.motors(8.0, 8.0)?;
                    self.phase = Phase::Approach { lost: lost + 1 };
                }
            },
            Phase::ToCorner { lost } => {
                let colour = if api.holding()? == Some("live") { "green" } else { "red" };
                if api.holding()?.is_none() {
                    self.phase = self.search(api.heading()?);
                    return Ok(ZoneStep::Busy);
                }
                let ahead = api.distance(0)?;
                let corner = api.camera_corner(colour)?;
                // Against the wall with the corner just seen ahead: the victim is over the evacuation point.
                if (ahead < 6.0 || api.touch(0)?) && (corner.is_some() || lost < 40) {
                    api.stop();
                    let live = api.holding()? == Some("live");
                    api.release()?;
                    self.saved += 1;
                    self.live_saved += u32::from(live);
                    self.phase = Phase::BackOff { until_ms: now + 900 };
                } else if let Some((angle, _)) = corner {
                    let turn = (angle * 0.5).clamp(-18.0, 18.0);
                    let speed = if angle.abs() > 30.0 { 0.0 } else { 22.0 };
                    api.motors(speed - turn, speed + turn)?;
                    self.phase = Phase::ToCorner { lost: 0 };
                } else if lost < 40 {
                    // Just lost from view (too close, or behind the gripper's edge): keep going.
                    self.phase = Phase::ToCorner { lost: lost + 1 };
                } else {
                    // Turn until the corner is in view; against a wall, back off first.
                    if ahead < 5.0 {
                        api.motors(-20.0, -20.0)?;
                    } else {
                        api.motors(-15.0, 15.0)?;
                    }
                    self.phase = Phase::ToCorner { lost: lost + 1 };
                }
            }
            Phase::BackOff { until_ms } => {
                api.motors(-25.0, -25.0)?;
                if now >= until_ms {
                    self.phase = self.next_after_rescue(api, now)?;
                }
            }
            Phase::FindWall => {
                api.motors(25.0, 25.0)?;
                if api.distance(0)? < 10.0 || api.touch(0)? {
                    // Walls run along the compass axes: turn left to the next one.
                    self.phase = Phase::Turn { target_deg: axis(api.heading()?) + 90.0 };
                }
            }
            Phase::Turn { target_deg } => {
                let heading = api.heading()?;
                if turn_toward(api, heading, target_deg)? {
                    self.phase = Phase::WallFollow { axis_deg: target_deg, since_ms: now };
                }
            }
            Phase::WallFollow { axis_deg, since_ms } => {
                let (ahead, right) = (api.distance(0)?, api.distance(2)?);
                let floor = [api.color(1)?, api.color(2)?, api.color(3)?];
                if floor.contains(&"black") {
                    self.phase = Phase::Leave { until_ms: now + 900 };
                } else if (floor.contains(&"silver") && now - since_ms > 1500) || ahead < 12.0 {
                    // A wall ahead, or the way in (not out that way): turn left and follow on.
                    self.phase = Phase::Turn { target_deg: axis_deg + 90.0 };
                } else if right > 35.0 && now - since_ms > 1500 {
                    self.phase = Phase::PastEdge { axis_deg, until_ms: now + 1100 };
                } else {
                    // Along the axis, leaning toward the wall when far from it and away when close.
                    let wanted = axis_deg + ((10.0 - right) * 2.0).clamp(-20.0, 20.0);
                    let error = turned_by(wanted, api.heading()?);
                    let turn = (error * 0.8).clamp(-15.0, 15.0);
                    api.motors(30.0 - turn, 30.0 + turn)?;
                }
            }
            Phase::PastEdge { axis_deg, until_ms } => {
                api.motors(30.0, 30.0)?;
                if now >= until_ms || api.distance(0)? < 10.0 {
                    self.phase = Phase::IntoOpening { target_deg: axis_deg - 90.0 };
                }
            }
            Phase::IntoOpening { target_deg } => {
                let heading = api.heading()?;
                if turn_toward(api, heading, target_deg)? {
                    self.phase = Phase::Through { axis_deg: target_deg, until_ms: now + 2500 };
                }
            }
            Phase::Leave { until_ms } => {
                // Straight on over the tape until the line beyond it is under a sensor.
                api.motors(20.0, 20.0)?;
                let on_line = (0..5).map(|i| api.color(i)).collect::<Result<Vec<_>, _>>()?.contains(&"black");
                if now >= until_ms && (on_line || now >= until_ms + 1500) {
                    return Ok(ZoneStep::Out);
                }
            }
            Phase::Through { axis_deg, until_ms } => {
                api.motors(22.0, 22.0)?;
                let floor = [api.color(1)?, api.color(2)?, api.color(3)?];
                if floor.contains(&"black") {
                    self.phase = Phase::Leave { until_ms: now + 900 };
                } else if floor.contains(&"silver") || now >= until_ms || api.distance(0)? < 8.0 {
                    // Not the way out: back the way it came, and on along the wall.
                    self.phase = Phase::Turn { target_deg: axis_deg + 180.0 };
                }
            }
        }
        api.wait(10.0)?;
        Ok(ZoneStep::Busy)
    }
}
