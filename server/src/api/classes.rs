//! Classes: a teacher creates one and gets its code; students join with the code and a nickname (and get a PIN to
//! log back in with); the teacher sees the class, its students' progress and PINs, and exports the grades as CSV.

use std::collections::BTreeMap;

use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, header};
use axum::response::IntoResponse;
use lessons::export::spreadsheet_safe;
use serde::Deserialize;
use serde_json::{Value, json};

use super::body::Body;
use super::teachers::new_session;
use super::{ApiError, AppState};
use crate::auth::{Caller, random_code, random_pin};
use crate::store::accounts::is_unique_violation;
use crate::store::{ClassRow, StudentRow, SubmissionStatus, now_ms};

/// Characters in a class code.
const CODE_LENGTH: usize = 6;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NewClass {
    name: String,
}

/// `POST /api/classes` (teacher): a new class and its code.
pub async fn create(
    State(state): State<AppState>,
    caller: Caller,
    Body(new): Body<NewClass>,
) -> Result<Json<Value>, ApiError> {
    let teacher = caller.teacher()?;
    let name = checked_name("name", &new.name, 60)?;
    for _ in 0..10 {
        match state.store.create_class(teacher.id, &random_code(CODE_LENGTH), &name).await {
            Ok(class) => return Ok(Json(class_json(&class))),
            Err(e) if is_unique_violation(&e) => continue,
            Err(e) => return Err(e.into()),
        }
    }
    Err(ApiError::internal())
}

/// `GET /api/classes` (teacher): their classes.
pub async fn list(State(state): State<AppState>, caller: Caller) -> Result<Json<Value>, ApiError> {
    let teacher = caller.teacher()?;
    let classes = state.store.classes_of(teacher.id).await?;
    Ok(Json(json!({ "classes": classes.iter().map(class_json).collect::<Vec<_>>() })))
}

/// The class with `code` if the caller is its teacher: 404 for a class that does not exist, 403 for another's.
pub async fn own_class(state: &AppState, caller: &Caller, code: &str) -> Result<ClassRow, ApiError> {
    let teacher = caller.teacher()?;
    let class = find_class(state, code).await?;
    if class.teacher_id != teacher.id {
        return Err(ApiError::forbidden("this class belongs to another teacher"));
    }
    Ok(class)
}

/// Whether teacher `teacher_id` teaches the class `class_id`.
pub async fn teaches(state: &AppState, teacher_id: i64, class_id: i64) -> Result<bool, ApiError> {
    Ok(state.store.classes_of(teacher_id).await?.iter().any(|c| c.id == class_id))
}

/// The class with `code`; 404 when there is none.
pub async fn find_class(state: &AppState, code: &str) -> Result<ClassRow, ApiError> {
    state.store.class_by_code(&code.trim().to_ascii_uppercase()).await?.ok_or_else(|| {
        ApiError::not_found(format!("there is no class with the code {code}: check it with your teacher"))
            .with_code("class_not_found", json!({ "code": code }))
    })
}

