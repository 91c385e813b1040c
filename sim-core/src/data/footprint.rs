//! A robot's footprint as an inspector measures it: the smallest cylinder that holds the whole robot seen from
//! above — the chassis, the wheels and every sensor mount, wherever they stick out — not just the chassis the
//! physics collides with. A sensor on a pole 30 cm ahead makes the robot 30 cm long at inspection, as it would
//! with a real ruler.

use super::kit::{BodyShape, Drive, RobotKit};

/// Points on the chassis outline's circle: enough that the centre found is within a hair of the true one (the
/// radius is then measured against the exact circle, so it is never too small).
const CIRCLE_SAMPLES: usize = 96;

/// The smallest cylinder that holds a whole robot, in the robot frame.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Footprint {
    /// Its centre, forward and left of the robot's centre, in cm.
    pub centre_cm: [f32; 2],
    /// Its diameter, in cm.
    pub diameter_cm: f32,
}

impl RobotKit {
    /// The smallest cylinder that holds the chassis, the wheels and every sensor mount.
    pub fn footprint(&self) -> Footprint {
        let mut points = self.outline_points();
        points.extend(self.wheel_points());
        points.extend(self.sensors.iter().map(|s| [f64::from(s.x_cm), f64::from(s.y_cm)]));
        let (centre, mut radius) = smallest_enclosing_circle(&points);
        // The sampled chassis circle lies inside the real one: measure against the real one.
        if let BodyShape::Circle { diameter_cm } = self.body {
            radius = radius.max(libm::hypot(centre[0], centre[1]) + f64::from(diameter_cm) / 2.0);
        }
        Footprint { centre_cm: [centre[0] as f32, centre[1] as f32], diameter_cm: (2.0 * radius) as f32 }
    }

    /// Diameter of the smallest cylinder that holds the chassis, the wheels and every sensor mount, in cm.
    pub fn footprint_diameter_cm(&self) -> f32 {
        self.footprint().diameter_cm
    }

    /// The chassis outline: a box's corners, or points around a circle.
    fn outline_points(&self) -> Vec<[f64; 2]> {
        match self.body {
            BodyShape::Box { length_cm, width_cm } => {
                let (x, y) = (f64::from(length_cm) / 2.0, f64::from(width_cm) / 2.0);
                vec![[x, y], [x, -y], [-x, y], [-x, -y]]
            }
            BodyShape::Circle { diameter_cm } => {
                let r = f64::from(diameter_cm) / 2.0;
                (0..CIRCLE_SAMPLES)
                    .map(|i| {
                        let a = i as f64 * core::f64::consts::TAU / CIRCLE_SAMPLES as f64;
                        [r * libm::cos(a), r * libm::sin(a)]
                    })
                    .collect()
            }
        }
    }

    /// Each wheel's front and back edge, where it touches the floor.
    fn wheel_points(&self) -> Vec<[f64; 2]> {
        let r = f64::from(self.drive.wheel_diameter_cm()) / 2.0;
        match &self.drive {
            Drive::Differential { track_width_cm, .. } => {
                let y = f64::from(*track_width_cm) / 2.0;
                vec![[r, y], [-r, y], [r, -y], [-r, -y]]
            }
            Drive::Omni { wheel_angles_deg, base_radius_cm, .. } => wheel_angles_deg
                .iter()
                .flat_map(|angle| {
                    let a = f64::from(*angle).to_radians();
                    let (cos, sin) = (libm::cos(a), libm::sin(a));
                    let base = f64::from(*base_radius_cm);
                    // An omni wheel rolls along the tangent: its edges are a wheel radius either way along it.
                    let centre = [base * cos, base * sin];
                    [[centre[0] - r * sin, centre[1] + r * cos], [centre[0] + r * sin, centre[1] - r * cos]]
                })
                .collect(),
        }
    }
}

/// The smallest circle holding `points` (Welzl's algorithm, iterative): its centre and radius. The points are
/// visited in a fixed scrambled order, which keeps the expected work linear and the answer deterministic.
fn smallest_enclosing_circle(points: &[[f64; 2]]) -> ([f64; 2], f64) {
    let order = scrambled(points.len());
    let p = |i: usize| points[order[i]];
    let inside = |c: &([f64; 2], f64), q: [f64; 2]| distance(c.0, q) <= c.1 * (1.0 + 1e-12) + 1e-9;
    let mut circle = ([0.0, 0.0], 0.0);
    for i in 0..points.len() {
        if inside(&circle, p(i)) {
            continue;
        }
        circle = (p(i), 0.0);
        for j in 0..i {
            if inside(&circle, p(j)) {
                continue;
            }
            circle = diameter_circle(p(i), p(j));
            for k in 0..j {
                if !inside(&circle, p(k)) {
                    circle = circumcircle(p(i), p(j), p(k));
                }
            }
        }
    }
    circle
}

/// `0..n` in a fixed pseudo-random order (a small LCG; no randomness from outside).
fn scrambled(n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut state: u32 = 0x9e37_79b9;
    for i in (1..n).rev() {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        order.swap(i, (state >> 8) as usize % (i + 1));
    }
    order
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    libm::hypot(a[0] - b[0], a[1] - b[1])
}

fn diameter_circle(a: [f64; 2], b: [f64; 2]) -> ([f64; 2], f64) {
    ([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0], distance(a, b) / 2.0)
}

/// The circle through three points; for points in a line, the circle on the two farthest apart.
fn circumcircle(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> ([f64; 2], f64) {
    let (bx, by) = (b[0] - a[0], b[1] - a[1]);
    let (cx, cy) = (c[0] - a[0], c[1] - a[1]);
    let d = 2.0 * (bx * cy - by * cx);
    if d.abs() < 1e-12 {
        let pairs = [diameter_circle(a, b), diameter_circle(a, c), diameter_circle(b, c)];
        return pairs.into_iter().fold(([0.0, 0.0], -1.0), |best, next| if next.1 > best.1 { next } else { best });
    }
    let (b2, c2) = (bx * bx + by * by, cx * cx + cy * cy);
    let centre = [a[0] + (cy * b2 - by * c2) / d, a[1] + (bx * c2 - cx * b2) / d];
    (centre, distance(centre, a))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-6
    }

    #[test]
    fn the_smallest_circle_of_a_square_is_its_circumcircle() {
        let (c, r) = smallest_enclosing_circle(&[[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]]);
        assert!(close(c[0], 0.0) && close(c[1], 0.0) && close(r, 2f64.sqrt()), "{c:?} {r}");
    }

    #[test]
    fn a_point_far_off_moves_the_circle_towards_it() {
        // A 10 cm square and a point 20 cm ahead: the circle spans from the back corners to the point.
        let points = [[5.0, 5.0], [5.0, -5.0], [-5.0, 5.0], [-5.0, -5.0], [20.0, 0.0]];
        let (c, r) = smallest_enclosing_circle(&points);
        for q in points {
            assert!(distance(c, q) <= r + 1e-9);
        }
        // The circle through (-5, ±5) and (20, 0): centre (7, 0), radius 13.
        assert!(close(c[0], 7.0) && close(c[1], 0.0) && close(r, 13.0), "{c:?} {r}");
    }

    #[test]
    fn points_in_a_line_and_repeated_points_are_handled() {
        let (c, r) = smallest_enclosing_circle(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 0.0], [0.0, 0.0]]);
        assert!(close(c[0], 1.0) && close(r, 1.0), "{c:?} {r}");
        assert_eq!(smallest_enclosing_circle(&[]), ([0.0, 0.0], 0.0));
    }
}
