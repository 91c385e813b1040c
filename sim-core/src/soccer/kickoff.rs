//! Kick-off: at the start of each half and after every goal. Every robot that is
//! in play (or waiting only for a kick-off) goes to its kick-off position on its
//! own half, the ball to its start (the centre spot; a drill's own spot); robots read their compass as 0 when
//! facing the goal they attack (calibrated, as teams do before a match).

use crate::events::RefereeRule;
use crate::geometry::{Vec2, compass_heading_deg};
use crate::physics::BodyPose;

use super::{Pitch, Referee, Team};

/// Sets up a kick-off for `team` and writes the call.
pub(super) fn kick_off(referee: &mut Referee, pitch: &mut Pitch<'_>, team: Team, explanation: &str) {
    let half = referee.state.half;
    for i in 0..pitch.robots.len() {
        // A damaged robot comes back at a kick-off once its minute is over; out-of-bounds robots sit out theirs.
        if let Some(off) = referee.state.off[i] {
            if off.until_kickoff && pitch.tick >= off.back_at_tick {
                referee.state.off[i] = None;
            } else {
                continue;
            }
        }
        let pose = kickoff_pose(referee, i, half);
        pitch.place_robot(i, pose);
        let attack_east = referee.teams[i].defends(half) < 0.0;
        pitch.robots[i].compass_zero_deg = compass_heading_deg(if attack_east { 0.0 } else { core::f32::consts::PI });
        referee.state.robot_anchor[i] = (pose.position_cm, pitch.tick);
    }
    let ball = if half == 1 { referee.ball_home } else { Vec2::new(-referee.ball_home.x, -referee.ball_home.y) };
    pitch.place_ball(ball);
    referee.state.ball_anchor = (ball, pitch.tick);
    referee.state.last_touch = None;
    pitch.call(RefereeRule::Kickoff, None, Some(team), Vec2::default(), explanation.to_owned());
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
