//! The rapier2d world: walls, robot bodies, balls and stage props, stepped at a fixed timestep.
//!
//! The physics world is in **metres** and radians (what rapier is tuned for);
//! everything students and data files see is in cm and degrees.

use rapier2d::prelude::*;

use crate::data::arena::Arena;
use crate::data::kit::{BodyShape, RobotKit};
use crate::data::scenario::BallPlacement;
use crate::geometry::{CM_PER_M, Vec2};

/// Fixed simulation parameters. The timestep is a documented field, never a `step()` argument.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimParams {
    /// Length of one tick in microseconds (10 000 µs = 100 Hz).
    pub tick_us: u64,
}

impl SimParams {
    /// The engine's standard parameters: 100 ticks per simulated second.
    pub const STANDARD: Self = Self { tick_us: 10_000 };

    /// Tick length in seconds.
    pub fn dt_secs(self) -> f32 {
        self.tick_us as f32 / 1e6
    }
}

impl Default for SimParams {
    fn default() -> Self {
        Self::STANDARD
    }
}

/// How fast a rolling ball slows down on carpet, as linear damping (1/s).
const BALL_ROLLING_DAMPING: f32 = 0.35;
/// How fast a pushed box slides to a stop on the stage floor, as linear and angular damping (1/s).
const BOX_SLIDING_DAMPING: f32 = 6.0;

/// Collision groups: walls stop everything; a goal's crossbar stops robots but not the ball.
const WALLS: Group = Group::GROUP_1;
const ROBOTS: Group = Group::GROUP_2;
const BALLS: Group = Group::GROUP_3;
const CROSSBARS: Group = Group::GROUP_4;
/// Stage props: performers and boxes, tall enough to block every sight line.
const PROPS: Group = Group::GROUP_5;

/// A field vector in cm as rapier's, in metres.
fn metres(cm: Vec2) -> Vector {
    Vector::new(cm.x / CM_PER_M, cm.y / CM_PER_M)
}

fn groups(memberships: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(memberships, filter, InteractionTestMode::And)
}

/// What stops a sensor's sight line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sight {
    /// Walls, crossbars, robots and balls (distance and touch sensors).
    Everything,
    /// Everything but goal crossbars: low, like the ball's IR light.
    UnderCrossbars,
    /// Everything but balls: high, like a camera looking at a goal over the ball.
    OverBalls,
}

/// Pose of a body in field units: centre in cm, angle in radians from +x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPose {
    /// Centre in cm.
    pub position_cm: Vec2,
    /// Facing direction in radians counter-clockwise from +x.
    pub angle_rad: f32,
}

impl BodyPose {
    /// Field-frame position of a point given in the body frame (cm).
    pub fn to_world(&self, local_cm: Vec2) -> Vec2 {
        self.position_cm + local_cm.rotated(self.angle_rad)
    }

    /// Body-frame coordinates of a field-frame point (cm).
    pub fn to_local(&self, world_cm: Vec2) -> Vec2 {
        (world_cm - self.position_cm).rotated(-self.angle_rad)
    }
}

/// The rapier world and the handles the simulator needs.
pub struct Physics {
    /// The rapier world (bodies, colliders, pipelines).
    pub world: PhysicsWorld,
}

