//! The Soccer Simulation league's penalty-area rule (`simulation` rules only):
//! a robot that stays (partly) inside a penalty area longer than allowed
//! (15 s) is moved to the free neutral spot furthest from the ball.

use crate::events::RefereeRule;

use super::out_of_bounds::outline;
use super::{Pitch, Referee};

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    let Some(limit_secs) = referee.params.penalty_area_max_secs else { return };
    if pitch.ball().is_none() {
        return;
    }
    for i in 0..pitch.robots.len() {
        let inside = referee.in_play(i)
            && [-1.0, 1.0].into_iter().any(|side| {
                outline(pitch.robot_pos(i), pitch.robot_radius(i))
                    .any(|p| referee.marks.in_penalty_area(side, [p.x, p.y]))
            });
        if !inside {
            referee.state.in_area_since[i] = None;
            continue;
        }
        let since = *referee.state.in_area_since[i].get_or_insert(pitch.tick);
        if ((pitch.tick - since) as f64 * pitch.tick_secs) < f64::from(limit_secs) {
            continue;
        }
        let at = pitch.robot_pos(i);
        let text = format!(
            "{} stayed in a penalty area for {limit_secs:.0} s: it moves to a neutral spot.",
            pitch.robots[i].slot
        );
        pitch.call(RefereeRule::PenaltyAreaStay, Some(i), Some(referee.teams[i]), at, text);
        referee.move_to_furthest_spot(pitch, i);
    }
}
