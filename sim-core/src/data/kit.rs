//! Robot kits: the body, drive, kicker and sensors of a robot, as data.
//!
//! Kits live in `assets/robots/*.json`. All lengths are in centimetres and all
//! angles in degrees, in the **robot frame**: `x` points forward, `y` to the
//! robot's left, angles count counter-clockwise from straight ahead.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A robot kit: everything about a robot except its program.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotKit {
    /// Short machine name, e.g. `lego-small`.
    pub name: String,
    /// One line saying what the kit is like.
    pub description: String,
    /// Outline of the chassis seen from above.
    pub body: BodyShape,
    /// Total mass in grams.
    pub mass_g: f32,
    /// Tyre–floor friction coefficient (0.1 slippery … 1.5 sticky rubber).
    #[serde(default = "default_traction")]
    pub traction: f32,
    /// How the wheels are arranged and how fast the motors are.
    pub drive: Drive,
    /// An optional solenoid kicker at the front of the robot.
    #[serde(default)]
    pub kicker: Option<Kicker>,
    /// An optional gripper at the front that picks up a victim ball (`grab()`, `release()`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<Gripper>,
    /// The sensors, in the order the robot API numbers them per kind.
    #[serde(default)]
    pub sensors: Vec<SensorMount>,
}

fn default_traction() -> f32 {
    0.8
}

/// The chassis outline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum BodyShape {
    /// A rectangle centred on the robot origin.
    Box {
        /// Front-to-back length in cm.
        length_cm: f32,
        /// Side-to-side width in cm.
        width_cm: f32,
    },
    /// A cylinder (a disc from above) centred on the robot origin.
    Circle {
        /// Diameter in cm.
        diameter_cm: f32,
    },
}

impl BodyShape {
    /// Diameter of the smallest circle around the robot origin that holds the body, in cm.
    pub fn enclosing_diameter_cm(&self) -> f32 {
        match *self {
            Self::Box { length_cm, width_cm } => libm::hypotf(length_cm, width_cm),
            Self::Circle { diameter_cm } => diameter_cm,
        }
    }

    /// How far the body reaches forward of the robot origin, in cm.
    pub fn front_cm(&self) -> f32 {
        match *self {
            Self::Box { length_cm, .. } => length_cm / 2.0,
            Self::Circle { diameter_cm } => diameter_cm / 2.0,
        }
    }
}

/// The drive train.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Drive {
    /// Two driven wheels on one axle (plus casters): `motors(left, right)`.
    Differential {
        /// Distance between the two wheels' contact points, in cm.
        track_width_cm: f32,
        /// Wheel diameter in cm (sets encoder degrees per cm).
        wheel_diameter_cm: f32,
        /// Motor limits.
        #[serde(flatten)]
        motor: MotorLimits,
    },
    /// Omni wheels around the body: `drive(direction, speed, turn)` moves in any direction.
    Omni {
        /// Where each wheel sits, as an angle around the centre (0 = front, 90 = left).
        wheel_angles_deg: Vec<f32>,
        /// Distance from the robot centre to each wheel, in cm.
        base_radius_cm: f32,
        /// Wheel diameter in cm.
        wheel_diameter_cm: f32,
        /// Motor limits.
        #[serde(flatten)]
        motor: MotorLimits,
    },
}

impl Drive {
    /// The motor limits, whatever the wheel layout.
    pub fn motor(&self) -> &MotorLimits {
        match self {
            Self::Differential { motor, .. } | Self::Omni { motor, .. } => motor,
        }
    }

    /// The motor limits, to change them (a lesson's "tired batteries" condition).
    pub fn motor_mut(&mut self) -> &mut MotorLimits {
        match self {
            Self::Differential { motor, .. } | Self::Omni { motor, .. } => motor,
        }
    }

    /// Wheel diameter in cm.
    pub fn wheel_diameter_cm(&self) -> f32 {
        match *self {
            Self::Differential { wheel_diameter_cm, .. } | Self::Omni { wheel_diameter_cm, .. } => wheel_diameter_cm,
        }
    }
}

/// Speed and acceleration limits of the drive motors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MotorLimits {
    /// Wheel rim speed at 100 % power, in cm/s.
    pub max_wheel_speed_cm_per_s: f32,
    /// How quickly a wheel can change speed, in cm/s².
    pub max_wheel_accel_cm_per_s2: f32,
    /// Plain DC motors without speed control: the force all drive motors together push with when stalled, in
    /// newtons, at full battery. Such motors slow under load: climbing a slope takes `weight · sin(slope) ÷
    /// stall push` of the top speed off (a robot driving slower than that stalls), and driving down adds as much.
    /// Left out, the motors hold their speed as LEGO's speed-controlled motors do, losing a little only at the top
    /// of their power (see `docs/RESCUE.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stall_push_n: Option<f32>,
}

