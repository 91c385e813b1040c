//! Damaged robots: a robot whose program crashed, or that has not moved for a while, is taken off. "Even if
//! repaired, the robot must remain off the field for at least one minute or until the next kick-off is due. …
//! After a robot has been fixed, it will be placed on the unoccupied neutral spot furthest from the ball, facing
//! its own goal." (RCJ Soccer rules, Damaged robots.) So it comes back after a minute or at the next kick-off,
//! whichever is first ([`super::out_of_bounds::bring_back`], [`super::kickoff`]); a crashed program cannot be
//! fixed during the match and does not come back. Other rules send robots off as damaged too ([`send_off`]).

//!
//! The Simulation league has no damaged robots: a robot whose path over 15 s is shorter than 0.5 m gets a lack of
//! progress and is moved to one of the three nearest free neutral spots, and plays on ([`respawn`]).

use crate::events::RefereeRule;

use super::rules::Progress;
use super::{Off, Pitch, Placing, Referee, lack_of_progress};

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    for i in 0..pitch.robots.len() {
        if !referee.in_play(i) {
            continue;
        }
        if pitch.crashed[i] {
            send_off(referee, pitch, i, "its program stopped with an error");
            continue;
        }
        let immobile_secs = referee.params.immobile_secs;
        let idle = match referee.params.robot_progress {
            Progress::Circle { radius_cm } => {
                let at = pitch.robot_pos(i);
                let (anchor, since) = referee.state.robot_anchor[i];
                if at.distance(anchor) > radius_cm {
                    referee.state.robot_anchor[i] = (at, pitch.tick);
                }
                ((pitch.tick - since) as f64 * pitch.tick_secs >= f64::from(immobile_secs))
                    .then(|| format!("it has not moved for {immobile_secs:.0} s"))
            }
            Progress::Path { min_cm } => (!referee.state.robot_paths[i].is_progress())
                .then(|| format!("it has travelled less than {min_cm:.0} cm in {immobile_secs:.0} s")),
        };
        let Some(why) = idle else { continue };
        if referee.params.idle_robot_respawns {
            respawn(referee, pitch, i, &why);
        } else {
            send_off(referee, pitch, i, &why);
        }
    }
}

/// The Simulation league's lack of progress of a robot: it goes to one of the nearest free neutral spots and plays
/// on, facing the goal it attacks (as rcj-soccersim puts it back). With every spot taken the call waits.
fn respawn(referee: &mut Referee, pitch: &mut Pitch<'_>, i: usize, why: &str) {
    let at = pitch.robot_pos(i);
    let Some(spot) = referee.lack_of_progress_spot(pitch, Placing::Robot(i), at) else { return };
    let text = format!(
        "Lack of progress of {} ({why}): it goes to {}.",
        pitch.robots[i].slot,
        lack_of_progress::spot_words(referee)
    );
    pitch.call(RefereeRule::LackOfProgress, Some(i), Some(referee.teams[i]), at, text);
    let pose = referee.facing_attack(i, spot);
    pitch.place_robot(i, pose);
    referee.reset_robot_timers(pitch, i);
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
