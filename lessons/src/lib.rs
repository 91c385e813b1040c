//! Lesson packs and headless grading.
//!
//! A lesson pack (`lessons/packs/*.json`, schema `lessons/schema/lesson-pack.schema.json`) is a course of
//! lessons; each lesson names a scenario, a starter program, checks, hints, a reference solution and the maths
//! in it ([`pack`]). The grader ([`grade`]) runs a submission through the lesson's checks ([`check`]) with
//! `sim-core` and gives 0–100 with every check explained in the student's language ([`messages`]). It has no
//! files, clock or threads, so the CLI, the server and the browser (wasm) give the same grade. [`verify`] is
//! what `arena lessons check` runs: every text translated, every reference solution passing, every starter
//! failing. A lesson's teacher's guide is in [`guide`]; the suggested ten-week courses that string lessons together
//! are in [`plan`].

#![forbid(unsafe_code)]

pub mod blocks;
pub mod check;
pub mod course_hand_in;
pub mod export;
pub mod expression;
#[cfg(test)]
mod fuzz;
pub mod grade;
pub mod guide;
pub mod json;
pub mod messages;
pub mod pack;
pub mod plan;
pub mod python_blocks;
pub mod roles;
pub mod source;
pub mod submission;
pub mod verify;

pub use grade::{Grade, GradeReport, Submission, grade};
pub use pack::{Lesson, LessonPack};

/// `(pack id, file, JSON text)` of every built-in pack, in teaching order.
pub const PACKS: &[(&str, &str, &str)] = &[
    ("first-steps", "lessons/packs/first-steps.json", include_str!("../packs/first-steps.json")),
    ("rescue-line", "lessons/packs/rescue-line.json", include_str!("../packs/rescue-line.json")),
    ("soccer", "lessons/packs/soccer.json", include_str!("../packs/soccer.json")),
    ("dance", "lessons/packs/dance.json", include_str!("../packs/dance.json")),
];

/// Parses a pack strictly; the error names the file, the field path and what is wrong.
pub fn parse_pack(file: &str, text: &str) -> Result<LessonPack, sim_core::data::DataError> {
    sim_core::data::parse_strict(file, text)
}

/// Every built-in pack, parsed once (a broken built-in pack is a bug a test catches).
pub fn builtin_packs() -> &'static [LessonPack] {
    static PARSED: std::sync::OnceLock<Vec<LessonPack>> = std::sync::OnceLock::new();
    PARSED.get_or_init(|| PACKS.iter().filter_map(|(_, file, text)| parse_pack(file, text).ok()).collect())
}

/// Splits `PACK#LESSON`.
pub fn split_id(id: &str) -> Option<(&str, &str)> {
    id.split_once('#').filter(|(p, l)| !p.is_empty() && !l.is_empty())
}

/// The lesson `PACK#LESSON` among `packs`, or a message saying what there is.
pub fn find<'a>(packs: &'a [LessonPack], id: &str) -> Result<(&'a LessonPack, &'a Lesson), String> {
    let Some((pack_id, lesson_id)) = split_id(id) else {
        return Err(format!("'{id}' is not a lesson id: write PACK#LESSON, e.g. first-steps#drive-forward"));
    };
    let pack = packs.iter().find(|p| p.id == pack_id).ok_or_else(|| {
        format!(
            "there is no lesson pack '{pack_id}' (packs: {})",
            packs.iter().map(|p| p.id.as_str()).collect::<Vec<_>>().join(", ")
        )
    })?;
    let lesson = pack.lesson(lesson_id).ok_or_else(|| {
        format!(
            "pack '{pack_id}' has no lesson '{lesson_id}' (its lessons: {})",
            pack.lessons.iter().map(|l| l.id.as_str()).collect::<Vec<_>>().join(", ")
        )
    })?;
    Ok((pack, lesson))
}

/// The JSON Schema of a lesson pack, as committed in `lessons/schema/lesson-pack.schema.json`.
pub fn pack_schema() -> String {
    let mut text = serde_json::to_string_pretty(&schemars::schema_for!(LessonPack)).unwrap_or_default();
    text.push('\n');
    text
}
