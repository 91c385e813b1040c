//! Remote control ("drive it yourself"): a driver's inputs move the robot, are kept in the replay and re-simulate
//! to the same hash whether they arrived live or all at the start; bad inputs are refused by name.

#![allow(clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;

use common::scenario;
use sim_core::brain::remote::{MAX_REMOTE_INPUTS, RemoteInput};
use sim_core::replay::Replay;
use sim_core::{Program, World};

fn driven(slot: &str, inputs: Vec<RemoteInput>) -> BTreeMap<String, Program> {
    BTreeMap::from([(slot.to_owned(), Program::Remote { inputs })])
}

fn hold(forward: i32, turn: i32) -> RemoteInput {
    RemoteInput { forward, turn, ..RemoteInput::default() }
}

fn position(world: &World, index: usize) -> (f32, f32, f32) {
    let view = world.robot_view(index).unwrap();
    (view.position_cm.x, view.position_cm.y, view.angle_rad)
}

/// Drives `slot` live for `ticks` ticks, changing the hold at the given ticks.
fn drive_live(world: &mut World, slot: &str, ticks: u64, changes: &[(u64, RemoteInput)]) {
    for tick in 0..ticks {
        for (at, input) in changes {
            if *at == tick {
                world.remote_input(slot, *input).unwrap();
            }
        }
        world.step();
    }
}

#[test]
fn holding_forward_drives_the_robot_forward_and_letting_go_stops_it() {
    let mut world = World::new(scenario("rc-first-drive", 10.0), driven("robot", Vec::new())).unwrap();
    let start = position(&world, 0);
    drive_live(&mut world, "robot", 200, &[(0, hold(60, 0)), (100, hold(0, 0))]);
    let end = position(&world, 0);
    // The robot faces −y (heading −90° in the scenario is "down" the start tile): forward moves it along its facing.
    let moved = ((end.0 - start.0).powi(2) + (end.1 - start.1).powi(2)).sqrt();
    assert!(moved > 15.0, "held forward for 1 s at 60 %: moved only {moved:.1} cm");
    assert!((end.2 - start.2).abs() < 0.05, "no turn was held, yet it turned {:.3} rad", end.2 - start.2);
    let after = position(&world, 0);
    world.step();
    world.step();
    let still = position(&world, 0);
    assert!((still.0 - after.0).abs() < 0.01 && (still.1 - after.1).abs() < 0.01, "let go: it stopped");
    assert_eq!(
        world.programs()["robot"],
        Program::Remote { inputs: vec![hold(60, 0), RemoteInput { at_us: 1_000_000, ..hold(0, 0) }] }
    );
}

#[test]
fn holding_left_turns_anticlockwise() {
    let mut world = World::new(scenario("rc-first-drive", 10.0), driven("robot", Vec::new())).unwrap();
    let start = position(&world, 0).2;
    drive_live(&mut world, "robot", 50, &[(0, hold(0, 50))]);
    assert!(position(&world, 0).2 > start + 0.3, "turn +50 for 0.5 s turns left");
}