/// A kicker that pushes the ball away from the front of the robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Kicker {
    /// Ball speed right after a kick, in cm/s.
    pub ball_speed_cm_per_s: f32,
    /// How far in front of the body the ball may be and still be kicked, in cm.
    pub reach_cm: f32,
    /// Time the kicker needs to recharge, in ms.
    pub reload_ms: u32,
}

/// A gripper that holds one ball in front of the robot (Rescue Line victims).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Gripper {
    /// How far in front of the body a ball may be and still be caught, in cm.
    pub reach_cm: f32,
}

/// A sensor and where it is mounted on the robot (read and written as a [`SensorSpec`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(from = "SensorSpec", into = "SensorSpec")]
pub struct SensorMount {
    /// What the sensor measures, with its own settings.
    pub kind: SensorKind,
    /// Mounting position forward of the robot centre, in cm.
    pub x_cm: f32,
    /// Mounting position left of the robot centre, in cm.
    pub y_cm: f32,
    /// Direction the sensor faces, in degrees (0 = forward, 90 = left).
    pub angle_deg: f32,
}

/// A sensor as written in a kit file: its kind, settings and mounting pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SensorSpec {
    /// Downward light/colour sensor: `light(i)` (0–100 reflected light) and `color(i)`.
    Floor {
        /// Position forward of the robot centre, in cm.
        #[serde(default)]
        x_cm: f32,
        /// Position left of the robot centre, in cm.
        #[serde(default)]
        y_cm: f32,
        /// Radius of the spot the sensor averages over, in cm.
        #[serde(default = "default_spot_cm")]
        spot_radius_cm: f32,
    },
    /// Ultrasonic / laser range finder: `distance(i)` in cm.
    Distance {
        /// Position forward of the robot centre, in cm.
        #[serde(default)]
        x_cm: f32,
        /// Position left of the robot centre, in cm.
        #[serde(default)]
        y_cm: f32,
        /// Direction it faces, in degrees (0 = forward, 90 = left).
        #[serde(default)]
        angle_deg: f32,
        /// Longest distance it can measure, in cm.
        range_cm: f32,
    },
    /// Bumper switch: `touch(i)` is true while something presses it.
    Touch {
        /// Position forward of the robot centre, in cm.
        #[serde(default)]
        x_cm: f32,
        /// Position left of the robot centre, in cm.
        #[serde(default)]
        y_cm: f32,
        /// Direction it faces, in degrees (0 = forward, 90 = left).
        #[serde(default)]
        angle_deg: f32,
        /// How far in front of the mount it feels, in cm.
        #[serde(default = "default_touch_reach_cm")]
        reach_cm: f32,
    },
    /// Compass: `heading()`.
    Compass,
    /// Gyroscope: `gyro()`.
    Gyro,
    /// Tilt sensor (an accelerometer): `tilt()`, how steeply the robot points up or down a ramp.
    Tilt,
    /// Position sensor (the Soccer Simulation league's GPS): `position()`.
    Gps,
    /// Infrared ball seeker: `ball()`.
    IrSeeker {
        /// Position forward of the robot centre, in cm.
        #[serde(default)]
        x_cm: f32,
        /// Position left of the robot centre, in cm.
        #[serde(default)]
        y_cm: f32,
        /// Distance beyond which the ball is not seen, in cm.
        #[serde(default = "default_ir_range_cm")]
        range_cm: f32,
    },
    /// Visible-light seeker (a ring of light sensors, Japan Open 2001): `ball()` finds a glowing ball and
    /// `beacon(color)` the goals' beacons.
    LightSeeker {
        /// Position forward of the robot centre, in cm.
        #[serde(default)]
        x_cm: f32,
        /// Position left of the robot centre, in cm.
        #[serde(default)]
        y_cm: f32,
        /// Distance beyond which the ball and the beacons are not seen, in cm.
        #[serde(default = "default_ir_range_cm")]
        range_cm: f32,
    },
    /// Camera: `camera_ball()` and `camera_goal(color)` (Open league robots).
    Camera {
        /// Position forward of the robot centre, in cm.
        #[serde(default)]
        x_cm: f32,
        /// Position left of the robot centre, in cm.
        #[serde(default)]
        y_cm: f32,
        /// Direction it looks, in degrees (0 = forward, 90 = left).
        #[serde(default)]
        angle_deg: f32,
        /// Field of view, in degrees (360 for an omnidirectional camera with a mirror).
        fov_deg: f32,
        /// Distance beyond which it sees nothing, in cm.
        #[serde(default = "default_camera_range_cm")]
        range_cm: f32,
    },
}

fn default_camera_range_cm() -> f32 {
    250.0
}

