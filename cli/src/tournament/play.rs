//! Playing matches: one match is one seeded run of the scenario with two teams'
//! programs in its slots; a batch runs on several threads and comes back in
//! schedule order, so results never depend on `--jobs`.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;
use sim_core::replay::Replay;
use sim_core::{Program, Scenario, World};

use super::teams::Team;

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
    #[serde(skip)]
    pub(super) yellow_index: usize,
    #[serde(skip)]
    pub(super) blue_index: usize,
}

/// The programs for a fixture: team robot `k` plays slot `yellowK+1` / `blueK+1`.
fn programs(scenario: &Scenario, teams: &[Team], fixture: &Fixture) -> BTreeMap<String, Program> {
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
        if let Some(program) = team.program(k) {
            programs.insert(placement.slot.clone(), program.clone());
        }
    }
    programs
}

/// Plays one fixture; writes its (compact) replay into `out/replays/`.
fn play(scenario: &Scenario, teams: &[Team], fixture: &Fixture, out: &Path) -> anyhow::Result<Played> {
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
            team: teams[team_of(&e.slot)].name.clone(),
            slot: e.slot.clone(),
            line: e.line,
            message: e.message.clone(),
        })
        .collect();
    let replay = format!("replays/{}.json", fixture.id);
    let text = serde_json::to_string(&Replay::from_world(&world).without_frames())?;
    std::fs::write(out.join(&replay), text).map_err(|err| anyhow::anyhow!("cannot write {replay}: {err}"))?;
    Ok(Played {
        id: fixture.id.clone(),
        stage: fixture.stage.clone(),
        yellow: teams[fixture.yellow].name.clone(),
        blue: teams[fixture.blue].name.clone(),
        seed: fixture.seed,
        yellow_goals: goals("yellow"),
        blue_goals: goals("blue"),
        state_hash: outcome.state_hash,
        replay,
        crashes,
        yellow_index: fixture.yellow,
        blue_index: fixture.blue,
    })
}

/// Plays `fixtures` on `jobs` threads, ticking `progress` once per match; results in fixture order.
pub fn play_all(
    scenario: &Scenario,
    teams: &[Team],
    fixtures: &[Fixture],
    jobs: usize,
    out: &Path,
    progress: &indicatif::ProgressBar,
) -> anyhow::Result<Vec<Played>> {
    let next = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<anyhow::Result<Played>>>> = fixtures.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, fixtures.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(fixture) = fixtures.get(i) else { break };
                    let played = play(scenario, teams, fixture, out);
                    if let Ok(mut slot) = results[i].lock() {
                        *slot = Some(played);
                    }
                    progress.inc(1);
                }
            });
        }
    });
    results
        .into_iter()
        .map(|cell| cell.into_inner().ok().flatten().unwrap_or_else(|| Err(anyhow::anyhow!("a match was not played"))))
        .collect()
}
