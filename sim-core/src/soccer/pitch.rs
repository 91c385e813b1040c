//! What the referee may look at and change: robot and ball positions, placing
//! bodies on spots, taking robots off the field, and writing its calls.

use crate::api::BallInfo;
use crate::events::{Event, EventKind, RefereeCall, RefereeRule};
use crate::geometry::Vec2;
use crate::physics::{BodyPose, Physics};
use crate::robot::Robot;

use super::{Referee, Team};

/// The world as the referee sees it during one tick.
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

    /// Writes a call into the event log.
    pub fn call(&mut self, kind: RefereeRule, robot: Option<usize>, team: Option<Team>, at: Vec2, explanation: String) {
        let slot = robot.map(|i| self.robots[i].slot.clone());
        let call =
            RefereeCall { kind, slot, team: team.map(|t| t.name().to_owned()), at_cm: [at.x, at.y], explanation };
        self.events.push(Event { t_secs: self.seconds(), kind: EventKind::Referee(call) });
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

    /// Takes robot `i` off the field: it waits beside the field, where nothing touches it.
    pub fn bench(&mut self, i: usize) {
        let body = self.robots[i].body;
        let x = -self.half_arena_cm[0] + 15.0 + 30.0 * i as f32;
        let bench = BodyPose { position_cm: Vec2::new(x, -self.half_arena_cm[1] - 20.0), angle_rad: 0.0 };
        self.physics.place(body, bench);
        self.physics.set_in_play(body, false);
    }
}

impl Referee {
    /// Neutral spots no robot in play stands on and the ball is not on.
    pub(crate) fn free_spots(&self, pitch: &Pitch<'_>) -> Vec<Vec2> {
        let ball = pitch.ball();
        self.marks
            .neutral_spots
            .iter()
            .map(|s| Vec2::new(s[0], s[1]))
            .filter(|spot| {
                let robot_near = (0..pitch.robots.len())
                    .any(|i| self.in_play(i) && pitch.robot_pos(i).distance(*spot) < pitch.robot_radius(i) + 4.0);
                let ball_near = ball.is_some_and(|(b, r)| b.distance(*spot) < r + 4.0);
                !robot_near && !ball_near
            })
            .collect()
    }

    /// The free neutral spot furthest from (`furthest`) or nearest to `from`; the centre spot if none is free.
    pub(crate) fn spot_from(&self, pitch: &Pitch<'_>, from: Vec2, furthest: bool) -> Vec2 {
        let spots = self.free_spots(pitch);
        let by_distance = |a: &&Vec2, b: &&Vec2| a.distance(from).total_cmp(&b.distance(from));
        let chosen = if furthest { spots.iter().max_by(by_distance) } else { spots.iter().min_by(by_distance) };
        chosen.copied().unwrap_or_default()
    }

    /// A robot placed back facing its own goal, as the rules ask.
    pub(crate) fn facing_own_goal(&self, i: usize, at: Vec2) -> BodyPose {
        let own = self.teams[i].defends(self.state.half);
        BodyPose { position_cm: at, angle_rad: if own < 0.0 { core::f32::consts::PI } else { 0.0 } }
    }
}
