//! The ball leaving the field: in a real match a hard shot can jump the wall
//! (the wedge at its foot lifts the ball). Here a ball that hits a wall faster
//! than the field's `ball_clears_wall_cm_per_s`, or is somehow beyond the walls,
//! has left the field: the robot that moved it last is damaged (`RCJ.md`) and
//! the ball goes to the free neutral spot nearest to where it left.

use crate::events::RefereeRule;
use crate::geometry::Vec2;

use super::{Pitch, Placing, Referee, damaged};

/// Clearance under which the ball counts as touching a wall, in cm.
const TOUCH_CM: f32 = 0.5;

/// How the ball at `ball` (radius `radius_cm`), which moved at `velocity` just before, left the field, if it did.
/// `half_arena_cm` is half the arena to the walls; `clears_at` the wall-jumping speed.
pub(super) fn left_the_field(
    half_arena_cm: [f32; 2],
    ball: Vec2,
    radius_cm: f32,
    velocity: Vec2,
    clears_at: Option<f32>,
) -> Option<String> {
    let [hx, hy] = half_arena_cm;
    if ball.x.abs() > hx || ball.y.abs() > hy {
        return Some("the ball is beyond the walls".to_owned());
    }
    let clears_at = clears_at?;
    // Speed towards each wall the ball touches now.
    let towards = [
        (ball.x.abs() + radius_cm >= hx - TOUCH_CM).then(|| velocity.x * ball.x.signum()),
        (ball.y.abs() + radius_cm >= hy - TOUCH_CM).then(|| velocity.y * ball.y.signum()),
    ];
    let speed = towards.into_iter().flatten().fold(0.0_f32, f32::max);
    (speed > clears_at).then(|| format!("the ball hit the wall at {speed:.0} cm/s and flew over it"))
}

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    let Some((ball, radius)) = pitch.ball() else { return };
    let before = referee.state.ball_velocity;
    referee.state.ball_velocity = pitch.ball_velocity();
    let clears_at = referee.marks.ball_clears_wall_cm_per_s;
    let Some(how) = left_the_field(pitch.half_arena_cm, ball, radius, before, clears_at) else { return };
    if !referee.params.ball_out_damages {
        // The Simulation league: a ball outside the field is a lack of progress, nobody is damaged.
        let spot = referee
            .lack_of_progress_spot(pitch, Placing::Ball, ball)
            .unwrap_or(referee.ball_spot_from(pitch, ball, false));
        let text = format!("Lack of progress: {how}; it goes to {}.", super::lack_of_progress::spot_words(referee));
        pitch.call(RefereeRule::LackOfProgress, None, None, ball, text);
        pitch.place_ball(spot);
        referee.state.ball_velocity = Vec2::default();
        referee.reset_ball_timers(pitch);
        return;
    }
    let kicker = referee.state.last_touch.filter(|&i| referee.in_play(i));
    let who = kicker.map_or(String::new(), |i| format!(" {} moved it last and is damaged.", pitch.robots[i].slot));
    let text = format!("Ball out: {how}.{who} The ball goes to the nearest free neutral spot.");
    let team = kicker.map(|i| referee.teams[i]);
    pitch.call(RefereeRule::BallOut, kicker, team, ball, text);
    if let Some(i) = kicker {
        damaged::send_off(referee, pitch, i, "it sent the ball out of the field");
    }
    let spot = referee.ball_spot_from(pitch, ball, false);
    pitch.place_ball(spot);
    referee.state.ball_velocity = Vec2::default();
    referee.state.ball_anchor = (spot, pitch.tick);
}
