//! The knockout bracket as a pure function of what has been played: seeded so the best teams meet last, each tie
//! played over N seeds with sides swapped and decided on aggregate goals; a level tie gets up to
//! [`EXTRA_SEEDS`] extra seeds (one at a time), then the higher seed goes through.
//!
//! [`progress`] replays the bracket from the matches played so far and says which fixtures come next, so `arena
//! tournament` (plays them on threads) and the classroom server (queues them as jobs as earlier ones finish, on
//! any number of workers, after a restart too) decide every tie the same way.

use serde::Serialize;

use crate::fixture::{Fixture, Played};
use crate::schedule::{bracket_order, pairing, round_name};

/// Extra seeds a level knockout tie gets before the higher seed goes through.
pub const EXTRA_SEEDS: u64 = 3;

/// One knockout tie.
#[derive(Clone, Debug, Serialize)]
pub struct Tie {
    /// The higher-seeded team (or the only one, with a bye).
    pub home: String,
    /// The other team; `None` for a bye.
    pub away: Option<String>,
    /// Aggregate goals of `home`.
    pub home_goals: u32,
    /// Aggregate goals of `away`.
    pub away_goals: u32,
    /// Who went through; `None` while the tie is being played.
    pub winner: Option<String>,
    /// `goals`, `extra seeds`, `higher seed`, `bye`, or `playing` while undecided.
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

/// Where a bracket stands.
#[derive(Clone, Debug, Default)]
pub struct Progress {
    /// The rounds reached so far; the last may still be playing.
    pub rounds: Vec<Round>,
    /// The fixtures to play next (all of them can be played at once); empty once there is a champion.
    pub next: Vec<Fixture>,
    /// The champion's team index, once decided.
    pub champion: Option<usize>,
}

/// How many matches a bracket of `teams` teams plays without extra seeds: each of its `teams - 1` ties over
/// `seeds` seeds, both ways round.
pub fn base_matches(teams: usize, seeds: u64) -> usize {
    teams.saturating_sub(1) * 2 * seeds as usize
}

/// Aggregate goals of `a` and `b` over `matches`.
fn aggregate<'a>(matches: impl Iterator<Item = &'a Played>, a: usize, b: usize) -> (u32, u32) {
    matches.fold((0, 0), |(ga, gb), m| {
        if m.yellow_index == a && m.blue_index == b {
            (ga + m.yellow_goals, gb + m.blue_goals)
        } else if m.yellow_index == b && m.blue_index == a {
            (ga + m.blue_goals, gb + m.yellow_goals)
        } else {
            (ga, gb)
        }
    })
}

