//! The robot API: the one set of functions every brain (Python or built-in)
//! uses to sense and act, with the robot time each call costs.
//!
//! Student units: percent, cm, degrees (0 = straight ahead, positive = left /
//! counter-clockwise), milliseconds. The Python names and docs are in
//! `docs/robot-api.md`, generated from [`FUNCTIONS`].

use rapier2d::prelude::RigidBodyHandle;

use crate::data::arena::ColorName;
use crate::data::field::SoccerMarks;
use crate::data::kit::{SeekerBand, SensorKind};
use crate::data::scenario::{BallKind, SensorNoise};
use crate::events::{ConsoleLine, Event, EventKind};
use crate::floor::FloorMap;
use crate::geometry::{Vec2, compass_heading_deg, round1, wrap_180, wrap_pi};
use crate::physics::{Physics, Sight};
use crate::robot::Robot;

/// Robot time every API call costs, in µs (1 ms), except `wait(ms)` which costs `ms`.
pub const CALL_COST_US: u64 = 1_000;

/// The longest single `wait()`, in ms (one hour of robot time).
pub const MAX_WAIT_MS: f64 = 3_600_000.0;

/// One function of the student API, for documentation, completion and checks.
#[derive(Clone, Copy, Debug)]
pub struct ApiFunction {
    /// Python name.
    pub name: &'static str,
    /// Signature as students write it.
    pub signature: &'static str,
    /// What it returns, in student words.
    pub returns: &'static str,
    /// One-sentence description.
    pub doc: &'static str,
}

