//! The soccer referee's own use of the pitch ([`crate::judge::Pitch`]): writing
//! its calls, taking robots off the field, and finding free neutral spots.

use crate::events::{Event, EventKind, RefereeCall, RefereeRule};
use crate::geometry::Vec2;
pub(crate) use crate::judge::Pitch;
use crate::physics::BodyPose;

use super::{Referee, Team};

impl Pitch<'_> {
    /// Writes a call into the event log.
    pub fn call(&mut self, kind: RefereeRule, robot: Option<usize>, team: Option<Team>, at: Vec2, explanation: String) {
        let slot = robot.map(|i| self.robots[i].slot.clone());
        let call =
            RefereeCall { kind, slot, team: team.map(|t| t.name().to_owned()), at_cm: [at.x, at.y], explanation };
        self.events.push(Event { t_secs: self.seconds(), kind: EventKind::Referee(call) });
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
