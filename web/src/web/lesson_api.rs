//! The lesson API of `WebHandle`: the built-in packs, opening a lesson in the simulator and grading the
//! student's program with the same grader as `arena grade`.

use wasm_bindgen::prelude::*;

use super::{WebHandle, js_error, to_json};

/// The scenario name a lesson runs under: `lesson:PACK#LESSON`.
pub fn scenario_name(id: &str) -> String {
    format!("lesson:{id}")
}

#[wasm_bindgen]
impl WebHandle {
    /// The built-in lesson packs as JSON (the pack format: `lessons/schema/lesson-pack.schema.json`).
    #[wasm_bindgen(js_name = lessonPacks)]
    pub fn lesson_packs(&self) -> Result<String, JsValue> {
        to_json(&lessons::builtin_packs())
    }

    /// Opens lesson `PACK#LESSON` in the simulator (as the scenario `lesson:PACK#LESSON`); returns the slot the
    /// student programs.
    #[wasm_bindgen(js_name = loadLesson)]
    pub fn load_lesson(&self, id: &str) -> Result<String, JsValue> {
        let (_, lesson) = lessons::find(lessons::builtin_packs(), id).map_err(js_error)?;
        let scenario = lesson.scenario().map_err(js_error)?;
        let slot = lesson.slot_in(&scenario).map_err(js_error)?;
        self.session.borrow_mut().load_scenario(&scenario_name(id), scenario).map_err(js_error)?;
        self.repaint();
        Ok(slot)
    }

    /// Grades `python` for lesson `PACK#LESSON` (see [`grade_lesson`]) on the page's own thread.
    #[wasm_bindgen(js_name = gradeLesson)]
    pub fn grade_lesson(
        &self,
        id: &str,
        python: &str,
        blocks_json: Option<String>,
        language: &str,
    ) -> Result<String, JsValue> {
        grade_lesson(id, python, blocks_json, language)
    }
}

/// Grades `python` (and the blocks it was made with, as JSON, when it was) for lesson `PACK#LESSON`, with messages
/// in `language`. Returns JSON `{ "grade": …, "replays": [{ "check": i, "replay": … }] }`: the grade exactly as
/// `arena grade --json` prints it, and a replay (the `arena run --replay` format) of each run a failed check
/// looked at, under the index of the first check that failed on it, so the page can show the student that run.
/// A free function, so the page's grading Web Worker (`web/src-js/grader-worker.js`) can call it without an app
/// or a canvas.
#[wasm_bindgen(js_name = gradeLesson)]
pub fn grade_lesson(id: &str, python: &str, blocks_json: Option<String>, language: &str) -> Result<String, JsValue> {
    let (pack, lesson) = lessons::find(lessons::builtin_packs(), id).map_err(js_error)?;
    let blocks = blocks_json.and_then(|text| serde_json::from_str(&text).ok());
    let submission = lessons::Submission { python: python.to_owned(), blocks, file_name: "robot.py".to_owned() };
    let report = lessons::grade(pack, lesson, &submission, language).map_err(|e| js_error(e.to_string()))?;
    let replays: Vec<_> =
        report.replays.iter().map(|(check, replay)| serde_json::json!({ "check": check, "replay": replay })).collect();
    to_json(&serde_json::json!({ "grade": report.grade, "replays": replays }))
}