/// Every robot API function, in the order the docs list them.
pub const FUNCTIONS: &[ApiFunction] = &[
    ApiFunction {
        name: "motors",
        signature: "motors(left, right)",
        returns: "nothing",
        doc: "Sets the left and right motor power in percent (-100 to 100; negative = backwards). The motors keep running until you change them.",
    },
    ApiFunction {
        name: "drive",
        signature: "drive(direction_deg, speed, turn=0)",
        returns: "nothing",
        doc: "Omni-wheel robots: moves toward direction_deg (0 = ahead, 90 = left, -90 = right) at speed percent while turning at turn percent (positive = left). Differential robots accept direction 0 or 180 only.",
    },
    ApiFunction {
        name: "stop",
        signature: "stop()",
        returns: "nothing",
        doc: "Sets all motors to 0 (the robot brakes).",
    },
    ApiFunction {
        name: "wait",
        signature: "wait(ms)",
        returns: "nothing",
        doc: "Lets ms milliseconds of robot time pass; motors keep doing what they were told.",
    },
    ApiFunction {
        name: "time",
        signature: "time()",
        returns: "milliseconds (int)",
        doc: "Robot time since the start, in milliseconds.",
    },
    ApiFunction {
        name: "light",
        signature: "light(i=0)",
        returns: "0 (black) to 100 (white)",
        doc: "Reflected light seen by floor sensor i.",
    },
    ApiFunction {
        name: "color",
        signature: "color(i=0)",
        returns: "\"white\", \"black\", \"green\", \"silver\", \"red\", \"blue\", \"yellow\" or \"other\"",
        doc: "Colour seen by floor sensor i.",
    },
    ApiFunction {
        name: "distance",
        signature: "distance(i=0)",
        returns: "cm (float)",
        doc: "Distance from distance sensor i to the nearest obstacle; the sensor's range when nothing is in sight.",
    },
    ApiFunction {
        name: "heading",
        signature: "heading()",
        returns: "degrees, -180 to 180",
        doc: "Compass: 0 = facing north (up on the screen), positive = turned left (counter-clockwise). In soccer, 0 = facing the goal the robot attacks.",
    },
    ApiFunction {
        name: "position",
        signature: "position()",
        returns: "(x_cm, y_cm)",
        doc: "Position sensor (GPS, the Soccer Simulation league's robots): where the robot's centre is, in cm from the middle of the field, x towards where heading() reads 0 (in soccer, the goal the robot attacks), y to the left of it.",
    },
    ApiFunction {
        name: "gyro",
        signature: "gyro()",
        returns: "degrees per second",
        doc: "How fast the robot is turning; positive = turning left.",
    },
    ApiFunction {
        name: "tilt",
        signature: "tilt()",
        returns: "degrees, positive = nose up",
        doc: "Tilt sensor (accelerometer): how steeply the robot points up (positive) or down (negative), e.g. on a ramp, a speed bump or a seesaw; 0 on level floor.",
    },
    ApiFunction {
        name: "touch",
        signature: "touch(i=0)",
        returns: "True or False",
        doc: "Whether touch sensor i is pressed.",
    },
    ApiFunction {
        name: "encoder",
        signature: "encoder(i)",
        returns: "degrees (int)",
        doc: "How far wheel i has turned since the start (0 = left, 1 = right on differential robots).",
    },
    ApiFunction {
        name: "ball",
        signature: "ball()",
        returns: "(direction_deg, strength) or None",
        doc: "Ball seeker (IR, or a light seeker for a glowing ball): direction of the ball (0 = ahead, positive = left) and strength 0-100 (higher = closer); None when the ball is not seen.",
    },
    ApiFunction {
        name: "ball_pulses",
        signature: "ball_pulses()",
        returns: "0, 8, 12, 16 or 20 (int)",
        doc: "IR receiver: how many of the ball's 20 light pulses per cycle arrive — the ball flashes in steps of falling brightness, so the nearer it is, the more you count (20 close, 8 far, 0 not seen).",
    },
    ApiFunction {
        name: "beacon",
        signature: "beacon(color)",
        returns: "(direction_deg, strength) or None",
        doc: "Light seeker: direction (0 = ahead, positive = left) and strength 0-100 of the \"yellow\" or \"blue\" goal's light beacon, on a field with goal beacons; None when it is not seen.",
    },
    ApiFunction {
        name: "camera_ball",
        signature: "camera_ball()",
        returns: "(angle_deg, distance_cm) or None",
        doc: "Camera (Open league robots): where the orange ball is — angle from straight ahead (positive = left) and distance — or None when it is not in view.",
    },
    ApiFunction {
        name: "camera_goal",
        signature: "camera_goal(color)",
        returns: "(angle_deg, distance_cm) or None",
        doc: "Camera: where the \"yellow\" or \"blue\" goal's centre is — angle from straight ahead and distance — or None when it is not in view.",
    },
    ApiFunction {
        name: "camera_victim",
        signature: "camera_victim()",
        returns: "(angle_deg, distance_cm, \"live\" or \"dead\") or None",
        doc: "Camera: the nearest victim ball in view in a Rescue Line evacuation zone (silver = live, black = dead); None when none is in view.",
    },
    ApiFunction {
        name: "camera_corner",
        signature: "camera_corner(color)",
        returns: "(angle_deg, distance_cm) or None",
        doc: "Camera: the \"green\" (live victims) or \"red\" (dead victims) evacuation point in a corner of the zone; None when out of view.",
    },
    ApiFunction {
        name: "kick",
        signature: "kick()",
        returns: "nothing",
        doc: "Fires the kicker; a ball just in front of the robot flies forward. Needs a second to recharge.",
    },
    ApiFunction {
        name: "grab",
        signature: "grab()",
        returns: "True if it caught a victim",
        doc: "Gripper: closes on the nearest victim ball just in front of the robot and holds it. The robot holds one at a time.",
    },
    ApiFunction {
        name: "release",
        signature: "release()",
        returns: "True if it held one",
        doc: "Gripper: opens; the victim drops in front of the robot. Drop it on the matching evacuation point to rescue it.",
    },
    ApiFunction {
        name: "holding",
        signature: "holding()",
        returns: "\"live\", \"dead\" or None",
        doc: "Gripper: which victim it holds, None when empty.",
    },
    ApiFunction {
        name: "led",
        signature: "led(color)",
        returns: "nothing",
        doc: "Switches the LED to a colour name such as \"red\" or \"green\"; \"off\" switches it off.",
    },
    ApiFunction {
        name: "sound",
        signature: "sound(freq_hz, ms)",
        returns: "nothing",
        doc: "Plays a tone of freq_hz hertz for ms milliseconds (the program does not wait for it).",
    },
    ApiFunction {
        name: "send",
        signature: "send(message)",
        returns: "nothing",
        doc: "Team radio: sends a number or a short text (up to 40 characters) to your team-mates (in soccer, the robots of your team; elsewhere every other robot). It arrives within 10 ms.",
    },
    ApiFunction {
        name: "receive",
        signature: "receive()",
        returns: "a number, a text or None",
        doc: "Team radio: the newest message a team-mate sent since you last called receive(), or None when nothing new came.",
    },
    ApiFunction {
        name: "beat",
        signature: "beat()",
        returns: "a number",
        doc: "The music's beat now: 0 when the music starts, 4.5 half a beat after beat 4 (without music: a steady 120 beats per minute).",
    },
    ApiFunction {
        name: "bar",
        signature: "bar()",
        returns: "a whole number",
        doc: "The bar of the music now, counting from 1 (a bar is 4 beats in most songs, 3 in a waltz).",
    },
    ApiFunction {
        name: "bpm",
        signature: "bpm()",
        returns: "a number",
        doc: "The music's tempo now, in beats per minute.",
    },
    ApiFunction {
        name: "wait_beats",
        signature: "wait_beats(n)",
        returns: "nothing",
        doc: "Waits n beats of the music (n may be 0.5 for half a beat). The motors keep doing what they were told.",
    },
    ApiFunction {
        name: "wait_until_beat",
        signature: "wait_until_beat(n)",
        returns: "nothing",
        doc: "Waits until beat n of the music (4.5 = half a beat after beat 4); returns at once if it has passed.",
    },
    ApiFunction {
        name: "print",
        signature: "print(...)",
        returns: "nothing",
        doc: "Writes to the console, stamped with the robot time. Costs no robot time.",
    },
];

/// Why a robot API call could not be carried out.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ApiError {
    /// The kit does not have the sensor asked for.
    #[error("{}", missing_sensor_message(kit, sensor, *index, *count, function))]
    MissingSensor {
        /// Kit name.
        kit: String,
        /// Sensor label.
        sensor: &'static str,
        /// The number asked for.
        index: i64,
        /// How many the kit has.
        count: usize,
        /// The API function.
        function: &'static str,
    },
    /// Sideways driving on a differential robot.
    #[error(
        "{function}(): the '{kit}' robot has two wheels on one axle, so it can only drive straight (direction 0 or 180) and turn. Use motors(left, right) to steer, or an omni-wheel kit."
    )]
    NeedsOmni {
        /// Kit name.
        kit: String,
        /// The API function.
        function: &'static str,
    },
    /// A kick without a kicker.
    #[error("kick(): the '{kit}' robot has no kicker. Soccer kits such as 'omni-soccer' have one.")]
    NoKicker {
        /// Kit name.
        kit: String,
    },
    /// A gripper command without a gripper.
    #[error("grab() / release(): the '{kit}' robot has no gripper. The 'lego-rescue' kit has one.")]
    NoGripper {
        /// Kit name.
        kit: String,
    },
    /// A number outside what a function accepts.
    #[error("{function}(): {message}")]
    BadValue {
        /// The API function.
        function: &'static str,
        /// What is wrong.
        message: String,
    },
}

