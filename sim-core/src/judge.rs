//! What a challenge's judge (the soccer referee, the Rescue Line scorer) may
//! look at and change during a tick: robot and ball positions, placing bodies,
//! and the event log. Each judge adds its own calls in its own module.

use crate::api::BallInfo;
use crate::events::Event;
use crate::geometry::Vec2;
use crate::physics::{BodyPose, Physics};
use crate::robot::Robot;

/// The world as a judge sees it during one tick.
pub(crate) struct Pitch<'a> {
    pub physics: &'a mut Physics,
    pub robots: &'a mut [Robot],
    pub balls: &'a [BallInfo],
    pub events: &'a mut Vec<Event>,
    /// Ticks run so far (the tick just finished).
    pub tick: u64,
    /// Ticks in the whole run.
    pub total_ticks: u64,
    /// Seconds per tick.
    pub tick_secs: f64,
    /// Microseconds per tick (for exact event times).
    pub tick_us: u64,
    /// Per robot: its program stopped with an error.
    pub crashed: &'a [bool],
    /// Half the arena (to the walls) `[x, y]` in cm.
    pub half_arena_cm: [f32; 2],
}

impl Pitch<'_> {
    pub fn robot_pos(&self, i: usize) -> Vec2 {
        self.physics.pose(self.robots[i].body).position_cm
    }

    pub fn robot_radius(&self, i: usize) -> f32 {
        self.robots[i].kit.body.enclosing_diameter_cm() / 2.0
    }

    /// The (first) ball's centre and radius.
    pub fn ball(&self) -> Option<(Vec2, f32)> {
        self.balls.first().map(|b| (self.physics.pose(b.body).position_cm, b.diameter_cm / 2.0))
    }

    /// The (first) ball's velocity in cm/s.
    pub fn ball_velocity(&self) -> Vec2 {
        self.balls.first().map_or(Vec2::default(), |b| self.physics.velocity(b.body).0)
    }

    /// Simulated seconds at this tick, computed like [`crate::World::sim_secs`].
    pub fn seconds(&self) -> f64 {
        self.tick as f64 * self.tick_us as f64 / 1e6
    }

    pub fn ticks(&self, secs: f32) -> u64 {
        (f64::from(secs) / self.tick_secs).round() as u64
    }

    /// Puts the ball on `spot`, at rest.
    pub fn place_ball(&mut self, spot: Vec2) {
        if let Some(ball) = self.balls.first() {
            self.physics.place(ball.body, BodyPose { position_cm: spot, angle_rad: 0.0 });
        }
    }

    /// Puts robot `i` on the field at `pose`, at rest.
    pub fn place_robot(&mut self, i: usize, pose: BodyPose) {
        let body = self.robots[i].body;
        self.physics.set_in_play(body, true);
        self.physics.place(body, pose);
    }
}
