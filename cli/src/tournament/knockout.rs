//! The knockout bracket: seeded so the best teams meet last, each tie played
//! over N seeds with sides swapped and decided on aggregate goals; a level tie
//! gets up to three extra seeds, then the higher seed goes through.

use std::path::Path;

use serde::Serialize;
use sim_core::Scenario;

use super::play::{Fixture, Played, play_all};
use super::teams::Team;
use competition::schedule::{bracket_order, pairing, round_name};

/// Extra seeds a level knockout tie gets before the higher seed goes through.
const EXTRA_SEEDS: u64 = 3;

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

/// One knockout tie.
#[derive(Clone, Debug, Serialize)]
pub struct Tie {
    /// The higher-seeded team (or the only one, with a bye).
    pub home: String,
    /// The other team; `None` for a bye.
    pub away: Option<String>,
    /// Aggregate goals of `home` and `away`.
    pub home_goals: u32,
    /// Aggregate goals of `away`.
    pub away_goals: u32,
    /// Who went through.
    pub winner: String,
    /// `goals`, `extra seeds`, `higher seed` or `bye`.
    pub decided_by: String,
    /// Ids of the matches played.
    pub matches: Vec<String>,
}

/// One knockout round.
#[derive(Clone, Debug, Serialize)]
pub struct Round {
    /// `quarter-final`, `semi-final`, `final`, …
    pub name: String,
    /// Its ties, in bracket order.
    pub ties: Vec<Tie>,
}

/// Aggregate goals of `a` and `b` over `matches`.
fn aggregate(matches: &[Played], a: usize, b: usize) -> (u32, u32) {
    matches.iter().fold((0, 0), |(ga, gb), m| {
        if m.yellow_index == a && m.blue_index == b {
            (ga + m.yellow_goals, gb + m.blue_goals)
        } else if m.yellow_index == b && m.blue_index == a {
            (ga + m.blue_goals, gb + m.yellow_goals)
        } else {
            (ga, gb)
        }
    })
}

/// Plays the bracket of `seeded` teams (best first); returns the rounds, every match and the champion.
pub fn run(ctx: &Context<'_>, seeded: &[usize]) -> anyhow::Result<(Vec<Round>, Vec<Played>, usize)> {
    let names = |i: usize| ctx.teams[i].name.clone();
    let size = seeded.len().next_power_of_two();
    let mut slots: Vec<Option<usize>> = bracket_order(size).into_iter().map(|s| seeded.get(s - 1).copied()).collect();
    let seed_rank = |team: usize| seeded.iter().position(|&t| t == team).unwrap_or(usize::MAX);
    let (mut rounds, mut all) = (Vec::new(), Vec::new());
    while slots.len() > 1 {
        let name = round_name(slots.len());
        let pairs: Vec<(Option<usize>, Option<usize>)> =
            slots.chunks(2).map(|c| (c[0], c.get(1).copied().flatten())).collect();
        let id = |k: usize| format!("ko-{}-{:02}", name.replace(' ', "-"), k + 1);
        let mut fixtures = Vec::new();
        for (k, pair) in pairs.iter().enumerate() {
            if let (Some(a), Some(b)) = pair {
                fixtures.extend(pairing(&id(k), &name, *a, *b, 1..=ctx.seeds));
            }
        }
        let mut played = ctx.play(&name, &fixtures)?;
        // Level ties: extra seeds, one pair at a time.
        for extra in 1..=EXTRA_SEEDS {
            let level: Vec<(usize, usize, usize)> = pairs
                .iter()
                .enumerate()
                .filter_map(|(k, p)| match p {
                    (Some(a), Some(b)) => {
                        let (ga, gb) = aggregate(&played, *a, *b);
                        (ga == gb).then_some((k, *a, *b))
                    }
                    _ => None,
                })
                .collect();
            if level.is_empty() {
                break;
            }
            let seed = ctx.seeds + extra;
            let extra_fixtures: Vec<Fixture> =
                level.iter().flat_map(|&(k, a, b)| pairing(&id(k), &name, a, b, seed..=seed)).collect();
            played.extend(ctx.play(&format!("{name} (extra)"), &extra_fixtures)?);
        }
        let mut ties = Vec::new();
        let mut next = Vec::new();
        for pair in &pairs {
            let tie = match *pair {
                (Some(a), Some(b)) => {
                    let (home, away) = if seed_rank(a) <= seed_rank(b) { (a, b) } else { (b, a) };
                    let (gh, ga) = aggregate(&played, home, away);
                    let matches: Vec<&Played> = played
                        .iter()
                        .filter(|m| {
                            [m.yellow_index, m.blue_index].contains(&home)
                                && [m.yellow_index, m.blue_index].contains(&away)
                        })
                        .collect();
                    let extra_played = matches.iter().any(|m| m.seed > ctx.seeds);
                    let (winner, decided_by) = match gh.cmp(&ga) {
                        std::cmp::Ordering::Greater => (home, if extra_played { "extra seeds" } else { "goals" }),
                        std::cmp::Ordering::Less => (away, if extra_played { "extra seeds" } else { "goals" }),
                        std::cmp::Ordering::Equal => (home, "higher seed"),
                    };
                    next.push(Some(winner));
                    Tie {
                        home: names(home),
                        away: Some(names(away)),
                        home_goals: gh,
                        away_goals: ga,
                        winner: names(winner),
                        decided_by: decided_by.to_owned(),
                        matches: matches.iter().map(|m| m.id.clone()).collect(),
                    }
                }
                (Some(only), None) | (None, Some(only)) => {
                    next.push(Some(only));
                    Tie {
                        home: names(only),
                        away: None,
                        home_goals: 0,
                        away_goals: 0,
                        winner: names(only),
                        decided_by: "bye".to_owned(),
                        matches: Vec::new(),
                    }
                }
                (None, None) => {
                    next.push(None);
                    continue;
                }
            };
            ties.push(tie);
        }
        rounds.push(Round { name, ties });
        all.extend(played);
        slots = next;
    }
    let champion = slots.first().copied().flatten().unwrap_or(seeded[0]);
    Ok((rounds, all, champion))
}
