//! A course checked for the course editor: every problem with the tile it is
//! about (so the editor can mark it), and the path order when the course is
//! fine. `arena course check` prints the same problems.

use serde::Serialize;

use super::course::Course;
use super::load::{DataError, course_problems, parse_course};

/// What the course editor shows after "Check".
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CourseReport {
    /// Every problem; empty when the course can be run.
    pub problems: Vec<CourseProblem>,
    /// The tiles in the order the robot meets them (a tile crossed twice is listed twice); empty when there are
    /// problems.
    pub path: Vec<[i32; 2]>,
    /// Checkpoint tiles, start included.
    pub checkpoints: usize,
}

/// One problem, with the tile it is about when there is one.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CourseProblem {
    /// The field, e.g. `tiles[3].turns`.
    pub path: String,
    /// What is wrong and how to fix it.
    pub message: String,
    /// The tile `[column, row]`, when the problem is about one.
    pub at: Option<[i32; 2]>,
}

/// Checks a course given as JSON text (`file` names it in messages).
pub fn course_report(file: &str, text: &str) -> CourseReport {
    let course: Option<Course> = serde_json::from_str(text).ok();
    let problems: Vec<CourseProblem> =
        course_problems(file, text).iter().map(|problem| describe(problem, course.as_ref())).collect();
    if !problems.is_empty() {
        return CourseReport { problems, path: Vec::new(), checkpoints: 0 };
    }
    match parse_course(file, text) {
        Err(error) => {
            CourseReport { problems: vec![describe(&error, course.as_ref())], path: Vec::new(), checkpoints: 0 }
        }
        Ok(course) => match crate::data::convert::course_path(&course) {
            Err(error) => CourseReport {
                problems: vec![CourseProblem { path: "tiles".to_owned(), message: error.to_string(), at: None }],
                path: Vec::new(),
                checkpoints: 0,
            },
            Ok(path) => CourseReport {
                problems: Vec::new(),
                path: path.steps.iter().map(|s| [s.coord.x, s.coord.y]).collect(),
                checkpoints: course.tiles.iter().filter(|t| t.checkpoint || t.at == course.start).count(),
            },
        },
    }
}

fn describe(error: &DataError, course: Option<&Course>) -> CourseProblem {
    let (path, message) = match error {
        DataError::Invalid { path, .. } | DataError::OutOfRange { path, .. } | DataError::UnknownName { path, .. } => {
            (path.clone(), error.message())
        }
    };
    let at = course.and_then(|c| tile_of(&path, c)).or_else(|| first_coordinates(&message));
    CourseProblem { path, message, at }
}

/// The tile a field path points into: `tiles[i]…`, `start` or `after_zone`.
fn tile_of(path: &str, course: &Course) -> Option<[i32; 2]> {
    if let Some(rest) = path.strip_prefix("tiles[") {
        let index: usize = rest.split(']').next()?.parse().ok()?;
        return course.tiles.get(index).map(|t| t.at);
    }
    match path {
        "start" => Some(course.start),
        "after_zone" => course.after_zone,
        _ => None,
    }
}

/// The first pair of whole numbers written `a, b` in a message (`[4, 2]`, or a CMS key `4,2,0`).
fn first_coordinates(message: &str) -> Option<[i32; 2]> {
    let bytes = message.as_bytes();
    let number_at = |mut i: usize| -> Option<(i32, usize)> {
        let start = i;
        if bytes.get(i) == Some(&b'-') {
            i += 1;
        }
        while bytes.get(i).is_some_and(u8::is_ascii_digit) {
            i += 1;
        }
        message[start..i].parse().ok().map(|n| (n, i))
    };
    let skip_spaces = |mut i: usize| {
        while bytes.get(i) == Some(&b' ') {
            i += 1;
        }
        i
    };
    for start in 0..bytes.len() {
        let begins_number = bytes[start].is_ascii_digit() && (start == 0 || !bytes[start - 1].is_ascii_alphanumeric());
        if !begins_number {
            continue;
        }
        let Some((x, after_x)) = number_at(start) else { continue };
        let comma = skip_spaces(after_x);
        if bytes.get(comma) != Some(&b',') {
            continue;
        }
        if let Some((y, _)) = number_at(skip_spaces(comma + 1)) {
            return Some([x, y]);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_built_in_course_has_no_problems_and_a_path_from_start_to_exit() {
        let (_, file, text) = crate::data::builtin::COURSES.iter().find(|(n, _, _)| *n == "rescue-first-line").unwrap();
        let report = course_report(file, text);
        assert!(report.problems.is_empty(), "{:?}", report.problems);
        assert_eq!(report.path.first(), Some(&[0, 0]));
        assert_eq!(report.path.last(), Some(&[0, 2]));
        assert_eq!(report.path.len(), 9);
        assert_eq!(report.checkpoints, 2);
    }

    #[test]
    fn a_wrongly_turned_tile_is_named_with_its_coordinates() {
        let text = r#"{ "name": "t", "description": "", "start": [0, 0], "tiles": [
            { "at": [0, 0], "tile": "tile-0" }, { "at": [1, 0], "tile": "tile-0", "turns": 1 },
            { "at": [2, 0], "tile": "exit", "turns": 3 } ] }"#;
        let report = course_report("my.json", text);
        assert_eq!(report.problems.len(), 1, "{:?}", report.problems);
        assert_eq!(report.problems[0].at, Some([1, 0]), "{:?}", report.problems);
        assert!(report.path.is_empty());
    }

    #[test]
    fn a_second_tile_on_one_cell_points_at_that_cell() {
        let text = r#"{ "name": "t", "description": "", "start": [0, 0], "tiles": [
            { "at": [0, 0], "tile": "tile-0" }, { "at": [3, 2], "tile": "tile-0" }, { "at": [3, 2], "tile": "tile-1" } ] }"#;
        let report = course_report("my.json", text);
        assert!(
            report.problems.iter().any(|p| p.at == Some([3, 2]) && p.message.contains("two tiles")),
            "{:?}",
            report.problems
        );
    }

    #[test]
    fn broken_json_is_one_problem_without_a_tile() {
        let report = course_report("my.json", "{ \"name\": ");
        assert_eq!(report.problems.len(), 1);
        assert_eq!(report.problems[0].at, None);
    }

    #[test]
    fn coordinates_are_read_from_messages() {
        assert_eq!(first_coordinates("the line ends at [4, 2]: this tile"), Some([4, 2]));
        assert_eq!(first_coordinates("tile (3,1) is odd"), Some([3, 1]));
        assert_eq!(first_coordinates("runs in a circle at tile 5,0,0 and never"), Some([5, 0]));
        assert_eq!(first_coordinates("no tile here [a] at all"), None);
    }
}
