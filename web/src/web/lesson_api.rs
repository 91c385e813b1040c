//! The lesson API of `WebHandle`: the built-in packs, opening a lesson in the simulator and grading the
//! student's program with the same grader as `arena grade`. A lesson of a pack that is not built in (one the
//! teacher published to the class) comes with its pack's JSON.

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

    /// Opens lesson `PACK#LESSON` (of the built-in packs, or of the pack `pack_json` when given) in the simulator
    /// (as the scenario `lesson:PACK#LESSON`), in its setup number `setup` (0 or none: the lesson's own, 1: its
    /// first condition — the ball elsewhere, a shot, tired motors — and so on, as the grader tries them); returns
    /// the slot the student programs.
    #[wasm_bindgen(js_name = loadLesson)]
    pub fn load_lesson(&self, id: &str, pack_json: Option<String>, setup: Option<u32>) -> Result<String, JsValue> {
        let (scenario, slot) = with_lesson(id, pack_json, |_, lesson| {
            let setups = lesson.setups();
            let index = setup.unwrap_or(0) as usize;
            let condition = *setups.get(index).ok_or_else(|| {
                js_error(format!("the lesson has {} setups; there is no setup {index}", setups.len()))
            })?;
            let scenario = lesson.scenario_in(None, condition).map_err(js_error)?;
            let slot = lesson.slot_in(&scenario).map_err(js_error)?;
            Ok((scenario, slot))
        })?;
        self.session.borrow_mut().load_scenario(&scenario_name(id), scenario).map_err(js_error)?;
        self.repaint();
        Ok(slot)
    }

    /// Grades `python` for lesson `PACK#LESSON` (see [`grade_lesson`]) on the page's own thread.
    #[wasm_bindgen(js_name = gradeLesson)]
    pub fn grade_lesson(
        &self,
        id: &str,
        work_json: &str,
        language: &str,
        pack_json: Option<String>,
    ) -> Result<String, JsValue> {
        grade_lesson(id, work_json, language, pack_json)
    }
}

/// Calls `f` with lesson `id` and its pack: a built-in one, or the pack `pack_json` (checked as on load).
fn with_lesson<T>(
    id: &str,
    pack_json: Option<String>,
    f: impl FnOnce(&lessons::LessonPack, &lessons::Lesson) -> Result<T, JsValue>,
) -> Result<T, JsValue> {
    match pack_json {
        Some(text) => {
            let pack = lessons::parse_pack("the class's lesson pack", &text).map_err(|e| js_error(e.to_string()))?;
            let (pack, lesson) = lessons::find(std::slice::from_ref(&pack), id).map_err(js_error)?;
            f(pack, lesson)
        }
        None => {
            let (pack, lesson) = lessons::find(lessons::builtin_packs(), id).map_err(js_error)?;
            f(pack, lesson)
        }
    }
}

/// Grades `python` (and the blocks it was made with, as JSON, when it was; or the course, as JSON, in a lesson
/// whose hand-in is a course) for lesson `PACK#LESSON` (of the built-in packs, or of `pack_json` when given),
/// with messages in `language`. Returns JSON `{ "grade": …, "replays": [{ "check": i, "replay": … }] }`: the grade exactly as
/// `arena grade --json` prints it, and a replay (the `arena run --replay` format) of each run a failed check
/// looked at, under the index of the first check that failed on it, so the page can show the student that run.
/// `work_json` is what the student hands in: `{python, blocks?, course?, kit?}` (the blocks as Blockly JSON, the
/// course in a course lesson, the student's own kit in a lesson that takes own kits).
/// A free function, so the page's grading Web Worker (`web/src-js/grader-worker.js`) can call it without an app
/// or a canvas.
#[wasm_bindgen(js_name = gradeLesson)]
pub fn grade_lesson(id: &str, work_json: &str, language: &str, pack_json: Option<String>) -> Result<String, JsValue> {
    let submission = submission_of(work_json)?;
    let report = with_lesson(id, pack_json, |pack, lesson| {
        lessons::grade(pack, lesson, &submission, language).map_err(|e| js_error(e.to_string()))
    })?;
    let replays: Vec<_> =
        report.replays.iter().map(|(check, replay)| serde_json::json!({ "check": check, "replay": replay })).collect();
    to_json(&serde_json::json!({ "grade": report.grade, "replays": replays }))
}

/// The student's work from the page's JSON `{python, blocks?, course?, kit?}`, read deep (long programs' blocks
/// nest deeper than a plain parse reads).
fn submission_of(work_json: &str) -> Result<lessons::Submission, JsValue> {
    let mut work: serde_json::Value =
        lessons::json::from_str(work_json).map_err(|e| js_error(format!("the work handed in: {e}")))?;
    let mut take = |key: &str| work.get_mut(key).map(serde_json::Value::take).filter(|v| !v.is_null());
    let python = match take("python") {
        Some(serde_json::Value::String(python)) => python,
        None => String::new(),
        Some(_) => return Err(js_error("the work handed in: `python` is not text")),
    };
    Ok(lessons::Submission {
        python,
        blocks: take("blocks"),
        file_name: "robot.py".to_owned(),
        course: take("course"),
        kit: take("kit"),
    })
}
