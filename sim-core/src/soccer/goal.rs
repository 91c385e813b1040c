//! Goals: the ball touches the back wall of a goal. The team defending that goal
//! concedes (an own goal counts for the other team) and kicks off. The match goes
//! on whatever the difference: only the final score is trimmed ([`Referee::score`]).
//!
//! "Any goal scored by the penalized team while the penalized robot is on the field will not be granted" (RCJ
//! Soccer rules, Out of bounds): a goal does not count when a robot of the scoring team is out of bounds and not
//! yet removed. This referee removes a robot the moment it is out, so that is a robot out of bounds at the moment
//! the ball goes in, or the one that played the ball last and was sent off since (the ball it pushed as it went out
//! rolls on — a human referee would still be lifting it). A goal a teammate scores while it serves its minute
//! counts: the team plays one short.

use crate::data::field::SoccerMarks;
use crate::events::RefereeRule;
use crate::geometry::Vec2;

use super::{Pitch, Referee, Team, kickoff, out_of_bounds};

/// The side (−1 west, +1 east) whose goal's back wall the ball touches, if any.
pub(super) fn goal_side(marks: &SoccerMarks, ball: Vec2, ball_radius_cm: f32) -> Option<f32> {
    let back = marks.half_playing_cm[0] + marks.goal_depth_cm;
    let inside_width = ball.y.abs() <= marks.goal_width_cm / 2.0;
    (inside_width && ball.x.abs() + ball_radius_cm >= back - 0.5).then(|| ball.x.signum())
}

/// The side whose goal the ball's centre is in, rcj-soccersim's way (`is_in_*_goal`): past the goal line by
/// `past_cm` (negative: short of it), strictly within the goal's width and 1 mm short of its back wall.
pub(super) fn centre_in_goal(marks: &SoccerMarks, ball: Vec2, past_cm: f32) -> Option<f32> {
    let inside_width = ball.y.abs() < marks.goal_width_cm / 2.0;
    let x = ball.x.abs();
    let hx = marks.half_playing_cm[0];
    (inside_width && x > hx + past_cm && x < hx + marks.goal_depth_cm - 0.1).then(|| ball.x.signum())
}

/// Returns whether play was stopped this tick.
pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) -> bool {
    let Some((ball, r)) = pitch.ball() else { return false };
    let side = match referee.params.goal_centre_past_line_cm {
        Some(past) => centre_in_goal(&referee.marks, ball, past),
        None => goal_side(&referee.marks, ball, r),
    };
    let Some(side) = side else { return false };
    let half = referee.state.half;
    let conceding = if Team::Yellow.defends(half) == side { Team::Yellow } else { Team::Blue };
    let scoring = conceding.other();
    let goal_name = if side < 0.0 { "west (yellow)" } else { "east (blue)" };
    let out_now = (0..pitch.robots.len()).find(|&i| {
        referee.params.out_of_bounds
            && referee.teams[i] == scoring
            && referee.in_play(i)
            && matches!(out_of_bounds::verdict(referee, pitch, i), out_of_bounds::Verdict::Out(_))
    });
    let played_it_and_sent_off = referee
        .state
        .last_touch
        .filter(|&i| referee.teams[i] == scoring && referee.state.off[i].is_some_and(|off| off.out_of_bounds));
    let sent_off = out_now.or(played_it_and_sent_off);
    if let Some(i) = sent_off {
        let text = format!(
            "No goal: {} was out of bounds when {} scored. The ball goes to a free neutral spot.",
            pitch.robots[i].slot,
            scoring.name()
        );
        pitch.call(RefereeRule::GoalDisallowed, Some(i), Some(scoring), ball, text);
        let spot = referee.ball_spot_from(pitch, ball, false);
        pitch.place_ball(spot);
        referee.state.ball_anchor = (spot, pitch.tick);
        return true;
    }
    referee.state.goals[scoring.index()] += 1;
    let toucher = referee.state.last_touch;
    let own_goal = toucher.is_some_and(|i| referee.teams[i] == conceding);
    let [y, b] = referee.state.goals;
    let how = match (toucher, own_goal) {
        (Some(i), true) => format!("an own goal by {}", pitch.robots[i].slot),
        (Some(i), false) => format!("scored by {}", pitch.robots[i].slot),
        (None, _) => "the ball rolled in".to_owned(),
    };
    let text = format!(
        "Goal for {} ({how}): the ball touched the back of the {goal_name} goal. Yellow {y}, blue {b}.",
        scoring.name()
    );
    pitch.call(RefereeRule::Goal, toucher, Some(scoring), ball, text);
    let text = format!("{} was scored against and kicks off.", kickoff::capitalised(conceding.name()));
    let wait = referee.params.post_goal_wait_secs;
    if wait > 0.0 {
        referee.state.kickoff_due = Some((conceding, pitch.tick + pitch.ticks(wait), text));
    } else {
        kickoff::kick_off(referee, pitch, conceding, &text);
    }
    true
}
