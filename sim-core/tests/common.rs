//! Helpers shared by the sim-core integration tests.

#![allow(dead_code, clippy::unwrap_used)]

use std::collections::BTreeMap;

use sim_core::outcome::Outcome;
use sim_core::{Program, Scenario, World};

/// A built-in scenario with a new duration.
pub fn scenario(name: &str, duration_secs: f32) -> Scenario {
    let mut scenario = sim_core::builtin::scenario(name).unwrap().unwrap();
    scenario.duration_secs = duration_secs;
    scenario
}

/// A Python program for slot `robot`.
pub fn python(source: &str) -> BTreeMap<String, Program> {
    BTreeMap::from([(
        "robot".to_owned(),
        Program::Python { file_name: "test.py".to_owned(), source: source.to_owned() },
    )])
}

/// A built-in bot for slot `robot`.
pub fn bot(name: &str) -> BTreeMap<String, Program> {
    BTreeMap::from([("robot".to_owned(), Program::Builtin { name: name.to_owned() })])
}

/// Runs to the end and returns the outcome.
pub fn run(scenario: Scenario, programs: BTreeMap<String, Program>) -> Outcome {
    let mut world = World::new(scenario, programs).unwrap();
    world.run_to_end();
    world.outcome()
}

/// The console text of a run, one printed line per entry.
pub fn printed(outcome: &Outcome) -> Vec<String> {
    outcome.console.iter().map(|l| l.text.clone()).collect()
}
