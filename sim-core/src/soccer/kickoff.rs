//! Kick-off: at the start of each half and after every goal. Every robot that is able to play goes to its
//! kick-off position on its own half — robots off the field come back, whatever time they had left ("Before a
//! kick-off, all damaged or out-of-bounds robots are allowed to return to the playing field immediately") — and
//! the ball to its start (the centre spot; a drill's own spot). Robots read their compass as 0 when facing the
//! goal they attack (calibrated, as teams do before a match). Every timer starts again.
//!
//! A team with no robot on the field cannot kick off: the kick-off is neutral (every robot outside the centre
//! circle, which the kick-off positions already are). When every robot of a team that has robots is damaged at a
//! kick-off (their programs crashed: they cannot be fixed during the match), "gameplay will be paused and the
//! remaining team will be awarded 1 goal for each elapsed 30 seconds that their opponent's robots remain
//! damaged" ([`paused`]).

use crate::events::RefereeRule;
use crate::geometry::{Vec2, compass_heading_deg};
use crate::physics::BodyPose;

use super::{Pitch, Referee, Team};

/// Seconds of a pause for each goal awarded to the team that still has robots.
pub(super) const AWARD_SECS: f32 = 30.0;

/// Sets up a kick-off for `team` and writes the call.
pub(super) fn kick_off(referee: &mut Referee, pitch: &mut Pitch<'_>, team: Team, explanation: &str) {
    let half = referee.state.half;
    referee.state.kickoff_due = None;
    let noise = referee.params.start_noise_cm;
    for i in 0..pitch.robots.len() {
        referee.state.in_area_since[i] = None;
        referee.state.robot_paths[i].reset();
        referee.state.area_timers[i].reset();
        if pitch.crashed[i] {
            continue;
        }
        referee.state.off[i] = None;
        let mut pose = kickoff_pose(referee, i, half);
        if noise > 0.0 {
            // rcj-soccersim: translation + (random() - 0.5) * 0.15 m, in x and in y.
            let dx = (referee.rng.uniform() - 0.5) * 2.0 * noise;
            let dy = (referee.rng.uniform() - 0.5) * 2.0 * noise;
            pose.position_cm = pose.position_cm + Vec2::new(dx, dy);
        }
        pitch.place_robot(i, pose);
        let attack_east = referee.teams[i].defends(half) < 0.0;
        pitch.robots[i].compass_zero_deg = compass_heading_deg(if attack_east { 0.0 } else { core::f32::consts::PI });
        referee.state.robot_anchor[i] = (pose.position_cm, pitch.tick);
    }
    if let Some(from_centre) = referee.params.kickoff_robot_from_centre_cm {
        // rcj-soccersim: "Always kickoff with the third robot", placed in front of the centre spot.
        let last = (0..pitch.robots.len()).rev().find(|&i| referee.teams[i] == team && !pitch.crashed[i]);
        if let Some(i) = last {
            let own = team.defends(half);
            let pose = referee.facing_attack(i, Vec2::new(own * from_centre, 0.0));
            pitch.place_robot(i, pose);
            referee.state.robot_anchor[i] = (pose.position_cm, pitch.tick);
        }
    }
    let ball = if half == 1 { referee.ball_home } else { Vec2::new(-referee.ball_home.x, -referee.ball_home.y) };
    pitch.place_ball(ball);
    referee.state.ball_anchor = (ball, pitch.tick);
    referee.state.ball_path.reset();
    referee.state.last_touch = None;
    referee.state.events_seen = pitch.events.len();
    referee.state.paused_for = None;
    let on_field = |t: Team| (0..pitch.robots.len()).filter(|&i| referee.teams[i] == t && !pitch.crashed[i]).count();
    let has_robots = |t: Team| referee.teams.contains(&t);
    // A team with robots, all damaged for good, against a team that can play: the pause and its goals.
    let stranded = [Team::Yellow, Team::Blue].into_iter().find(|&t| has_robots(t) && on_field(t) == 0);
    if let Some(out) = stranded
        && on_field(out.other()) > 0
    {
        let text = format!(
            "Kick-off: every {} robot is damaged, so play is paused; {} gets a goal for each {AWARD_SECS:.0} s they \
             stay damaged.",
            out.name(),
            out.other().name()
        );
        pitch.call(RefereeRule::Kickoff, None, Some(out.other()), Vec2::default(), text);
        referee.state.paused_for = Some((out.other(), pitch.tick + pitch.ticks(AWARD_SECS)));
        for i in 0..pitch.robots.len() {
            pitch.bench(i);
        }
        return;
    }
    if on_field(team) == 0 {
        let text = format!("{explanation} {} has no robot on the field: a neutral kick-off.", capitalised(team.name()));
        pitch.call(RefereeRule::Kickoff, None, None, Vec2::default(), text);
        return;
    }
    pitch.call(RefereeRule::Kickoff, None, Some(team), Vec2::default(), explanation.to_owned());
}

/// After a goal, the Simulation league waits before the kick-off (3 s; play goes on, nothing is judged): the
/// kick-off when its time has come. Returns whether the referee is waiting (or just kicked off).
pub(super) fn waiting_after_goal(referee: &mut Referee, pitch: &mut Pitch<'_>) -> bool {
    let Some((team, at_tick, text)) = referee.state.kickoff_due.clone() else { return false };
    if pitch.tick >= at_tick {
        kick_off(referee, pitch, team, &text);
    }
    true
}

/// While play is paused (see [`kick_off`]): awards the next goal when its 30 s are over. Returns whether play is
/// paused (no other rule is judged then).
pub(super) fn paused(referee: &mut Referee, pitch: &mut Pitch<'_>) -> bool {
    let Some((team, next_goal_tick)) = referee.state.paused_for else { return false };
    if pitch.tick >= next_goal_tick {
        referee.state.goals[team.index()] += 1;
        let [y, b] = referee.state.goals;
        let text = format!(
            "Goal for {} (awarded: the other team has had no robot able to play for {AWARD_SECS:.0} s). Yellow {y}, \
             blue {b}.",
            team.name()
        );
        pitch.call(RefereeRule::Goal, None, Some(team), Vec2::default(), text);
        referee.state.paused_for = Some((team, next_goal_tick + pitch.ticks(AWARD_SECS)));
    }
    true
}

/// Robot `i`'s kick-off pose in `half`: the scenario's start pose, mirrored in the second half
/// (the scenario keeps both teams on their own half and outside the centre circle).
pub(super) fn kickoff_pose(referee: &Referee, i: usize, half: u8) -> BodyPose {
    let home = referee.home[i];
    if half == 1 {
        return home;
    }
    BodyPose {
        position_cm: Vec2::new(-home.position_cm.x, -home.position_cm.y),
        angle_rad: home.angle_rad + core::f32::consts::PI,
    }
}

/// `word` with a capital first letter.
pub(super) fn capitalised(word: &str) -> String {
    let mut chars = word.chars();
    chars.next().map(|c| c.to_uppercase().chain(chars).collect()).unwrap_or_default()
}
