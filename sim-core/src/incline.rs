//! Floors that are not level — ramps, speed bumps, seesaws — in a world seen
//! from above. The floor stays a flat picture; what changes under a robot is
//! what a real one would feel:
//!
//! - **Tilt**: `tilt()` reads how steeply the robot points up (+) or down (−): the slope under its centre times
//!   the cosine of the angle between its heading and the way up.
//! - **Gravity**: each tick the robot is pulled downhill by `g · sin(slope)`; its wheels push back within their
//!   grip, so a robot stopped on a ramp stays put, and one rolling freely runs down.
//! - **Motor load**: speed-controlled motors (LEGO's) hold their speed, losing a little at the top of their power:
//!   the part of the wheels' velocity that points uphill is scaled by `1 − MOTOR_LOAD · sin(slope)`. Plain DC
//!   motors (a kit with `stall_push_n`) slow under load the way a DC motor does: the slope's pull along the way
//!   the robot drives, divided by the motors' stall push, is the share of the top speed taken off going up and
//!   added going down; a robot asking for less than that stalls (its gearbox holds it there).
//! - **Grip on a bump**: while crossing a speed bump the wheels are partly off the floor: half the grip.
//!
//! A speed bump and a seesaw are ridges: the floor rises toward their middle line from both sides, so a robot
//! crossing one points up, then down. For a seesaw that is the board tipping as the robot's centre passes the
//! pivot. These approximations are described in `docs/RESCUE.md`.

use crate::data::arena::{Incline, InclineKind};
use crate::geometry::Vec2;

/// How much slower the motors turn per unit of `sin(slope)` when climbing.
pub const MOTOR_LOAD: f32 = 0.6;

/// Grip left while the wheels cross a speed bump, as a share.
pub const BUMP_GRIP: f32 = 0.5;

/// The floor's slope at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slope {
    /// Unit vector pointing up the slope (field frame).
    pub uphill: Vec2,
    /// Steepness in radians.
    pub angle_rad: f32,
    /// What makes it.
    pub kind: InclineKind,
}

impl Slope {
    /// How steeply a robot facing `heading_rad` (field angle from +x) points up, in degrees (negative = down).
    pub fn pitch_deg(&self, heading_rad: f32) -> f32 {
        let facing = Vec2::from_angle(heading_rad);
        libm::asinf((libm::sinf(self.angle_rad) * facing.dot(self.uphill)).clamp(-1.0, 1.0)).to_degrees()
    }
}

/// The slope under `point_cm`, if it is on an incline (the last listed wins where they overlap).
pub fn slope_at(inclines: &[Incline], point_cm: Vec2) -> Option<Slope> {
    inclines.iter().rev().find_map(|incline| {
        let offset = point_cm - Vec2::new(incline.center[0], incline.center[1]);
        let inside = offset.x.abs() <= incline.size_cm[0] / 2.0 && offset.y.abs() <= incline.size_cm[1] / 2.0;
        if !inside || incline.slope_deg == 0.0 {
            return None;
        }
        let across = Vec2::from_angle(incline.uphill_deg.to_radians());
        let uphill = match incline.kind {
            InclineKind::Ramp => across,
            // A ridge rises toward its middle line from both sides.
            InclineKind::SpeedBump | InclineKind::Seesaw if offset.dot(across) < 0.0 => across,
            InclineKind::SpeedBump | InclineKind::Seesaw => across * -1.0,
        };
        Some(Slope { uphill, angle_rad: incline.slope_deg.to_radians(), kind: incline.kind })
    })
}

/// The wheels' target velocity (field frame, any unit) on `slope`: slower where it points uphill.
pub fn loaded_velocity(target: Vec2, slope: &Slope) -> Vec2 {
    let up = target.dot(slope.uphill);
    if up <= 0.0 {
        return target;
    }
    let slower = (1.0 - MOTOR_LOAD * libm::sinf(slope.angle_rad)).max(0.0);
    target - slope.uphill * (up * (1.0 - slower))
}

/// Plain DC motors (no speed control) at their limits: what a slope does to them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcMotors {
    /// The wheels' speed at full power on level floor, in the target velocity's unit.
    pub free_speed: f32,
    /// The robot's weight ÷ the motors' stall push: the share of the free speed a vertical climb would take.
    pub load: f32,
}

