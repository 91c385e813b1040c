//! The opponent ladder: `bot:level2` beats `bot:level1`, and `bot:level3` beats
//! `bot:level2`, in most of 20 seeded full matches of `soccer-2v2` (10 seeds,
//! each played with both side assignments).

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use sim_core::{Program, World};

/// Goals of (`home`, `away`) in one match with `home` playing yellow or blue.
fn play(home: &str, away: &str, seed: u64, home_is_yellow: bool) -> (u64, u64) {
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
    if home_is_yellow { (yellow, blue) } else { (blue, yellow) }
}

/// (wins, draws, losses) of `stronger` against `weaker` over 20 matches.
fn tally(stronger: &str, weaker: &str) -> (u32, u32, u32) {
    let mut result = (0, 0, 0);
    for seed in 1..=10 {
        for stronger_is_yellow in [true, false] {
            let (a, b) = play(stronger, weaker, seed, stronger_is_yellow);
            match a.cmp(&b) {
                std::cmp::Ordering::Greater => result.0 += 1,
                std::cmp::Ordering::Equal => result.1 += 1,
                std::cmp::Ordering::Less => result.2 += 1,
            }
        }
    }
    result
}

#[test]
fn level2_beats_level1_in_most_matches() {
    let (wins, draws, losses) = tally("level2", "level1");
    println!("level2 vs level1: {wins}-{draws}-{losses}");
    assert!(wins > 10, "level2 vs level1: {wins} wins, {draws} draws, {losses} losses");
}

#[test]
fn level3_beats_level2_in_most_matches() {
    let (wins, draws, losses) = tally("level3", "level2");
    println!("level3 vs level2: {wins}-{draws}-{losses}");
    assert!(wins > 10, "level3 vs level2: {wins} wins, {draws} draws, {losses} losses");
}
