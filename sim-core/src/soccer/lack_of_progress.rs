//! Lack of progress of the ball. RCJ: "Lack of progress occurs if there is no progress in the gameplay for a
//! reasonable period of time … a referee will call lack of progress and will move the ball to the nearest
//! unoccupied neutral spot" — here the ball not leaving a 5 cm circle for 10 s (the Soccer Simulation league's
//! time). The Simulation league judges the ball's path over 10 s instead ([`super::path_progress`]) and moves it to
//! one of the three nearest free spots.

use crate::events::RefereeRule;

use super::rules::Progress;
use super::{Pitch, Placing, Referee};

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    let Some((ball, _)) = pitch.ball() else { return };
    let secs = referee.params.lack_of_progress_secs;
    let stuck = match referee.params.ball_progress {
        Progress::Circle { radius_cm } => {
            let (anchor, since) = referee.state.ball_anchor;
            if ball.distance(anchor) > radius_cm {
                referee.state.ball_anchor = (ball, pitch.tick);
                return;
            }
            ((pitch.tick - since) as f64 * pitch.tick_secs) >= f64::from(secs)
        }
        Progress::Path { .. } => !referee.state.ball_path.is_progress(),
    };
    if !stuck {
        return;
    }
    // Every spot taken: the call waits (the referee's count goes on) until one is free.
    let Some(spot) = referee.lack_of_progress_spot(pitch, Placing::Ball, ball) else { return };
    let how = match referee.params.ball_progress {
        Progress::Circle { .. } => format!("the ball has hardly moved for {secs:.0} s"),
        Progress::Path { min_cm } => format!("the ball has travelled less than {min_cm:.0} cm in {secs:.0} s"),
    };
    let text = format!("Lack of progress: {how}; it goes to {}.", spot_words(referee));
    pitch.call(RefereeRule::LackOfProgress, None, None, ball, text);
    pitch.place_ball(spot);
    referee.reset_ball_timers(pitch);
}

/// Which spot a lack of progress uses, in words.
pub(super) fn spot_words(referee: &Referee) -> String {
    match referee.params.spots.nearest_of {
        0 | 1 => "the nearest free neutral spot".to_owned(),
        n => format!("one of the {n} nearest free neutral spots (drawn)"),
    }
}
