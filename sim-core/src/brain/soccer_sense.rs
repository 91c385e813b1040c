//! What a built-in soccer bot knows of the field from its own sensors, as a student's robot would: facing the goal
//! it attacks (compass 0), its four distance sensors see the two end walls and the two side walls, so where it
//! stands follows from them — from the longer reading of each pair, since a robot or the ball in the way only makes
//! a reading shorter. The field's size is learnt the same way (the longest wall-to-wall sums seen), so the bots play
//! on any RCJ field. The ball's place follows from the IR seeker's direction and strength.
//!
//! Coordinates: centimetres from the centre spot, +x towards the goal the bot attacks, +y to its left.

use crate::api::{ApiError, RobotApi};

/// The bots' robot (the omni-soccer kit): its distance sensors sit on its 21 cm body's edge.
pub(super) const RADIUS_CM: f64 = 10.5;
/// The outer area between a goal line and the end wall (RCJ: 12 cm).
const OUTER_AREA_CM: f64 = 12.0;
/// Depth and width of a penalty area (RCJ Lightweight/Open: 25 × 80 cm; Entry's are narrower).
pub(super) const PENALTY_DEPTH_CM: f64 = 25.0;
pub(super) const PENALTY_HALF_WIDTH_CM: f64 = 40.0;
/// The longest of many wall-to-wall sums runs over the true size by the sensors' noise (two readings, each off
/// by up to some 3 cm), so the learnt size is that much less.
const NOISE_OVER_CM: f64 = 5.0;
/// Turned further than this from the goal it attacks, a bot's sensors do not see the walls square on.
const SQUARE_ON_DEG: f64 = 15.0;

/// A point or a direction on the field.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Point {
    pub x: f64,
    pub y: f64,
}

impl Point {
    pub fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    pub fn minus(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }

    pub fn plus(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }

    pub fn times(self, k: f64) -> Self {
        Self::new(self.x * k, self.y * k)
    }

    pub fn length(self) -> f64 {
        libm::hypot(self.x, self.y)
    }

    pub fn unit(self) -> Self {
        let l = self.length();
        if l < 1e-9 { Self::new(1.0, 0.0) } else { self.times(1.0 / l) }
    }

    /// Angle in degrees, counter-clockwise from +x.
    pub fn angle_deg(self) -> f64 {
        libm::atan2(self.y, self.x).to_degrees()
    }
}

/// The field as a bot has learnt it, and where it last thought it was.
#[derive(Clone, Debug, Default)]
pub(super) struct FieldMap {
    /// Wall to wall, end to end and side to side, in cm (the longest seen so far).
    length_cm: f64,
    width_cm: f64,
    /// The last estimate of where the bot stands, and when (robot ms).
    last: Option<(Point, i64)>,
    /// The velocity last asked of the drive, in cm/s on the field (to carry the estimate on between looks).
    pub(super) asked: Point,
    /// How many looks so far.
    looks: u64,
}

/// Robot speed at 100 % drive, in cm/s (roughly: the estimate is kept within what the sensors allow anyway).
const CM_PER_S_AT_FULL: f64 = 100.0;

/// One look round.
#[derive(Clone, Copy, Debug)]
pub(super) struct View {
    /// Where the bot stands.
    pub at: Point,
    /// The compass, degrees (0 facing the goal it attacks, positive to the left).
    pub heading_deg: f64,
    /// The ball: where it is, and its direction relative to the bot's front, when the seeker sees it.
    pub ball: Option<(Point, f64, i64)>,
    /// Half the field inside the walls, in cm.
    pub half_length_cm: f64,
    pub half_width_cm: f64,
    /// The distance sensors: front, left, back, right, in cm.
    pub readings: [f64; 4],
}

impl View {
    /// The goal line the bot attacks (x), in cm from the centre.
    pub fn goal_line_x(&self) -> f64 {
        self.half_length_cm - OUTER_AREA_CM
    }
}

/// In front of a goal (within this of the middle, in cm) an end sensor sees the goal's crossbar, not the wall.
const GOAL_HALF_WIDTH_CM: f64 = 30.0;
/// The crossbar stands this far in front of the end wall: the outer area, less its thickness.
const CROSSBAR_FROM_WALL_CM: f64 = OUTER_AREA_CM - 1.0;

/// How far away the ball is, from the seeker's strength (its falloff, see `RobotApi::ball`).
fn distance_of_strength(strength: i64) -> f64 {
    let strength_at = |d: f64| 100.0 * (1.0 - d / 300.0) / (1.0 + (d / 50.0) * (d / 50.0));
    let (mut near, mut far) = (0.0, 300.0);
    for _ in 0..24 {
        let mid = (near + far) / 2.0;
        if strength_at(mid) > strength as f64 { near = mid } else { far = mid }
    }
    (near + far) / 2.0
}