/// `GET /api/classes/{code}` (its teacher): the class, its students with their PINs, each student's best grade per
/// lesson, and the checks the class fails most per lesson.
pub async fn show(
    State(state): State<AppState>,
    caller: Caller,
    Path(code): Path<String>,
) -> Result<Json<Value>, ApiError> {
    let class = own_class(&state, &caller, &code).await?;
    let students = state.store.students_of(class.id).await?;
    let submissions = state.store.submissions_of_class(class.id).await?;
    let mut best: BTreeMap<(i64, String), (i64, bool, usize)> = BTreeMap::new();
    let mut waiting: BTreeMap<i64, usize> = BTreeMap::new();
    // The newest report answers of each student for each lesson (submissions come oldest first).
    let mut reports: BTreeMap<(i64, String), &str> = BTreeMap::new();
    for submission in &submissions {
        if let Some(report) = submission.report.as_deref() {
            reports.insert((submission.student_id, submission.lesson.clone()), report);
        }
        match submission.status() {
            SubmissionStatus::Graded(grade) => {
                let entry = best.entry((submission.student_id, submission.lesson.clone())).or_insert((
                    grade.score,
                    grade.passed,
                    0,
                ));
                if grade.score > entry.0 {
                    (entry.0, entry.1) = (grade.score, grade.passed);
                }
                entry.2 += 1;
            }
            SubmissionStatus::Queued => *waiting.entry(submission.student_id).or_default() += 1,
            SubmissionStatus::Failed(_) => {}
        }
    }
    let students: Vec<Value> = students
        .iter()
        .map(|student| {
            let lessons: BTreeMap<&str, Value> = best
                .range((student.id, String::new())..(student.id + 1, String::new()))
                .map(|((id, lesson), (score, passed, tries))| {
                    let mut entry = json!({ "best": score, "passed": passed, "submissions": tries });
                    if let Some(report) = reports.get(&(*id, lesson.clone())) {
                        entry["report"] = (*report).into();
                    }
                    (lesson.as_str(), entry)
                })
                .collect();
            json!({ "id": student.id, "nickname": student.nickname, "pin": student.pin, "lessons": lessons,
                    "waiting": waiting.get(&student.id).copied().unwrap_or(0) })
        })
        .collect();
    Ok(Json(json!({ "class": class_json(&class), "students": students, "problems": common_problems(&submissions) })))
}

/// How a class did on one check of a lesson.
#[derive(Default)]
struct CheckTally {
    kind: String,
    /// In the words of the first submission that failed it.
    goal: String,
    failed: u32,
    of: u32,
}

