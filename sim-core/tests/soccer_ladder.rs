//! The opponent ladder: `bot:level2` beats `bot:level1`, and `bot:level3` beats `bot:level2`, in at least 70 % of
//! the decided matches among 80 seeded full matches of `soccer-2v2` (40 seeds, each played with both side
//! assignments) — and no match has a goal spree (a team scoring again and again from kick-offs into an emptied
//! half).

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use sim_core::events::{EventKind, RefereeRule};
use sim_core::{Program, World};

/// Seeds each pair plays, with both side assignments.
const SEEDS: u64 = 40;

/// A goal spree: this many goals by one team within [`SPREE_SECS`].
const SPREE_GOALS: usize = 4;
const SPREE_SECS: f64 = 30.0;

/// One match: goals of (`home`, `away`), and the times of each team's goals (home, away).
struct Match {
    goals: (u64, u64),
    goal_times: (Vec<f64>, Vec<f64>),
}

/// One match with `home` playing yellow or blue.
fn play(home: &str, away: &str, seed: u64, home_is_yellow: bool) -> Match {
    let mut scenario = sim_core::builtin::scenario("soccer-2v2").unwrap().unwrap();
    scenario.seed = seed;
    let programs: BTreeMap<String, Program> = ["yellow1", "yellow2", "blue1", "blue2"]
        .iter()
        .map(|slot| {
            let yellow = slot.starts_with("yellow");
            let bot = if yellow == home_is_yellow { home } else { away };
            ((*slot).to_owned(), Program::Builtin { name: bot.to_owned() })
        })
        .collect();
    let mut world = World::new(scenario, programs).unwrap();
    world.run_to_end();
    let score = world.score();
    let (yellow, blue) = (score["yellow"].as_u64().unwrap(), score["blue"].as_u64().unwrap());
    let times_of = |team: &str| -> Vec<f64> {
        world
            .events()
            .iter()
            .filter_map(|e| match &e.kind {
                EventKind::Referee(call) if call.kind == RefereeRule::Goal && call.team.as_deref() == Some(team) => {
                    Some(e.t_secs)
                }
                _ => None,
            })
            .collect()
    };
    let (y, b) = (times_of("yellow"), times_of("blue"));
    if home_is_yellow {
        Match { goals: (yellow, blue), goal_times: (y, b) }
    } else {
        Match { goals: (blue, yellow), goal_times: (b, y) }
    }
}

/// The shortest time in which a team scored [`SPREE_GOALS`] goals, if it did.
fn fastest_run_of_goals(times: &[f64]) -> Option<f64> {
    times.windows(SPREE_GOALS).map(|w| w[SPREE_GOALS - 1] - w[0]).min_by(f64::total_cmp)
}

/// Plays `stronger` against `weaker` over every seed and side; checks the win rate and that no match had a spree.
fn check_rung(stronger: &str, weaker: &str) {
    let (mut wins, mut draws, mut losses) = (0u32, 0u32, 0u32);
    for seed in 1..=SEEDS {
        for stronger_is_yellow in [true, false] {
            let m = play(stronger, weaker, seed, stronger_is_yellow);
            match m.goals.0.cmp(&m.goals.1) {
                std::cmp::Ordering::Greater => wins += 1,
                std::cmp::Ordering::Equal => draws += 1,
                std::cmp::Ordering::Less => losses += 1,
            }
            for times in [&m.goal_times.0, &m.goal_times.1] {
                if let Some(secs) = fastest_run_of_goals(times) {
                    assert!(
                        secs >= SPREE_SECS,
                        "{stronger} vs {weaker}, seed {seed}: {SPREE_GOALS} goals in {secs:.1} s (a goal spree)"
                    );
                }
            }
        }
    }
    println!("{stronger} vs {weaker}: {wins} won, {draws} drawn, {losses} lost");
    let decided = wins + losses;
    assert!(decided * 2 >= wins + draws + losses, "{stronger} vs {weaker}: most matches drawn ({draws})");
    assert!(
        wins * 10 >= decided * 7,
        "{stronger} vs {weaker}: {wins} of {decided} decided matches won (at least 70 % needed); {draws} drawn"
    );
}

#[test]
fn level2_beats_level1_in_most_decided_matches_without_goal_sprees() {
    check_rung("level2", "level1");
}

#[test]
fn level3_beats_level2_in_most_decided_matches_without_goal_sprees() {
    check_rung("level3", "level2");
}
