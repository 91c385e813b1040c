//! Line sumo: the judge counts a robot's seconds only while it is in the
//! circle alone (constructed placements with idle robots), calls every change
//! of holder, and the scenario's reference bot beats the basic line follower;
//! its Python version plays the same.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use sim_core::events::{EventKind, SumoCall, SumoRule};
use sim_core::{Program, Scenario, World};

fn scenario(duration_secs: f32) -> Scenario {
    let mut scenario = sim_core::builtin::scenario("line-sumo").unwrap().unwrap();
    scenario.duration_secs = duration_secs;
    scenario
}

fn programs(left: Program, right: Program) -> BTreeMap<String, Program> {
    BTreeMap::from([("left".to_owned(), left), ("right".to_owned(), right)])
}

fn bot(name: &str) -> Program {
    Program::Builtin { name: name.to_owned() }
}

fn run(scenario: Scenario, programs: BTreeMap<String, Program>) -> (serde_json::Value, Vec<SumoCall>) {
    let mut world = World::new(scenario, programs).unwrap();
    world.run_to_end();
    let outcome = world.outcome();
    let calls = outcome
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Sumo(call) => Some(call.clone()),
            _ => None,
        })
        .collect();
    (outcome.score, calls)
}

fn held(score: &serde_json::Value, slot: &str) -> f64 {
    score[slot]["held_secs"].as_f64().unwrap()
}

/// Puts robot `index` at `x_cm` on the middle line.
fn place(scenario: &mut Scenario, index: usize, x_cm: f32) {
    scenario.robots[index].x_cm = x_cm;
    scenario.robots[index].y_cm = 0.0;
}

#[test]
fn a_robot_alone_in_the_circle_holds_it_every_second() {
    let mut s = scenario(3.0);
    place(&mut s, 0, -10.0);
    let (score, calls) = run(s, programs(bot("idle"), bot("idle")));
    assert!((held(&score, "left") - 3.0).abs() < 0.02, "{score}");
    assert_eq!(held(&score, "right"), 0.0);
    assert_eq!(score["leader"], "left");
    assert_eq!(calls.len(), 1, "{calls:?}");
    assert_eq!(calls[0].kind, SumoRule::CircleHeld);
    assert_eq!(calls[0].slot.as_deref(), Some("left"));
}

#[test]
fn two_robots_in_the_circle_score_nothing() {
    let mut s = scenario(2.0);
    place(&mut s, 0, -12.0);
    place(&mut s, 1, 12.0);
    let (score, calls) = run(s, programs(bot("idle"), bot("idle")));
    assert_eq!((held(&score, "left"), held(&score, "right")), (0.0, 0.0));
    assert!(score.get("leader").is_none(), "level seconds have no leader: {score}");
    assert_eq!(calls.iter().map(|c| c.kind).collect::<Vec<_>>(), vec![SumoRule::CircleContested]);
}

#[test]
fn an_empty_circle_scores_nothing_and_says_nothing() {
    let (score, calls) = run(scenario(2.0), programs(bot("idle"), bot("idle")));
    assert_eq!((held(&score, "left"), held(&score, "right")), (0.0, 0.0));
    assert!(calls.is_empty(), "{calls:?}");
}

#[test]
fn the_sumo_bot_drives_in_and_pushes_the_basic_line_follower_out() {
    let (score, calls) = run(scenario(60.0), programs(bot("line-basic"), bot("line-sumo")));
    assert!(held(&score, "right") > 30.0, "{score}");
    assert!(held(&score, "left") < 5.0, "{score}");
    assert_eq!(score["leader"], "right");
    let kinds: Vec<SumoRule> = calls.iter().map(|c| c.kind).collect();
    assert!(kinds.contains(&SumoRule::CircleContested), "they met in the circle: {kinds:?}");
    let last = calls.last().unwrap();
    assert_eq!((last.kind, last.slot.as_deref()), (SumoRule::CircleHeld, Some("right")));
    assert!(last.explanation.contains("pushed the other robot out"), "{}", last.explanation);
}

#[test]
fn the_python_example_plays_like_the_built_in_bot() {
    let source = include_str!("../../examples/sumo/line_sumo.py");
    let python = Program::Python { file_name: "line_sumo.py".to_owned(), source: source.to_owned() };
    let (as_python, _) = run(scenario(60.0), programs(python, bot("line-basic")));
    let (as_rust, _) = run(scenario(60.0), programs(bot("line-sumo"), bot("line-basic")));
    assert!(held(&as_python, "left") > 30.0, "{as_python}");
    assert!((held(&as_python, "left") - held(&as_rust, "left")).abs() < 3.0, "python {as_python} rust {as_rust}");
}
