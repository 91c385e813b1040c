//! The built-in kits and scenarios, embedded from `assets/` at build time so the
//! simulator needs no files at run time (the browser has none).

use crate::data::course::Course;
use crate::data::field::SoccerField;
use crate::data::kit::RobotKit;
use crate::data::scenario::Scenario;
use crate::data::{DataError, parse_course, parse_field, parse_kit, parse_scenario};

/// `(name, file, JSON text)` of every built-in kit, sorted by name.
pub const KITS: &[(&str, &str, &str)] = &[
    ("dc-rescue", "assets/robots/dc-rescue.json", include_str!("../../../assets/robots/dc-rescue.json")),
    ("fischer-large", "assets/robots/fischer-large.json", include_str!("../../../assets/robots/fischer-large.json")),
    ("lego-rescue", "assets/robots/lego-rescue.json", include_str!("../../../assets/robots/lego-rescue.json")),
    (
        "lego-light-2001",
        "assets/robots/lego-light-2001.json",
        include_str!("../../../assets/robots/lego-light-2001.json"),
    ),
    ("lego-small", "assets/robots/lego-small.json", include_str!("../../../assets/robots/lego-small.json")),
    (
        "lego-soccer-2000",
        "assets/robots/lego-soccer-2000.json",
        include_str!("../../../assets/robots/lego-soccer-2000.json"),
    ),
    ("omni-line", "assets/robots/omni-line.json", include_str!("../../../assets/robots/omni-line.json")),
    (
        "omni-open-camera",
        "assets/robots/omni-open-camera.json",
        include_str!("../../../assets/robots/omni-open-camera.json"),
    ),
    ("omni-soccer", "assets/robots/omni-soccer.json", include_str!("../../../assets/robots/omni-soccer.json")),
    ("sim-cube", "assets/robots/sim-cube.json", include_str!("../../../assets/robots/sim-cube.json")),
];

/// `(name, file, JSON text)` of every built-in soccer field, sorted by name.
pub const FIELDS: &[(&str, &str, &str)] = &[
    ("entry-1v1", "assets/fields/entry-1v1.json", include_str!("../../../assets/fields/entry-1v1.json")),
    ("greyscale-2000", "assets/fields/greyscale-2000.json", include_str!("../../../assets/fields/greyscale-2000.json")),
    ("japan-2001", "assets/fields/japan-2001.json", include_str!("../../../assets/fields/japan-2001.json")),
    (
        "lightweight-2025",
        "assets/fields/lightweight-2025.json",
        include_str!("../../../assets/fields/lightweight-2025.json"),
    ),
    ("soccer-sim", "assets/fields/soccer-sim.json", include_str!("../../../assets/fields/soccer-sim.json")),
];

/// `(name, file, JSON text)` of every built-in Rescue Line course, sorted by name.
pub const COURSES: &[(&str, &str, &str)] = &[
    (
        "rescue-championship",
        "assets/courses/rescue-championship.json",
        include_str!("../../../assets/courses/rescue-championship.json"),
    ),
    (
        "rescue-first-line",
        "assets/courses/rescue-first-line.json",
        include_str!("../../../assets/courses/rescue-first-line.json"),
    ),
    (
        "rescue-gaps-and-turns",
        "assets/courses/rescue-gaps-and-turns.json",
        include_str!("../../../assets/courses/rescue-gaps-and-turns.json"),
    ),
    (
        "rescue-intersections",
        "assets/courses/rescue-intersections.json",
        include_str!("../../../assets/courses/rescue-intersections.json"),
    ),
    (
        "rescue-obstacles-and-ramps",
        "assets/courses/rescue-obstacles-and-ramps.json",
        include_str!("../../../assets/courses/rescue-obstacles-and-ramps.json"),
    ),
    ("rescue-ramps", "assets/courses/rescue-ramps.json", include_str!("../../../assets/courses/rescue-ramps.json")),
    (
        "rescue-sharp-corners",
        "assets/courses/rescue-sharp-corners.json",
        include_str!("../../../assets/courses/rescue-sharp-corners.json"),
    ),
    ("rescue-zone", "assets/courses/rescue-zone.json", include_str!("../../../assets/courses/rescue-zone.json")),
];

/// `(name, file, JSON text)` of every built-in song, sorted by name.
pub const MUSIC: &[(&str, &str, &str)] = &[
    ("march", "assets/music/march.json", include_str!("../../../assets/music/march.json")),
    ("matsuri", "assets/music/matsuri.json", include_str!("../../../assets/music/matsuri.json")),
    ("pop-beat", "assets/music/pop-beat.json", include_str!("../../../assets/music/pop-beat.json")),
    ("waltz", "assets/music/waltz.json", include_str!("../../../assets/music/waltz.json")),
];

