//! A course handed in (a lesson whose hand-in is a course): read and checked as the course editor's own check
//! does, and told apart from the built-in courses, so that "build a course" means building one.

use serde_json::Value;
use sim_core::data::course::Course;

/// The name the course is read under (never shown).
const FILE: &str = "course.json";

/// Why a handed-in course cannot be judged.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CourseProblem {
    /// There is no course in the hand-in (a program was handed in, or nothing).
    Missing,
    /// The course is not a valid Rescue Line course: the simulator's message, naming the field.
    Invalid(String),
    /// The course is a built-in one unchanged: its name.
    BuiltIn(String),
}

/// The course in `handed_in`, checked: a valid course that is not a built-in course with only its name, description
/// or time limit changed.
pub fn read(handed_in: Option<&Value>) -> Result<Course, CourseProblem> {
    let value = handed_in.ok_or(CourseProblem::Missing)?;
    if !value.is_object() {
        return Err(CourseProblem::Invalid("the course is not a JSON object (a course has tiles and a start)".into()));
    }
    let text = value.to_string();
    let course = sim_core::data::parse_course(FILE, &text).map_err(|e| {
        // Where in the course and what is wrong; the file name is the student's own.
        let message = e.to_string();
        CourseProblem::Invalid(message.strip_prefix(&format!("{FILE}: ")).unwrap_or(&message).to_owned())
    })?;
    if course.random.is_some() {
        let message =
            "random: a random course is laid by the simulator from a seed; lay your own tiles in the course editor";
        return Err(CourseProblem::Invalid(message.into()));
    }
    if let Some(name) = built_in_twin(&course) {
        return Err(CourseProblem::BuiltIn(name));
    }
    Ok(course)
}

/// The built-in course `course` is, apart from its name, description and time limit, where its tiles sit on the
/// grid and the order they are listed in.
fn built_in_twin(course: &Course) -> Option<String> {
    let layout = layout_of(course);
    sim_core::builtin::COURSES.iter().find_map(|(name, _, _)| {
        let built_in = sim_core::builtin::course(name).ok()?;
        (layout_of(&built_in) == layout).then(|| (*name).to_owned())
    })
}

/// What the robot drives on: the tiles sorted and moved to start at column 0, row 0, with the start, the tile
/// after the zone and the victims moved alike; no name, description, time limit or CMS size.
fn layout_of(course: &Course) -> Value {
    let mut course = course.clone();
    let left = course.tiles.iter().map(|t| t.at[0]).chain([course.start[0]]).min().unwrap_or(0);
    let top = course.tiles.iter().map(|t| t.at[1]).chain([course.start[1]]).min().unwrap_or(0);
    let shift = |at: &mut [i32; 2]| *at = [at[0] - left, at[1] - top];
    course.tiles.iter_mut().for_each(|t| shift(&mut t.at));
    shift(&mut course.start);
    course.after_zone.iter_mut().for_each(shift);
    course.tiles.sort_by_key(|t| (t.at[1], t.at[0]));
    let mut value = serde_json::to_value(&course).unwrap_or(Value::Null);
    if let Some(fields) = value.as_object_mut() {
        for label in ["name", "description", "time_limit_secs", "cms_size"] {
            fields.remove(label);
        }
    }
    value
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn built_in(name: &str) -> Value {
        serde_json::to_value(sim_core::builtin::course(name).unwrap()).unwrap()
    }

    #[test]
    fn a_built_in_course_renamed_is_still_the_built_in_course() {
        let mut course = built_in("rescue-sharp-corners");
        course["name"] = "my-own-course".into();
        course["description"] = "I made this".into();
        course["time_limit_secs"] = 300.into();
        assert_eq!(read(Some(&course)).unwrap_err(), CourseProblem::BuiltIn("rescue-sharp-corners".into()));
    }

    #[test]
    fn a_built_in_course_moved_or_listed_in_another_order_is_still_the_built_in_course() {
        let mut course = built_in("rescue-first-line");
        course["tiles"].as_array_mut().unwrap().reverse();
        for tile in course["tiles"].as_array_mut().unwrap() {
            tile["at"][0] = (tile["at"][0].as_i64().unwrap() + 2).into();
        }
        course["start"][0] = (course["start"][0].as_i64().unwrap() + 2).into();
        assert_eq!(read(Some(&course)).unwrap_err(), CourseProblem::BuiltIn("rescue-first-line".into()));
    }

    #[test]
    fn a_built_in_course_with_a_tile_changed_is_a_course_of_ones_own() {
        // The second tile of the gaps course, a gap, becomes a plain straight: another course.
        let mut course = built_in("rescue-gaps-and-turns");
        assert_eq!(course["tiles"][1]["tile"], "tile-11_2");
        course["tiles"][1]["tile"] = "tile-0".into();
        let read = read(Some(&course));
        assert!(read.is_ok(), "{read:?}");
    }

    #[test]
    fn nothing_text_and_broken_courses_are_named() {
        assert_eq!(read(None).unwrap_err(), CourseProblem::Missing);
        assert!(matches!(read(Some(&Value::from("tiles"))), Err(CourseProblem::Invalid(_))));
        let mut course = built_in("rescue-first-line");
        course["start"] = serde_json::json!([40, 40]);
        match read(Some(&course)) {
            Err(CourseProblem::Invalid(message)) => assert!(message.contains("start"), "{message}"),
            other => panic!("a start off the course was taken: {other:?}"),
        }
    }
}