/// Where the class is stuck: per lesson, the checks that students' latest graded submissions fail, most failed
/// first — `{ lesson: [{ check, kind, goal, failed, of }] }`.
fn common_problems(submissions: &[crate::store::SubmissionRow]) -> Value {
    let mut latest: BTreeMap<(String, i64), &crate::store::GradeRow> = BTreeMap::new();
    for submission in submissions {
        if let Some(grade) = &submission.grade {
            latest.insert((submission.lesson.clone(), submission.student_id), grade);
        }
    }
    let mut tally: BTreeMap<&str, BTreeMap<usize, CheckTally>> = BTreeMap::new();
    for ((lesson, _), grade) in &latest {
        let Ok(grade) = serde_json::from_str::<Value>(&grade.grade) else { continue };
        for (index, check) in grade["checks"].as_array().into_iter().flatten().enumerate() {
            let text = |key: &str| check[key].as_str().unwrap_or_default().to_owned();
            let entry = tally.entry(lesson.as_str()).or_default().entry(index).or_default();
            entry.of += 1;
            if entry.kind.is_empty() {
                entry.kind = text("kind");
            }
            if check["passed"] != true {
                entry.failed += 1;
                if entry.goal.is_empty() {
                    entry.goal = text("goal");
                }
            }
        }
    }
    let mut problems = serde_json::Map::new();
    for (lesson, checks) in tally {
        let mut failing: Vec<(usize, CheckTally)> = checks.into_iter().filter(|(_, c)| c.failed > 0).collect();
        if failing.is_empty() {
            continue;
        }
        failing.sort_by(|a, b| b.1.failed.cmp(&a.1.failed).then(a.0.cmp(&b.0)));
        let list = failing
            .into_iter()
            .map(|(index, c)| json!({ "check": index, "kind": c.kind, "goal": c.goal, "failed": c.failed, "of": c.of }))
            .collect();
        problems.insert(lesson.to_owned(), Value::Array(list));
    }
    Value::Object(problems)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Join {
    nickname: String,
}

/// `POST /api/classes/{code}/join`: a student joins with a nickname; the answer has the session token and the
/// student's PIN (to log back in on another computer).
pub async fn join(
    State(state): State<AppState>,
    Path(code): Path<String>,
    Body(join): Body<Join>,
) -> Result<impl IntoResponse, ApiError> {
    let class = find_class(&state, &code).await?;
    let nickname = checked_name("nickname", &join.nickname, 30)?;
    let student = match state.store.add_student(class.id, &nickname, &random_pin(6)).await {
        Ok(student) => student,
        Err(e) if is_unique_violation(&e) => {
            return Err(ApiError::conflict(format!(
                "someone in this class is already called {nickname}: pick another nickname, or if it is you, log in with your PIN (your teacher has it)"
            ))
            .with_code("nickname_taken", json!({ "nickname": nickname })));
        }
        Err(e) => return Err(e.into()),
    };
    student_session(&state, &class, &student).await
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudentLogin {
    nickname: String,
    pin: String,
}

/// `POST /api/classes/{code}/login`: a student who joined before logs back in with nickname and PIN.
pub async fn student_login(
    State(state): State<AppState>,
    Path(code): Path<String>,
    Body(login): Body<StudentLogin>,
) -> Result<impl IntoResponse, ApiError> {
    let class = find_class(&state, &code).await?;
    let mut student = state.store.student_by_nickname(class.id, &normal_name(&login.nickname)).await?;
    if student.is_none() {
        // A nickname stored before nicknames were normalised, as it was typed then.
        student = state.store.student_by_nickname(class.id, login.nickname.trim()).await?;
    }
    let wrong = || {
        ApiError::unauthorized("wrong nickname or PIN: your teacher can tell you your PIN")
            .with_code("wrong_pin", Value::Null)
    };
    let Some(student) = student else { return Err(wrong()) };
    // Per student, whatever address the tries come from: a few wrong PINs, then each try waits longer.
    let now = now_ms();
    if !state.store.take_pin_try(student.id, now).await? {
        let locked_until = state.store.pin_locked_until(student.id).await?;
        let secs = ((locked_until - now).max(1) + 999) / 1000;
        return Err(ApiError::too_many(format!(
            "too many wrong PINs for {}: wait {secs} s and try again, or ask your teacher for a new PIN",
            student.nickname
        ))
        .with_code("pin_locked", json!({ "secs": secs })));
    }
    if !constant_time_eq(student.pin.as_bytes(), login.pin.trim().as_bytes()) {
        return Err(wrong());
    }
    state.store.right_pin(student.id).await?;
    student_session(&state, &class, &student).await
}

/// Whether `a` and `b` are equal, taking as long wherever they differ (a PIN's digits cannot be found one by one
/// by timing).
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

async fn student_session(
    state: &AppState,
    class: &ClassRow,
    student: &StudentRow,
) -> Result<impl IntoResponse + use<>, ApiError> {
    let (token, _, _) = new_session(state, (None, Some(student.id))).await?;
    Ok(Json(json!({
        "token": token,
        "pin": student.pin,
        "student": { "id": student.id, "nickname": student.nickname },
        "class": { "code": class.code, "name": class.name },
    })))
}

/// `POST /api/classes/{code}/students/{id}/pin` (its teacher): a new PIN for a student.
pub async fn new_pin(
    State(state): State<AppState>,
    caller: Caller,
    Path((code, id)): Path<(String, i64)>,
) -> Result<Json<Value>, ApiError> {
    let class = own_class(&state, &caller, &code).await?;
    let student = state.store.student(id).await?.filter(|s| s.class_id == class.id);
    let Some(student) = student else {
        return Err(ApiError::not_found(format!("there is no student {id} in class {}", class.code)));
    };
    let pin = random_pin(6);
    state.store.set_pin(student.id, &pin).await?;
    Ok(Json(json!({ "id": student.id, "nickname": student.nickname, "pin": pin })))
}

/// `GET /api/classes/{code}/grades.csv` (its teacher): every graded submission, one row each.
pub async fn grades_csv(
    State(state): State<AppState>,
    caller: Caller,
    Path(code): Path<String>,
) -> Result<impl IntoResponse, ApiError> {
    let class = own_class(&state, &caller, &code).await?;
    let nicknames: BTreeMap<i64, String> =
        state.store.students_of(class.id).await?.into_iter().map(|s| (s.id, s.nickname)).collect();
    let mut csv = csv::Writer::from_writer(Vec::new());
    let internal = |_| ApiError::internal();
    csv.write_record(["submission", "student", "lesson", "submitted_ms", "status", "score", "passed", "report"])
        .map_err(internal)?;
    for submission in state.store.submissions_of_class(class.id).await? {
        let status = submission.status();
        let (score, passed) = match status {
            SubmissionStatus::Graded(grade) => (grade.score.to_string(), grade.passed.to_string()),
            _ => (String::new(), String::new()),
        };
        let nickname = nicknames.get(&submission.student_id).map_or("", String::as_str);
        csv.write_record([
            submission.id.to_string().as_str(),
            &spreadsheet_safe(nickname),
            &spreadsheet_safe(&submission.lesson),
            &submission.created_ms.to_string(),
            status.name(),
            &score,
            &passed,
            &spreadsheet_safe(submission.report.as_deref().unwrap_or("")),
        ])
        .map_err(internal)?;
    }
    let csv = csv.into_inner().map_err(|_| ApiError::internal())?;
    let mut headers = HeaderMap::new();
    headers.insert(header::CONTENT_TYPE, header::HeaderValue::from_static("text/csv; charset=utf-8"));
    let disposition = format!("attachment; filename=\"{}-grades.csv\"", class.code);
    headers.insert(
        header::CONTENT_DISPOSITION,
        header::HeaderValue::from_str(&disposition).map_err(|_| ApiError::internal())?,
    );
    Ok((headers, csv))
}

/// A name as it is stored and looked up: NFKC (full-width letters, composed accents and half-width kana in one
/// form) and trimmed, so two nicknames that look the same are the same.
pub fn normal_name(text: &str) -> String {
    use unicode_normalization::UnicodeNormalization as _;
    text.nfkc().collect::<String>().trim().to_owned()
}

/// Characters that show nothing, or turn the text around: zero-width spaces and joiners, bidirectional controls
/// (a right-to-left override makes "aiko" of "\u{202e}okia"), variation selectors, fillers and tags.
fn invisible(c: char) -> bool {
    matches!(c as u32,
        0x00AD | 0x034F | 0x061C | 0x115F | 0x1160 | 0x17B4 | 0x17B5 | 0x180B..=0x180F | 0x200B..=0x200F
        | 0x202A..=0x202E | 0x2060..=0x206F | 0x3164 | 0xFE00..=0xFE0F | 0xFEFF | 0xFFA0 | 0xFFF9..=0xFFFB
        | 0x1D173..=0x1D17A | 0xE0000..=0xE007F | 0xE0100..=0xE01EF)
}

/// `text` normalised ([`normal_name`]), 1–`max` characters, no control or invisible characters.
fn checked_name(field: &'static str, text: &str, max: usize) -> Result<String, ApiError> {
    let text = normal_name(text);
    let text = text.as_str();
    if text.is_empty() {
        return Err(ApiError::invalid(field, format!("{field} is empty")).with_code("empty", json!({ "field": field })));
    }
    if text.chars().count() > max {
        return Err(ApiError::invalid(field, format!("{field} is longer than {max} characters"))
            .with_code("too_long", json!({ "field": field, "max": max })));
    }
    if text.chars().any(|c| c.is_control() || invisible(c)) {
        return Err(ApiError::invalid(field, format!("{field} has a character in it that cannot be shown"))
            .with_code("control_character", json!({ "field": field })));
    }
    Ok(text.to_owned())
}

fn class_json(class: &ClassRow) -> Value {
    json!({ "id": class.id, "code": class.code, "name": class.name })
}
