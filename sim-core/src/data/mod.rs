//! The data layer: scenario, arena, robot-kit, field and course types (plain
//! `serde`), strict parsing that names the file and field of any mistake, range
//! checks, the built-in files, and what loading a Rescue course needs (the CMS
//! map format, its path finder, the random course generator). It depends on
//! nothing above it (`tests/layering.rs`).

pub mod arena;
pub mod builtin;
pub mod cms;
pub mod convert;
pub mod course;
mod course_report;
pub mod field;
mod footprint;
pub mod generate;
pub mod kit;
mod load;
pub mod music;
pub mod path;
pub mod props;
pub mod scenario;
pub mod team;
pub mod tiles;
mod validate;
pub mod zone;

pub use course_report::{CourseProblem, CourseReport, course_report};
pub use footprint::Footprint;
pub use load::{
    DataError, check_kit, course_problems, parse_course, parse_field, parse_kit, parse_scenario, parse_song,
    parse_strict,
};