#[test]
fn a_live_drive_replays_to_the_same_hash_as_its_recorded_inputs() {
    let changes = [(0, hold(60, 0)), (80, hold(40, 30)), (150, hold(-30, 0)), (151, hold(-30, -20)), (260, hold(0, 0))];
    let mut live = World::new(scenario("rc-first-drive", 4.0), driven("robot", Vec::new())).unwrap();
    drive_live(&mut live, "robot", 400, &changes);
    let replay = Replay::from_world(&live);
    let text = serde_json::to_string(&replay).unwrap();
    assert!(text.contains(r#""kind":"remote""#), "the drive is stored as a program");
    let parsed = Replay::parse("drive.replay.json", &text).unwrap();
    let check = parsed.verify("drive.replay.json").unwrap();
    assert!(check.matches(), "{check:?}");
    // The same inputs given before the run: the same world, tick for tick.
    let Program::Remote { inputs } = replay.programs["robot"].clone() else { panic!("not remote") };
    assert_eq!(inputs.len(), changes.len());
    let mut recorded = World::new(scenario("rc-first-drive", 4.0), driven("robot", inputs)).unwrap();
    recorded.run_to_end();
    assert_eq!(recorded.state_hash(), live.state_hash());
}

#[test]
fn two_drivers_play_soccer_and_the_second_kicks() {
    let mut world = World::new(
        scenario("rc-soccer-1v1", 6.0),
        BTreeMap::from([
            ("yellow1".to_owned(), Program::Remote { inputs: Vec::new() }),
            ("blue1".to_owned(), Program::Remote { inputs: Vec::new() }),
        ]),
    )
    .unwrap();
    let blue_start = position(&world, 1);
    let kick = RemoteInput { forward: 80, kick: true, ..RemoteInput::default() };
    world.remote_input("yellow1", hold(0, 60)).unwrap();
    world.remote_input("blue1", hold(80, 0)).unwrap();
    let mut kicked_at = None;
    for tick in 0..150 {
        // The driver presses kick when the robot's front reaches the ball (at the centre spot).
        if kicked_at.is_none() && position(&world, 1).0 < 16.0 {
            world.remote_input("blue1", kick).unwrap();
            kicked_at = Some(tick);
        }
        world.step();
    }
    assert!(kicked_at.is_some(), "blue1 never reached the ball");
    let blue_end = position(&world, 1);
    assert!((blue_end.0 - blue_start.0).abs() > 20.0, "blue1 drove towards the ball: {blue_start:?} → {blue_end:?}");
    assert!(
        world
            .events()
            .iter()
            .any(|e| matches!(&e.kind, sim_core::events::EventKind::Kick { slot, hit_ball: true } if slot == "blue1")),
        "{:?}",
        world.events()
    );
    let check = Replay::from_world(&world).verify("two.json").unwrap();
    assert!(check.matches(), "{check:?}");
}

#[test]
fn the_same_hold_again_is_not_stored_twice() {
    let mut world = World::new(scenario("rc-first-drive", 2.0), driven("robot", Vec::new())).unwrap();
    for _ in 0..50 {
        world.remote_input("robot", hold(30, 0)).unwrap();
        world.step();
    }
    world.remote_input("robot", hold(0, 0)).unwrap();
    let Program::Remote { inputs } = &world.programs()["robot"] else { panic!("not remote") };
    assert_eq!(inputs.len(), 2);
    // Nothing held at the start is no input at all.
    let mut idle = World::new(scenario("rc-first-drive", 2.0), driven("robot", Vec::new())).unwrap();
    idle.remote_input("robot", hold(0, 0)).unwrap();
    assert_eq!(idle.programs()["robot"], Program::Remote { inputs: Vec::new() });
}

#[test]
fn a_robot_with_a_program_cannot_be_driven() {
    let mut world = World::new(scenario("rc-soccer-1v1", 2.0), driven("yellow1", Vec::new())).unwrap();
    let err = world.remote_input("blue1", hold(50, 0)).unwrap_err();
    assert!(err.contains("blue1 is not driven by remote control"), "{err}");
    let err = world.remote_input("nobody", hold(50, 0)).unwrap_err();
    assert!(err.contains("nobody"), "{err}");
}

#[test]
fn a_power_out_of_range_is_refused_live_and_in_a_file() {
    let mut world = World::new(scenario("rc-first-drive", 2.0), driven("robot", Vec::new())).unwrap();
    let err = world.remote_input("robot", hold(0, 1000)).unwrap_err();
    assert!(err.contains("inputs[0].turn is 1000"), "{err}");
    let err = World::new(scenario("rc-first-drive", 2.0), driven("robot", vec![hold(0, 0), hold(-101, 0)]))
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("robot's remote-control inputs: inputs[1].forward is -101"), "{err}");
}

#[test]
fn an_edited_replay_with_inputs_out_of_order_or_too_many_is_refused_by_name() {
    let mut world = World::new(scenario("rc-first-drive", 2.0), driven("robot", Vec::new())).unwrap();
    drive_live(&mut world, "robot", 20, &[(0, hold(50, 0)), (10, hold(0, 0))]);
    let text = serde_json::to_string(&Replay::from_world(&world)).unwrap();
    let swapped = text.replace(r#""at_us":0,"#, r#""at_us":200000,"#);
    assert_ne!(swapped, text);
    let mut edited = Replay::parse("edited.json", &swapped).unwrap();
    let err = edited.verify("edited.json").unwrap_err().to_string();
    assert!(err.contains("edited.json") && err.contains("time order"), "{err}");
    // A file with more inputs than any drive makes is refused before it runs.
    edited.programs.insert("robot".to_owned(), Program::Remote { inputs: vec![hold(1, 0); MAX_REMOTE_INPUTS + 1] });
    let err = edited.verify("huge.json").unwrap_err().to_string();
    assert!(err.contains(&format!("more than the {MAX_REMOTE_INPUTS}")), "{err}");
    // Unknown fields in an input are a typo, named with the path.
    let typo = text.replace(r#""forward":50"#, r#""forwards":50"#);
    let err = Replay::parse("typo.json", &typo).unwrap_err().to_string();
    assert!(err.contains("typo.json") && err.contains("forwards"), "{err}");
}

#[test]
fn a_kick_without_a_kicker_is_ignored() {
    let mut world = World::new(scenario("rc-first-drive", 2.0), driven("robot", Vec::new())).unwrap();
    world.remote_input("robot", RemoteInput { kick: true, ..hold(20, 0) }).unwrap();
    for _ in 0..20 {
        world.step();
    }
    assert!(world.errors().is_empty(), "{:?}", world.errors());
}

#[test]
fn a_scenario_default_program_must_be_a_bot_or_remote() {
    let text = sim_core::builtin::SCENARIOS.iter().find(|(n, _, _)| *n == "rc-first-drive").unwrap().2;
    let mut scenario: serde_json::Value = serde_json::from_str(text).unwrap();
    for typo in ["remote-control", "chaser", "bot:", ""] {
        scenario["robots"][0]["default_program"] = typo.into();
        let err = sim_core::data::parse_scenario("typo.json", &scenario.to_string()).unwrap_err().to_string();
        assert!(err.contains("typo.json") && err.contains("robots[0].default_program"), "{typo}: {err}");
    }
    // `remote` is a robot driven by hand: a run without a driver leaves it where it stands.
    let mut world = World::new(scenario_from(text), BTreeMap::new()).unwrap();
    assert_eq!(world.programs()["robot"], Program::Remote { inputs: Vec::new() });
    let start = position(&world, 0);
    for _ in 0..50 {
        world.step();
    }
    assert_eq!(position(&world, 0), start);
}

fn scenario_from(text: &str) -> sim_core::Scenario {
    sim_core::data::parse_scenario("rc-first-drive.json", text).unwrap()
}
