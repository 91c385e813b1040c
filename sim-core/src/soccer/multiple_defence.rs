//! Multiple defence: "If two robots from the same team are at least partially in a penalty area, the robot further
//! from the ball will be moved to the furthest unoccupied neutral spot immediately" (RCJ Soccer rules, Inside the
//! Penalty Area). The rule says *a* penalty area: two attackers in the opponents' area are called as two defenders
//! in their own are. Pushing is judged first ("the referees will call and resolve the pushing situation first").

use crate::events::RefereeRule;

use super::out_of_bounds::outline;
use super::{Pitch, Referee};

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    if !referee.params.multiple_defence {
        return;
    }
    let Some((ball, _)) = pitch.ball() else { return };
    for (team, side) in [super::Team::Yellow, super::Team::Blue].into_iter().flat_map(|t| [(t, -1.0f32), (t, 1.0)]) {
        let defenders: Vec<usize> = (0..pitch.robots.len())
            .filter(|&i| referee.teams[i] == team && referee.in_play(i))
            .filter(|&i| {
                outline(pitch.robot_pos(i), pitch.robot_radius(i))
                    .any(|p| referee.marks.in_penalty_area(side, [p.x, p.y]))
            })
            .collect();
        if defenders.len() < 2 {
            continue;
        }
        let Some(&further) = defenders
            .iter()
            .max_by(|&&a, &&b| pitch.robot_pos(a).distance(ball).total_cmp(&pitch.robot_pos(b).distance(ball)))
        else {
            continue;
        };
        let at = pitch.robot_pos(further);
        let text = format!(
            "Multiple defence: two {} robots in {} penalty area; {} (further from the ball) moves to a neutral spot.",
            team.name(),
            if side == team.defends(referee.state.half) { "their own" } else { "the opponents'" },
            pitch.robots[further].slot
        );
        pitch.call(RefereeRule::MultipleDefence, Some(further), Some(team), at, text);
        referee.move_to_furthest_spot(pitch, further);
    }
}