impl Physics {
    /// An empty world without gravity (we look from above) at `params.tick_us`.
    pub fn new(params: SimParams) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = params.dt_secs();
        Self { world }
    }

    /// Adds the arena's walls and blocks as fixed colliders.
    pub fn add_walls(&mut self, arena: &Arena) {
        let mut segments: Vec<([f32; 2], [f32; 2], f32, bool)> =
            arena.walls.iter().map(|w| (w.from, w.to, w.thickness_cm, w.ball_passes)).collect();
        if arena.border_walls {
            let t = crate::data::arena::default_wall_thickness_cm();
            let (hw, hh) = (arena.width_cm / 2.0 + t / 2.0, arena.height_cm / 2.0 + t / 2.0);
            segments.extend([
                ([-hw, -hh], [hw, -hh], t, false),
                ([hw, -hh], [hw, hh], t, false),
                ([hw, hh], [-hw, hh], t, false),
                ([-hw, hh], [-hw, -hh], t, false),
            ]);
        }
        for (from, to, thickness_cm, ball_passes) in segments {
            let (a, b) = (Vec2::new(from[0], from[1]), Vec2::new(to[0], to[1]));
            let mid = (a + b) * 0.5;
            let half_len = a.distance(b) / 2.0 + thickness_cm / 2.0;
            let collider = ColliderBuilder::cuboid(half_len / CM_PER_M, thickness_cm / 2.0 / CM_PER_M)
                .translation(Vector::new(mid.x / CM_PER_M, mid.y / CM_PER_M))
                .rotation((b - a).angle())
                .friction(0.3)
                .restitution(0.3)
                .collision_groups(if ball_passes { groups(CROSSBARS, ROBOTS) } else { groups(WALLS, Group::ALL) })
                .build();
            self.world.colliders.insert(collider);
        }
        for block in &arena.blocks {
            let collider =
                ColliderBuilder::cuboid(block.size_cm[0] / 2.0 / CM_PER_M, block.size_cm[1] / 2.0 / CM_PER_M)
                    .translation(Vector::new(block.center[0] / CM_PER_M, block.center[1] / CM_PER_M))
                    .rotation(block.angle_deg.to_radians())
                    .friction(0.5)
                    .restitution(0.1)
                    .collision_groups(groups(WALLS, Group::ALL))
                    .build();
            self.world.colliders.insert(collider);
        }
    }

    /// Adds a robot body; returns its body handle.
    pub fn add_robot(&mut self, kit: &RobotKit, pose: BodyPose) -> RigidBodyHandle {
        let body = RigidBodyBuilder::dynamic()
            .translation(metres(pose.position_cm))
            .rotation(pose.angle_rad)
            .can_sleep(false)
            .build();
        let handle = self.world.bodies.insert(body);
        let shape = match kit.body {
            BodyShape::Box { length_cm, width_cm } => {
                ColliderBuilder::cuboid(length_cm / 2.0 / CM_PER_M, width_cm / 2.0 / CM_PER_M)
            }
            BodyShape::Circle { diameter_cm } => ColliderBuilder::ball(diameter_cm / 2.0 / CM_PER_M),
        };
        let collider = shape
            .mass(kit.mass_g / 1000.0)
            .friction(0.4)
            .restitution(0.1)
            .collision_groups(groups(ROBOTS, Group::ALL))
            .build();
        self.world.colliders.insert_with_parent(collider, handle, &mut self.world.bodies);
        handle
    }

    /// Adds a ball; returns its body handle.
    pub fn add_ball(&mut self, ball: &BallPlacement) -> RigidBodyHandle {
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(ball.x_cm / CM_PER_M, ball.y_cm / CM_PER_M))
            .linvel(Vector::new(ball.velocity_cm_per_s[0] / CM_PER_M, ball.velocity_cm_per_s[1] / CM_PER_M))
            .linear_damping(BALL_ROLLING_DAMPING)
            .angular_damping(1.0)
            .ccd_enabled(true)
            .can_sleep(false)
            .build();
        let handle = self.world.bodies.insert(body);
        let collider = ColliderBuilder::ball(ball.diameter_cm / 2.0 / CM_PER_M)
            .mass(ball.mass_g / 1000.0)
            .friction(0.2)
            .restitution(0.6)
            .collision_groups(groups(BALLS, WALLS | ROBOTS | BALLS))
            .build();
        self.world.colliders.insert_with_parent(collider, handle, &mut self.world.bodies);
        handle
    }

    /// Adds a performer (a capsule `shoulders_cm` wide and `depth_cm` deep, facing `pose.angle_rad`) that moves
    /// only where [`Physics::move_kinematic`] sends it; returns its body handle.
    pub fn add_performer(&mut self, pose: BodyPose, shoulders_cm: f32, depth_cm: f32) -> RigidBodyHandle {
        let body = RigidBodyBuilder::kinematic_position_based()
            .translation(metres(pose.position_cm))
            .rotation(pose.angle_rad)
            .build();
        let handle = self.world.bodies.insert(body);
        let radius_cm = depth_cm / 2.0;
        let half_height_cm = (shoulders_cm / 2.0 - radius_cm).max(0.0);
        let collider = ColliderBuilder::capsule_y(half_height_cm / CM_PER_M, radius_cm / CM_PER_M)
            .friction(0.4)
            .restitution(0.1)
            .collision_groups(groups(PROPS, Group::ALL))
            .build();
        self.world.colliders.insert_with_parent(collider, handle, &mut self.world.bodies);
        handle
    }

    /// Adds a box robots can push (it slides to a stop on the floor); returns its body handle.
    pub fn add_box(&mut self, pose: BodyPose, size_cm: [f32; 2], mass_g: f32) -> RigidBodyHandle {
        let body = RigidBodyBuilder::dynamic()
            .translation(metres(pose.position_cm))
            .rotation(pose.angle_rad)
            .linear_damping(BOX_SLIDING_DAMPING)
            .angular_damping(BOX_SLIDING_DAMPING)
            .can_sleep(false)
            .build();
        let handle = self.world.bodies.insert(body);
        let collider = ColliderBuilder::cuboid(size_cm[0] / 2.0 / CM_PER_M, size_cm[1] / 2.0 / CM_PER_M)
            .mass(mass_g / 1000.0)
            .friction(0.5)
            .restitution(0.1)
            .collision_groups(groups(PROPS, Group::ALL))
            .build();
        self.world.colliders.insert_with_parent(collider, handle, &mut self.world.bodies);
        handle
    }

    /// Sends a kinematic body (a performer) to `pose` during the next step.
    pub fn move_kinematic(&mut self, handle: RigidBodyHandle, pose: BodyPose) {
        if let Some(body) = self.world.bodies.get_mut(handle) {
            body.set_next_kinematic_translation(metres(pose.position_cm));
            body.set_next_kinematic_rotation(Rotation::from_angle(pose.angle_rad));
        }
    }

    /// Pose of a body in field units.
    pub fn pose(&self, handle: RigidBodyHandle) -> BodyPose {
        let Some(body) = self.world.bodies.get(handle) else {
            return BodyPose { position_cm: Vec2::default(), angle_rad: 0.0 };
        };
        let t = body.translation();
        let rot = body.rotation();
        BodyPose {
            position_cm: Vec2::new(t.x * CM_PER_M, t.y * CM_PER_M),
            angle_rad: libm::atan2f(rot.sin(), rot.cos()),
        }
    }

    /// Linear velocity in cm/s (field frame) and angular velocity in rad/s.
    pub fn velocity(&self, handle: RigidBodyHandle) -> (Vec2, f32) {
        self.world.bodies.get(handle).map_or((Vec2::default(), 0.0), |body| {
            let v = body.linvel();
            (Vec2::new(v.x * CM_PER_M, v.y * CM_PER_M), body.angvel())
        })
    }

    /// Casts a ray from `origin_cm` along `angle_rad`, ignoring `exclude`;
    /// returns the hit collider's body and the distance in cm. `sight` says what stops it.
    pub fn cast_ray(
        &self,
        origin_cm: Vec2,
        angle_rad: f32,
        max_cm: f32,
        exclude: RigidBodyHandle,
        sight: Sight,
    ) -> Option<(Option<RigidBodyHandle>, f32)> {
        let dir = Vec2::from_angle(angle_rad);
        let ray = Ray::new(metres(origin_cm), Vector::new(dir.x, dir.y));
        let stops = match sight {
            Sight::Everything => Group::ALL,
            Sight::UnderCrossbars => WALLS | ROBOTS | BALLS | PROPS,
            Sight::OverBalls => WALLS | ROBOTS | CROSSBARS | PROPS,
        };
        let seen = groups(Group::ALL, stops);
        // A body out of play (a robot waiting beside the field, a victim in a gripper) stops no sight line.
        let bodies = &self.world.bodies;
        let in_play = |_: ColliderHandle, collider: &Collider| {
            collider.parent().is_none_or(|body| bodies.get(body).is_some_and(RigidBody::is_enabled))
        };
        let filter = QueryFilter::default().exclude_rigid_body(exclude).groups(seen).predicate(&in_play);
        let (collider, toi_m) = self.world.cast_ray(&ray, max_cm / CM_PER_M, true, filter)?;
        let parent = self.world.colliders.get(collider).and_then(Collider::parent);
        Some((parent, toi_m * CM_PER_M))
    }

    /// Puts a body at `pose`, at rest (a referee's placement).
    pub fn place(&mut self, handle: RigidBodyHandle, pose: BodyPose) {
        if let Some(body) = self.world.bodies.get_mut(handle) {
            body.set_translation(metres(pose.position_cm), true);
            body.set_rotation(Rotation::from_angle(pose.angle_rad), true);
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(0.0, true);
        }
    }

    /// Sets a body's linear velocity, in cm/s (field frame).
    pub fn set_velocity(&mut self, handle: RigidBodyHandle, velocity_cm: Vec2) {
        if let Some(body) = self.world.bodies.get_mut(handle) {
            body.set_linvel(metres(velocity_cm), true);
        }
    }

    /// Takes a body out of play (`false`: nothing touches it, sensors do not see it) or back in.
    pub fn set_in_play(&mut self, handle: RigidBodyHandle, in_play: bool) {
        if let Some(body) = self.world.bodies.get_mut(handle) {
            body.set_enabled(in_play);
        }
    }

    /// Whether a body is on the field (see [`Physics::set_in_play`]).
    pub fn is_in_play(&self, handle: RigidBodyHandle) -> bool {
        self.world.bodies.get(handle).is_some_and(RigidBody::is_enabled)
    }

    /// Finds the contacts and builds the scene queries before the first step, so sensors see walls and bodies
    /// at once. Every body is woken afterwards: rapier's islands keep a body that was not changed since this
    /// pass asleep (a ball, victim or box a robot bumps into would stand like a wall).
    pub fn prepare(&mut self) {
        self.world.detect_collisions(&(), &());
        let handles: Vec<RigidBodyHandle> = self.world.bodies.iter().map(|(handle, _)| handle).collect();
        for handle in handles {
            if let Some(body) = self.world.bodies.get_mut(handle) {
                body.wake_up(true);
            }
        }
    }

    /// Whether a body touches a wall or block (a collider of no body) after the last step.
    pub fn touches_fixed(&self, handle: RigidBodyHandle) -> bool {
        let Some(body) = self.world.bodies.get(handle) else { return false };
        body.colliders().iter().any(|&collider| {
            self.world.narrow_phase.contact_pairs_with(collider).any(|pair| {
                let other = if pair.collider1 == collider { pair.collider2 } else { pair.collider1 };
                pair.has_any_active_contact() && self.world.colliders.get(other).is_some_and(|c| c.parent().is_none())
            })
        })
    }

    /// Steps the world by one tick.
    pub fn step(&mut self) {
        self.world.step();
    }
}
