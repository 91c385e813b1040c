//! Rescue Line runs scored by the referee: a line follower on the first course
//! earns every tile, the checkpoint and the exit; a robot that drives in
//! circles gets lacks of progress, restarts on the checkpoint and skips after
//! three; the basic bot finishes the two plain line courses. Every point is an
//! event naming its tile, and the breakdown adds up to the official raw score.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use sim_core::events::{EventKind, RescueCall, RescueRule};
use sim_core::{Program, World};

fn run(program: Program, duration_secs: Option<f32>) -> (sim_core::Outcome, Vec<RescueCall>) {
    let mut scenario = sim_core::builtin::scenario("rescue-first-line").unwrap().unwrap();
    scenario.override_run(None, duration_secs).unwrap();
    let mut world = World::new(scenario, BTreeMap::from([("robot".to_owned(), program)])).unwrap();
    world.run_to_end();
    let outcome = world.outcome();
    let calls = outcome
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Rescue(call) => Some(call.clone()),
            _ => None,
        })
        .collect();
    (outcome, calls)
}

fn breakdown_sum(score: &serde_json::Value) -> i64 {
    score["breakdown"].as_array().unwrap().iter().map(|a| a["points"].as_i64().unwrap()).sum()
}

#[test]
fn a_line_follower_reaches_the_exit_and_earns_every_point() {
    let (outcome, calls) = run(Program::Builtin { name: "line-follower".to_owned() }, None);
    let score = &outcome.score;
    // 9 path tiles: start, 3, checkpoint, 3, exit. 5 for starting, 4 × 5 at the checkpoint, 60 exit bonus and
    // the 4 tiles after the checkpoint × 5.
    assert_eq!(score["total"], 105, "{score}");
    assert_eq!(score["raw"], 105);
    assert_eq!(score["lack_of_progress"], 0);
    assert_eq!(score["exit"], true);
    assert_eq!(breakdown_sum(score), 105);
    let kinds: Vec<RescueRule> = calls.iter().map(|c| c.kind).collect();
    assert_eq!(kinds.iter().filter(|k| **k == RescueRule::Tile).count(), 6);
    let checkpoint = calls.iter().find(|c| c.kind == RescueRule::Checkpoint).unwrap();
    assert_eq!((checkpoint.tile, checkpoint.points), ([3, 1], 20));
    assert!(checkpoint.explanation.contains("4 tiles × 5 points = 20"), "{}", checkpoint.explanation);
    assert_eq!(kinds.last(), Some(&RescueRule::Exit));
    assert!(outcome.sim_secs < 60.0, "the run ends at the exit, not at the time limit: {}", outcome.sim_secs);
}

#[test]
fn a_robot_that_circles_gets_lacks_of_progress_restarts_and_skips_after_three() {
    let circle = Program::Python {
        file_name: "circle.py".to_owned(),
        source: "motors(60, 35)\nwhile True:\n    wait(100)\n".to_owned(),
    };
    let (outcome, calls) = run(circle, Some(40.0));
    let lops: Vec<&RescueCall> = calls.iter().filter(|c| c.kind == RescueRule::LackOfProgress).collect();
    assert!(lops.len() >= 3, "{calls:#?}");
    assert!(lops[0].explanation.contains("left the course") || lops[0].explanation.contains("went to tile"));
    // Three in the first section: it skips to the checkpoint at (3, 1), whose tiles then score nothing.
    let skip = calls.iter().find(|c| c.kind == RescueRule::Skip).unwrap();
    assert_eq!(skip.tile, [3, 1]);
    assert!(!calls.iter().any(|c| c.kind == RescueRule::Checkpoint && c.points > 0));
    let score = &outcome.score;
    assert_eq!(score["exit"], false);
    assert_eq!(breakdown_sum(score), score["raw"].as_i64().unwrap());
    assert!(score["total"].as_i64().unwrap() < 105);
    assert_eq!(score["lack_of_progress"].as_u64().unwrap() as usize, lops.len());
    assert_eq!(calls.last().unwrap().kind, RescueRule::TimeUp);
}

