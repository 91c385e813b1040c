//! Competitions: a teacher starts one for a class from its students' latest graded submissions of a lesson —
//! soccer as a round robin (every pairing over some seeds, sides swapped), a knockout (seeded by lesson grade;
//! later rounds are added as earlier ones finish) or friendship games (two students a side, partners changing every
//! round), a Rescue time trial or a Dance showcase (each entry's run, ranked by points) — the workers play the
//! matches, and the standings update as they finish: `GET /api/competitions/{id}`, or live as server-sent events
//! for the projector.

use std::collections::BTreeMap;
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
use super::classes::{own_class, teaches};
use super::{ApiError, AppState};
use crate::auth::Caller;
use crate::store::{CompetitionRow, EntryRow, NewMatch};
use crate::tables;

/// The most matches one competition may have (40 entries over 1 seed is 1 560).
const MAX_MATCHES: usize = 2000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NewCompetition {
    /// The class code.
    class: String,
    /// Its name, e.g. "Friday cup".
    name: String,
    /// `PACK#LESSON`: each student's latest graded submission of it enters.
    lesson: String,
    /// The built-in scenario to play (by default from the lesson's challenge: `soccer-1v1`,
    /// `rescue-championship`, `dance-stage`).
    #[serde(default)]
    scenario: Option<String>,
    /// Soccer only: `round-robin` (the default), `knockout` or `friendship`.
    #[serde(default)]
    format: Option<String>,
    /// Seeds per soccer pairing or knockout tie (each played with sides swapped), or friendship rounds: 1–5,
    /// default 1.
    #[serde(default = "one")]
    seeds: u64,
    /// Simulated seconds per match or run, to play a shorter competition in class (the scenario's own otherwise).
    #[serde(default)]
    duration_secs: Option<u32>,
}

fn one() -> u64 {
    1
}

/// `soccer`, `rescue` or `dance`: how a scenario is played in a competition.
fn kind_of(scenario: &sim_core::Scenario) -> Option<&'static str> {
    match serde_json::to_value(&scenario.scoring).ok()?.get("kind")?.as_str()? {
        "soccer" => Some("soccer"),
        "rescue_line" => Some("rescue"),
        "dance" => Some("dance"),
        _ => None,
    }
}

/// `POST /api/competitions` (the class's teacher): 202 with its id; the matches are queued.
pub async fn create(
    State(state): State<AppState>,
    caller: Caller,
    Body(new): Body<NewCompetition>,
) -> Result<(StatusCode, Json<Value>), ApiError> {
    let class = own_class(&state, &caller, &new.class).await?;
    let name = new.name.trim().to_owned();
    if name.is_empty() || name.chars().count() > 60 {
        return Err(ApiError::invalid("name", "give the competition a name of 1–60 characters"));
    }
    let pack = crate::packs::find(&state.store, crate::packs::Owner::Class(class.id), &new.lesson)
        .await?
        .map_err(|message| ApiError::invalid("lesson", message))?;
    let (_, lesson) = lessons::find(std::slice::from_ref(pack.as_ref()), &new.lesson)
        .map_err(|message| ApiError::invalid("lesson", message))?;
    playable(lesson, &new.lesson)?;
    let friendship = new.format.as_deref() == Some("friendship");
    let scenario_name = new.scenario.clone().unwrap_or_else(|| default_scenario(lesson, friendship));
    let mut scenario = crate::matches::scenario(&scenario_name).map_err(|e| ApiError::invalid("scenario", e))?;
    scenario
        .override_run(None, new.duration_secs.map(|secs| secs as f32))
        .map_err(|e| ApiError::invalid("duration_secs", e))?;
    let Some(kind) = kind_of(&scenario) else {
        return Err(ApiError::invalid(
            "scenario",
            format!("{scenario_name} is not a soccer, Rescue Line or Dance scenario"),
        ));
    };
    let format = format_of(kind, new.format.as_deref())?;
    let per_side = scenario.robots.iter().filter(|r| r.slot.starts_with("yellow")).count();
    if format == "friendship" && per_side < 2 {
        return Err(ApiError::invalid(
            "scenario",
            format!("friendship games need two robots a side; {scenario_name} has {per_side} (try soccer-friendship)"),
        ));
    }
    if !(1..=5).contains(&new.seeds) {
        return Err(ApiError::invalid("seeds", "seeds per pairing (rounds, in friendship games): 1 to 5"));
    }
    let entries = entries(&state, class.id, &new.lesson).await?;
    let needed = if kind == "soccer" { 2 } else { 1 };
    if entries.len() < needed {
        return Err(ApiError::invalid(
            "lesson",
            format!(
                "{} students have a graded submission of {}; a {kind} competition needs at least {needed}",
                entries.len(),
                new.lesson
            ),
        ));
    }
    let matches = schedule(format, kind, &entries, new.seeds, scenario.seed);
    if matches.len() > MAX_MATCHES {
        return Err(ApiError::invalid(
            "seeds",
            format!("that is {} matches; at most {MAX_MATCHES}: use fewer seeds", matches.len()),
        ));
    }
    let row = CompetitionRow {
        id: 0,
        class_id: class.id,
        name,
        kind: kind.to_owned(),
        lesson: new.lesson.clone(),
        scenario: scenario_name,
        seeds: new.seeds as i64,
        duration_secs: new.duration_secs.map(i64::from),
        format: format.to_owned(),
    };
    let id = state.store.create_competition(&row, &entries, &matches).await?;
    Ok((
        StatusCode::ACCEPTED,
        Json(json!({ "id": id, "kind": kind, "format": format, "entries": entries.len(), "matches": matches.len() })),
    ))
}

