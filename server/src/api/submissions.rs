//! Submissions: a student hands in a program for a lesson; it is stored (with its grading job) before the answer
//! goes back, and graded by a worker. The student sees their own submissions; their teacher sees every one of the
//! class.

use std::convert::Infallible;
use std::time::Duration;

use axum::Json;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::sse::{Event, KeepAlive, Sse};
use futures_util::Stream;
use serde::Deserialize;
use serde_json::{Value, json};

use super::body::Body;
use super::classes::teaches;
use super::{ApiError, AppState};
use crate::auth::Caller;
use crate::packs::Owner;
use crate::store::{HandedIn, SubmissionRow, SubmissionStatus};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NewSubmission {
    /// `PACK#LESSON`.
    lesson: String,
    /// The program.
    python: String,
    /// The blocks, when made with blocks (Blockly JSON).
    #[serde(default)]
    blocks: Option<Value>,
    /// The answers to the lesson's report questions (plain text).
    #[serde(default)]
    report: Option<String>,
    /// The course, for a lesson whose hand-in is a Rescue Line course (the course editor's JSON).
    #[serde(default)]
    course: Option<Value>,
    /// The student's own robot kit (the kit builder's JSON), in a lesson that takes own kits.
    #[serde(default)]
    kit: Option<Value>,
    /// The language of the grade's messages: `en` (the default) or `ja`.
    #[serde(default = "english")]
    language: String,
}

/// The largest robot kit accepted, in bytes (a kit with 32 sensors is about 5 KiB).
const KIT_BYTES: usize = 64 * 1024;

/// The longest report answers accepted, in bytes (about ten pages of typing).
const REPORT_BYTES: usize = 32 * 1024;

fn english() -> String {
    "en".to_owned()
}

/// `POST /api/submissions` (student): stored and queued; 202 with its id.
pub async fn submit(
    State(state): State<AppState>,
    caller: Caller,
    Body(new): Body<NewSubmission>,
) -> Result<(StatusCode, Json<Value>), ApiError> {
    let student = caller.student()?;
    if let Err(message) = crate::packs::find(&state.store, Owner::Student(student.id), &new.lesson).await? {
        return Err(ApiError::invalid("lesson", message).with_code("no_such_lesson", json!({ "lesson": new.lesson })));
    }
    let limit = state.limits.program_bytes;
    if new.python.len() > limit {
        let (size, limit) = (new.python.len() / 1024, limit / 1024);
        return Err(ApiError::too_large(format!(
            "the program is {size} KiB; at most {limit} KiB is accepted (is something pasted twice?)"
        ))
        .with_code("program_too_large", json!({ "size": size, "limit": limit })));
    }
    let blocks = new.blocks.as_ref().map(Value::to_string);
    if blocks.as_ref().is_some_and(|b| b.len() > limit * 4) {
        return Err(ApiError::too_large(format!("the blocks are bigger than {} KiB", limit * 4 / 1024)));
    }
    let course = new.course.as_ref().map(Value::to_string);
    if course.as_ref().is_some_and(|c| c.len() > limit * 4) {
        return Err(ApiError::too_large(format!("the course is bigger than {} KiB", limit * 4 / 1024)));
    }
    // A kit is a few kilobytes; the grader checks everything else about it.
    let kit = new.kit.as_ref().map(Value::to_string);
    if kit.as_ref().is_some_and(|k| k.len() > KIT_BYTES) {
        return Err(ApiError::too_large(format!("the kit is bigger than {} KiB", KIT_BYTES / 1024)));
    }
    // A report is a few paragraphs; a page of text is plenty.
    let report = new.report.as_deref().map(str::trim).filter(|r| !r.is_empty());
    if report.is_some_and(|r| r.len() > REPORT_BYTES) {
        return Err(ApiError::too_large(format!(
            "the report is {} KiB; at most {} KiB is accepted",
            report.map_or(0, str::len) / 1024,
            REPORT_BYTES / 1024
        ))
        .with_code("report_too_large", json!({ "limit": REPORT_BYTES / 1024 })));
    }
    if !lessons::messages::speaks(&new.language) {
        let known: Vec<&str> = lessons::messages::LANGUAGES.iter().map(|(code, _)| *code).collect();
        return Err(ApiError::invalid(
            "language",
            format!("there are no grade messages in '{}' (there are: {})", new.language, known.join(", ")),
        ));
    }
    let waiting = state.store.waiting_of(student.id).await?;
    if waiting >= state.limits.waiting_per_student {
        return Err(ApiError::too_many(format!(
            "you have {waiting} submissions waiting for their grade: wait for them before handing in again"
        ))
        .with_code("too_many_waiting", json!({ "waiting": waiting })));
    }
    let work = HandedIn {
        lesson: &new.lesson,
        python: &new.python,
        blocks: blocks.as_deref(),
        course: course.as_deref(),
        kit: kit.as_deref(),
        report,
        language: &new.language,
    };
    let id = state.store.submit(student.id, &work).await?;
    Ok((StatusCode::ACCEPTED, Json(json!({ "id": id, "status": "queued" }))))
}

/// The submission `id` if the caller may see it: its student, or the teacher of the student's class.
async fn visible(state: &AppState, caller: &Caller, id: i64) -> Result<SubmissionRow, ApiError> {
    let not_found = || ApiError::not_found(format!("there is no submission {id} you can see"));
    let submission = state.store.submission(id).await?.ok_or_else(not_found)?;
    let allowed = match caller {
        Caller::Student(student) => student.id == submission.student_id,
        Caller::Teacher(teacher) => match state.store.student(submission.student_id).await? {
            Some(student) => teaches(state, teacher.id, student.class_id).await?,
            None => false,
        },
    };
    if !allowed {
        // The same answer as for a submission that does not exist: ids are not a way to find others' work.
        return Err(not_found());
    }
    Ok(submission)
}