/// `(name, file, JSON text)` of every built-in scenario, sorted by name.
pub const SCENARIOS: &[(&str, &str, &str)] = &[
    (
        "dance-performer",
        "assets/scenarios/dance-performer.json",
        include_str!("../../../assets/scenarios/dance-performer.json"),
    ),
    ("dance-stage", "assets/scenarios/dance-stage.json", include_str!("../../../assets/scenarios/dance-stage.json")),
    ("line-oval", "assets/scenarios/line-oval.json", include_str!("../../../assets/scenarios/line-oval.json")),
    ("line-sumo", "assets/scenarios/line-sumo.json", include_str!("../../../assets/scenarios/line-sumo.json")),
    (
        "rc-first-drive",
        "assets/scenarios/rc-first-drive.json",
        include_str!("../../../assets/scenarios/rc-first-drive.json"),
    ),
    (
        "rc-soccer-1v1",
        "assets/scenarios/rc-soccer-1v1.json",
        include_str!("../../../assets/scenarios/rc-soccer-1v1.json"),
    ),
    (
        "rescue-championship",
        "assets/scenarios/rescue-championship.json",
        include_str!("../../../assets/scenarios/rescue-championship.json"),
    ),
    (
        "rescue-first-line",
        "assets/scenarios/rescue-first-line.json",
        include_str!("../../../assets/scenarios/rescue-first-line.json"),
    ),
    (
        "rescue-gaps-and-turns",
        "assets/scenarios/rescue-gaps-and-turns.json",
        include_str!("../../../assets/scenarios/rescue-gaps-and-turns.json"),
    ),
    (
        "rescue-intersections",
        "assets/scenarios/rescue-intersections.json",
        include_str!("../../../assets/scenarios/rescue-intersections.json"),
    ),
    (
        "rescue-obstacles-and-ramps",
        "assets/scenarios/rescue-obstacles-and-ramps.json",
        include_str!("../../../assets/scenarios/rescue-obstacles-and-ramps.json"),
    ),
    ("rescue-ramps", "assets/scenarios/rescue-ramps.json", include_str!("../../../assets/scenarios/rescue-ramps.json")),
    (
        "rescue-random",
        "assets/scenarios/rescue-random.json",
        include_str!("../../../assets/scenarios/rescue-random.json"),
    ),
    (
        "rescue-random-easy",
        "assets/scenarios/rescue-random-easy.json",
        include_str!("../../../assets/scenarios/rescue-random-easy.json"),
    ),
    (
        "rescue-sharp-corners",
        "assets/scenarios/rescue-sharp-corners.json",
        include_str!("../../../assets/scenarios/rescue-sharp-corners.json"),
    ),
    ("rescue-zone", "assets/scenarios/rescue-zone.json", include_str!("../../../assets/scenarios/rescue-zone.json")),
    ("sandbox", "assets/scenarios/sandbox.json", include_str!("../../../assets/scenarios/sandbox.json")),
    ("sandbox-four", "assets/scenarios/sandbox-four.json", include_str!("../../../assets/scenarios/sandbox-four.json")),
    ("soccer-1v1", "assets/scenarios/soccer-1v1.json", include_str!("../../../assets/scenarios/soccer-1v1.json")),
    ("soccer-2000", "assets/scenarios/soccer-2000.json", include_str!("../../../assets/scenarios/soccer-2000.json")),
    ("soccer-2v2", "assets/scenarios/soccer-2v2.json", include_str!("../../../assets/scenarios/soccer-2v2.json")),
    (
        "soccer-empty-goal",
        "assets/scenarios/soccer-empty-goal.json",
        include_str!("../../../assets/scenarios/soccer-empty-goal.json"),
    ),
    (
        "soccer-friendship",
        "assets/scenarios/soccer-friendship.json",
        include_str!("../../../assets/scenarios/soccer-friendship.json"),
    ),
    (
        "soccer-japan-2001",
        "assets/scenarios/soccer-japan-2001.json",
        include_str!("../../../assets/scenarios/soccer-japan-2001.json"),
    ),
    (
        "soccer-open-2v2",
        "assets/scenarios/soccer-open-2v2.json",
        include_str!("../../../assets/scenarios/soccer-open-2v2.json"),
    ),
    (
        "soccer-penalty",
        "assets/scenarios/soccer-penalty.json",
        include_str!("../../../assets/scenarios/soccer-penalty.json"),
    ),
    ("soccer-sim", "assets/scenarios/soccer-sim.json", include_str!("../../../assets/scenarios/soccer-sim.json")),
];

