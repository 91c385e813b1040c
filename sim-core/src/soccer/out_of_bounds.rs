//! Out of bounds: a robot that touches the field's wall, or is fully inside the
//! opponents' penalty area, is off for a minute (the clock runs). It comes back
//! on the free neutral spot furthest from the ball, facing its own goal.
//!
//! "Fully inside a penalty area" (`../shared/RCJ.md`) is read as the opponents'
//! one: a robot defending its own goal is handled by multiple defence.

use crate::data::field::SoccerMarks;
use crate::events::RefereeRule;
use crate::geometry::Vec2;

use super::{Off, Pitch, Referee};

/// Clearance under which a robot counts as touching the wall, in cm.
const TOUCH_CM: f32 = 0.5;

/// Points on a robot's outline (and its centre), to test "fully inside" and "partly inside".
pub(super) fn outline(centre: Vec2, radius_cm: f32) -> impl Iterator<Item = Vec2> {
    (0..8)
        .map(move |k| centre + Vec2::from_angle(k as f32 * core::f32::consts::FRAC_PI_4) * radius_cm)
        .chain(core::iter::once(centre))
}

/// Why the robot at `centre` is out of bounds, if it is. `attacks` is the side (−1/+1) of the goal it attacks.
pub(super) fn violation(
    marks: &SoccerMarks,
    half_arena_cm: [f32; 2],
    centre: Vec2,
    radius_cm: f32,
    attacks: f32,
) -> Option<&'static str> {
    let touches_wall = centre.x.abs() + radius_cm >= half_arena_cm[0] - TOUCH_CM
        || centre.y.abs() + radius_cm >= half_arena_cm[1] - TOUCH_CM;
    if touches_wall {
        return Some("touched the wall");
    }
    if outline(centre, radius_cm).all(|p| marks.in_penalty_area(attacks, [p.x, p.y])) {
        return Some("went fully into the opponents' penalty area");
    }
    None
}

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    if !referee.params.out_of_bounds {
        return;
    }
    for i in 0..pitch.robots.len() {
        if !referee.in_play(i) {
            continue;
        }
        let attacks = -referee.teams[i].defends(referee.state.half);
        let at = pitch.robot_pos(i);
        let Some(why) = violation(&referee.marks, pitch.half_arena_cm, at, pitch.robot_radius(i), attacks) else {
            continue;
        };
        let secs = referee.params.out_secs;
        let text = format!("{} {why}: out of bounds, off for {secs:.0} s.", pitch.robots[i].slot);
        pitch.call(RefereeRule::OutOfBounds, Some(i), Some(referee.teams[i]), at, text);
        referee.state.off[i] =
            Some(Off { back_at_tick: pitch.tick + pitch.ticks(secs), until_kickoff: false, out_of_bounds: true });
        pitch.bench(i);
    }
}

/// Robots whose time off is over come back on the free neutral spot furthest from the ball.
pub(super) fn bring_back(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    for i in 0..pitch.robots.len() {
        let Some(off) = referee.state.off[i] else { continue };
        if off.until_kickoff || pitch.tick < off.back_at_tick || pitch.crashed[i] {
            continue;
        }
        let ball = pitch.ball().map_or(Vec2::default(), |(b, _)| b);
        let spot = referee.spot_from(pitch, ball, true);
        referee.state.off[i] = None;
        let pose = referee.facing_own_goal(i, spot);
        pitch.place_robot(i, pose);
        referee.state.robot_anchor[i] = (spot, pitch.tick);
        let text = format!("{} is back in play on a neutral spot.", pitch.robots[i].slot);
        pitch.call(RefereeRule::BackInPlay, Some(i), Some(referee.teams[i]), spot, text);
    }
}
