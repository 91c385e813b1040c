//! Damaged robots: a robot whose program crashed, or that has not moved for a while, is taken off. "Even if
//! repaired, the robot must remain off the field for at least one minute or until the next kick-off is due. …
//! After a robot has been fixed, it will be placed on the unoccupied neutral spot furthest from the ball, facing
//! its own goal." (RCJ Soccer rules, Damaged robots.) So it comes back after a minute or at the next kick-off,
//! whichever is first ([`super::out_of_bounds::bring_back`], [`super::kickoff`]); a crashed program cannot be
//! fixed during the match and does not come back. Other rules send robots off as damaged too ([`send_off`]).

use crate::events::RefereeRule;

use super::{Off, Pitch, Referee};

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    for i in 0..pitch.robots.len() {
        if !referee.in_play(i) {
            continue;
        }
        let at = pitch.robot_pos(i);
        let (anchor, since) = referee.state.robot_anchor[i];
        if at.distance(anchor) > referee.params.immobile_radius_cm {
            referee.state.robot_anchor[i] = (at, pitch.tick);
        }
        let still_secs = (pitch.tick - since) as f64 * pitch.tick_secs;
        let why = if pitch.crashed[i] {
            "its program stopped with an error".to_owned()
        } else if still_secs >= f64::from(referee.params.immobile_secs) {
            format!("it has not moved for {:.0} s", referee.params.immobile_secs)
        } else {
            continue;
        };
        send_off(referee, pitch, i, &why);
    }
}

/// Calls robot `i` damaged because of `why` and takes it off for a minute or until the next kick-off.
pub(super) fn send_off(referee: &mut Referee, pitch: &mut Pitch<'_>, i: usize, why: &str) {
    let secs = referee.params.damaged_secs;
    let back = if pitch.crashed[i] {
        "off for the rest of the match".to_owned()
    } else {
        format!("off for {secs:.0} s or until the next kick-off")
    };
    let text = format!("{} is damaged ({why}): {back}.", pitch.robots[i].slot);
    let at = pitch.robot_pos(i);
    pitch.call(RefereeRule::Damaged, Some(i), Some(referee.teams[i]), at, text);
    referee.state.off[i] = Some(Off { back_at_tick: pitch.tick + pitch.ticks(secs), out_of_bounds: false });
    pitch.bench(i);
}