/// Refuses a competition of a lesson whose students hand in a course: its hand-ins have no robot program to play.
fn playable(lesson: &lessons::pack::Lesson, id: &str) -> Result<(), ApiError> {
    if lesson.hand_in == lessons::pack::HandIn::Course {
        return Err(ApiError::invalid(
            "lesson",
            format!("{id}'s hand-ins are courses, not robot programs: pick a lesson whose students hand in a program"),
        ));
    }
    Ok(())
}

/// The scenario a competition of `lesson` plays by default: the lesson's own built-in one, else one for its
/// challenge (`soccer-friendship` for friendship games).
fn default_scenario(lesson: &lessons::pack::Lesson, friendship: bool) -> String {
    match &lesson.scenario {
        _ if friendship => "soccer-friendship".to_owned(),
        lessons::pack::ScenarioRef::Named(name) => name.clone(),
        lessons::pack::ScenarioRef::Inline(_) => match lesson.challenge {
            lessons::pack::Challenge::RescueLine => "rescue-championship",
            lessons::pack::Challenge::Dance => "dance-stage",
            _ => "soccer-1v1",
        }
        .to_owned(),
    }
}

/// The format a `kind` competition is played in: the `requested` one (soccer: round-robin by default, knockout,
/// friendship), or a trial (Rescue Line, Dance).
fn format_of(kind: &str, requested: Option<&str>) -> Result<&'static str, ApiError> {
    match (kind, requested) {
        ("soccer", None | Some("round-robin")) => Ok("round-robin"),
        ("soccer", Some("knockout")) => Ok("knockout"),
        ("soccer", Some("friendship")) => Ok("friendship"),
        ("soccer", Some(other)) => {
            Err(ApiError::invalid("format", format!("'{other}' is not a format: round-robin, knockout or friendship")))
        }
        (_, None | Some("trial")) => Ok("trial"),
        (_, Some(other)) => Err(ApiError::invalid(
            "format",
            format!("'{other}' is for soccer; a {kind} competition is a trial: leave the format out"),
        )),
    }
}

/// The entries: each student's latest graded submission of `lesson`, seeded by its grade (best first, a
/// knockout's seeding), then by nickname.
async fn entries(state: &AppState, class_id: i64, lesson: &str) -> Result<Vec<EntryRow>, ApiError> {
    let nicknames: BTreeMap<i64, String> =
        state.store.students_of(class_id).await?.into_iter().map(|s| (s.id, s.nickname)).collect();
    // student → (latest graded submission, its score)
    let mut latest: BTreeMap<i64, (i64, i64)> = BTreeMap::new();
    for submission in state.store.submissions_of_class(class_id).await? {
        if let (true, Some(grade)) = (submission.lesson == lesson, &submission.grade) {
            latest.insert(submission.student_id, (submission.id, grade.score));
        }
    }
    let mut ranked: Vec<(i64, String, i64, i64)> = latest
        .iter()
        .map(|(&student, &(submission, score))| {
            (score, nicknames.get(&student).cloned().unwrap_or_default(), student, submission)
        })
        .collect();
    ranked.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    Ok(ranked
        .into_iter()
        .enumerate()
        .map(|(index, (_, nickname, student_id, submission_id))| EntryRow {
            index: index as i64,
            student_id,
            nickname,
            submission_id,
        })
        .collect())
}

