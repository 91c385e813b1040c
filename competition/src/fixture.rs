//! One match: a fixture (who plays yellow, who blue, the seed) played as one seeded run of the scenario with the
//! two teams' programs in its slots, and what came of it.

use std::collections::BTreeMap;

use serde::Serialize;
use sim_core::replay::Replay;
use sim_core::{Program, Scenario, World, WorldError};

/// One match to play.
#[derive(Clone, Debug)]
pub struct Fixture {
    /// Unique, readable id, e.g. `rr-03-seed2-b` (also the replay's file name).
    pub id: String,
    /// `round-robin`, `group A`, `quarter-final`, …
    pub stage: String,
    /// Index of the team playing yellow.
    pub yellow: usize,
    /// Index of the team playing blue.
    pub blue: usize,
    /// The scenario seed.
    pub seed: u64,
}

/// A program that stopped with an error during a match (its robot was called damaged).
#[derive(Clone, Debug, Serialize)]
pub struct Crash {
    /// The team.
    pub team: String,
    /// The robot slot.
    pub slot: String,
    /// Program line, when known.
    pub line: Option<u32>,
    /// The friendly message.
    pub message: String,
}

/// What happened in one match.
#[derive(Clone, Debug, Serialize)]
pub struct Played {
    /// The fixture's id.
    pub id: String,
    /// The stage.
    pub stage: String,
    /// Team playing yellow.
    pub yellow: String,
    /// Team playing blue.
    pub blue: String,
    /// The scenario seed.
    pub seed: u64,
    /// Goals of yellow.
    pub yellow_goals: u32,
    /// Goals of blue.
    pub blue_goals: u32,
    /// The run's state hash (same on every machine).
    pub state_hash: String,
    /// Replay file, relative to the output folder.
    pub replay: String,
    /// Programs that crashed.
    pub crashes: Vec<Crash>,
    /// Index of the team playing yellow (in the competition's list).
    #[serde(skip)]
    pub yellow_index: usize,
    /// Index of the team playing blue.
    #[serde(skip)]
    pub blue_index: usize,
}

/// The programs for a fixture: a team's robot `k` plays slot `yellowK+1` / `blueK+1` (a team with fewer programs
/// than slots plays its last program in the others).
pub fn programs(scenario: &Scenario, teams: &[Vec<Program>], fixture: &Fixture) -> BTreeMap<String, Program> {
    let mut programs = BTreeMap::new();
    for placement in &scenario.robots {
        let (team, number) = if let Some(n) = placement.slot.strip_prefix("yellow") {
            (&teams[fixture.yellow], n)
        } else if let Some(n) = placement.slot.strip_prefix("blue") {
            (&teams[fixture.blue], n)
        } else {
            continue;
        };
        let k = number.parse::<usize>().unwrap_or(1).saturating_sub(1);
        if let Some(program) = team.get(k).or_else(|| team.last()) {
            programs.insert(placement.slot.clone(), program.clone());
        }
    }
    programs
}

/// Plays `fixture` of teams with `names` and `teams` (their programs): the result, with `replay` naming
/// `replays/ID.json`, and the run's replay (without frames).
pub fn play(
    scenario: &Scenario,
    names: &[String],
    teams: &[Vec<Program>],
    fixture: &Fixture,
) -> Result<(Played, Replay), WorldError> {
    let mut scenario = scenario.clone();
    scenario.seed = fixture.seed;
    let programs = programs(&scenario, teams, fixture);
    let mut world = World::new(scenario, programs)?;
    world.run_to_end();
    let outcome = world.outcome();
    let goals = |team: &str| outcome.score.get(team).and_then(serde_json::Value::as_u64).unwrap_or(0) as u32;
    let team_of = |slot: &str| if slot.starts_with("yellow") { fixture.yellow } else { fixture.blue };
    let crashes = outcome
        .errors
        .iter()
        .map(|e| Crash {
            team: names[team_of(&e.slot)].clone(),
            slot: e.slot.clone(),
            line: e.line,
            message: e.message.clone(),
        })
        .collect();
    let played = Played {
        id: fixture.id.clone(),
        stage: fixture.stage.clone(),
        yellow: names[fixture.yellow].clone(),
        blue: names[fixture.blue].clone(),
        seed: fixture.seed,
        yellow_goals: goals("yellow"),
        blue_goals: goals("blue"),
        state_hash: outcome.state_hash,
        replay: format!("replays/{}.json", fixture.id),
        crashes,
        yellow_index: fixture.yellow,
        blue_index: fixture.blue,
    };
    Ok((played, Replay::from_world(&world).without_frames()))
}
