//! Stage props in a running world: performers stepped along their scripted paths every tick (kinematic bodies
//! robots bump into and sensors see), and boxes robots push (dynamic bodies that slide to a stop).

use rapier2d::prelude::RigidBodyHandle;

use crate::data::music::Song;
use crate::data::props::{PERFORMER_DEPTH_CM, Prop};
use crate::geometry::Vec2;
use crate::physics::{BodyPose, Physics};

/// How fast a performer turns to face the way they walk, in radians per second (a calm half turn a second).
const PERFORMER_TURN_RAD_PER_S: f32 = std::f32::consts::PI;

/// The props of a world and their bodies, in scenario order.
pub(crate) struct StageProps {
    bodies: Vec<PropBody>,
}

struct PropBody {
    body: RigidBodyHandle,
    /// A performer's path; `None` for a box.
    walk: Option<Walk>,
}

/// A performer's path in seconds.
struct Walk {
    /// `(secs, position)` in time order.
    points: Vec<(f64, Vec2)>,
    repeat: bool,
    /// Where the performer faces now, in radians from +x.
    facing_rad: f32,
}

impl StageProps {
    /// Adds the scenario's props to `physics`; beats in performer paths are timed by `song`.
    pub fn new(props: &[Prop], song: &Song, physics: &mut Physics) -> Self {
        let bodies = props
            .iter()
            .map(|prop| match prop {
                Prop::Performer { shoulders_cm, heading_deg, path, repeat, .. } => {
                    let points: Vec<(f64, Vec2)> = path
                        .iter()
                        .map(|p| {
                            let secs = p.secs.unwrap_or_else(|| song.secs_at(p.beat.unwrap_or_default()));
                            (secs, Vec2::new(p.at[0], p.at[1]))
                        })
                        .collect();
                    let walk = Walk { points, repeat: *repeat, facing_rad: (heading_deg + 90.0).to_radians() };
                    let pose = BodyPose { position_cm: walk.position_at(0.0), angle_rad: walk.facing_rad };
                    PropBody { body: physics.add_performer(pose, *shoulders_cm, PERFORMER_DEPTH_CM), walk: Some(walk) }
                }
                Prop::Box { center, size_cm, angle_deg, mass_g, .. } => {
                    let pose =
                        BodyPose { position_cm: Vec2::new(center[0], center[1]), angle_rad: angle_deg.to_radians() };
                    PropBody { body: physics.add_box(pose, *size_cm, *mass_g), walk: None }
                }
            })
            .collect();
        Self { bodies }
    }

    /// Moves every performer to where their path has them at `secs` (the end of the coming tick).
    pub fn walk(&mut self, physics: &mut Physics, secs: f64, dt_secs: f32) {
        for prop in &mut self.bodies {
            let Some(walk) = &mut prop.walk else { continue };
            let now = physics.pose(prop.body).position_cm;
            let next = walk.position_at(secs);
            let step = next - now;
            if step.length() > 0.05 {
                let turn = wrap_angle(step.angle() - walk.facing_rad);
                let most = PERFORMER_TURN_RAD_PER_S * dt_secs;
                walk.facing_rad = wrap_angle(walk.facing_rad + turn.clamp(-most, most));
            }
            physics.move_kinematic(prop.body, BodyPose { position_cm: next, angle_rad: walk.facing_rad });
        }
    }

    /// Every prop's body, in scenario order (for recording and hashing).
    pub fn bodies(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        self.bodies.iter().map(|p| p.body)
    }

    /// How many props there are.
    pub fn len(&self) -> usize {
        self.bodies.len()
    }
}

impl Walk {
    /// Where the path has the performer at `secs`: waiting at the first point before its time, walking in a
    /// straight line between points, at the last point after it (or round again when the path repeats).
    fn position_at(&self, secs: f64) -> Vec2 {
        let (Some(&(first_t, first)), Some(&(last_t, last))) = (self.points.first(), self.points.last()) else {
            return Vec2::default();
        };
        let period = last_t - first_t;
        let t = if self.repeat && period > 0.0 && secs > last_t { first_t + (secs - first_t) % period } else { secs };
        if t <= first_t {
            return first;
        }
        for pair in self.points.windows(2) {
            let ((t0, p0), (t1, p1)) = (pair[0], pair[1]);
            if t <= t1 {
                let share = if t1 > t0 { ((t - t0) / (t1 - t0)) as f32 } else { 1.0 };
                return p0 + (p1 - p0) * share;
            }
        }
        last
    }
}

/// An angle in `-π ..= π`.
fn wrap_angle(angle: f32) -> f32 {
    let turn = std::f32::consts::TAU;
    let a = angle % turn;
    if a > std::f32::consts::PI {
        a - turn
    } else if a < -std::f32::consts::PI {
        a + turn
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk(points: &[(f64, [f32; 2])], repeat: bool) -> Walk {
        Walk { points: points.iter().map(|&(t, p)| (t, Vec2::new(p[0], p[1]))).collect(), repeat, facing_rad: 0.0 }
    }

    #[test]
    fn a_performer_waits_walks_and_stays() {
        let w = walk(&[(2.0, [0.0, 0.0]), (4.0, [100.0, 0.0]), (5.0, [100.0, 50.0])], false);
        assert_eq!(w.position_at(0.0), Vec2::new(0.0, 0.0));
        assert_eq!(w.position_at(3.0), Vec2::new(50.0, 0.0));
        assert_eq!(w.position_at(4.5), Vec2::new(100.0, 25.0));
        assert_eq!(w.position_at(60.0), Vec2::new(100.0, 50.0));
    }

    /// How far a robot driving at 30 cm/s for a second pushes a box, ball or robot standing 30 cm ahead (cm).
    fn pushed(target: &str) -> f32 {
        let mut physics = Physics::new(crate::physics::SimParams::STANDARD);
        let kit = crate::builtin::kit("lego-small").expect("lego-small is built in");
        let at = BodyPose { position_cm: Vec2::default(), angle_rad: 0.0 };
        let body = match target {
            "box" => physics.add_box(at, [16.0, 16.0], 150.0),
            "ball" => physics.add_ball(&crate::data::scenario::BallPlacement {
                x_cm: 0.0,
                y_cm: 0.0,
                diameter_cm: 7.4,
                mass_g: 80.0,
                kind: crate::data::scenario::BallKind::Ir,
                velocity_cm_per_s: [0.0, 0.0],
            }),
            _ => physics.add_robot(&kit, at),
        };
        let robot = physics.add_robot(&kit, BodyPose { position_cm: Vec2::new(-30.0, 0.0), angle_rad: 0.0 });
        physics.prepare();
        for _ in 0..100 {
            physics.set_velocity(robot, Vec2::new(30.0, 0.0));
            physics.step();
        }
        physics.pose(body).position_cm.x
    }

    #[test]
    fn a_robot_pushes_what_it_drives_into() {
        // Bodies nobody had touched since the first collision pass used to stand like walls.
        for target in ["box", "ball", "robot"] {
            assert!(pushed(target) > 10.0, "the {target} moved {} cm", pushed(target));
        }
    }

    #[test]
    fn a_repeating_path_starts_over() {
        let w = walk(&[(0.0, [0.0, 0.0]), (2.0, [100.0, 0.0]), (4.0, [0.0, 0.0])], true);
        assert_eq!(w.position_at(5.0), Vec2::new(50.0, 0.0));
        assert_eq!(w.position_at(9.0), Vec2::new(50.0, 0.0));
    }
}
