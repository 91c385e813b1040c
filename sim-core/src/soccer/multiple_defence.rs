//! Multiple defence: two robots of one team (partly) inside their own penalty
//! area. The one further from the ball goes to the free neutral spot furthest
//! from the ball.

use crate::events::RefereeRule;

use super::out_of_bounds::outline;
use super::{Pitch, Referee};

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    if !referee.params.multiple_defence {
        return;
    }
    let Some((ball, _)) = pitch.ball() else { return };
    for team in [super::Team::Yellow, super::Team::Blue] {
        let own = team.defends(referee.state.half);
        let defenders: Vec<usize> = (0..pitch.robots.len())
            .filter(|&i| referee.teams[i] == team && referee.in_play(i))
            .filter(|&i| {
                outline(pitch.robot_pos(i), pitch.robot_radius(i))
                    .any(|p| referee.marks.in_penalty_area(own, [p.x, p.y]))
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
        let spot = referee.spot_from(pitch, ball, true);
        let text = format!(
            "Multiple defence: two {} robots in their own penalty area; {} (further from the ball) moves to a neutral spot.",
            team.name(),
            pitch.robots[further].slot
        );
        pitch.call(RefereeRule::MultipleDefence, Some(further), Some(team), at, text);
        let pose = referee.facing_own_goal(further, spot);
        pitch.place_robot(further, pose);
        referee.state.robot_anchor[further] = (spot, pitch.tick);
    }
}
