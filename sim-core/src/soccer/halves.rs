//! Half time (teams swap sides, the other team kicks off) and full time (two
//! halves played, or the run's duration reached).

use crate::events::RefereeRule;
use crate::geometry::Vec2;

use super::{Pitch, Referee, kickoff};

/// Returns whether play was stopped this tick.
pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) -> bool {
    let full_time =
        pitch.tick >= pitch.total_ticks || (referee.state.half == 2 && pitch.tick >= 2 * referee.half_ticks);
    if full_time {
        let [y, b] = referee.trimmed_goals();
        let text = if [y, b] == referee.state.goals {
            format!("Full time: yellow {y}, blue {b}.")
        } else {
            let [scored_y, scored_b] = referee.state.goals;
            format!(
                "Full time: yellow {scored_y}, blue {scored_b}, trimmed to a {}-goal difference: yellow {y}, blue {b}.",
                referee.params.goal_difference_cap
            )
        };
        pitch.call(RefereeRule::FullTime, None, None, Vec2::default(), text);
        referee.state.ended = true;
        return true;
    }
    if referee.state.half == 1 && pitch.tick >= referee.half_ticks {
        let [y, b] = referee.state.goals;
        referee.state.half = 2;
        let text = format!("Half time: yellow {y}, blue {b}. The teams swap sides.");
        pitch.call(RefereeRule::HalfTime, None, None, Vec2::default(), text);
        let team = referee.first_kickoff.other();
        let text = format!("Second half: {} kicks off.", team.name());
        kickoff::kick_off(referee, pitch, team, &text);
        return true;
    }
    false
}