fn missing_sensor_message(kit: &str, sensor: &str, index: i64, count: usize, function: &str) -> String {
    match count {
        0 => format!("{function}(): the '{kit}' robot has no {sensor}. Pick a kit that has one, or remove this call."),
        1 => format!(
            "{function}({index}): the '{kit}' robot has only one {sensor}, number 0. Use {function}(0) or {function}()."
        ),
        n => format!("{function}({index}): the '{kit}' robot has {n} {sensor}s, numbered 0 to {}.", n - 1),
    }
}

/// A ball as sensors see it.
#[derive(Clone, Copy, Debug)]
pub struct BallInfo {
    /// Its rapier body.
    pub body: RigidBodyHandle,
    /// Diameter in cm.
    pub diameter_cm: f32,
    /// Which sensors see it.
    pub kind: BallKind,
}

/// What a seeker looks for.
#[derive(Clone, Copy)]
enum Seek {
    /// The ball of the seeker's own light (`ball()`): an IR ball for an IR seeker, a glowing one for a light seeker.
    Ball,
    /// The IR ball, with an IR seeker only (`ball_pulses()` counts its pulses).
    IrBall,
    /// A goal's beacon at this position (`None`: the field has none), with a light seeker only.
    Beacon(Option<[f32; 2]>),
}

/// The goal a student names: `"yellow"` or `"blue"`.
fn goal_colour(function: &'static str, color: &str) -> Result<ColorName, ApiError> {
    match color {
        "yellow" => Ok(ColorName::Yellow),
        "blue" => Ok(ColorName::Blue),
        other => Err(ApiError::BadValue {
            function,
            message: format!("the goals are \"yellow\" and \"blue\", not \"{other}\""),
        }),
    }
}

/// A ball or beacon the seeker sees.
#[derive(Clone, Copy, Debug)]
struct Sighting {
    distance_cm: f32,
    /// 0 = ahead of the robot, positive = left.
    direction_deg: f32,
    /// The seeker's range.
    range_cm: f32,
}

/// What a brain may touch while it runs: one robot, read-only views of the
/// world for its sensors, and the run's logs.
pub struct RobotApi<'a> {
    /// The robot being programmed.
    pub robot: &'a mut Robot,
    pub(crate) physics: &'a Physics,
    pub(crate) floor: &'a FloorMap,
    pub(crate) balls: &'a [BallInfo],
    /// The goals, on a soccer field (what `camera_goal` looks for).
    pub(crate) soccer: Option<&'a SoccerMarks>,
    /// Ramps, speed bumps and seesaws (what `tilt()` feels).
    pub(crate) inclines: &'a [crate::data::arena::Incline],
    /// The evacuation points of a Rescue Line course (what `camera_corner` looks for).
    pub(crate) evacuation: &'a [crate::rescue::zone::EvacuationTriangle],
    /// The music's beats (`beat()`, `wait_beats()`).
    pub(crate) song: &'a crate::data::music::Song,
    pub(crate) noise: &'a SensorNoise,
    pub(crate) events: &'a mut Vec<Event>,
    pub(crate) console: &'a mut Vec<ConsoleLine>,
}

