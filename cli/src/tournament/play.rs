//! Playing matches: one match is one seeded run of the scenario with two teams'
//! programs in its slots; a batch runs on several threads and comes back in
//! schedule order, so results never depend on `--jobs`.

use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

pub use competition::{Fixture, Played};
use sim_core::{Program, Scenario};

use super::teams::Team;

/// Plays one fixture (`competition::play`) and writes its compact replay into `out/replays/`.
fn play(
    scenario: &Scenario,
    names: &[String],
    programs: &[Vec<Program>],
    fixture: &Fixture,
    out: &Path,
) -> anyhow::Result<Played> {
    let (played, replay) = competition::play(scenario, names, programs, fixture)?;
    let text = serde_json::to_string(&replay)?;
    std::fs::write(out.join(&played.replay), text)
        .map_err(|err| anyhow::anyhow!("cannot write {}: {err}", played.replay))?;
    Ok(played)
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
    let names: Vec<String> = teams.iter().map(|t| t.name.clone()).collect();
    let programs: Vec<Vec<Program>> = teams.iter().map(|t| t.programs.clone()).collect();
    let next = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<anyhow::Result<Played>>>> = fixtures.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, fixtures.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(fixture) = fixtures.get(i) else { break };
                    let played = play(scenario, &names, &programs, fixture, out);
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
