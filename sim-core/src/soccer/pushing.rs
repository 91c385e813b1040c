//! Pushing: in a penalty area, an attacker pushes a defender while one of them
//! is at the ball. The ball goes to the free neutral spot furthest from it (so
//! no goal can follow from the push).

use crate::events::RefereeRule;

use super::out_of_bounds::outline;
use super::{Pitch, Referee};

/// Gap under which two bodies count as touching, in cm.
const CONTACT_CM: f32 = 1.0;

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    if !referee.params.pushing {
        return;
    }
    let Some((ball, ball_r)) = pitch.ball() else { return };
    let n = pitch.robots.len();
    let at_ball =
        |pitch: &Pitch<'_>, i: usize| pitch.robot_pos(i).distance(ball) <= pitch.robot_radius(i) + ball_r + CONTACT_CM;
    for defender in 0..n {
        if !referee.in_play(defender) {
            continue;
        }
        let own = referee.teams[defender].defends(referee.state.half);
        let in_area = |pitch: &Pitch<'_>, i: usize| {
            outline(pitch.robot_pos(i), pitch.robot_radius(i)).any(|p| referee.marks.in_penalty_area(own, [p.x, p.y]))
        };
        if !in_area(pitch, defender) {
            continue;
        }
        let pusher = (0..n).find(|&attacker| {
            referee.teams[attacker] != referee.teams[defender]
                && referee.in_play(attacker)
                && pitch.robot_gap(attacker, defender) <= CONTACT_CM
                && (at_ball(pitch, attacker) || at_ball(pitch, defender))
        });
        let Some(attacker) = pusher else { continue };
        let spot = referee.ball_spot_from(pitch, ball, true);
        let text = format!(
            "Pushing: {} pushed {} in the penalty area while at the ball; the ball goes to a neutral spot.",
            pitch.robots[attacker].slot, pitch.robots[defender].slot
        );
        let at = pitch.robot_pos(attacker);
        pitch.call(RefereeRule::Pushing, Some(attacker), Some(referee.teams[attacker]), at, text);
        pitch.place_ball(spot);
        referee.state.ball_anchor = (spot, pitch.tick);
        return;
    }
}
