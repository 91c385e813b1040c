//! Checks on stage props: colours, sizes, masses, and performer paths that stay on the floor and go forward in
//! time.

use crate::data::props::{PathPoint, Prop};
use crate::data::scenario::Scenario;

use super::Checker;

/// Most props one scenario may have.
const MAX_PROPS: usize = 8;

pub(super) fn validate(check: &mut Checker, scenario: &Scenario) {
    if scenario.props.len() > MAX_PROPS {
        check.fail("props", format!("{} props: a stage has room for {MAX_PROPS} at most", scenario.props.len()));
    }
    let half = [scenario.arena.width_cm / 2.0, scenario.arena.height_cm / 2.0];
    let song = scenario.song();
    for (i, prop) in scenario.props.iter().enumerate() {
        let at = format!("props[{i}]");
        check.colour(format!("{at}.color"), prop.color());
        if prop.name().chars().count() > 24 {
            check.fail(format!("{at}.name"), "a prop's name is a label: 24 characters at most");
        }
        match prop {
            Prop::Performer { shoulders_cm, heading_deg, path, .. } => {
                check.range(format!("{at}.shoulders_cm"), *shoulders_cm, 25.0, 100.0, "cm");
                check.range(format!("{at}.heading_deg"), *heading_deg, -360.0, 360.0, "°");
                if path.is_empty() {
                    check.fail(
                        format!("{at}.path"),
                        "a performer's path needs at least one point, e.g. {\"at\": [0, 150], \"beat\": 0}",
                    );
                }
                let mut previous: Option<f64> = None;
                for (j, point) in path.iter().enumerate() {
                    let at = format!("{at}.path[{j}]");
                    check.range(format!("{at}.at[0]"), point.at[0], -half[0], half[0], "cm");
                    check.range(format!("{at}.at[1]"), point.at[1], -half[1], half[1], "cm");
                    let Some(secs) = point_secs(check, &at, point, &song) else { continue };
                    if previous.is_some_and(|p| secs < p) {
                        check.fail(
                            at,
                            "the points of a path go forward in time: this one comes before the one above it",
                        );
                    }
                    previous = Some(secs);
                }
            }
            Prop::Box { center, size_cm, angle_deg, mass_g, .. } => {
                check.range(format!("{at}.center[0]"), center[0], -half[0], half[0], "cm");
                check.range(format!("{at}.center[1]"), center[1], -half[1], half[1], "cm");
                check.range(format!("{at}.size_cm[0]"), size_cm[0], 2.0, 200.0, "cm");
                check.range(format!("{at}.size_cm[1]"), size_cm[1], 2.0, 200.0, "cm");
                check.range(format!("{at}.angle_deg"), *angle_deg, -360.0, 360.0, "°");
                check.range(format!("{at}.mass_g"), *mass_g, 10.0, 5000.0, "g");
            }
        }
    }
}

/// When a path point is reached, in seconds; a problem when it gives neither or both of `beat` and `secs`.
fn point_secs(check: &mut Checker, at: &str, point: &PathPoint, song: &crate::data::music::Song) -> Option<f64> {
    match (point.beat, point.secs) {
        (Some(beat), None) if beat.is_finite() && beat >= 0.0 => Some(song.secs_at(beat)),
        (None, Some(secs)) if secs.is_finite() && secs >= 0.0 => Some(secs),
        (Some(_), Some(_)) => {
            check.fail(at, "give the point a \"beat\" or a \"secs\", not both");
            None
        }
        (None, None) => {
            check.fail(at, "say when the point is reached: \"beat\": 8 (a beat of the song) or \"secs\": 4.0");
            None
        }
        _ => {
            check.fail(at, "a point's beat or time is a number from 0 up");
            None
        }
    }
}
