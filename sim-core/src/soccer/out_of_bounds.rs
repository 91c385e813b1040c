//! Out of bounds: "If a robot touches a wall or moves completely into the penalty area it will be called for being
//! out of bounds. When this situation arises, the robot is removed from the field for a one-minute penalty. There
//! is no time stoppage for the game itself. The robot is allowed to return if a kick-off occurs before the penalty
//! has elapsed. … After the penalty time has passed, robot will be placed on the unoccupied neutral spot furthest
//! from the ball, facing its own goal." (RCJ Soccer rules, Out of bounds.)
//!
//! "A referee can waive the penalty if the robot was accidentally pushed out of bounds by an opposing robot. In such
//! a case, the referee will call "pushed out" and may slightly push the robot back onto the field." This referee
//! waives it whenever an opponent touches the robot at that moment, or touches the ball the robot touches (pushing
//! it through the ball): it calls `pushed_out` and leaves the robot
//! where it is, not called again while an opponent still touches it and for [`PUSHED_OUT_GRACE_SECS`] after, so it
//! can drive clear.
//!
//! "Completely into the penalty area" means either penalty area, its own too ("No robots are allowed to be fully
//! inside the penalty area", Inside the Penalty Area): a goalie must keep part of itself outside its own area.

use crate::data::field::SoccerMarks;
use crate::events::RefereeRule;
use crate::geometry::Vec2;

use super::{Off, Pitch, Referee};

/// Clearance under which a robot counts as touching the wall, in cm.
const TOUCH_CM: f32 = 0.5;

/// Seconds a pushed-out robot has to drive clear before it can be called out of bounds again.
pub(super) const PUSHED_OUT_GRACE_SECS: f32 = 2.0;

/// Gap under which two robots count as touching, in cm.
const ROBOTS_TOUCH_CM: f32 = 1.0;

/// What the referee makes of robot `i` (in play) now.
pub(super) enum Verdict {
    /// On the field, or pushed out and still within its grace.
    Clear,
    /// Out of bounds, with an opponent touching it: pushed out, no penalty.
    PushedOut(&'static str),
    /// Out of bounds, why.
    Out(&'static str),
}

/// Whether an opponent of robot `i` pushes it: touches it, or touches the ball that touches it.
fn touched_by_opponent(referee: &Referee, pitch: &Pitch<'_>, i: usize) -> bool {
    let through_ball = pitch.ball_gap(i) <= ROBOTS_TOUCH_CM;
    (0..pitch.robots.len()).any(|j| {
        referee.teams[j] != referee.teams[i]
            && referee.in_play(j)
            && (pitch.robot_gap(i, j) <= ROBOTS_TOUCH_CM || (through_ball && pitch.ball_gap(j) <= ROBOTS_TOUCH_CM))
    })
}

/// The referee's verdict on robot `i`.
pub(super) fn verdict(referee: &Referee, pitch: &Pitch<'_>, i: usize) -> Verdict {
    let attacks = -referee.teams[i].defends(referee.state.half);
    let Some(why) = violation(&referee.marks, pitch.half_arena_cm, pitch.robot_pos(i), pitch.robot_radius(i), attacks)
    else {
        return Verdict::Clear;
    };
    if touched_by_opponent(referee, pitch, i) {
        Verdict::PushedOut(why)
    } else if pitch.tick < referee.state.pushed_out_until[i] {
        Verdict::Clear
    } else {
        Verdict::Out(why)
    }
}

/// Points on a robot's outline (and its centre), to test "fully inside" and "partly inside".
pub(super) fn outline(centre: Vec2, radius_cm: f32) -> impl Iterator<Item = Vec2> {
    (0..8)
        .map(move |k| centre + Vec2::from_angle(k as f32 * core::f32::consts::FRAC_PI_4) * radius_cm)
        .chain(core::iter::once(centre))
}

/// Why the robot at `centre` is out of bounds, if it is. `attacks` is the side (−1/+1) of the goal it attacks.
pub(super) fn violation(
    marks: &SoccerMarks,
    half_arena_cm: [f32; 2],
    centre: Vec2,
    radius_cm: f32,
    attacks: f32,
) -> Option<&'static str> {
    let touches_wall = centre.x.abs() + radius_cm >= half_arena_cm[0] - TOUCH_CM
        || centre.y.abs() + radius_cm >= half_arena_cm[1] - TOUCH_CM;
    if touches_wall {
        return Some("touched the wall");
    }
    let fully_inside = |side: f32| outline(centre, radius_cm).all(|p| marks.in_penalty_area(side, [p.x, p.y]));
    if fully_inside(attacks) {
        return Some("went fully into the opponents' penalty area");
    }
    if fully_inside(-attacks) {
        return Some("went fully into its own penalty area");
    }
    None
}

pub(super) fn judge(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    if !referee.params.out_of_bounds {
        return;
    }
    for i in 0..pitch.robots.len() {
        if !referee.in_play(i) {
            continue;
        }
        let at = pitch.robot_pos(i);
        match verdict(referee, pitch, i) {
            Verdict::Clear => {}
            Verdict::PushedOut(why) => {
                let grace_ends = pitch.tick + pitch.ticks(PUSHED_OUT_GRACE_SECS);
                if pitch.tick >= referee.state.pushed_out_until[i] {
                    let text = format!(
                        "{} {why}, pushed by an opponent: pushed out, no penalty. It plays on.",
                        pitch.robots[i].slot
                    );
                    pitch.call(RefereeRule::PushedOut, Some(i), Some(referee.teams[i]), at, text);
                }
                referee.state.pushed_out_until[i] = grace_ends;
            }
            Verdict::Out(why) => {
                let secs = referee.params.out_secs;
                let text = format!("{} {why}: out of bounds, off for {secs:.0} s.", pitch.robots[i].slot);
                pitch.call(RefereeRule::OutOfBounds, Some(i), Some(referee.teams[i]), at, text);
                referee.state.off[i] = Some(Off { back_at_tick: pitch.tick + pitch.ticks(secs), out_of_bounds: true });
                pitch.bench(i);
            }
        }
    }
}

/// Robots whose time off is over (out of bounds, damaged, or waiting for a free spot) come back on the free
/// neutral spot furthest from the ball, facing their own goal; with no spot free they wait. A robot whose program
/// crashed does not come back.
pub(super) fn bring_back(referee: &mut Referee, pitch: &mut Pitch<'_>) {
    for i in 0..pitch.robots.len() {
        let Some(off) = referee.state.off[i] else { continue };
        if pitch.tick < off.back_at_tick || pitch.crashed[i] {
            continue;
        }
        referee.state.off[i] = None;
        if let Some(spot) = referee.move_to_furthest_spot(pitch, i) {
            let text = format!("{} is back in play on a neutral spot.", pitch.robots[i].slot);
            pitch.call(RefereeRule::BackInPlay, Some(i), Some(referee.teams[i]), spot, text);
        }
    }
}