#[test]
fn rescue_events_read_as_the_contract_says() {
    let (outcome, _) = run(Program::Builtin { name: "line-follower".to_owned() }, None);
    let json = serde_json::to_value(&outcome.events).unwrap();
    let checkpoint = json.as_array().unwrap().iter().find(|e| e["kind"] == "checkpoint").unwrap();
    assert_eq!(checkpoint["tile"], serde_json::json!([3, 1]));
    assert_eq!(checkpoint["points"], 20);
    assert!(checkpoint["explanation"].is_string() && checkpoint["t_secs"].as_f64().unwrap() > 0.0);
    let breakdown = outcome.score["breakdown"].as_array().unwrap();
    assert_eq!(breakdown[0], serde_json::json!({ "item": "start", "tile": [0, 0], "points": 5 }));
}

#[test]
fn the_basic_bot_and_its_python_version_complete_the_two_plain_line_courses() {
    let python = Program::Python {
        file_name: "line_basic.py".to_owned(),
        source: include_str!("../../examples/rescue/line_basic.py").to_owned(),
    };
    // The other courses have intersections, bricks and the evacuation zone, which a two-sensor follower cannot
    // handle: that is `bot:line-pro`'s job (below).
    for course in ["rescue-first-line", "rescue-gaps-and-turns"] {
        for program in [Program::Builtin { name: "line-basic".to_owned() }, python.clone()] {
            // Each built-in course has a scenario of the same name.
            let scenario = sim_core::builtin::scenario(course).unwrap().unwrap();
            let mut world = World::new(scenario, BTreeMap::from([("robot".to_owned(), program)])).unwrap();
            world.run_to_end();
            let score = world.score();
            assert_eq!(score["exit"], true, "{course}: {score}");
            assert_eq!(score["lack_of_progress"], 0, "{course}: {score}");
        }
    }
}

#[test]
fn the_pro_bot_and_its_python_version_complete_every_built_in_course_and_rescue_victims() {
    let python = Program::Python {
        file_name: "line_pro.py".to_owned(),
        source: include_str!("../../examples/rescue/line_pro.py").to_owned(),
    };
    for (course, _, _) in sim_core::builtin::COURSES {
        for program in [Program::Builtin { name: "line-pro".to_owned() }, python.clone()] {
            let mut scenario = sim_core::builtin::scenario(course).unwrap().unwrap();
            // The two first courses are for the small two-sensor kit; the pro bot needs five floor sensors.
            scenario.robots[0].kit = sim_core::data::scenario::KitRef::Named("lego-rescue".to_owned());
            let is_python = matches!(program, Program::Python { .. });
            let mut world = World::new(scenario, BTreeMap::from([("robot".to_owned(), program)])).unwrap();
            world.run_to_end();
            let outcome = world.outcome();
            let score = &outcome.score;
            assert!(outcome.errors.is_empty(), "{course}: {:?}", outcome.errors);
            assert_eq!(score["exit"], true, "{course} (python: {is_python}): {score}");
            // On the championship course the Rust bot loses the line once, at the green-marker junction after
            // the seesaw.
            let allowed = if *course == "rescue-championship" { 1 } else { 0 };
            assert!(score["lack_of_progress"].as_u64().unwrap() <= allowed, "{course}: {score}");
            let victims = &score["victims"];
            let all = victims["live"].as_u64().unwrap() + victims["dead"].as_u64().unwrap();
            // Every victim, but the Python version gives up the championship's dead one to reach the exit in time.
            assert!(victims["rescued"].as_u64().unwrap() + u64::from(is_python) >= all, "{course}: {score}");
            if all > 0 {
                assert!(
                    score["multiplier"].as_f64().unwrap() >= 1.96,
                    "{course}: victims on their own colour: {score}"
                );
            }
        }
    }
}
