//! Playing one competition match in a worker: a soccer fixture between two entries (`competition::play`, as
//! `arena tournament` plays it), a friendship match of two robots a side, or one entry's run in a Rescue time trial or a Dance showcase, scored by the
//! scenario's own referee.

use std::collections::BTreeMap;

use serde_json::json;
use sim_core::replay::Replay;
use sim_core::{Program, Scenario, World};

use crate::store::{CompetitionRow, MatchRow};

/// What a played match stores.
pub struct MatchOutcome {
    /// Yellow's and blue's goals; a trial's points and 0.
    pub scores: (i64, i64),
    /// The result JSON.
    pub result: String,
    /// The replay JSON (without frames: the page re-simulates it).
    pub replay: String,
}

/// The built-in scenario `name`.
pub fn scenario(name: &str) -> Result<Scenario, String> {
    match sim_core::builtin::scenario(name) {
        Some(result) => result.map_err(|e| e.to_string()),
        None => {
            Err(format!("there is no built-in scenario '{name}' (built-in: {})", sim_core::builtin::scenario_names()))
        }
    }
}

/// The points of a trial run: a Rescue score's `total`, a Dance routine's `automatic_total`.
fn points(score: &serde_json::Value) -> f64 {
    score.get("total").or_else(|| score.get("automatic_total")).and_then(serde_json::Value::as_f64).unwrap_or(0.0)
}

/// Plays match `played` of `competition` whose entries are `(nickname, python)`.
pub fn play(
    competition: &CompetitionRow,
    entries: &[(String, String)],
    played: &MatchRow,
) -> Result<MatchOutcome, String> {
    let mut scenario = scenario(&competition.scenario)?;
    scenario.override_run(None, competition.duration_secs.map(|secs| secs as f32))?;
    let program = |(nickname, python): &(String, String)| Program::Python {
        file_name: format!("{nickname}.py"),
        source: python.clone(),
    };
    let index = |i: i64| {
        usize::try_from(i)
            .ok()
            .filter(|&i| i < entries.len())
            .ok_or_else(|| format!("match {} names entry {i}, which does not exist", played.id))
    };
    if competition.kind == "soccer" {
        let (names, teams, fixture) = if let (Some(yellow2), Some(blue2)) = (played.yellow2, played.blue2) {
            // Friendship: two sides of two robots, each a student's program or a house robot.
            let robot = |e: i64| -> Result<(String, Program), String> {
                if e == crate::tables::HOUSE {
                    let bot = crate::tables::HOUSE_BOT.to_owned();
                    return Ok(("house robot".to_owned(), Program::Builtin { name: bot }));
                }
                let entry = &entries[index(e)?];
                Ok((entry.0.clone(), program(entry)))
            };
            let mut names = Vec::new();
            let mut teams = Vec::new();
            for (first, second) in [(played.yellow, yellow2), (played.blue, blue2)] {
                let (a, b) = (robot(first)?, robot(second)?);
                names.push(format!("{} & {}", a.0, b.0));
                teams.push(vec![a.1, b.1]);
            }
            let fixture = competition::Fixture {
                id: played.fixture.clone(),
                stage: played.stage.clone(),
                yellow: 0,
                blue: 1,
                seed: played.seed as u64,
            };
            (names, teams, fixture)
        } else {
            let names: Vec<String> = entries.iter().map(|(nickname, _)| nickname.clone()).collect();
            let teams: Vec<Vec<Program>> = entries.iter().map(|entry| vec![program(entry)]).collect();
            let fixture = competition::Fixture {
                id: played.fixture.clone(),
                stage: played.stage.clone(),
                yellow: index(played.yellow)?,
                blue: index(played.blue)?,
                seed: played.seed as u64,
            };
            (names, teams, fixture)
        };
        let (result, replay) = competition::play(&scenario, &names, &teams, &fixture).map_err(|e| e.to_string())?;
        return Ok(MatchOutcome {
            scores: (i64::from(result.yellow_goals), i64::from(result.blue_goals)),
            result: serde_json::to_string(&result).map_err(|e| e.to_string())?,
            replay: serde_json::to_string(&replay).map_err(|e| e.to_string())?,
        });
    }
    // A trial: the entry's program in the scenario's first slot.
    let entry = &entries[index(played.yellow)?];
    let slot = scenario.robots.first().map(|r| r.slot.clone()).ok_or("the scenario has no robot")?;
    scenario.seed = played.seed as u64;
    let programs = BTreeMap::from([(slot, program(entry))]);
    let mut world = World::new(scenario, programs).map_err(|e| e.to_string())?;
    world.run_to_end();
    let outcome = world.outcome();
    let points = points(&outcome.score);
    let result = json!({
        "id": played.fixture,
        "entry": entry.0,
        "points": points,
        "sim_secs": outcome.sim_secs,
        "state_hash": outcome.state_hash,
        "errors": outcome.errors.iter().map(|e| json!({ "line": e.line, "message": e.message })).collect::<Vec<_>>(),
    });
    Ok(MatchOutcome {
        scores: (points.round() as i64, 0),
        result: result.to_string(),
        replay: serde_json::to_string(&Replay::from_world(&world).without_frames()).map_err(|e| e.to_string())?,
    })
}
