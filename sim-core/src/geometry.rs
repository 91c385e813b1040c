//! Small deterministic geometry helpers (all trigonometry through `libm`).

use std::f32::consts::{PI, TAU};

/// Centimetres per metre: data is in cm, the physics world in metres.
pub const CM_PER_M: f32 = 100.0;

/// A 2D point or vector in field coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec2 {
    /// x (east).
    pub x: f32,
    /// y (north).
    pub y: f32,
}

impl Vec2 {
    /// Makes a vector.
    pub const fn new(x: f32, y: f32) -> Self {
        Self { x, y }
    }

    /// Unit vector at `angle_rad` counter-clockwise from +x.
    pub fn from_angle(angle_rad: f32) -> Self {
        Self::new(libm::cosf(angle_rad), libm::sinf(angle_rad))
    }

    /// Length.
    pub fn length(self) -> f32 {
        libm::hypotf(self.x, self.y)
    }

    /// Distance to `other`.
    pub fn distance(self, other: Self) -> f32 {
        (self - other).length()
    }

    /// Dot product.
    pub fn dot(self, other: Self) -> f32 {
        self.x * other.x + self.y * other.y
    }

    /// This vector rotated counter-clockwise by `angle_rad`.
    pub fn rotated(self, angle_rad: f32) -> Self {
        let (s, c) = (libm::sinf(angle_rad), libm::cosf(angle_rad));
        Self::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }

    /// Angle counter-clockwise from +x, in radians (−π, π].
    pub fn angle(self) -> f32 {
        libm::atan2f(self.y, self.x)
    }
}

impl std::ops::Add for Vec2 {
    type Output = Self;
    fn add(self, rhs: Self) -> Self {
        Self::new(self.x + rhs.x, self.y + rhs.y)
    }
}

impl std::ops::Sub for Vec2 {
    type Output = Self;
    fn sub(self, rhs: Self) -> Self {
        Self::new(self.x - rhs.x, self.y - rhs.y)
    }
}

impl std::ops::Mul<f32> for Vec2 {
    type Output = Self;
    fn mul(self, rhs: f32) -> Self {
        Self::new(self.x * rhs, self.y * rhs)
    }
}

/// Wraps an angle in radians into (−π, π].
pub fn wrap_pi(angle_rad: f32) -> f32 {
    let mut a = libm::fmodf(angle_rad, TAU);
    if a <= -PI {
        a += TAU;
    } else if a > PI {
        a -= TAU;
    }
    a
}

/// Wraps an angle in degrees into (−180, 180].
pub fn wrap_180(angle_deg: f32) -> f32 {
    wrap_pi(angle_deg.to_radians()).to_degrees()
}

/// Compass heading in degrees (0 = facing north / +y, positive = turned left) of a
/// body facing `angle_rad` counter-clockwise from +x.
pub fn compass_heading_deg(angle_rad: f32) -> f32 {
    wrap_180(angle_rad.to_degrees() - 90.0)
}

/// Distance from `p` to the segment `a`–`b`.
pub fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let len2 = ab.dot(ab);
    let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + ab * t)
}

/// Whether `p` lies inside the polygon with corners `points` (`[x, y]`, in order; even–odd rule).
pub fn polygon_contains(points: &[[f32; 2]], p: Vec2) -> bool {
    let mut inside = false;
    let mut previous = points.last().copied().unwrap_or_default();
    for &corner in points {
        let ([ax, ay], [bx, by]) = (previous, corner);
        if (ay > p.y) != (by > p.y) && p.x < ax + (p.y - ay) / (by - ay) * (bx - ax) {
            inside = !inside;
        }
        previous = corner;
    }
    inside
}

/// Rounds to one decimal place (the precision sensors report).
pub fn round1(value: f32) -> f32 {
    libm::roundf(value * 10.0) / 10.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_keeps_angles_in_range() {
        assert!((wrap_180(190.0) - -170.0).abs() < 1e-3);
        assert!((wrap_180(-190.0) - 170.0).abs() < 1e-3);
        assert!((wrap_180(180.0) - 180.0).abs() < 1e-3);
    }

    #[test]
    fn segment_distance() {
        let d = distance_to_segment(Vec2::new(0.0, 1.0), Vec2::new(-1.0, 0.0), Vec2::new(1.0, 0.0));
        assert!((d - 1.0).abs() < 1e-6);
        let end = distance_to_segment(Vec2::new(3.0, 0.0), Vec2::new(-1.0, 0.0), Vec2::new(1.0, 0.0));
        assert!((end - 2.0).abs() < 1e-6);
    }
}
