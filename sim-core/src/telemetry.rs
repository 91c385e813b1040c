//! Telemetry: exact sensor readings and robot state for viewers and plots,
//! read without noise and without using robot time.

use crate::api::RobotApi;
use crate::data::kit::{RobotKit, SeekerBand, SensorKind, SensorMount};
use crate::geometry::Vec2;
use crate::physics::BodyPose;

/// One sensor's reading and where it is, for drawing.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorReading {
    /// The call a program would make, e.g. `light(0)`.
    pub call: String,
    /// The value as text, as `print` would show it.
    pub text: String,
    /// The value as a number, for plots (`None` for text-only readings such as colours, or no ball seen).
    pub value: Option<f64>,
    /// Whether this reading is ever a number (false for colours): what a plot can offer.
    pub numeric: bool,
    /// Where the sensor is, in field cm.
    pub position_cm: Vec2,
    /// Which way it looks, radians from +x (field frame).
    pub angle_rad: f32,
    /// Kind of sensor.
    pub kind: SensorKind,
}

/// A robot as a viewer sees it.
#[derive(Clone, Debug)]
pub struct RobotView {
    /// Slot name.
    pub slot: String,
    /// Its kit (for the body outline).
    pub kit: RobotKit,
    /// Centre in cm.
    pub position_cm: Vec2,
    /// Facing direction, radians from +x.
    pub angle_rad: f32,
    /// LED colour, if on.
    pub led: Option<String>,
    /// Motor rim speeds in cm/s.
    pub motor_speeds_cm_per_s: Vec<f32>,
    /// Every sensor's current reading.
    pub sensors: Vec<SensorReading>,
    /// `none`, `running`, `finished` or `error`.
    pub program: &'static str,
    /// On the field (false while a soccer referee has it off, waiting beside the field).
    pub in_play: bool,
    /// Its costume, if the scenario gives it one.
    pub costume: Option<crate::data::scenario::Costume>,
}

/// Reads every sensor in `mounts` (the kit's, in kit order) through the same code a program uses.
pub(crate) fn read_all(api: &mut RobotApi<'_>, mounts: &[SensorMount], pose: BodyPose) -> Vec<SensorReading> {
    let mut counts = [0i64; 9];
    let mut out = Vec::with_capacity(mounts.len() + 2);
    for mount in mounts {
        let slot = match mount.kind {
            SensorKind::Floor { .. } => 0,
            SensorKind::Distance { .. } => 1,
            SensorKind::Touch { .. } => 2,
            SensorKind::Compass => 3,
            SensorKind::Gyro => 4,
            SensorKind::Seeker { .. } => 5,
            SensorKind::Camera { .. } => 6,
            SensorKind::Tilt => 7,
            SensorKind::Gps => 8,
        };
        let i = counts[slot];
        counts[slot] += 1;
        let position_cm = pose.to_world(Vec2::new(mount.x_cm, mount.y_cm));
        let angle_rad = pose.angle_rad + mount.angle_deg.to_radians();
        let mut push = |call: String, text: String, value: Option<f64>| {
            let numeric = !matches!(mount.kind, SensorKind::Floor { .. }) || value.is_some();
            out.push(SensorReading { call, text, value, numeric, position_cm, angle_rad, kind: mount.kind.clone() });
        };
        match mount.kind {
            SensorKind::Floor { .. } => {
                let light = api.light(i).unwrap_or_default();
                push(format!("light({i})"), light.to_string(), Some(light as f64));
                let color = api.color(i).unwrap_or("other");
                push(format!("color({i})"), color.to_owned(), None);
            }
            SensorKind::Distance { .. } => {
                let d = api.distance(i).unwrap_or_default();
                push(format!("distance({i})"), format!("{d:.1}"), Some(d));
            }
            SensorKind::Touch { .. } => {
                let t = api.touch(i).unwrap_or_default();
                push(format!("touch({i})"), if t { "True" } else { "False" }.to_owned(), Some(f64::from(u8::from(t))));
            }
            SensorKind::Compass => {
                let h = api.heading().unwrap_or_default();
                push("heading()".to_owned(), format!("{h:.1}"), Some(h));
            }
            SensorKind::Gyro => {
                let g = api.gyro().unwrap_or_default();
                push("gyro()".to_owned(), format!("{g:.1}"), Some(g));
            }
            SensorKind::Gps => {
                let (x, y) = api.position().unwrap_or_default();
                push("position()".to_owned(), format!("({x:.1}, {y:.1})"), Some(x));
            }
            SensorKind::Tilt => {
                let tilt = api.tilt().unwrap_or_default();
                push("tilt()".to_owned(), format!("{tilt:.1}"), Some(tilt));
            }
            SensorKind::Seeker { band, .. } => {
                let mut seeker = |call: String, seen: Option<(f64, i64)>| match seen {
                    Some((direction, strength)) => push(call, format!("({direction:.1}, {strength})"), Some(direction)),
                    None => push(call, "None".to_owned(), None),
                };
                seeker("ball()".to_owned(), api.ball().unwrap_or_default());
                if band == SeekerBand::Visible {
                    // A light seeker also finds the goals' beacons (on a field that has them).
                    if api.soccer.is_some_and(|marks| marks.goal_beacons) {
                        for color in ["yellow", "blue"] {
                            seeker(format!("beacon(\"{color}\")"), api.beacon(color).unwrap_or_default());
                        }
                    }
                } else {
                    let pulses = api.ball_pulses().unwrap_or_default();
                    push("ball_pulses()".to_owned(), pulses.to_string(), Some(pulses as f64));
                }
            }
            SensorKind::Camera { .. } => {
                let text =
                    |seen: Option<(f64, f64)>| seen.map_or("None".to_owned(), |(a, d)| format!("({a:.1}, {d:.1})"));
                if api.evacuation.is_empty() {
                    let ball = api.camera_ball().unwrap_or_default();
                    push("camera_ball()".to_owned(), text(ball), ball.map(|(angle, _)| angle));
                    for color in ["yellow", "blue"] {
                        let goal = api.camera_goal(color).unwrap_or_default();
                        push(format!("camera_goal(\"{color}\")"), text(goal), goal.map(|(angle, _)| angle));
                    }
                } else {
                    // A Rescue Line zone: what the camera is for there.
                    let victim = api.camera_victim().unwrap_or_default();
                    let shown =
                        victim.map_or("None".to_owned(), |(a, d, kind)| format!("({a:.1}, {d:.1}, \"{kind}\")"));
                    push("camera_victim()".to_owned(), shown, victim.map(|(angle, _, _)| angle));
                    for color in ["green", "red"] {
                        let corner = api.camera_corner(color).unwrap_or_default();
                        push(format!("camera_corner(\"{color}\")"), text(corner), corner.map(|(angle, _)| angle));
                    }
                }
            }
        }
    }
    out
}