/// Where the bot stands along one axis, from the two opposite sensors: each reading is the true distance, or
/// shorter when a robot or the ball is in the way, so the bot is somewhere between the place the low wall's
/// reading gives (`low`) and the one the high wall's gives (`high`) — exactly there when both see their walls.
/// When they disagree, one sensor has something in the way; it is most likely the one reading shorter
/// (`low_is_longer` says which), so the longer reading places the bot — unless its last estimate (`last`) says the
/// other way, which keeps the estimate steady when a robot stands right next to it.
fn between(low: f64, high: f64, low_is_longer: bool, last: Option<f64>) -> f64 {
    if low >= high {
        // Both see their walls (within the sensors' noise).
        return (low + high) / 2.0;
    }
    let by_longer = if low_is_longer { low } else { high };
    match last {
        Some(last) if (last.clamp(low, high) - by_longer).abs() > 30.0 => last.clamp(low, high),
        _ => by_longer,
    }
}

impl FieldMap {
    /// Reads the compass, the four distance sensors and the seeker.
    pub fn look(&mut self, api: &mut RobotApi<'_>) -> Result<View, ApiError> {
        let heading_deg = api.heading()?;
        let [front, left, back, right] = [api.distance(0)?, api.distance(1)?, api.distance(2)?, api.distance(3)?];
        // Off the field (benched) or turned away, the sensors do not see the field's walls square on.
        let square_on = heading_deg.abs() < SQUARE_ON_DEG && [front, left, back, right].iter().all(|r| *r < 249.0);
        let now = api.time_ms();
        let carried = self.last.map(|(p, t)| p.plus(self.asked.times((now - t) as f64 / 1000.0)));
        if square_on {
            self.width_cm = self.width_cm.max((left + right + 2.0 * RADIUS_CM).min(200.0));
        }
        // Until the walls have been seen: the Lightweight field (219 × 158 cm inside a 12 cm outer area).
        let half_width_cm = if self.width_cm >= 120.0 { (self.width_cm - NOISE_OVER_CM) / 2.0 } else { 91.0 };
        let y_right = -half_width_cm + RADIUS_CM + right;
        let y_left = half_width_cm - RADIUS_CM - left;
        let y = between(y_right, y_left, right >= left, carried.map(|p| p.y));
        // In front of a goal the end sensors see its crossbar.
        let end_offset = if y.abs() < GOAL_HALF_WIDTH_CM { CROSSBAR_FROM_WALL_CM } else { 0.0 };
        // Only clear of the goals: in front of one, a sensor may see the crossbar or past it into the goal.
        if square_on && y.abs() > GOAL_HALF_WIDTH_CM + RADIUS_CM {
            self.length_cm = self.length_cm.max((front + back + 2.0 * RADIUS_CM).min(260.0));
        }
        let half_length_cm = if self.length_cm >= 180.0 { (self.length_cm - NOISE_OVER_CM) / 2.0 } else { 121.5 };
        let x_back = -half_length_cm + end_offset + RADIUS_CM + back;
        let x_front = half_length_cm - end_offset - RADIUS_CM - front;
        // At the very first look the bot stands in its own half, as at every kick-off: that decides which of the
        // two end readings to believe when something stands in front of one (a teammate, its own goal).
        let first_look = carried.is_none() && self.looks == 0;
        let carried_x =
            if first_look { Some(if x_back < 0.0 { x_back } else { x_front }) } else { carried.map(|p| p.x) };
        let x = between(x_back, x_front, back >= front, carried_x);
        self.looks += 1;
        let at = Point::new(x, y);
        // Benched, it will come back somewhere else: the estimate starts again from the readings.
        let benched = [front, left, back, right].iter().any(|r| *r >= 249.0);
        self.last = if benched { None } else { Some((at, now)) };
        let ball = api.ball()?.map(|(direction, strength)| {
            let angle = (direction + heading_deg).to_radians();
            let d = distance_of_strength(strength);
            (at.plus(Point::new(libm::cos(angle) * d, libm::sin(angle) * d)), direction, strength)
        });
        Ok(View { at, heading_deg, ball, half_length_cm, half_width_cm, readings: [front, left, back, right] })
    }
}

/// Where a bot may stand: off the walls, never fully inside a penalty area, and (`keep_out_of_own_area`, for a
/// field player whose goalie guards the area) not in its own penalty area at all, so there is no multiple defence;
/// a defender (`own_half_only`) stays in its own half.
#[derive(Clone, Copy, Debug)]
pub(super) struct Region {
    pub keep_out_of_own_area: bool,
    pub own_half_only: bool,
}

/// Room a field player keeps from its own end wall, in cm.
const OWN_END_MARGIN_CM: f64 = 25.0;
/// Room a bot keeps from a wall, in cm (touching one is out of bounds).
const WALL_MARGIN_CM: f64 = 8.0;

