//! Scenario, arena and robot-kit data: plain `serde` types, strict parsing that
//! names the file and field of any mistake, and range checks.

pub mod arena;
pub mod course;
mod course_report;
pub mod field;
pub mod kit;
mod load;
pub mod music;
pub mod props;
pub mod scenario;
mod validate;

pub use course_report::{CourseProblem, CourseReport, course_report};
pub use load::{
    DataError, course_problems, parse_course, parse_field, parse_kit, parse_scenario, parse_song, parse_strict,
};
