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

    /// The gap between robots `a` and `b`, in cm (negative when they overlap).
    pub fn robot_gap(&self, a: usize, b: usize) -> f32 {
        self.robot_pos(a).distance(self.robot_pos(b)) - self.robot_radius(a) - self.robot_radius(b)
    }

    /// The gap between robot `i` and the ball, in cm (infinite with no ball).
    pub fn ball_gap(&self, i: usize) -> f32 {
        self.ball().map_or(f32::INFINITY, |(ball, r)| self.robot_pos(i).distance(ball) - self.robot_radius(i) - r)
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

/// Room left between a placed robot or ball and everything already on the field, in cm (so two robots are never
/// placed touching, let alone on top of each other).
pub(crate) const PLACEMENT_MARGIN_CM: f32 = 2.0;

/// What a neutral spot is wanted for: the ball, or robot `i` (which does not block a spot for itself).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Placing {
    /// The ball.
    Ball,
    /// Robot `i`.
    Robot(usize),
}

impl Referee {
    /// The radius of what is placed, in cm.
    fn radius_of(pitch: &Pitch<'_>, placing: Placing) -> f32 {
        match placing {
            Placing::Ball => pitch.ball().map_or(0.0, |(_, r)| r),
            Placing::Robot(i) => pitch.robot_radius(i),
        }
    }

    /// Neutral spots where `placing` fits: at least both radii and [`PLACEMENT_MARGIN_CM`] from every robot in play
    /// and from the ball.
    pub(crate) fn free_spots(&self, pitch: &Pitch<'_>, placing: Placing) -> Vec<Vec2> {
        let radius = Self::radius_of(pitch, placing);
        let ball = pitch.ball().filter(|_| placing != Placing::Ball);
        self.marks
            .neutral_spots
            .iter()
            .map(|s| Vec2::new(s[0], s[1]))
            .filter(|spot| {
                let robot_near = (0..pitch.robots.len()).filter(|&i| Placing::Robot(i) != placing).any(|i| {
                    let clearance = (pitch.robot_radius(i) + radius + PLACEMENT_MARGIN_CM)
                        .max(self.params.spots.occupied_within_cm);
                    self.in_play(i) && pitch.robot_pos(i).distance(*spot) < clearance
                });
                let ball_near = ball.is_some_and(|(b, r)| {
                    b.distance(*spot) < (r + radius + PLACEMENT_MARGIN_CM).max(self.params.spots.occupied_within_cm)
                });
                !robot_near && !ball_near
            })
            .collect()
    }

    /// The free neutral spot (for `placing`) furthest from (`furthest`) or nearest to `from`; `None` when every
    /// spot is taken (the robot then waits off the field, the call waits a tick).
    pub(crate) fn spot_from(&self, pitch: &Pitch<'_>, placing: Placing, from: Vec2, furthest: bool) -> Option<Vec2> {
        let spots = self.free_spots(pitch, placing);
        let by_distance = |a: &&Vec2, b: &&Vec2| a.distance(from).total_cmp(&b.distance(from));
        let chosen = if furthest { spots.iter().max_by(by_distance) } else { spots.iter().min_by(by_distance) };
        chosen.copied()
    }

    /// The spot a lack of progress sends `placing` to: the nearest free neutral spot (RCJ), or one of the
    /// [`super::rules::SpotRule::nearest_of`] nearest drawn from the seed (the Simulation league: "random.choice(
    /// nearest_spots[:3])"). `None` when every spot is taken.
    pub(crate) fn lack_of_progress_spot(&mut self, pitch: &Pitch<'_>, placing: Placing, from: Vec2) -> Option<Vec2> {
        let mut spots = self.free_spots(pitch, placing);
        spots.sort_by(|a, b| a.distance(from).total_cmp(&b.distance(from)));
        spots.truncate(self.params.spots.nearest_of.max(1));
        match spots.len() {
            0 => None,
            1 => Some(spots[0]),
            n => Some(spots[self.rng.below(n)]),
        }
    }

    /// For a ball that must be moved now (it left the field, a goal was not granted): the free spot as
    /// [`Referee::spot_from`] picks it, else the neutral spot with the most room around it.
    pub(crate) fn ball_spot_from(&self, pitch: &Pitch<'_>, from: Vec2, furthest: bool) -> Vec2 {
        self.spot_from(pitch, Placing::Ball, from, furthest).unwrap_or_else(|| {
            let room = |spot: Vec2| {
                (0..pitch.robots.len())
                    .filter(|&i| self.in_play(i))
                    .map(|i| spot.distance(pitch.robot_pos(i)) - pitch.robot_radius(i))
                    .fold(f32::INFINITY, f32::min)
            };
            self.marks
                .neutral_spots
                .iter()
                .map(|s| Vec2::new(s[0], s[1]))
                .max_by(|a, b| room(*a).total_cmp(&room(*b)))
                .unwrap_or_default()
        })
    }

    /// Moves robot `i` to the free neutral spot furthest from the ball, facing its own goal; when no spot is free
    /// it waits off the field and comes back as soon as one is ([`super::out_of_bounds::bring_back`]). Returns
    /// where it went, if it went on.
    pub(crate) fn move_to_furthest_spot(&mut self, pitch: &mut Pitch<'_>, i: usize) -> Option<Vec2> {
        let ball = pitch.ball().map_or(Vec2::default(), |(b, _)| b);
        match self.spot_from(pitch, Placing::Robot(i), ball, true) {
            Some(spot) => {
                let pose = self.facing_own_goal(i, spot);
                pitch.place_robot(i, pose);
                self.reset_robot_timers(pitch, i);
                Some(spot)
            }
            None => {
                self.state.off[i] = Some(super::Off { back_at_tick: pitch.tick, out_of_bounds: false });
                pitch.bench(i);
                None
            }
        }
    }

    /// A robot placed facing the goal it attacks (rcj-soccersim puts moved robots back in their starting rotation).
    pub(crate) fn facing_attack(&self, i: usize, at: Vec2) -> BodyPose {
        let own = self.teams[i].defends(self.state.half);
        BodyPose { position_cm: at, angle_rad: if own < 0.0 { 0.0 } else { core::f32::consts::PI } }
    }

    /// A robot placed back facing its own goal, as the rules ask.
    pub(crate) fn facing_own_goal(&self, i: usize, at: Vec2) -> BodyPose {
        let own = self.teams[i].defends(self.state.half);
        BodyPose { position_cm: at, angle_rad: if own < 0.0 { core::f32::consts::PI } else { 0.0 } }
    }
}