impl From<SensorSpec> for SensorMount {
    fn from(spec: SensorSpec) -> Self {
        let (kind, x_cm, y_cm, angle_deg) = match spec {
            SensorSpec::Floor { x_cm, y_cm, spot_radius_cm } => (SensorKind::Floor { spot_radius_cm }, x_cm, y_cm, 0.0),
            SensorSpec::Distance { x_cm, y_cm, angle_deg, range_cm } => {
                (SensorKind::Distance { range_cm }, x_cm, y_cm, angle_deg)
            }
            SensorSpec::Touch { x_cm, y_cm, angle_deg, reach_cm } => {
                (SensorKind::Touch { reach_cm }, x_cm, y_cm, angle_deg)
            }
            SensorSpec::Compass => (SensorKind::Compass, 0.0, 0.0, 0.0),
            SensorSpec::Gyro => (SensorKind::Gyro, 0.0, 0.0, 0.0),
            SensorSpec::Tilt => (SensorKind::Tilt, 0.0, 0.0, 0.0),
            SensorSpec::Gps => (SensorKind::Gps, 0.0, 0.0, 0.0),
            SensorSpec::IrSeeker { x_cm, y_cm, range_cm } => {
                (SensorKind::Seeker { range_cm, band: SeekerBand::Infrared }, x_cm, y_cm, 0.0)
            }
            SensorSpec::LightSeeker { x_cm, y_cm, range_cm } => {
                (SensorKind::Seeker { range_cm, band: SeekerBand::Visible }, x_cm, y_cm, 0.0)
            }
            SensorSpec::Camera { x_cm, y_cm, angle_deg, fov_deg, range_cm } => {
                (SensorKind::Camera { fov_deg, range_cm }, x_cm, y_cm, angle_deg)
            }
        };
        Self { kind, x_cm, y_cm, angle_deg }
    }
}

impl From<SensorMount> for SensorSpec {
    fn from(mount: SensorMount) -> Self {
        let SensorMount { kind, x_cm, y_cm, angle_deg } = mount;
        match kind {
            SensorKind::Floor { spot_radius_cm } => Self::Floor { x_cm, y_cm, spot_radius_cm },
            SensorKind::Distance { range_cm } => Self::Distance { x_cm, y_cm, angle_deg, range_cm },
            SensorKind::Touch { reach_cm } => Self::Touch { x_cm, y_cm, angle_deg, reach_cm },
            SensorKind::Compass => Self::Compass,
            SensorKind::Gyro => Self::Gyro,
            SensorKind::Tilt => Self::Tilt,
            SensorKind::Gps => Self::Gps,
            SensorKind::Seeker { range_cm, band: SeekerBand::Infrared } => Self::IrSeeker { x_cm, y_cm, range_cm },
            SensorKind::Seeker { range_cm, band: SeekerBand::Visible } => Self::LightSeeker { x_cm, y_cm, range_cm },
            SensorKind::Camera { fov_deg, range_cm } => Self::Camera { x_cm, y_cm, angle_deg, fov_deg, range_cm },
        }
    }
}

/// The kinds of sensor a kit can carry, with their settings.
#[derive(Clone, Debug, PartialEq)]
pub enum SensorKind {
    /// Downward light/colour sensor.
    Floor {
        /// Radius of the spot the sensor averages over, in cm.
        spot_radius_cm: f32,
    },
    /// Range finder.
    Distance {
        /// Longest distance it can measure, in cm.
        range_cm: f32,
    },
    /// Bumper switch.
    Touch {
        /// How far in front of the mount it feels, in cm.
        reach_cm: f32,
    },
    /// Compass.
    Compass,
    /// Gyroscope.
    Gyro,
    /// Tilt sensor (accelerometer).
    Tilt,
    /// Position sensor (GPS).
    Gps,
    /// Ball seeker: infrared (`ir_seeker`, the RCJ pulsed ball) or visible light (`light_seeker`, a glowing ball
    /// and goal beacons).
    Seeker {
        /// Distance beyond which the ball is not seen, in cm.
        range_cm: f32,
        /// The light it sees.
        band: SeekerBand,
    },
    /// Camera that finds the orange ball and the goals by colour.
    Camera {
        /// Field of view, in degrees (360 for an omnidirectional camera with a mirror).
        fov_deg: f32,
        /// Distance beyond which it sees nothing, in cm.
        range_cm: f32,
    },
}

/// The light a ball seeker sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SeekerBand {
    /// Infrared: the RCJ pulsed IR ball.
    Infrared,
    /// Visible light: a glowing ball (`"kind": "light"`) and the goals' beacons.
    Visible,
}

impl SensorKind {
    /// The name students see in messages ("floor light sensor", …).
    pub fn label(&self) -> &'static str {
        match self {
            Self::Floor { .. } => "floor light/colour sensor",
            Self::Distance { .. } => "distance sensor",
            Self::Touch { .. } => "touch sensor",
            Self::Compass => "compass",
            Self::Gyro => "gyro",
            Self::Tilt => "tilt sensor",
            Self::Gps => "position sensor (GPS)",
            Self::Seeker { band: SeekerBand::Infrared, .. } => "IR ball seeker",
            Self::Seeker { band: SeekerBand::Visible, .. } => "light seeker",
            Self::Camera { .. } => "camera",
        }
    }
}

fn default_spot_cm() -> f32 {
    0.6
}
fn default_touch_reach_cm() -> f32 {
    0.8
}
fn default_ir_range_cm() -> f32 {
    300.0
}
