//! Playing the knockout bracket offline: [`competition::knockout`] decides the ties and says which fixtures come
//! next; this plays each batch on threads with a progress bar.

use std::path::Path;

use sim_core::Scenario;

use super::play::{Fixture, Played, play_all};
use super::teams::Team;
use competition::knockout;
pub use competition::knockout::Round;

/// What every stage needs to play matches.
pub struct Context<'a> {
    pub scenario: &'a Scenario,
    pub teams: &'a [Team],
    pub jobs: usize,
    pub out: &'a Path,
    pub seeds: u64,
}

impl Context<'_> {
    /// Plays `fixtures` with a progress bar named `stage`.
    pub fn play(&self, stage: &str, fixtures: &[Fixture]) -> anyhow::Result<Vec<Played>> {
        let bar = indicatif::ProgressBar::new(fixtures.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{msg:>16} [{bar:32}] {pos}/{len} matches, {eta} left")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_message(stage.to_owned());
        let played = play_all(self.scenario, self.teams, fixtures, self.jobs, self.out, &bar);
        bar.finish_and_clear();
        played
    }
}

/// Plays the bracket of `seeded` teams (best first): each batch of fixtures [`knockout::progress`] asks for, until
/// there is a champion. Returns the rounds, every match and the champion.
pub fn run(ctx: &Context<'_>, seeded: &[usize]) -> anyhow::Result<(Vec<Round>, Vec<Played>, usize)> {
    let names: Vec<String> = ctx.teams.iter().map(|t| t.name.clone()).collect();
    let mut all = Vec::new();
    loop {
        let now = knockout::progress(seeded, &names, ctx.seeds, &all);
        let Some(first) = now.next.first() else {
            return Ok((now.rounds, all, now.champion.unwrap_or(seeded[0])));
        };
        let stage = if first.seed > ctx.seeds { format!("{} (extra)", first.stage) } else { first.stage.clone() };
        all.extend(ctx.play(&stage, &now.next)?);
    }
}