/// The bracket of `seeded` teams (best first, named by `names`) over `seeds` seeds per tie, given `played` (any
/// matches: only this bracket's fixture ids count).
pub fn progress(seeded: &[usize], names: &[String], seeds: u64, played: &[Played]) -> Progress {
    let name = |i: usize| names.get(i).cloned().unwrap_or_default();
    let seed_rank = |team: usize| seeded.iter().position(|&t| t == team).unwrap_or(usize::MAX);
    let size = seeded.len().next_power_of_two();
    let mut slots: Vec<Option<usize>> = bracket_order(size).into_iter().map(|s| seeded.get(s - 1).copied()).collect();
    let mut rounds = Vec::new();
    while slots.len() > 1 {
        let round = round_name(slots.len());
        let pairs: Vec<(Option<usize>, Option<usize>)> =
            slots.chunks(2).map(|c| (c[0], c.get(1).copied().flatten())).collect();
        let id = |k: usize| format!("ko-{}-{:02}", round.replace(' ', "-"), k + 1);
        let tie_matches = |k: usize| {
            let prefix = format!("{}-seed", id(k));
            played.iter().filter(move |m| m.id.starts_with(&prefix))
        };
        // The fixtures this round still needs: every real tie's base seeds, then extra seeds while level.
        let mut next = Vec::new();
        for (k, pair) in pairs.iter().enumerate() {
            let (Some(a), Some(b)) = *pair else { continue };
            let missing = |fixture: &Fixture| !played.iter().any(|m| m.id == fixture.id);
            let base: Vec<Fixture> = pairing(&id(k), &round, a, b, 1..=seeds).into_iter().filter(missing).collect();
            if !base.is_empty() {
                next.extend(base);
                continue;
            }
            for extra in 1..=EXTRA_SEEDS {
                let seed = seeds + extra;
                let earlier = tie_matches(k).filter(|m| m.seed < seed);
                let (ga, gb) = aggregate(earlier, a, b);
                if ga != gb {
                    break;
                }
                let pending: Vec<Fixture> =
                    pairing(&id(k), &round, a, b, seed..=seed).into_iter().filter(missing).collect();
                if !pending.is_empty() {
                    next.extend(pending);
                    break;
                }
            }
        }
        let undecided = |k: usize| next.iter().any(|f| f.id.starts_with(&format!("{}-seed", id(k))));
        let mut ties = Vec::new();
        let mut winners = Vec::new();
        for (k, pair) in pairs.iter().enumerate() {
            let tie = match *pair {
                (Some(a), Some(b)) => {
                    let (home, away) = if seed_rank(a) <= seed_rank(b) { (a, b) } else { (b, a) };
                    let (gh, ga) = aggregate(tie_matches(k), home, away);
                    let extra_played = tie_matches(k).any(|m| m.seed > seeds);
                    let how = if extra_played { "extra seeds" } else { "goals" };
                    let (winner, decided_by) = if undecided(k) {
                        (None, "playing")
                    } else {
                        match gh.cmp(&ga) {
                            std::cmp::Ordering::Greater => (Some(home), how),
                            std::cmp::Ordering::Less => (Some(away), how),
                            std::cmp::Ordering::Equal => (Some(home), "higher seed"),
                        }
                    };
                    winners.push(winner);
                    Tie {
                        home: name(home),
                        away: Some(name(away)),
                        home_goals: gh,
                        away_goals: ga,
                        winner: winner.map(name),
                        decided_by: decided_by.to_owned(),
                        matches: tie_matches(k).map(|m| m.id.clone()).collect(),
                    }
                }
                (Some(only), None) | (None, Some(only)) => {
                    winners.push(Some(only));
                    Tie {
                        home: name(only),
                        away: None,
                        home_goals: 0,
                        away_goals: 0,
                        winner: Some(name(only)),
                        decided_by: "bye".to_owned(),
                        matches: Vec::new(),
                    }
                }
                (None, None) => {
                    winners.push(None);
                    continue;
                }
            };
            ties.push(tie);
        }
        rounds.push(Round { name: round, ties });
        if !next.is_empty() {
            return Progress { rounds, next, champion: None };
        }
        slots = winners;
    }
    let champion = slots.first().copied().flatten().or_else(|| seeded.first().copied());
    Progress { rounds, next: Vec::new(), champion }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plays `fixture` with yellow scoring `goals(yellow, blue, seed)`.
    fn result(fixture: &Fixture, goals: impl Fn(usize, usize, u64) -> (u32, u32)) -> Played {
        let (yellow_goals, blue_goals) = goals(fixture.yellow, fixture.blue, fixture.seed);
        Played {
            id: fixture.id.clone(),
            stage: fixture.stage.clone(),
            yellow: String::new(),
            blue: String::new(),
            seed: fixture.seed,
            yellow_goals,
            blue_goals,
            state_hash: String::new(),
            replay: String::new(),
            crashes: Vec::new(),
            yellow_index: fixture.yellow,
            blue_index: fixture.blue,
        }
    }

    /// Plays the bracket to its end; the final progress and the number of batches it took.
    fn play_out(teams: usize, goals: impl Fn(usize, usize, u64) -> (u32, u32)) -> (Progress, usize) {
        let names: Vec<String> = (0..teams).map(|i| format!("t{i}")).collect();
        let seeded: Vec<usize> = (0..teams).collect();
        let mut played = Vec::new();
        for batch in 0.. {
            let now = progress(&seeded, &names, 1, &played);
            if now.next.is_empty() {
                return (now, batch);
            }
            played.extend(now.next.iter().map(|f| result(f, &goals)));
        }
        unreachable!()
    }

    #[test]
    fn the_lower_index_always_wins_so_the_top_seed_is_champion() {
        let (done, batches) = play_out(5, |y, b, _| if y < b { (2, 0) } else { (0, 2) });
        assert_eq!(done.champion, Some(0));
        let names: Vec<&str> = done.rounds.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["quarter-final", "semi-final", "final"]);
        assert_eq!(done.rounds[0].ties.iter().filter(|t| t.decided_by == "bye").count(), 3);
        assert_eq!(batches, 3);
    }

    #[test]
    fn a_level_tie_gets_extra_seeds_then_goes_to_the_higher_seed() {
        // Always 1–1: three extra seeds, one batch each, then the higher seed.
        let (done, batches) = play_out(2, |_, _, _| (1, 1));
        let tie = &done.rounds[0].ties[0];
        assert_eq!((tie.decided_by.as_str(), tie.winner.as_deref()), ("higher seed", Some("t0")));
        assert_eq!(tie.matches.len(), 2 * (1 + EXTRA_SEEDS as usize));
        assert_eq!(batches, 1 + EXTRA_SEEDS as usize);
        // Level until the second extra seed, which the lower seed wins.
        let (done, _) = play_out(2, |y, _, seed| if seed == 3 && y == 1 { (1, 0) } else { (0, 0) });
        let tie = &done.rounds[0].ties[0];
        assert_eq!((tie.decided_by.as_str(), tie.winner.as_deref()), ("extra seeds", Some("t1")));
    }

    #[test]
    fn an_unfinished_round_says_what_is_left() {
        let names: Vec<String> = (0..4).map(|i| format!("t{i}")).collect();
        let first = progress(&[0, 1, 2, 3], &names, 1, &[]);
        assert_eq!(first.next.len(), 4, "two semi-finals, both ways round");
        assert_eq!(base_matches(4, 1), 6);
        let half: Vec<Played> = first.next[..1].iter().map(|f| result(f, |_, _, _| (1, 0))).collect();
        let now = progress(&[0, 1, 2, 3], &names, 1, &half);
        assert_eq!(now.next.len(), 3);
        assert_eq!(now.rounds[0].ties[0].decided_by, "playing");
        assert_eq!(now.champion, None);
    }
}