/// The matches to queue when the competition starts (a knockout's first round; later rounds follow its results).
fn schedule(format: &str, kind: &str, entries: &[EntryRow], seeds: u64, scenario_seed: u64) -> Vec<NewMatch> {
    match format {
        "round-robin" => {
            let members: Vec<usize> = (0..entries.len()).collect();
            competition::schedule::round_robin("rr", "round-robin", &members, seeds)
                .into_iter()
                .map(NewMatch::from)
                .collect()
        }
        "knockout" => crate::tables::first_round(entries, seeds),
        "friendship" => {
            let entry = |e: Option<usize>| e.map_or(crate::tables::HOUSE, |e| e as i64);
            competition::friendship::schedule(entries.len(), seeds)
                .into_iter()
                .map(|m| NewMatch {
                    fixture: m.id,
                    stage: m.stage,
                    yellow: entry(m.yellow[0]),
                    blue: entry(m.blue[0]),
                    second: Some((entry(m.yellow[1]), entry(m.blue[1]))),
                    seed: m.seed as i64,
                })
                .collect()
        }
        _ => {
            let stage = if kind == "rescue" { "time trial" } else { "showcase" };
            (0..entries.len())
                .map(|i| NewMatch {
                    fixture: format!("run-{:02}", i + 1),
                    stage: stage.to_owned(),
                    yellow: i as i64,
                    blue: -1,
                    second: None,
                    seed: scenario_seed as i64,
                })
                .collect()
        }
    }
}

/// The competition `id` if the caller may see it: its class's teacher, or a student of the class.
async fn visible(state: &AppState, caller: &Caller, id: i64) -> Result<CompetitionRow, ApiError> {
    let not_found = || ApiError::not_found(format!("there is no competition {id} you can see"));
    let competition = state.store.competition(id).await?.ok_or_else(not_found)?;
    let allowed = match caller {
        Caller::Student(student) => student.class_id == competition.class_id,
        Caller::Teacher(teacher) => teaches(state, teacher.id, competition.class_id).await?,
    };
    if allowed { Ok(competition) } else { Err(not_found()) }
}

/// The competition as JSON: entries, every match (played or not), standings and progress.
async fn view(state: &AppState, competition: &CompetitionRow) -> Result<Value, ApiError> {
    let entries = state.store.entries(competition.id).await?;
    let matches = state.store.matches(competition.id).await?;
    let played = matches.iter().filter(|m| m.yellow_score.is_some()).count();
    let (played, total) = tables::progress(competition, entries.len(), played as i64, matches.len() as i64);
    let (bracket, champion, finished) = if competition.format == "knockout" {
        let progress = tables::bracket(competition, &entries, &matches);
        let champion = progress.champion.and_then(|c| entries.get(c)).map(|e| e.nickname.clone());
        let finished = champion.is_some();
        (serde_json::to_value(&progress.rounds).unwrap_or(Value::Null), champion, finished)
    } else {
        (Value::Null, None, played == total)
    };
    Ok(json!({
        "id": competition.id,
        "name": competition.name,
        "kind": competition.kind,
        "format": competition.format,
        "lesson": competition.lesson,
        "scenario": competition.scenario,
        "seeds": competition.seeds,
        "duration_secs": competition.duration_secs,
        "entries": entries.iter().map(|e| json!({ "index": e.index, "nickname": e.nickname, "submission": e.submission_id })).collect::<Vec<_>>(),
        "matches": matches.iter().map(|m| {
            // A match that could not be played counts 0–0 and says why (with a code the page translates, if any).
            let result = m.result.as_deref().and_then(|r| serde_json::from_str::<Value>(r).ok());
            let error = result.as_ref().and_then(|r| r.get("error").cloned());
            let error_code = result.as_ref().and_then(|r| r.get("code").cloned());
            let error_params = result.as_ref().and_then(|r| r.get("params").cloned());
            let status = match (m.yellow_score, &error) {
                (Some(_), None) => "played",
                (Some(_), Some(_)) => "failed",
                (None, _) => "waiting",
            };
            json!({
                "fixture": m.fixture, "stage": m.stage, "seed": m.seed,
                "yellow": tables::side_name(&entries, m.yellow, m.yellow2), "blue": tables::side_name(&entries, m.blue, m.blue2),
                "status": status, "error": error, "error_code": error_code, "error_params": error_params,
                "yellow_score": m.yellow_score, "blue_score": m.blue_score,
                "replay": (status == "played").then(|| format!("/api/competitions/{}/replays/{}", competition.id, m.fixture)),
            })
        }).collect::<Vec<_>>(),
        "standings": tables::standings(competition, &entries, &matches),
        "bracket": bracket,
        "champion": champion,
        "progress": { "played": played, "total": total },
        "finished": finished,
    }))
}