fn names(table: &[(&str, &str, &str)]) -> String {
    table.iter().map(|(name, _, _)| *name).collect::<Vec<_>>().join(", ")
}

/// Names of the built-in kits, comma-separated (for messages).
pub fn kit_names() -> String {
    names(KITS)
}

/// Names of the built-in scenarios, comma-separated (for messages).
pub fn scenario_names() -> String {
    names(SCENARIOS)
}

/// The `(file, text)` of `name` in `table`, or the error naming what is built in (`known`, worked out only then).
fn find(
    table: &'static [(&'static str, &'static str, &'static str)],
    name: &str,
    path: &str,
    what: &'static str,
    known: impl FnOnce() -> String,
) -> Result<(&'static str, &'static str), DataError> {
    table.iter().find(|(n, _, _)| *n == name).map(|(_, file, text)| (*file, *text)).ok_or_else(|| {
        DataError::UnknownName {
            file: "(built-in)".to_owned(),
            path: path.to_owned(),
            what,
            name: name.to_owned(),
            known: known(),
        }
    })
}

/// The built-in kit called `name`, parsed and checked.
pub fn kit(name: &str) -> Result<RobotKit, DataError> {
    let (file, text) = find(KITS, name, "kit", "robot kit", kit_names)?;
    parse_kit(file, text)
}

/// Names of the built-in soccer fields, comma-separated (for messages).
pub fn field_names() -> String {
    names(FIELDS)
}

/// The built-in soccer field called `name`, parsed and checked.
pub fn field(name: &str) -> Result<SoccerField, DataError> {
    let (file, text) = find(FIELDS, name, "arena", "soccer field", field_names)?;
    parse_field(file, text)
}

/// Names of the built-in Rescue Line courses, comma-separated (for messages).
pub fn course_names() -> String {
    names(COURSES)
}

/// The built-in Rescue Line course called `name`, parsed and checked.
pub fn course(name: &str) -> Result<Course, DataError> {
    let (file, text) =
        find(COURSES, name, "arena", "soccer field or course", || format!("{}, {}", field_names(), course_names()))?;
    parse_course(file, text)
}

/// Names of the built-in songs, comma-separated (for messages).
pub fn music_names() -> String {
    names(MUSIC)
}

/// The built-in song called `name`, parsed and checked.
pub fn song(name: &str) -> Result<crate::data::music::Song, DataError> {
    let (file, text) = find(MUSIC, name, "scoring.music", "song", music_names)?;
    crate::data::parse_song(file, text)
}

/// The built-in scenario called `name`, parsed and checked.
pub fn scenario(name: &str) -> Option<Result<Scenario, DataError>> {
    SCENARIOS.iter().find(|(n, _, _)| *n == name).map(|(_, file, text)| parse_scenario(file, text))
}

/// The built-in scenario whose robot, kit and rules a course of one's own is run with
/// (`arena run COURSE.json`, the course editor's "Try it").
pub const COURSE_TEMPLATE: &str = "rescue-championship";

/// A course of one's own as a scenario: [`COURSE_TEMPLATE`]'s robot and rules on it (see [`Scenario::on_course`]).
pub fn course_scenario(course: &Course) -> Result<Scenario, String> {
    let template = scenario(COURSE_TEMPLATE)
        .ok_or_else(|| format!("the built-in scenario {COURSE_TEMPLATE} is missing"))?
        .map_err(|e| e.to_string())?;
    template.on_course(course)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_and_is_named_after_its_file() {
        for (name, _, _) in KITS {
            let kit = kit(name).expect("built-in kit parses");
            assert_eq!(&kit.name, name);
        }
        for (name, _, _) in FIELDS {
            let field = field(name).expect("built-in field parses");
            assert_eq!(&field.name, name);
        }
        for (name, _, _) in COURSES {
            let course = course(name).expect("built-in course parses");
            assert_eq!(&course.name, name);
        }
        for (name, _, _) in SCENARIOS {
            let scenario = scenario(name).expect("exists").expect("built-in scenario parses");
            assert_eq!(&scenario.name, name);
        }
    }

    #[test]
    fn the_omni_soccer_kit_fits_the_lightweight_limits() {
        let kit = kit("omni-soccer").expect("built-in kit");
        assert!(kit.body.enclosing_diameter_cm() <= 22.0);
        assert!(kit.mass_g <= 1400.0);
        assert!(kit.kicker.is_some());
    }
}