impl Region {
    /// `target` moved to the nearest place the bot may stand.
    pub fn clamp(self, view: &View, target: Point) -> Point {
        let max_x = view.half_length_cm - RADIUS_CM - WALL_MARGIN_CM;
        let max_y = view.half_width_cm - RADIUS_CM - WALL_MARGIN_CM;
        let mut p = Point::new(target.x.clamp(-max_x, max_x), target.y.clamp(-max_y, max_y));
        let area_front = view.goal_line_x() - PENALTY_DEPTH_CM;
        let beside_area = p.y.abs() < PENALTY_HALF_WIDTH_CM + RADIUS_CM;
        // The opponents' area: partly inside at most (its front line within the bot, with 4 cm to spare).
        if beside_area && p.x > area_front + RADIUS_CM - 4.0 {
            p.x = area_front + RADIUS_CM - 4.0;
        }
        // Its own area: partly inside at most, or (a field player) wholly outside with 10 cm to spare.
        let own_limit = if self.keep_out_of_own_area { RADIUS_CM + 10.0 } else { -RADIUS_CM + 4.0 };
        if p.y.abs() < PENALTY_HALF_WIDTH_CM + RADIUS_CM + 10.0 && p.x < -area_front + own_limit {
            p.x = -area_front + own_limit;
        }
        // A field player keeps out of its own end's corners, where attackers would pin it against the end wall.
        if self.keep_out_of_own_area || self.own_half_only {
            p.x = p.x.max(-view.half_length_cm + RADIUS_CM + OWN_END_MARGIN_CM);
        }
        if self.own_half_only {
            p.x = p.x.min(-RADIUS_CM);
        }
        p
    }
}

/// Closer than this to something (a wall, a robot), a sensor pushes the bot away, in cm.
const TOO_CLOSE_CM: f64 = 9.0;

/// Drives towards `target` (clamped into `region`) at up to `speed`, slowing in the last `settle_cm`, turning to
/// keep facing the goal it attacks. A distance sensor closer than [`TOO_CLOSE_CM`] to something that is not the
/// ball pushes it away (a wall it would touch, a robot it would bump).
pub(super) fn drive_to(
    api: &mut RobotApi<'_>,
    map: &mut FieldMap,
    view: &View,
    region: Region,
    target: Point,
    speed: f64,
    settle_cm: f64,
) -> Result<(), ApiError> {
    let target = region.clamp(view, target);
    let to = target.minus(view.at);
    let distance = to.length();
    let speed = speed * (distance / settle_cm).min(1.0);
    drive_along(api, map, view, to.unit().times(speed))
}

/// Drives with `velocity` (percent of full speed, on the field), kept off the walls.
fn drive_along(api: &mut RobotApi<'_>, map: &mut FieldMap, view: &View, velocity: Point) -> Result<(), ApiError> {
    // On the field: no further towards a wall the bot is already close to.
    let mut velocity = velocity;
    let max_x = view.half_length_cm - RADIUS_CM - WALL_MARGIN_CM;
    let max_y = view.half_width_cm - RADIUS_CM - WALL_MARGIN_CM;
    if view.at.x.abs() > max_x && velocity.x * view.at.x > 0.0 {
        velocity.x = -view.at.x.signum() * 15.0;
    }
    if view.at.y.abs() > max_y && velocity.y * view.at.y > 0.0 {
        velocity.y = -view.at.y.signum() * 15.0;
    }
    map.asked = velocity.times(CM_PER_S_AT_FULL / 100.0);
    // In the robot's own frame: forward x, left y.
    let direction = (velocity.angle_deg() - view.heading_deg).to_radians();
    let speed = velocity.length();
    let (mut x, mut y) = (libm::cos(direction) * speed, libm::sin(direction) * speed);
    let ball_deg = view.ball.map(|(_, d, _)| d);
    // How far the walls are by the position estimate, in the robot's directions (it faces the goal it attacks).
    let wall_gaps = [
        view.half_length_cm - RADIUS_CM - view.at.x,
        view.half_width_cm - RADIUS_CM - view.at.y,
        view.half_length_cm - RADIUS_CM + view.at.x,
        view.half_width_cm - RADIUS_CM + view.at.y,
    ];
    for (sensor, facing_deg) in [(0, 0.0f64), (1, 90.0), (2, 180.0), (3, -90.0)] {
        // A sensor pointing at the ball sees the ball, not a wall: then only the estimate tells where the wall is.
        let sees_ball =
            ball_deg.is_some_and(|ball| (libm::fmod(ball - facing_deg + 540.0, 360.0) - 180.0).abs() < 20.0);
        let gap = if sees_ball { wall_gaps[sensor] } else { view.readings[sensor].min(wall_gaps[sensor]) };
        if gap < TOO_CLOSE_CM {
            let (cx, cy) = (libm::cos(facing_deg.to_radians()), libm::sin(facing_deg.to_radians()));
            // No further towards it, and a push away.
            let towards = x * cx + y * cy;
            if towards > 0.0 {
                x -= towards * cx;
                y -= towards * cy;
            }
            let push = (TOO_CLOSE_CM - gap) / TOO_CLOSE_CM * 60.0;
            x -= cx * push;
            y -= cy * push;
        }
    }
    let turn = (-view.heading_deg * 0.8).clamp(-60.0, 60.0);
    api.drive(libm::atan2(y, x).to_degrees(), libm::hypot(x, y).min(100.0), turn)
}