impl RobotApi<'_> {
    /// The robot's clock, in µs.
    pub fn clock_us(&self) -> u64 {
        self.robot.clock_us
    }

    fn charge(&mut self) {
        self.robot.clock_us += CALL_COST_US;
        self.robot.api_calls += 1;
    }

    fn t_secs(&self) -> f64 {
        self.robot.clock_us as f64 / 1e6
    }

    fn pose(&self) -> crate::physics::BodyPose {
        self.physics.pose(self.robot.body)
    }

    fn mount(
        &self,
        function: &'static str,
        i: i64,
        label: &'static str,
        matches: impl Fn(&SensorKind) -> bool + Copy,
    ) -> Result<usize, ApiError> {
        usize::try_from(i).ok().and_then(|i| self.robot.sensor_index(i, matches)).ok_or_else(|| {
            ApiError::MissingSensor {
                kit: self.robot.kit.name.clone(),
                sensor: label,
                index: i,
                count: self.robot.sensor_count(matches),
                function,
            }
        })
    }

    /// `motors(left, right)`: motor power in percent.
    pub fn motors(&mut self, left_pct: f64, right_pct: f64) -> Result<(), ApiError> {
        self.charge();
        for (name, v) in [("left", left_pct), ("right", right_pct)] {
            if !v.is_finite() {
                return Err(ApiError::BadValue {
                    function: "motors",
                    message: format!("{name} power must be a number from -100 to 100, not {v}"),
                });
            }
        }
        self.robot.drive.set_tank(left_pct as f32, right_pct as f32);
        Ok(())
    }

    /// `drive(direction_deg, speed, turn)`.
    pub fn drive(&mut self, direction_deg: f64, speed_pct: f64, turn_pct: f64) -> Result<(), ApiError> {
        self.charge();
        if !(direction_deg.is_finite() && speed_pct.is_finite() && turn_pct.is_finite()) {
            return Err(ApiError::BadValue {
                function: "drive",
                message: "direction, speed and turn must be numbers".to_owned(),
            });
        }
        if self.robot.drive.is_omni() {
            self.robot.drive.set_omni(direction_deg as f32, speed_pct as f32, turn_pct as f32);
            return Ok(());
        }
        let direction = wrap_180(direction_deg as f32);
        let forward = if direction.abs() < 0.5 {
            speed_pct
        } else if direction.abs() > 179.5 {
            -speed_pct
        } else {
            return Err(ApiError::NeedsOmni { kit: self.robot.kit.name.clone(), function: "drive" });
        };
        self.robot.drive.set_tank((forward - turn_pct) as f32, (forward + turn_pct) as f32);
        Ok(())
    }

    /// `stop()`.
    pub fn stop(&mut self) {
        self.charge();
        self.robot.drive.stop();
    }

    /// `wait(ms)`: advances the robot clock by `ms` (rounded to whole µs).
    pub fn wait(&mut self, ms: f64) -> Result<(), ApiError> {
        if !ms.is_finite() || ms < 0.0 {
            self.charge();
            return Err(ApiError::BadValue {
                function: "wait",
                message: format!("the time must be 0 or more milliseconds, not {ms}"),
            });
        }
        let us = (ms.min(MAX_WAIT_MS) * 1000.0).round() as u64;
        self.robot.api_calls += 1;
        // A zero wait still costs one call, so `while True: wait(0)` moves time on.
        self.robot.clock_us += us.max(CALL_COST_US);
        Ok(())
    }

    /// `time()`: robot time in ms.
    pub fn time_ms(&mut self) -> i64 {
        let now = self.robot.clock_us / 1000;
        self.charge();
        i64::try_from(now).unwrap_or(i64::MAX)
    }

    /// `light(i)`: reflected light 0–100 of floor sensor `i`.
    pub fn light(&mut self, i: i64) -> Result<i64, ApiError> {
        self.charge();
        let index = self.mount("light", i, "floor light/colour sensor", |k| matches!(k, SensorKind::Floor { .. }))?;
        let mount = &self.robot.kit.sensors[index];
        let SensorKind::Floor { spot_radius_cm } = mount.kind else {
            return Ok(0);
        };
        let centre = self.pose().to_world(Vec2::new(mount.x_cm, mount.y_cm));
        // Average the spot: the centre and six points on its rim, so a sensor
        // half over a line edge reads a value between black and white.
        let mut sum = self.floor.paint_at(centre).reflectance();
        for k in 0..6 {
            let offset = Vec2::from_angle(k as f32 * std::f32::consts::FRAC_PI_3) * spot_radius_cm;
            sum += self.floor.paint_at(centre + offset).reflectance();
        }
        let reading = self.robot.noise.perturb(sum / 7.0, self.noise.light);
        Ok(libm::roundf(reading.clamp(0.0, 100.0)) as i64)
    }

    /// `color(i)`: colour name under floor sensor `i`.
    pub fn color(&mut self, i: i64) -> Result<&'static str, ApiError> {
        self.charge();
        let index = self.mount("color", i, "floor light/colour sensor", |k| matches!(k, SensorKind::Floor { .. }))?;
        let mount = &self.robot.kit.sensors[index];
        let centre = self.pose().to_world(Vec2::new(mount.x_cm, mount.y_cm));
        Ok(self.floor.paint_at(centre).color.as_str())
    }

    /// `distance(i)`: cm to the nearest obstacle in front of distance sensor `i`.
    pub fn distance(&mut self, i: i64) -> Result<f64, ApiError> {
        self.charge();
        let index = self.mount("distance", i, "distance sensor", |k| matches!(k, SensorKind::Distance { .. }))?;
        let mount = &self.robot.kit.sensors[index];
        let SensorKind::Distance { range_cm } = mount.kind else {
            return Ok(0.0);
        };
        let pose = self.pose();
        let origin = pose.to_world(Vec2::new(mount.x_cm, mount.y_cm));
        let angle = pose.angle_rad + mount.angle_deg.to_radians();
        let hit_cm = self
            .physics
            .cast_ray(origin, angle, range_cm, self.robot.body, Sight::Everything)
            .map_or(range_cm, |(_, d)| d);
        let reading = self.robot.noise.perturb(hit_cm, self.noise.distance_cm);
        let reading = f64::from(round1(reading.clamp(0.0, range_cm)));
        self.notice();
        Ok(reading)
    }

    /// Marks the moment the program read a distance sensor or bumper (see `Robot::last_sensor_read_us`).
    fn notice(&mut self) {
        self.robot.last_sensor_read_us = Some(self.robot.clock_us);
    }

    /// `heading()`: compass degrees, 0 = north, positive = left.
    pub fn heading(&mut self) -> Result<f64, ApiError> {
        self.charge();
        self.mount("heading", 0, "compass", |k| matches!(k, SensorKind::Compass))?;
        let heading = wrap_180(compass_heading_deg(self.pose().angle_rad) - self.robot.compass_zero_deg);
        let reading = self.robot.noise.perturb(heading, self.noise.heading_deg);
        Ok(f64::from(round1(wrap_180(reading))))
    }

    /// `position()`: the robot's centre in cm from the middle of the field, x towards where the compass reads 0
    /// (the goal it attacks, in soccer), y to the left of that; with the scenario's distance noise.
    pub fn position(&mut self) -> Result<(f64, f64), ApiError> {
        self.charge();
        self.mount("position", 0, "position sensor (GPS)", |k| matches!(k, SensorKind::Gps))?;
        let p = self.pose().position_cm;
        // Compass 0 points this way (radians counter-clockwise from +x): compass degrees are from north.
        let zero = (self.robot.compass_zero_deg + 90.0).to_radians();
        let (sin, cos) = (libm::sinf(zero), libm::cosf(zero));
        let (x, y) = (p.x * cos + p.y * sin, -p.x * sin + p.y * cos);
        let x = self.robot.noise.perturb(x, self.noise.distance_cm);
        let y = self.robot.noise.perturb(y, self.noise.distance_cm);
        Ok((f64::from(round1(x)), f64::from(round1(y))))
    }

    /// `gyro()`: turn rate in degrees per second, positive = left.
    pub fn gyro(&mut self) -> Result<f64, ApiError> {
        self.charge();
        self.mount("gyro", 0, "gyro", |k| matches!(k, SensorKind::Gyro))?;
        let (_, omega) = self.physics.velocity(self.robot.body);
        let reading = self.robot.noise.perturb(omega.to_degrees(), self.noise.gyro_deg_per_s);
        Ok(f64::from(round1(reading)))
    }

    /// `tilt()`: how steeply the robot points up (+) or down (−), in degrees, one decimal.
    pub fn tilt(&mut self) -> Result<f64, ApiError> {
        self.charge();
        self.mount("tilt", 0, "tilt sensor", |k| matches!(k, SensorKind::Tilt))?;
        let pose = self.pose();
        let frozen = self.robot.frozen_sensors.contains(&crate::data::scenario::FrozenSensor::Tilt);
        let slope = if frozen { None } else { crate::incline::slope_at(self.inclines, pose.position_cm) };
        let pitch = slope.map_or(0.0, |s| s.pitch_deg(pose.angle_rad));
        let noisy = self.robot.noise.perturb(pitch, self.noise.heading_deg);
        Ok(f64::from(round1(noisy)))
    }

    /// `touch(i)`: whether touch sensor `i` is pressed.
    pub fn touch(&mut self, i: i64) -> Result<bool, ApiError> {
        self.charge();
        let index = self.mount("touch", i, "touch sensor", |k| matches!(k, SensorKind::Touch { .. }))?;
        let mount = &self.robot.kit.sensors[index];
        let SensorKind::Touch { reach_cm } = mount.kind else {
            return Ok(false);
        };
        let pose = self.pose();
        let angle = pose.angle_rad + mount.angle_deg.to_radians();
        // Three feelers across a 3 cm wide bumper plate.
        let pressed = [-1.5f32, 0.0, 1.5].iter().any(|side| {
            let local = Vec2::new(mount.x_cm, mount.y_cm)
                + Vec2::from_angle(mount.angle_deg.to_radians() + std::f32::consts::FRAC_PI_2) * *side;
            self.physics.cast_ray(pose.to_world(local), angle, reach_cm, self.robot.body, Sight::Everything).is_some()
        });
        self.notice();
        Ok(pressed)
    }

    /// `encoder(i)`: degrees wheel `i` has turned.
    pub fn encoder(&mut self, i: i64) -> Result<i64, ApiError> {
        self.charge();
        let degrees = usize::try_from(i).ok().and_then(|i| self.robot.drive.encoder_deg(i));
        degrees.map(|d| libm::round(d) as i64).ok_or_else(|| ApiError::MissingSensor {
            kit: self.robot.kit.name.clone(),
            sensor: "wheel encoder",
            index: i,
            count: self.robot.drive.wheel_count(),
            function: "encoder",
        })
    }

    /// `ball()`: `(direction_deg, strength)` of the nearest visible ball.
    pub fn ball(&mut self) -> Result<Option<(f64, i64)>, ApiError> {
        Ok(self.nearest_light("ball", Seek::Ball)?.map(|seen| self.seeker_reading(seen)))
    }

    /// A seeker's `(direction_deg, strength)` with the scenario's noise. The seeker measures the light's
    /// amplitude, which falls off roughly with the square of the distance, reaching 0 at the range: 100 touching,
    /// about 50 at 40 cm, about 13 at 1 m.
    fn seeker_reading(&mut self, seen: Sighting) -> (f64, i64) {
        let direction = wrap_180(self.robot.noise.perturb(seen.direction_deg, self.noise.ball_direction_deg));
        let falloff = seen.distance_cm / 50.0;
        let strength = 100.0 * (1.0 - seen.distance_cm / seen.range_cm) / (1.0 + falloff * falloff);
        (f64::from(round1(direction)), libm::roundf(strength.clamp(0.0, 100.0)) as i64)
    }

    /// `beacon(color)`: `(direction_deg, strength)` of the `yellow` or `blue` goal's light beacon, seen by a light
    /// seeker; `None` when it is out of range or hidden (or the field has no beacons).
    pub fn beacon(&mut self, color: &str) -> Result<Option<(f64, i64)>, ApiError> {
        let goal = goal_colour("beacon", color).inspect_err(|_| self.charge())?;
        let beacon = self.soccer.and_then(|marks| marks.beacon_cm(goal));
        Ok(self.nearest_light("beacon", Seek::Beacon(beacon))?.map(|seen| self.seeker_reading(seen)))
    }

    /// `ball_pulses()`: how many of the ball's 20 carrier pulses per cycle reach the sensor (0, 8, 12, 16 or 20).
    ///
    /// The RCJ pulsed ball's stepped waveform: 8 pulses at full intensity, then 4 each at 1/4, 1/16 and 1/64.
    /// Light falls with the square of the distance, so a step 4 times weaker reaches half as far: within the
    /// seeker's range the 8 full pulses arrive, within half of it 12, a quarter 16, an eighth all 20. This is
    /// what a simple IR receiver (TSOP) sees: a stepped, rough distance.
    pub fn ball_pulses(&mut self) -> Result<i64, ApiError> {
        Ok(self.nearest_light("ball_pulses", Seek::IrBall)?.map_or(0, |seen| {
            let reach = seen.distance_cm / seen.range_cm;
            [(0.125, 20), (0.25, 16), (0.5, 12), (1.0, 8)].into_iter().find(|(r, _)| reach <= *r).map_or(0, |(_, n)| n)
        }))
    }

    /// The nearest light the seeker sees (in range, not hidden by a robot or a wall) of those `seek` asks for.
    fn nearest_light(&mut self, function: &'static str, seek: Seek) -> Result<Option<Sighting>, ApiError> {
        self.charge();
        let index = match seek {
            Seek::Ball => self.mount(function, 0, "ball seeker", |k| matches!(k, SensorKind::Seeker { .. }))?,
            Seek::IrBall => self.mount(function, 0, "IR ball seeker", |k| {
                matches!(k, SensorKind::Seeker { band: SeekerBand::Infrared, .. })
            })?,
            Seek::Beacon(_) => self.mount(function, 0, "light seeker", |k| {
                matches!(k, SensorKind::Seeker { band: SeekerBand::Visible, .. })
            })?,
        };
        let mount = &self.robot.kit.sensors[index];
        let SensorKind::Seeker { range_cm, band } = mount.kind else {
            return Ok(None);
        };
        let pose = self.pose();
        let eye = pose.to_world(Vec2::new(mount.x_cm, mount.y_cm));
        let sees = match band {
            SeekerBand::Infrared => BallKind::Ir,
            SeekerBand::Visible => BallKind::Light,
        };
        // What shines: the balls of the seeker's light (with their bodies and sizes), or the one beacon.
        let lights: Vec<(Vec2, Option<RigidBodyHandle>, f32)> = match seek {
            Seek::Beacon(at) => at.map(|[x, y]| (Vec2::new(x, y), None, 0.0)).into_iter().collect(),
            Seek::Ball | Seek::IrBall => self
                .balls
                .iter()
                .filter(|b| b.kind == sees)
                .map(|b| (self.physics.pose(b.body).position_cm, Some(b.body), b.diameter_cm))
                .collect(),
        };
        let mut best: Option<Sighting> = None;
        for (centre, body, diameter_cm) in lights {
            let to_light = centre - eye;
            let distance = to_light.length();
            if distance > range_cm {
                continue;
            }
            // The light is blocked by other robots and walls in the way (a beacon: by anything before it).
            let visible = match self.physics.cast_ray(
                eye,
                to_light.angle(),
                distance + diameter_cm,
                self.robot.body,
                Sight::UnderCrossbars,
            ) {
                None => true,
                Some((hit, at)) => (body.is_some() && hit == body) || (body.is_none() && at >= distance - 1.0),
            };
            if visible && best.is_none_or(|b| distance < b.distance_cm) {
                let direction_deg = wrap_180((to_light.angle() - pose.angle_rad).to_degrees());
                best = Some(Sighting { distance_cm: distance, direction_deg, range_cm });
            }
        }
        Ok(best)
    }

    /// `camera_ball()`: angle (degrees, 0 = straight ahead of the robot, positive = left) and distance (cm)
    /// of the nearest orange ball the camera sees, or `None`.
    pub fn camera_ball(&mut self) -> Result<Option<(f64, f64)>, ApiError> {
        self.charge();
        let Some((eye, look, fov, range)) = self.camera("camera_ball")? else { return Ok(None) };
        let mut best: Option<(f32, f32)> = None;
        for ball in self.balls.iter().filter(|b| b.kind == BallKind::Orange) {
            let centre = self.physics.pose(ball.body).position_cm;
            let Some(angle) = self.in_view(eye, look, fov, range, centre, Some(ball.body), 0.0) else { continue };
            let distance = (centre - eye).length();
            if best.is_none_or(|(d, _)| distance < d) {
                best = Some((distance, angle));
            }
        }
        Ok(best.map(|(distance, angle)| self.camera_reading(angle, distance)))
    }

    /// `camera_goal(color)`: angle and distance of the `yellow` or `blue` goal's centre, or `None` when it is
    /// out of view (or this is not a soccer field).
    pub fn camera_goal(&mut self, color: &str) -> Result<Option<(f64, f64)>, ApiError> {
        self.charge();
        let side = if goal_colour("camera_goal", color)? == ColorName::Yellow { -1.0 } else { 1.0 };
        let Some((eye, look, fov, range)) = self.camera("camera_goal")? else { return Ok(None) };
        let Some(marks) = self.soccer else { return Ok(None) };
        let goal = Vec2::new(side * (marks.half_playing_cm[0] + marks.goal_depth_cm / 2.0), 0.0);
        // The goal itself stops the sight line: it counts as seen when nothing else is closer than its mouth.
        let slack = marks.goal_depth_cm / 2.0 + 2.0;
        let Some(angle) = self.in_view(eye, look, fov, range, goal, None, slack) else { return Ok(None) };
        Ok(Some(self.camera_reading(angle, (goal - eye).length())))
    }

    /// `camera_victim()`: angle, distance and kind (`"live"` or `"dead"`) of the nearest victim ball in view, or
    /// `None` when no victim is in view.
    pub fn camera_victim(&mut self) -> Result<Option<(f64, f64, &'static str)>, ApiError> {
        self.charge();
        let Some((eye, look, fov, range)) = self.camera("camera_victim")? else { return Ok(None) };
        let mut best: Option<(f32, f32, &'static str)> = None;
        for ball in self.balls.iter().filter(|b| self.physics.is_in_play(b.body)) {
            let Some(kind) = ball.kind.victim_name() else { continue };
            let centre = self.physics.pose(ball.body).position_cm;
            let Some(angle) = self.in_view(eye, look, fov, range, centre, Some(ball.body), 0.0) else { continue };
            let distance = (centre - eye).length();
            if best.is_none_or(|(d, _, _)| distance < d) {
                best = Some((distance, angle, kind));
            }
        }
        Ok(best.map(|(distance, angle, kind)| {
            let (angle, distance) = self.camera_reading(angle, distance);
            (angle, distance, kind)
        }))
    }

    /// `camera_corner(color)`: angle and distance of the `green` or `red` evacuation point's centre, or `None`
    /// when it is out of view (or the course has no evacuation zone).
    pub fn camera_corner(&mut self, color: &str) -> Result<Option<(f64, f64)>, ApiError> {
        self.charge();
        let wanted = match color {
            "green" => crate::data::course::EvacuationPoint::Green,
            "red" => crate::data::course::EvacuationPoint::Red,
            other => {
                return Err(ApiError::BadValue {
                    function: "camera_corner",
                    message: format!("the evacuation points are \"green\" and \"red\", not \"{other}\""),
                });
            }
        };
        let Some((eye, look, fov, range)) = self.camera("camera_corner")? else { return Ok(None) };
        let Some(point) = self.evacuation.iter().find(|p| p.colour == wanted) else { return Ok(None) };
        let centre = point.centre();
        // The point lies on the floor in a corner: seen when no wall or robot is nearer than its middle.
        let Some(angle) = self.in_view(eye, look, fov, range, centre, None, 8.0) else { return Ok(None) };
        Ok(Some(self.camera_reading(angle, (centre - eye).length())))
    }

    /// The camera's eye, look direction (rad), field of view (rad) and range, if the kit has a camera.
    fn camera(&self, function: &'static str) -> Result<Option<(Vec2, f32, f32, f32)>, ApiError> {
        let index = self.mount(function, 0, "camera", |k| matches!(k, SensorKind::Camera { .. }))?;
        let mount = &self.robot.kit.sensors[index];
        let SensorKind::Camera { fov_deg, range_cm } = mount.kind else { return Ok(None) };
        let pose = self.pose();
        let eye = pose.to_world(Vec2::new(mount.x_cm, mount.y_cm));
        Ok(Some((eye, pose.angle_rad + mount.angle_deg.to_radians(), fov_deg.to_radians(), range_cm)))
    }

    /// The angle (degrees from the robot's front) of `target` if the camera sees it: in range, inside the field
    /// of view and not hidden; a sight line may end up to `slack_cm` short of the target (a goal's own walls).
    #[allow(clippy::too_many_arguments)]
    fn in_view(
        &self,
        eye: Vec2,
        look_rad: f32,
        fov_rad: f32,
        range_cm: f32,
        target: Vec2,
        target_body: Option<RigidBodyHandle>,
        slack_cm: f32,
    ) -> Option<f32> {
        let to = target - eye;
        let distance = to.length();
        if distance > range_cm || wrap_pi(to.angle() - look_rad).abs() > fov_rad / 2.0 + 1e-4 {
            return None;
        }
        let sight = if target_body.is_some() { Sight::UnderCrossbars } else { Sight::OverBalls };
        let hit = self.physics.cast_ray(eye, to.angle(), distance + 1.0, self.robot.body, sight);
        let visible =
            hit.is_none_or(|(body, d)| (target_body.is_some() && body == target_body) || d >= distance - slack_cm);
        visible.then(|| wrap_180((to.angle() - self.pose().angle_rad).to_degrees()))
    }

    /// A camera reading with the scenario's noise: `(angle_deg, distance_cm)`, one decimal.
    fn camera_reading(&mut self, angle_deg: f32, distance_cm: f32) -> (f64, f64) {
        let angle = wrap_180(self.robot.noise.perturb(angle_deg, self.noise.ball_direction_deg));
        let distance = self.robot.noise.perturb(distance_cm, self.noise.distance_cm).max(0.0);
        (f64::from(round1(angle)), f64::from(round1(distance)))
    }

    /// `kick()`: fires the kicker at the next physics step.
    pub fn kick(&mut self) -> Result<(), ApiError> {
        self.charge();
        let Some(kicker) = &self.robot.kit.kicker else {
            return Err(ApiError::NoKicker { kit: self.robot.kit.name.clone() });
        };
        let ready =
            self.robot.last_kick_us.is_none_or(|t| self.robot.clock_us >= t + u64::from(kicker.reload_ms) * 1000);
        if ready {
            self.robot.kick_requested = true;
            self.robot.last_kick_us = Some(self.robot.clock_us);
        }
        Ok(())
    }

    /// `grab()`: closes the gripper on the nearest victim ball in front of the robot (caught at the next physics
    /// step); returns whether there was one in reach. A robot holds one ball at a time.
    pub fn grab(&mut self) -> Result<bool, ApiError> {
        self.charge();
        let Some(gripper) = &self.robot.kit.gripper else {
            return Err(ApiError::NoGripper { kit: self.robot.kit.name.clone() });
        };
        if self.robot.holding.is_some() {
            return Ok(false);
        }
        let (pose, front) = (self.pose(), self.robot.kit.body.front_cm());
        let reach = gripper.reach_cm;
        let caught = self
            .balls
            .iter()
            .enumerate()
            .filter(|(_, b)| b.kind.victim_name().is_some() && self.physics.is_in_play(b.body))
            .filter_map(|(i, b)| {
                let local = pose.to_local(self.physics.pose(b.body).position_cm);
                let gap = local.x - b.diameter_cm / 2.0 - front;
                (local.x > 0.0 && gap <= reach && local.y.abs() <= 4.0).then_some((i, gap))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i);
        if caught.is_some() {
            self.robot.grip_request = Some(caught);
        }
        Ok(caught.is_some())
    }

    /// `release()`: opens the gripper; the ball it held drops in front of the robot. Returns whether it held one.
    pub fn release(&mut self) -> Result<bool, ApiError> {
        self.charge();
        if self.robot.kit.gripper.is_none() {
            return Err(ApiError::NoGripper { kit: self.robot.kit.name.clone() });
        }
        let held = self.robot.holding.is_some() || matches!(self.robot.grip_request, Some(Some(_)));
        self.robot.grip_request = Some(None);
        Ok(held)
    }

    /// `holding()`: `"live"` or `"dead"` for the victim the gripper holds, `None` when empty.
    pub fn holding(&mut self) -> Result<Option<&'static str>, ApiError> {
        self.charge();
        let held = match self.robot.grip_request {
            Some(request) => request,
            None => self.robot.holding,
        };
        Ok(held.and_then(|i| self.balls.get(i)).and_then(|b| b.kind.victim_name()))
    }

    /// `led(color)`: sets the LED; `"off"` switches it off.
    pub fn led(&mut self, color: &str) -> Result<(), ApiError> {
        self.charge();
        let color = color.trim().to_lowercase();
        if color.is_empty() || color.len() > 20 {
            return Err(ApiError::BadValue {
                function: "led",
                message: "give a colour name such as \"red\", or \"off\"".to_owned(),
            });
        }
        let new = (color != "off").then_some(color.clone());
        if new != self.robot.led {
            self.robot.led = new;
            let event = Event { t_secs: self.t_secs(), kind: EventKind::Led { slot: self.robot.slot.clone(), color } };
            self.events.push(event);
        }
        Ok(())
    }

    /// `sound(freq_hz, ms)`: plays a tone (an event; the program does not wait).
    pub fn sound(&mut self, freq_hz: f64, ms: f64) -> Result<(), ApiError> {
        self.charge();
        if !(20.0..=20_000.0).contains(&freq_hz) || !(0.0..=60_000.0).contains(&ms) {
            return Err(ApiError::BadValue {
                function: "sound",
                message: "the pitch must be 20 to 20000 Hz and the length 0 to 60000 ms".to_owned(),
            });
        }
        let event = Event {
            t_secs: self.t_secs(),
            kind: EventKind::Sound { slot: self.robot.slot.clone(), freq_hz: freq_hz as f32, duration_ms: ms as f32 },
        };
        self.events.push(event);
        Ok(())
    }

    /// `send(message)`: broadcasts `message` to the team-mates (see [`crate::radio`]).
    pub fn send(&mut self, message: crate::radio::RadioMessage) -> Result<(), ApiError> {
        self.charge();
        if let crate::radio::RadioMessage::Text(text) = &message
            && text.chars().count() > crate::radio::MAX_TEXT_CHARS
        {
            return Err(ApiError::BadValue {
                function: "send",
                message: format!(
                    "a message may be at most {} characters long; send a number or a short word such as \"attack\"",
                    crate::radio::MAX_TEXT_CHARS
                ),
            });
        }
        if let crate::radio::RadioMessage::Float(value) = message
            && !value.is_finite()
        {
            return Err(ApiError::BadValue {
                function: "send",
                message: "send a real number, not nan or inf".to_owned(),
            });
        }
        self.robot.radio_sent = Some(message);
        Ok(())
    }

    /// `receive()`: the newest unread message from a team-mate, if any.
    pub fn receive(&mut self) -> Option<crate::radio::RadioMessage> {
        self.charge();
        self.robot.radio_inbox.take()
    }

    /// `beat()`: the music's beat at the robot's time.
    pub fn beat(&mut self) -> f64 {
        let beat = self.song.beat_at(self.t_secs());
        self.charge();
        (beat * 1000.0).round() / 1000.0
    }

    /// `bar()`: the bar at the robot's time, from 1.
    pub fn bar(&mut self) -> i64 {
        let bar = self.song.bar_at(self.t_secs());
        self.charge();
        bar
    }

    /// `bpm()`: the tempo at the robot's time.
    pub fn bpm(&mut self) -> f64 {
        let bpm = self.song.bpm_at(self.t_secs());
        self.charge();
        bpm
    }

    /// `wait_beats(n)`: waits `n` beats from now, following tempo changes.
    pub fn wait_beats(&mut self, n: f64) -> Result<(), ApiError> {
        if !n.is_finite() || n < 0.0 {
            self.charge();
            return Err(ApiError::BadValue {
                function: "wait_beats",
                message: format!("give a number of beats, 0 or more (0.5 = half a beat), not {n}"),
            });
        }
        let until = self.song.secs_at(self.song.beat_at(self.t_secs()) + n);
        self.wait_until_secs(until);
        Ok(())
    }

    /// `wait_until_beat(n)`: waits until beat `n`.
    pub fn wait_until_beat(&mut self, n: f64) -> Result<(), ApiError> {
        if !n.is_finite() {
            self.charge();
            return Err(ApiError::BadValue {
                function: "wait_until_beat",
                message: format!("give a beat number, not {n}"),
            });
        }
        let until = self.song.secs_at(n);
        self.wait_until_secs(until);
        Ok(())
    }

    /// Advances the clock to `secs` (at least by one call's cost), as `wait` does.
    fn wait_until_secs(&mut self, secs: f64) {
        let now = self.robot.clock_us;
        let until = (secs.min(MAX_WAIT_MS / 1000.0) * 1e6).round().max(0.0) as u64;
        self.robot.api_calls += 1;
        self.robot.clock_us = until.max(now + CALL_COST_US);
    }

    /// `print(...)`: one console line, stamped with the robot time.
    pub fn print(&mut self, text: String) {
        let line = ConsoleLine { slot: self.robot.slot.clone(), t_secs: self.t_secs(), text };
        self.console.push(line);
    }
}
