//! The motor and drive model: wheel speed targets with acceleration limits, and
//! the traction-limited impulse that moves the robot body toward the velocity
//! its wheels ask for.

use crate::data::kit::{Drive, RobotKit};
use crate::geometry::Vec2;

/// Standard gravity in m/s², for the traction limit.
pub(crate) const GRAVITY_M_PER_S2: f32 = 9.81;

/// One wheel: where it is and which way it pushes (robot frame, cm).
#[derive(Clone, Debug)]
struct Wheel {
    position_cm: Vec2,
    direction: Vec2,
}

/// Wheel layout and motor state of one robot.
#[derive(Clone, Debug)]
pub struct DriveTrain {
    wheels: Vec<Wheel>,
    omni: bool,
    max_speed_cm_per_s: f32,
    max_accel_cm_per_s2: f32,
    /// Speed each motor is asked for, cm/s at the rim.
    target_cm_per_s: Vec<f32>,
    /// Speed each motor actually turns at, cm/s at the rim.
    speed_cm_per_s: Vec<f32>,
    /// Rotation of each wheel since the start, in degrees (what encoders read).
    rotation_deg: Vec<f64>,
    wheel_circumference_cm: f32,
    /// `(vx, vy, omega)` from wheel speeds: a 3 × n least-squares solution.
    body_from_wheels: Vec<[f32; 3]>,
}

impl DriveTrain {
    /// Builds the drive train of `kit`.
    pub fn new(kit: &RobotKit) -> Self {
        let wheels: Vec<Wheel> = match &kit.drive {
            Drive::Differential { track_width_cm, .. } => vec![
                Wheel { position_cm: Vec2::new(0.0, track_width_cm / 2.0), direction: Vec2::new(1.0, 0.0) },
                Wheel { position_cm: Vec2::new(0.0, -track_width_cm / 2.0), direction: Vec2::new(1.0, 0.0) },
            ],
            Drive::Omni { wheel_angles_deg, base_radius_cm, .. } => wheel_angles_deg
                .iter()
                .map(|angle_deg| {
                    let angle = angle_deg.to_radians();
                    Wheel {
                        position_cm: Vec2::from_angle(angle) * *base_radius_cm,
                        // An omni wheel pushes along the tangent (counter-clockwise).
                        direction: Vec2::from_angle(angle + std::f32::consts::FRAC_PI_2),
                    }
                })
                .collect(),
        };
        let omni = matches!(kit.drive, Drive::Omni { .. });
        let n = wheels.len();
        let motor = kit.drive.motor();
        let body_from_wheels = least_squares(&wheels, omni);
        Self {
            wheels,
            omni,
            max_speed_cm_per_s: motor.max_wheel_speed_cm_per_s,
            max_accel_cm_per_s2: motor.max_wheel_accel_cm_per_s2,
            target_cm_per_s: vec![0.0; n],
            speed_cm_per_s: vec![0.0; n],
            rotation_deg: vec![0.0; n],
            wheel_circumference_cm: std::f32::consts::PI * kit.drive.wheel_diameter_cm(),
            body_from_wheels,
        }
    }

    /// Whether the robot can move sideways (`drive()` in any direction).
    pub fn is_omni(&self) -> bool {
        self.omni
    }

    /// Number of driven wheels (= encoders).
    pub fn wheel_count(&self) -> usize {
        self.wheels.len()
    }

    /// Encoder reading of wheel `i`, in degrees.
    pub fn encoder_deg(&self, i: usize) -> Option<f64> {
        self.rotation_deg.get(i).copied()
    }

    /// Current motor speeds, cm/s (for the state hash and replays).
    pub fn speeds_cm_per_s(&self) -> &[f32] {
        &self.speed_cm_per_s
    }

    /// Differential drive: left and right power in percent (−100…100).
    /// On an omni robot the same call drives forward with `(left + right) / 2` and turns with the difference.
    pub fn set_tank(&mut self, left_pct: f32, right_pct: f32) {
        if self.omni {
            self.set_omni(0.0, (left_pct + right_pct) / 2.0, (right_pct - left_pct) / 2.0);
        } else {
            self.target_cm_per_s[0] = left_pct.clamp(-100.0, 100.0) / 100.0 * self.max_speed_cm_per_s;
            self.target_cm_per_s[1] = right_pct.clamp(-100.0, 100.0) / 100.0 * self.max_speed_cm_per_s;
        }
    }

    /// Moves toward `direction_deg` (0 = ahead, 90 = left) at `speed_pct` while
    /// turning with `turn_pct` (positive = counter-clockwise). Wheel speeds are
    /// scaled down together if any would exceed 100 %.
    pub fn set_omni(&mut self, direction_deg: f32, speed_pct: f32, turn_pct: f32) {
        let speed = speed_pct.clamp(-100.0, 100.0) / 100.0;
        let turn = turn_pct.clamp(-100.0, 100.0) / 100.0;
        let v = Vec2::from_angle(direction_deg.to_radians()) * speed;
        let mut wheel: Vec<f32> = self
            .wheels
            .iter()
            .map(|w| {
                let radius = w.position_cm.length().max(1e-3);
                w.direction.dot(v) + turn * w.direction.dot(Vec2::new(-w.position_cm.y, w.position_cm.x)) / radius
            })
            .collect();
        let largest = wheel.iter().fold(0.0f32, |m, s| m.max(s.abs()));
        if largest > 1.0 {
            wheel.iter_mut().for_each(|s| *s /= largest);
        }
        for (target, s) in self.target_cm_per_s.iter_mut().zip(wheel) {
            *target = s * self.max_speed_cm_per_s;
        }
    }

