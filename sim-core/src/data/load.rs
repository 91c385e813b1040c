//! Strict JSON parsing of scenarios and kits with errors that name the file and
//! the field path, so a teacher can find the mistake.

use serde::de::DeserializeOwned;

use super::course::Course;
use super::field::SoccerField;
use super::kit::RobotKit;
use super::scenario::Scenario;
use super::validate::{Problem, validate_course, validate_field, validate_kit, validate_scenario};

/// Why a scenario or kit could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// The file is not valid JSON or does not match the expected shape.
    #[error("{file}: at `{path}`: {message}")]
    Invalid {
        /// The file (or built-in name) that was read.
        file: String,
        /// Where in the document the problem is, e.g. `robots[0].kit`.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A value is outside the range the simulator supports.
    #[error("{file}: at `{path}`: {message}")]
    OutOfRange {
        /// The file (or built-in name) that was read.
        file: String,
        /// Where in the document the problem is.
        path: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A kit or scenario name that is not built in.
    #[error("{file}: at `{path}`: there is no built-in {what} called '{name}' (built-in: {known})")]
    UnknownName {
        /// The file (or built-in name) that was read.
        file: String,
        /// Where in the document the name is.
        path: String,
        /// "robot kit", "scenario", …
        what: &'static str,
        /// The unknown name.
        name: String,
        /// The names that exist, comma-separated.
        known: String,
    },
}

impl DataError {
    /// The message without the file and path (for errors nested in another document).
    pub fn message(&self) -> String {
        match self {
            Self::Invalid { message, .. } | Self::OutOfRange { message, .. } => message.clone(),
            Self::UnknownName { what, name, known, .. } => {
                format!("there is no built-in {what} called '{name}' (built-in: {known})")
            }
        }
    }

    /// Where in the document the problem is, e.g. `sensors[2].x_cm`.
    pub fn path(&self) -> &str {
        match self {
            Self::Invalid { path, .. } | Self::OutOfRange { path, .. } | Self::UnknownName { path, .. } => path,
        }
    }

    pub(crate) fn from_problem(file: &str, problem: Problem) -> Self {
        Self::OutOfRange { file: file.to_owned(), path: problem.path, message: problem.message }
    }
}

/// Replaces Rust type names in serde messages with words teachers know.
fn friendly_types(message: &str) -> String {
    [
        ("f32", "a number"),
        ("f64", "a number"),
        ("u64", "a whole number"),
        ("u32", "a whole number"),
        ("a sequence", "a list [...]"),
        ("a map", "an object {...}"),
    ]
    .iter()
    .fold(message.to_owned(), |text, (from, to)| text.replace(from, to))
}

/// Parses `text` as `T`, reporting the failing field path and JSON line/column.
pub fn parse_strict<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, DataError> {
    // Some Windows editors start a file with a byte-order mark; it is not part of the JSON.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut deserializer = serde_json::Deserializer::from_str(text);
    let parsed: Result<T, _> = serde_path_to_error::deserialize(&mut deserializer);
    let value = parsed.map_err(|err| {
        let path = err.path().to_string();
        let inner = err.into_inner();
        DataError::Invalid {
            file: file.to_owned(),
            path: if path == "." || path == "?" { "(top level)".to_owned() } else { path },
            message: format!("{} — check the spelling and type of this field", friendly_types(&inner.to_string())),
        }
    })?;
    deserializer.end().map_err(|err| DataError::Invalid {
        file: file.to_owned(),
        path: "(end of file)".to_owned(),
        message: err.to_string(),
    })?;
    Ok(value)
}

/// Parses and checks a scenario. `file` names the source in error messages.
pub fn parse_scenario(file: &str, text: &str) -> Result<Scenario, DataError> {
    let mut scenario: Scenario = parse_strict(file, text)?;
    scenario.remake_random_course().map_err(|message| {
        DataError::from_problem(file, super::validate::Problem { path: "arena".to_owned(), message })
    })?;
    if let Some(problem) = validate_scenario(&scenario).into_iter().next() {
        return Err(DataError::from_problem(file, problem));
    }
    Ok(scenario)
}

/// Parses and checks a soccer field. `file` names the source in error messages.
pub fn parse_field(file: &str, text: &str) -> Result<SoccerField, DataError> {
    let field: SoccerField = parse_strict(file, text)?;
    if let Some(problem) = validate_field(&field).into_iter().next() {
        return Err(DataError::from_problem(file, problem));
    }
    Ok(field)
}

/// Parses and checks a robot kit. `file` names the source in error messages.
pub fn parse_kit(file: &str, text: &str) -> Result<RobotKit, DataError> {
    let kit: RobotKit = parse_strict(file, text)?;
    if let Some(problem) = validate_kit(&kit, "").into_iter().next() {
        return Err(DataError::from_problem(file, problem));
    }
    Ok(kit)
}

/// Parses and checks a song (`assets/music/*.json`). `file` names the source in error messages.
pub fn parse_song(file: &str, text: &str) -> Result<super::music::Song, DataError> {
    let song: super::music::Song = parse_strict(file, text)?;
    if let Some(problem) = super::validate::validate_song(&song).into_iter().next() {
        return Err(DataError::from_problem(file, problem));
    }
    Ok(song)
}

/// Parses and checks a Rescue Line course, and finds the evacuation zone's way in and out along its path.
/// `file` names the source in error messages.
pub fn parse_course(file: &str, text: &str) -> Result<Course, DataError> {
    let mut course: Course = parse_strict(file, text)?;
    if let Some(problem) = validate_course(&course).into_iter().next() {
        return Err(DataError::from_problem(file, problem));
    }
    crate::data::convert::mark_zone_sides(&mut course).map_err(|e| DataError::OutOfRange {
        file: file.to_owned(),
        path: "tiles".to_owned(),
        message: e.to_string(),
    })?;
    Ok(course)
}

/// Parses and checks a robot kit, with every problem (for the kit builder to show at once), each naming the file
/// and field.
pub fn check_kit(file: &str, text: &str) -> Result<RobotKit, Vec<DataError>> {
    let kit: RobotKit = parse_strict(file, text).map_err(|error| vec![error])?;
    let problems = validate_kit(&kit, "");
    if problems.is_empty() {
        return Ok(kit);
    }
    Err(problems.into_iter().map(|p| DataError::from_problem(file, p)).collect())
}

/// Every problem with a Rescue Line course (for `arena course check`), each naming the file and field; empty when
/// the course is fine.
pub fn course_problems(file: &str, text: &str) -> Vec<DataError> {
    match parse_strict::<Course>(file, text) {
        Err(error) => vec![error],
        Ok(course) => validate_course(&course).into_iter().map(|p| DataError::from_problem(file, p)).collect(),
    }
}
