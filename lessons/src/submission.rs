//! Submission files: a student's `.py`, or the file the page exports (`*.submission.json`: the lesson, the
//! Python, the blocks and the grade the browser gave), which `arena grade` re-grades to the same result.

use serde::{Deserialize, Serialize};

use crate::grade::{Grade, Submission};

/// The `format` field of an exported submission.
pub const SUBMISSION_FORMAT: &str = "junior-arena-submission";

/// An exported submission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubmissionFile {
    /// Always [`SUBMISSION_FORMAT`].
    pub format: String,
    /// `PACK#LESSON`.
    pub lesson: String,
    /// The student's name or nickname, if they gave one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub student: Option<String>,
    /// The program that runs (empty when the hand-in is a course).
    #[serde(default)]
    pub python: String,
    /// The blocks it was made with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<serde_json::Value>,
    /// The grade the browser gave (for comparison; never trusted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grade: Option<Grade>,
    /// The student's answers to the lesson's report questions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<String>,
    /// The course, when the lesson's hand-in is a course (the course editor's JSON).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub course: Option<serde_json::Value>,
    /// The student's own robot kit, in a lesson that takes own kits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kit: Option<serde_json::Value>,
}

/// A submission read from a file, with what the file says about itself.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadSubmission {
    /// What to grade.
    pub submission: Submission,
    /// The lesson the file names (exported submissions only).
    pub lesson: Option<String>,
    /// The student the file names.
    pub student: Option<String>,
    /// The grade the browser gave.
    pub browser_grade: Option<Grade>,
    /// The answers to the report questions, when the file has them.
    pub report: Option<String>,
}

/// Reads `text` of the file `file_name`: Python, or an exported submission (`.json`, or any file that is a JSON
/// object).
pub fn read_submission(file_name: &str, text: &str) -> Result<ReadSubmission, String> {
    let base = file_name.rsplit(['/', '\\']).next().unwrap_or(file_name).to_owned();
    // An exported submission is JSON (its name may have lost the `.json`, e.g. a browser download's temp file).
    if !file_name.ends_with(".json") && !text.trim_start().starts_with('{') {
        return Ok(ReadSubmission {
            submission: Submission { python: text.to_owned(), blocks: None, file_name: base, course: None, kit: None },
            lesson: None,
            student: None,
            browser_grade: None,
            report: None,
        });
    }
    // The blocks of a long program nest deeper than a plain parse reads: read the JSON deep, then its fields
    // strictly (a wrong field is named with its path).
    let value: serde_json::Value =
        crate::json::from_str(text).map_err(|e| format!("{file_name}: this is not a submission file: {e}"))?;
    // A course saved from the course editor (it has tiles and no format) is a course hand-in as it is.
    if value.get("format").is_none() && value.get("tiles").is_some() {
        return Ok(ReadSubmission {
            submission: Submission {
                python: String::new(),
                blocks: None,
                file_name: base,
                course: Some(value),
                kit: None,
            },
            lesson: None,
            student: None,
            browser_grade: None,
            report: None,
        });
    }
    let file: SubmissionFile = serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        format!("{file_name}: {path}: {} — check the spelling and type of this field", e.into_inner())
    })?;
    if file.format != SUBMISSION_FORMAT {
        return Err(format!("{file_name}: \"format\" is '{}', not '{SUBMISSION_FORMAT}'", file.format));
    }
    Ok(ReadSubmission {
        submission: Submission {
            python: file.python,
            blocks: file.blocks,
            file_name: "robot.py".to_owned(),
            course: file.course,
            kit: file.kit,
        },
        lesson: Some(file.lesson),
        student: file.student,
        browser_grade: file.grade,
        report: file.report.filter(|r| !r.trim().is_empty()),
    })
}
