//! Competitions: a teacher starts one for a class from its students' latest graded submissions of a lesson —
//! a soccer round robin (every pairing over some seeds, sides swapped), a Rescue time trial or a Dance showcase
//! (each entry's run, ranked by points) — the workers play the matches, and the standings update as they finish:
//! `GET /api/competitions/{id}`, or live as server-sent events for the projector.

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
use crate::store::{CompetitionRow, EntryRow, MatchRow, NewMatch};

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
    /// Seeds per soccer pairing (each played with sides swapped): 1–5, default 1.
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
    let (_, lesson) =
        lessons::find(lessons::builtin_packs(), &new.lesson).map_err(|e| ApiError::invalid("lesson", e.to_string()))?;
    // By default the lesson's own built-in scenario, else one for its challenge.
    let scenario_name = new.scenario.clone().unwrap_or_else(|| match &lesson.scenario {
        lessons::pack::ScenarioRef::Named(name) => name.clone(),
        lessons::pack::ScenarioRef::Inline(_) => match lesson.challenge {
            lessons::pack::Challenge::RescueLine => "rescue-championship",
            lessons::pack::Challenge::Dance => "dance-stage",
            _ => "soccer-1v1",
        }
        .to_owned(),
    });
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
    if !(1..=5).contains(&new.seeds) {
        return Err(ApiError::invalid("seeds", "seeds per pairing: 1 to 5"));
    }
    // Each student's latest graded submission of the lesson.
    let nicknames: BTreeMap<i64, String> =
        state.store.students_of(class.id).await?.into_iter().map(|s| (s.id, s.nickname)).collect();
    let mut latest: BTreeMap<i64, i64> = BTreeMap::new();
    for submission in state.store.submissions_of_class(class.id).await? {
        if submission.lesson == new.lesson && submission.grade.is_some() {
            latest.insert(submission.student_id, submission.id);
        }
    }
    let entries: Vec<EntryRow> = latest
        .iter()
        .enumerate()
        .map(|(index, (student_id, submission_id))| EntryRow {
            index: index as i64,
            student_id: *student_id,
            nickname: nicknames.get(student_id).cloned().unwrap_or_default(),
            submission_id: *submission_id,
        })
        .collect();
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
    let matches: Vec<NewMatch> = if kind == "soccer" {
        let members: Vec<usize> = (0..entries.len()).collect();
        competition::schedule::round_robin("rr", "round-robin", &members, new.seeds)
            .into_iter()
            .map(|f| (f.id, f.stage, f.yellow as i64, f.blue as i64, f.seed as i64))
            .collect()
    } else {
        let stage = if kind == "rescue" { "time trial" } else { "showcase" };
        (0..entries.len())
            .map(|i| (format!("run-{:02}", i + 1), stage.to_owned(), i as i64, -1, scenario.seed as i64))
            .collect()
    };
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
    };
    let id = state.store.create_competition(&row, &entries, &matches).await?;
    Ok((
        StatusCode::ACCEPTED,
        Json(json!({ "id": id, "kind": kind, "entries": entries.len(), "matches": matches.len() })),
    ))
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

/// The standings of a soccer round robin from its played matches.
fn soccer_standings(entries: &[EntryRow], matches: &[MatchRow]) -> Value {
    let names: Vec<String> = entries.iter().map(|e| e.nickname.clone()).collect();
    let played: Vec<competition::Played> = matches
        .iter()
        .filter_map(|m| {
            let (yellow_goals, blue_goals) = (m.yellow_score?, m.blue_score?);
            Some(competition::Played {
                id: m.fixture.clone(),
                stage: m.stage.clone(),
                yellow: names.get(m.yellow as usize).cloned().unwrap_or_default(),
                blue: names.get(m.blue as usize).cloned().unwrap_or_default(),
                seed: m.seed as u64,
                yellow_goals: yellow_goals as u32,
                blue_goals: blue_goals as u32,
                state_hash: String::new(),
                replay: String::new(),
                crashes: Vec::new(),
                yellow_index: m.yellow as usize,
                blue_index: m.blue as usize,
            })
        })
        .collect();
    let members: Vec<usize> = (0..entries.len()).collect();
    serde_json::to_value(competition::table(&members, &names, &played)).unwrap_or(Value::Null)
}

/// A trial's ranking: points, then the shorter run, then the name.
fn trial_ranking(entries: &[EntryRow], matches: &[MatchRow]) -> Value {
    let mut runs: Vec<(f64, f64, &str)> = matches
        .iter()
        .filter_map(|m| {
            let result: Value = serde_json::from_str(m.result.as_deref()?).ok()?;
            let entry = entries.get(m.yellow as usize)?;
            Some((
                result["points"].as_f64().unwrap_or(0.0),
                result["sim_secs"].as_f64().unwrap_or(0.0),
                entry.nickname.as_str(),
            ))
        })
        .collect();
    runs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(b.2)));
    Value::Array(
        runs.iter()
            .enumerate()
            .map(|(place, (points, secs, name))| json!({ "rank": place + 1, "team": name, "points": points, "secs": secs }))
            .collect(),
    )
}

/// The competition as JSON: entries, every match (played or not), standings and progress.
async fn view(state: &AppState, competition: &CompetitionRow) -> Result<Value, ApiError> {
    let entries = state.store.entries(competition.id).await?;
    let matches = state.store.matches(competition.id).await?;
    let played = matches.iter().filter(|m| m.yellow_score.is_some()).count();
    let name = |i: i64| entries.get(i as usize).map_or(Value::Null, |e| e.nickname.as_str().into());
    let standings = if competition.kind == "soccer" {
        soccer_standings(&entries, &matches)
    } else {
        trial_ranking(&entries, &matches)
    };
    Ok(json!({
        "id": competition.id,
        "name": competition.name,
        "kind": competition.kind,
        "lesson": competition.lesson,
        "scenario": competition.scenario,
        "seeds": competition.seeds,
        "duration_secs": competition.duration_secs,
        "entries": entries.iter().map(|e| json!({ "index": e.index, "nickname": e.nickname, "submission": e.submission_id })).collect::<Vec<_>>(),
        "matches": matches.iter().map(|m| json!({
            "fixture": m.fixture, "stage": m.stage, "yellow": name(m.yellow), "blue": name(m.blue), "seed": m.seed,
            "status": if m.yellow_score.is_some() { "played" } else { "waiting" },
            "yellow_score": m.yellow_score, "blue_score": m.blue_score,
            "replay": m.yellow_score.map(|_| format!("/api/competitions/{}/replays/{}", competition.id, m.fixture)),
        })).collect::<Vec<_>>(),
        "standings": standings,
        "progress": { "played": played, "total": matches.len() },
        "finished": played == matches.len(),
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
        list.push(json!({ "id": competition.id, "name": competition.name, "kind": competition.kind, "lesson": competition.lesson,
                          "progress": { "played": played, "total": total } }));
    }
    Ok(Json(json!({ "competitions": list })))
}