/// The wheels' target velocity (field frame) on `slope` with plain DC motors: slower going up, faster going down,
/// stalled (zero) when going up takes more than the motors are asked for.
pub fn dc_motor_velocity(target: Vec2, slope: &Slope, motors: DcMotors) -> Vec2 {
    let speed = target.length();
    if speed == 0.0 {
        return target; // stopped or turning on the spot: the gearbox holds the robot
    }
    let direction = target * (1.0 / speed);
    let climb = libm::sinf(slope.angle_rad) * direction.dot(slope.uphill);
    let loaded = (speed - motors.free_speed * motors.load * climb).max(0.0);
    direction * loaded
}

/// The share of the tyres' grip left on `slope`.
pub fn grip_share(slope: &Slope) -> f32 {
    let share = libm::cosf(slope.angle_rad);
    if slope.kind == InclineKind::SpeedBump { share * BUMP_GRIP } else { share }
}

/// Velocity change gravity gives in one tick of `dt_secs` on `slope`, in m/s (field frame).
pub fn gravity_dv_m_per_s(slope: &Slope, dt_secs: f32) -> Vec2 {
    slope.uphill * (-crate::drive::GRAVITY_M_PER_S2 * libm::sinf(slope.angle_rad) * dt_secs)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(kind: InclineKind) -> Incline {
        Incline { kind, center: [0.0, 0.0], size_cm: [30.0, 30.0], uphill_deg: 90.0, slope_deg: 20.0 }
    }

    #[test]
    fn a_robot_facing_up_a_ramp_points_up_and_facing_down_points_down() {
        let slope = slope_at(&[ramp(InclineKind::Ramp)], Vec2::new(0.0, 5.0)).expect("on the ramp");
        assert!((slope.pitch_deg(core::f32::consts::FRAC_PI_2) - 20.0).abs() < 1e-3);
        assert!((slope.pitch_deg(-core::f32::consts::FRAC_PI_2) + 20.0).abs() < 1e-3);
        assert!(slope.pitch_deg(0.0).abs() < 1e-3, "across the slope is level");
        assert_eq!(slope_at(&[ramp(InclineKind::Ramp)], Vec2::new(0.0, 16.0)), None, "off the ramp");
    }

    #[test]
    fn a_seesaw_tips_when_the_centre_passes_the_pivot() {
        let seesaw = [ramp(InclineKind::Seesaw)];
        let north = core::f32::consts::FRAC_PI_2;
        let before = slope_at(&seesaw, Vec2::new(0.0, -5.0)).expect("on it");
        let after = slope_at(&seesaw, Vec2::new(0.0, 5.0)).expect("on it");
        assert!(before.pitch_deg(north) > 19.0 && after.pitch_deg(north) < -19.0);
    }

    #[test]
    fn climbing_is_slower_and_a_bump_halves_the_grip() {
        let slope = slope_at(&[ramp(InclineKind::Ramp)], Vec2::default()).expect("on the ramp");
        let up = loaded_velocity(Vec2::new(0.0, 30.0), &slope);
        assert!(up.y < 30.0 * 0.85 && up.y > 30.0 * 0.7, "{up:?}");
        assert_eq!(loaded_velocity(Vec2::new(0.0, -30.0), &slope), Vec2::new(0.0, -30.0), "downhill: no load");
        let bump = slope_at(&[ramp(InclineKind::SpeedBump)], Vec2::new(0.0, -1.0)).expect("on the bump");
        assert!(grip_share(&bump) < 0.5 && grip_share(&slope) > 0.9);
        assert!(gravity_dv_m_per_s(&slope, 0.01).y < 0.0, "gravity pulls downhill");
    }

    #[test]
    fn plain_dc_motors_slow_uphill_stall_when_slow_and_speed_up_downhill() {
        let slope = slope_at(&[ramp(InclineKind::Ramp)], Vec2::default()).expect("on the ramp");
        let motors = DcMotors { free_speed: 40.0, load: 0.6 };
        let lost = 40.0 * 0.6 * libm::sinf(20f32.to_radians()); // 8.2 cm/s
        let up = dc_motor_velocity(Vec2::new(0.0, 30.0), &slope, motors);
        assert!((up.y - (30.0 - lost)).abs() < 1e-3, "{up:?}");
        let down = dc_motor_velocity(Vec2::new(0.0, -30.0), &slope, motors);
        assert!((down.y + 30.0 + lost).abs() < 1e-3, "{down:?}");
        assert_eq!(dc_motor_velocity(Vec2::new(0.0, 8.0), &slope, motors), Vec2::default(), "too slow: stalled");
        let across = dc_motor_velocity(Vec2::new(30.0, 0.0), &slope, motors);
        assert!((across.x - 30.0).abs() < 1e-4 && across.y.abs() < 1e-4, "across the slope: no load {across:?}");
        assert_eq!(dc_motor_velocity(Vec2::default(), &slope, motors), Vec2::default());
    }
}