    /// Stops all motors (they still brake at the acceleration limit).
    pub fn stop(&mut self) {
        self.target_cm_per_s.iter_mut().for_each(|t| *t = 0.0);
    }

    /// Advances motor speeds by `dt_secs` and returns the body velocity the
    /// wheels ask for: `(forward/sideways velocity in robot frame, cm/s; turn rate, rad/s)`.
    pub fn update(&mut self, dt_secs: f32) -> (Vec2, f32) {
        let max_step = self.max_accel_cm_per_s2 * dt_secs;
        for ((speed, target), rotation) in
            self.speed_cm_per_s.iter_mut().zip(&self.target_cm_per_s).zip(&mut self.rotation_deg)
        {
            *speed += (target - *speed).clamp(-max_step, max_step);
            *rotation += f64::from(*speed * dt_secs / self.wheel_circumference_cm * 360.0);
        }
        self.body_velocity(&self.speed_cm_per_s)
    }

    /// The body velocity the program asks for (the motors' targets, before acceleration limits): `(forward/sideways
    /// in robot frame, cm/s; turn rate, rad/s)`. Dance judges moves by it.
    pub fn commanded_motion(&self) -> (Vec2, f32) {
        self.body_velocity(&self.target_cm_per_s)
    }

    /// Fastest speed of a wheel, in cm/s.
    pub fn max_speed_cm_per_s(&self) -> f32 {
        self.max_speed_cm_per_s
    }

    fn body_velocity(&self, wheel_cm_per_s: &[f32]) -> (Vec2, f32) {
        let mut body = [0.0f32; 3];
        for (row, speed) in self.body_from_wheels.iter().zip(wheel_cm_per_s) {
            for (b, r) in body.iter_mut().zip(row) {
                *b += r * speed;
            }
        }
        (Vec2::new(body[0], body[1]), body[2])
    }
}

/// Pseudo-inverse of the wheel matrix: row i maps wheel i's speed into `(vx, vy, ω)`.
/// A differential drive cannot move sideways, so it solves for `(vx, ω)` only.
fn least_squares(wheels: &[Wheel], omni: bool) -> Vec<[f32; 3]> {
    // Each wheel's speed is J_i · (vx, vy, ω) with J_i = (dx, dy, dx·(−py) + dy·px).
    let jacobian: Vec<[f64; 3]> = wheels
        .iter()
        .map(|w| {
            let (dx, dy) = (f64::from(w.direction.x), f64::from(w.direction.y));
            let (px, py) = (f64::from(w.position_cm.x), f64::from(w.position_cm.y));
            [dx, dy, -dx * py + dy * px]
        })
        .collect();
    let used: Vec<usize> = if omni { vec![0, 1, 2] } else { vec![0, 2] };
    let k = used.len();
    // Normal matrix JᵀJ restricted to the used unknowns.
    let mut normal = vec![vec![0.0f64; k]; k];
    for row in &jacobian {
        for (a, &ia) in used.iter().enumerate() {
            for (b, &ib) in used.iter().enumerate() {
                normal[a][b] += row[ia] * row[ib];
            }
        }
    }
    let inverse = invert(normal);
    jacobian
        .iter()
        .map(|row| {
            let mut out = [0.0f32; 3];
            for (a, &ia) in used.iter().enumerate() {
                let value: f64 = used.iter().enumerate().map(|(b, &ib)| inverse[a][b] * row[ib]).sum();
                out[ia] = value as f32;
            }
            out
        })
        .collect()
}

/// Gauss–Jordan inverse of a small matrix (returns zeros if singular).
fn invert(mut m: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let n = m.len();
    let mut inv: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect()).collect();
    for col in 0..n {
        let Some(pivot) = (col..n).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs())) else {
            continue;
        };
        if m[pivot][col].abs() < 1e-12 {
            return vec![vec![0.0; n]; n];
        }
        m.swap(col, pivot);
        inv.swap(col, pivot);
        let p = m[col][col];
        for j in 0..n {
            m[col][j] /= p;
            inv[col][j] /= p;
        }
        for row in 0..n {
            if row != col {
                let factor = m[row][col];
                for j in 0..n {
                    m[row][j] -= factor * m[col][j];
                    inv[row][j] -= factor * inv[col][j];
                }
            }
        }
    }
    inv
}

/// Largest velocity change the tyres can give in one step: μ · g · dt, in m/s.
pub fn traction_dv_m_per_s(traction: f32, dt_secs: f32) -> f32 {
    traction * GRAVITY_M_PER_S2 * dt_secs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin;

    #[test]
    fn differential_full_power_drives_straight_at_max_speed() {
        let kit = builtin::kit("lego-small").expect("built-in kit");
        let mut drive = DriveTrain::new(&kit);
        drive.set_tank(100.0, 100.0);
        let mut v = (Vec2::default(), 0.0);
        for _ in 0..200 {
            v = drive.update(0.01);
        }
        let max = kit.drive.motor().max_wheel_speed_cm_per_s;
        assert!((v.0.x - max).abs() < 1e-3, "{v:?}");
        assert!(v.0.y.abs() < 1e-4 && v.1.abs() < 1e-4);
    }

    #[test]
    fn omni_drive_moves_sideways() {
        let kit = builtin::kit("omni-soccer").expect("built-in kit");
        let mut drive = DriveTrain::new(&kit);
        drive.set_omni(90.0, 50.0, 0.0);
        let mut v = (Vec2::default(), 0.0);
        for _ in 0..200 {
            v = drive.update(0.01);
        }
        assert!(v.0.x.abs() < 1e-3 && v.0.y > 1.0 && v.1.abs() < 1e-4, "{v:?}");
    }
}
