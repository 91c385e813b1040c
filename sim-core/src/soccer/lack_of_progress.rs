//! Lack of progress: the ball has not clearly moved for a while (the Soccer
//! Simulation league uses 10 s). It goes to the free neutral spot nearest to it.

use crate::events::RefereeRule;

use super::{Pitch, Referee};

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    let Some((ball, _)) = pitch.ball() else { return };
    let (anchor, since) = referee.state.ball_anchor;
    if ball.distance(anchor) > referee.params.progress_radius_cm {
        referee.state.ball_anchor = (ball, pitch.tick);
        return;
    }
    let secs = referee.params.lack_of_progress_secs;
    if ((pitch.tick - since) as f64 * pitch.tick_secs) < f64::from(secs) {
        return;
    }
    // Every spot taken: the call waits (the referee's count goes on) until one is free.
    let Some(spot) = referee.spot_from(pitch, super::Placing::Ball, ball, false) else { return };
    let text = format!(
        "Lack of progress: the ball has hardly moved for {secs:.0} s; it goes to the nearest free neutral spot."
    );
    pitch.call(RefereeRule::LackOfProgress, None, None, ball, text);
    pitch.place_ball(spot);
    referee.state.ball_anchor = (spot, pitch.tick);
}