/// The JSON of a submission: status, and the grade once there is one.
fn submission_json(submission: &SubmissionRow, with_program: bool) -> Value {
    let mut value = json!({
        "id": submission.id,
        "lesson": submission.lesson,
        "student_id": submission.student_id,
        "submitted_ms": submission.created_ms,
    });
    let status = submission.status();
    value["status"] = status.name().into();
    match status {
        SubmissionStatus::Graded(grade) => value["grade"] = serde_json::from_str(&grade.grade).unwrap_or(Value::Null),
        SubmissionStatus::Failed(error) => {
            value["error"] = error.message.as_str().into();
            // The page says it in the student's language when it knows the code (as for the API's refusals).
            if let Some(code) = &error.code {
                value["error_code"] = code.as_str().into();
                value["error_params"] =
                    error.params.as_deref().and_then(|p| serde_json::from_str(p).ok()).unwrap_or_else(|| json!({}));
            }
        }
        SubmissionStatus::Queued => {}
    }
    if let Some(report) = &submission.report {
        value["report"] = report.as_str().into();
    }
    if with_program {
        value["python"] = submission.python.as_str().into();
        if let Some(blocks) = &submission.blocks {
            value["blocks"] = serde_json::from_str(blocks).unwrap_or(Value::Null);
        }
        if let Some(course) = &submission.course {
            value["course"] = serde_json::from_str(course).unwrap_or(Value::Null);
        }
        if let Some(kit) = &submission.kit {
            value["kit"] = serde_json::from_str(kit).unwrap_or(Value::Null);
        }
    }
    value
}

/// `GET /api/submissions/{id}`: status and grade (and the program).
pub async fn show(State(state): State<AppState>, caller: Caller, Path(id): Path<i64>) -> Result<Json<Value>, ApiError> {
    let submission = visible(&state, &caller, id).await?;
    Ok(Json(submission_json(&submission, true)))
}

/// `GET /api/submissions/{id}/replays`: the replays of the runs its failed checks looked at, sent as stored (a
/// failed Rescue run's is ≈ 1 MB: parsing it into a tree to write it out again would take ten times that).
pub async fn replays(
    State(state): State<AppState>,
    caller: Caller,
    Path(id): Path<i64>,
) -> Result<impl axum::response::IntoResponse, ApiError> {
    let submission = visible(&state, &caller, id).await?;
    let replays = state.store.submission_replays(submission.id).await?.unwrap_or_else(|| "[]".to_owned());
    let body = format!("{{\"id\": {}, \"replays\": {replays}}}", submission.id);
    Ok(([(axum::http::header::CONTENT_TYPE, "application/json")], body))
}

/// `GET /api/submissions/{id}/events`: a stream (server-sent events) of where the submission is — `queued`
/// events with how many hand-ins are ahead of it while it waits, then one `done` event with the submission as
/// `GET /api/submissions/{id}` gives it (without its program) — so a page waiting for a grade holds one
/// connection instead of asking again and again. It ends after the `done` event, or after ten minutes (the page
/// then asks again).
pub async fn events(
    State(state): State<AppState>,
    caller: Caller,
    Path(id): Path<i64>,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let submission = visible(&state, &caller, id).await?;
    let deadline = tokio::time::Instant::now() + Duration::from_secs(600);
    let stream = futures_util::stream::unfold(
        (state, submission.id, -1i64, false),
        move |(state, id, shown, done)| async move {
            if done {
                return None;
            }
            loop {
                match state.store.submission_summary(id).await {
                    Ok(Some(summary)) if !matches!(summary.status(), SubmissionStatus::Queued) => {
                        let event = Event::default().event("done").data(submission_json(&summary, false).to_string());
                        return Some((Ok(event), (state, id, shown, true)));
                    }
                    Ok(Some(_)) => {
                        let ahead = state.store.jobs_ahead_of(id).await.unwrap_or(shown);
                        if ahead != shown {
                            let event = Event::default().event("queued").data(json!({ "ahead": ahead }).to_string());
                            return Some((Ok(event), (state, id, ahead, false)));
                        }
                    }
                    // Deleted, or the store is away: the page asks again.
                    Ok(None) | Err(_) => return None,
                }
                if tokio::time::Instant::now() >= deadline {
                    return None;
                }
                tokio::time::sleep(Duration::from_millis(500)).await;
            }
        },
    );
    Ok(Sse::new(stream).keep_alive(KeepAlive::default()))
}

/// A page of a list: `?limit=N` (1–200, 50 when not given) items older than `?before=ID`.
#[derive(Debug, Default, serde::Deserialize)]
pub struct Page {
    /// How many, at most.
    pub limit: Option<i64>,
    /// Only items with a smaller id.
    pub before: Option<i64>,
}

/// `GET /api/submissions` (student): their own submissions, newest first, a page at a time (`next` is the
/// `before` of the next page, when there is one).
pub async fn mine(
    State(state): State<AppState>,
    caller: Caller,
    axum::extract::Query(page): axum::extract::Query<Page>,
) -> Result<Json<Value>, ApiError> {
    let student = caller.student()?;
    let limit = page.limit.unwrap_or(50).clamp(1, 200);
    let submissions = state.store.submissions_of(student.id, page.before, limit).await?;
    let next = (submissions.len() as i64 == limit).then(|| submissions.last().map(|s| s.id)).flatten();
    Ok(Json(json!({
        "submissions": submissions.iter().map(|s| submission_json(s, false)).collect::<Vec<_>>(),
        "next": next,
    })))
}