/// `GET /api/competitions/{id}`: standings, matches and progress.
pub async fn show(State(state): State<AppState>, caller: Caller, Path(id): Path<i64>) -> Result<Json<Value>, ApiError> {
    let competition = visible(&state, &caller, id).await?;
    Ok(Json(view(&state, &competition).await?))
}

/// `GET /api/competitions/{id}/events`: server-sent events, a `standings` event (the same JSON as
/// `GET /api/competitions/{id}`) at once and whenever a match finishes, until the last one has.
pub async fn events(
    State(state): State<AppState>,
    caller: Caller,
    Path(id): Path<i64>,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let competition = visible(&state, &caller, id).await?;
    let stream = futures_util::stream::unfold(
        (state, competition, -1i64, false),
        |(state, competition, last, done)| async move {
            if done {
                return None;
            }
            loop {
                let played = state.store.match_counts(competition.id).await.map_or(last, |(played, _)| played);
                if played != last {
                    let view = view(&state, &competition).await.unwrap_or(Value::Null);
                    let finished = view["finished"].as_bool().unwrap_or(true);
                    // What the view counted: a match may have finished between the count and the view.
                    let shown = view["progress"]["played"].as_i64().unwrap_or(played);
                    let event = Event::default().event("standings").data(view.to_string());
                    return Some((Ok(event), (state, competition, shown, finished)));
                }
                tokio::time::sleep(Duration::from_millis(400)).await;
            }
        },
    );
    Ok(Sse::new(stream).keep_alive(KeepAlive::default()))
}

/// `GET /api/competitions/{id}/replays/{fixture}`: a played match's replay.
pub async fn replay(
    State(state): State<AppState>,
    caller: Caller,
    Path((id, fixture)): Path<(i64, String)>,
) -> Result<(StatusCode, [(axum::http::HeaderName, &'static str); 1], String), ApiError> {
    let competition = visible(&state, &caller, id).await?;
    let replay = state.store.match_replay(competition.id, &fixture).await?;
    let replay = replay
        .ok_or_else(|| ApiError::not_found(format!("match {fixture} has not been played (or does not exist)")))?;
    Ok((StatusCode::OK, [(axum::http::header::CONTENT_TYPE, "application/json")], replay))
}

/// `GET /api/classes/{code}/competitions` (its teacher): the class's competitions with their progress.
pub async fn of_class(
    State(state): State<AppState>,
    caller: Caller,
    Path(code): Path<String>,
) -> Result<Json<Value>, ApiError> {
    let class = own_class(&state, &caller, &code).await?;
    let mut list = Vec::new();
    for competition in state.store.competitions_of(class.id).await? {
        let (played, total) = state.store.match_counts(competition.id).await?;
        let entries = state.store.entries(competition.id).await?.len();
        let (played, total) = tables::progress(&competition, entries, played, total);
        list.push(json!({ "id": competition.id, "name": competition.name, "kind": competition.kind,
                          "format": competition.format, "lesson": competition.lesson,
                          "progress": { "played": played, "total": total } }));
    }
    Ok(Json(json!({ "competitions": list })))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    /// A class's hand-ins of the course lesson are courses: a time trial of them would run robots with no program.
    #[test]
    fn a_course_lesson_cannot_be_played_as_a_competition() {
        let pack = lessons::builtin_packs().iter().find(|p| p.id == "rescue-line").unwrap();
        let refused = super::playable(pack.lesson("break-the-robot").unwrap(), "rescue-line#break-the-robot");
        assert!(format!("{:?}", refused.unwrap_err()).contains("hand-ins are courses"));
        assert!(super::playable(pack.lesson("random-courses").unwrap(), "rescue-line#random-courses").is_ok());
    }
}
