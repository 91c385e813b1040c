//! Checks on soccer scenarios: a soccer field, a ball, team slots, and, for a
//! match, a legal kick-off (ball on the centre spot, every robot inside the
//! field on its own half and outside the centre circle), because the referee
//! puts robots back on these positions at every kick-off.

use crate::data::scenario::{KitRef, MAX_DURATION_SECS, RobotPlacement, Scenario};
use crate::data::team::Team;

use super::Checker;

pub(super) fn validate(check: &mut Checker, scenario: &Scenario, half_secs: f32, drill: bool) {
    check.range("scoring.half_secs", half_secs, 1.0, MAX_DURATION_SECS, "s");
    let Some(marks) = &scenario.arena.soccer else {
        check.fail("arena", "soccer needs a soccer field as its arena, e.g. \"arena\": \"lightweight-2025\"");
        return;
    };
    let Some(ball) = scenario.balls.first() else {
        check.fail("balls", "soccer needs a ball");
        return;
    };
    if !drill && (ball.x_cm != 0.0 || ball.y_cm != 0.0) {
        check.fail(
            "balls[0]",
            format!(
                "a match kicks off from the centre spot (0, 0), not ({}, {}); a practice drill says \"drill\": true \
                 in its scoring",
                ball.x_cm, ball.y_cm
            ),
        );
    }
    for (i, robot) in scenario.robots.iter().enumerate() {
        let Some(team) = Team::from_slot(&robot.slot) else {
            check.fail(
                format!("robots[{i}].slot"),
                format!("soccer slots name their team: yellow1, yellow2, blue1, blue2 (not '{}')", robot.slot),
            );
            continue;
        };
        if drill {
            continue;
        }
        if let Some(problem) = kickoff_problem(robot, team, marks.half_playing_cm, marks.centre_circle_radius_cm) {
            check.fail(
                format!("robots[{i}]"),
                format!(
                    "{} {problem} at kick-off (the referee puts it back there after every goal; a practice drill \
                     that starts elsewhere says \"drill\": true in its scoring)",
                    robot.slot
                ),
            );
        }
    }
}

/// What is wrong with `robot`'s start as a kick-off position for `team` (first half), if anything.
fn kickoff_problem(robot: &RobotPlacement, team: Team, half_playing_cm: [f32; 2], circle_cm: f32) -> Option<String> {
    let radius = radius_cm(&robot.kit)?;
    let (x, y) = (robot.x_cm, robot.y_cm);
    let own_side = team.defends(1);
    if x * own_side < radius {
        let half = if own_side < 0.0 { "west (x ≤ −" } else { "east (x ≥ " };
        return Some(format!("must stand wholly on its own half: {half}{radius:.1} cm for this robot), not x = {x}"));
    }
    if x.abs() + radius > half_playing_cm[0] || y.abs() + radius > half_playing_cm[1] {
        return Some(format!(
            "must stand inside the playing area (|x| ≤ {:.1}, |y| ≤ {:.1} cm for this robot), not ({x}, {y})",
            half_playing_cm[0] - radius,
            half_playing_cm[1] - radius
        ));
    }
    let gap = libm::hypotf(x, y) - radius;
    (gap < circle_cm).then(|| {
        format!("must stand outside the centre circle ({circle_cm} cm from the centre spot; it is {gap:.1} cm away)")
    })
}

/// The robot's radius, or `None` when its kit is unknown (the kit check reports that).
fn radius_cm(kit: &KitRef) -> Option<f32> {
    let diameter = match kit {
        KitRef::Inline(kit) => kit.body.enclosing_diameter_cm(),
        KitRef::Named(name) => crate::data::builtin::kit(name).ok()?.body.enclosing_diameter_cm(),
    };
    Some(diameter / 2.0)
}
