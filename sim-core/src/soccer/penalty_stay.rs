//! The Soccer Simulation league's penalty-area rule (`simulation` rules only; rcj-soccersim's
//! `check_robots_in_penalty_area`): a robot whose centre stays inside a penalty area for longer than allowed (15 s),
//! out of it for no longer than the grace (2 s) in between ([`super::area_timer`]), is moved to the free neutral
//! spot furthest from it, facing the goal it attacks, and plays on.

use crate::data::field::SoccerMarks;
use crate::events::RefereeRule;
use crate::geometry::Vec2;

use super::{Pitch, Placing, Referee};

/// Whether `centre` is in the penalty area on `side`, as rcj-soccersim judges it (`is_in_*_penalty`): strictly past
/// the area's front line and strictly within its width, a plain rectangle reaching back into the goal.
pub(super) fn centre_in_area(marks: &SoccerMarks, side: f32, centre: Vec2) -> bool {
    let [depth, width] = marks.penalty_area_cm;
    side * centre.x > marks.half_playing_cm[0] - depth && centre.y.abs() < width / 2.0
}

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    let Some(stay) = referee.params.penalty_area_stay else { return };
    let now_secs = pitch.tick as f64 * pitch.tick_secs;
    for i in 0..pitch.robots.len() {
        if !referee.in_play(i) {
            continue;
        }
        let at = pitch.robot_pos(i);
        let inside = [-1.0, 1.0].into_iter().any(|side| centre_in_area(&referee.marks, side, at));
        let timer = &mut referee.state.area_timers[i];
        timer.track(inside, now_secs, f64::from(stay.reset_after_secs));
        if !timer.is_violating(now_secs, f64::from(stay.allowed_secs)) {
            continue;
        }
        let Some(spot) = referee.spot_from(pitch, Placing::Robot(i), at, true) else { continue };
        let text = format!(
            "{} stayed in a penalty area for more than {:.0} s: it moves to the free neutral spot furthest from it.",
            pitch.robots[i].slot, stay.allowed_secs
        );
        pitch.call(RefereeRule::PenaltyAreaStay, Some(i), Some(referee.teams[i]), at, text);
        let pose = referee.facing_attack(i, spot);
        pitch.place_robot(i, pose);
        referee.reset_robot_timers(pitch, i);
    }
}
