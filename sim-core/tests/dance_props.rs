//! Dance props: a performer walks her path on the song's beats, robots see her and cannot push her off it,
//! boxes are pushed and slide to a stop, bad props are refused with the field named, and the example routine
//! dances with the performer.

#![allow(clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;

use sim_core::data::props::Prop;
use sim_core::{Program, Scenario, World};

fn stage(duration_secs: f32) -> Scenario {
    common::scenario("dance-performer", duration_secs)
}

fn py(source: &str) -> Program {
    Program::Python { file_name: "routine.py".to_owned(), source: source.to_owned() }
}

/// Runs `scenario` with `robot1` running `source`; returns the world at the end.
fn run(scenario: Scenario, source: &str) -> World {
    let mut world = World::new(scenario, BTreeMap::from([("robot1".to_owned(), py(source))])).unwrap();
    world.run_to_end();
    world
}

/// Where body `body` (robots, then balls, then props) is in the recording at `tick`, in cm.
fn at(world: &World, body: usize, tick: usize) -> (f32, f32) {
    let frames = world.recorder();
    let i = (tick * frames.bodies as usize + body) * 3;
    (frames.data[i] as f32 / 100.0, frames.data[i + 1] as f32 / 100.0)
}

#[test]
fn the_performer_walks_her_path_on_the_beats_of_the_song() {
    // Aiko waits at (-200, 140) until beat 4, reaches (200, 140) on beat 12: beat 8 is half way.
    let mut scenario = stage(8.0);
    let song = scenario.song();
    let world = run(scenario.clone(), "stop()\n");
    let aiko = world.robot_count();
    let tick_of = |beat: f64| (song.secs_at(beat) * 100.0).round() as usize;
    assert_eq!(at(&world, aiko, tick_of(2.0)), (-200.0, 140.0));
    let (x, y) = at(&world, aiko, tick_of(8.0));
    assert!(x.abs() < 1.0 && (y - 140.0).abs() < 0.01, "at beat 8 Aiko is at ({x}, {y})");
    // The same path with a slower song: beat 8 comes later.
    if let sim_core::data::scenario::Scoring::Dance { music, .. } = &mut scenario.scoring {
        *music = sim_core::builtin::song("march").unwrap();
    }
    let slow = run(scenario.clone(), "stop()\n");
    let march = scenario.song();
    let (x, _) = at(&slow, aiko, (march.secs_at(8.0) * 100.0).round() as usize);
    assert!(x.abs() < 1.0, "with the march, Aiko is half way on its beat 8 too: x = {x}");
}

#[test]
fn a_robot_sees_the_performer_pass_and_cannot_push_her_off_her_path() {
    // robot1 at (-60, -20) turned to face north: its distance sensor looks along x = -60, where Aiko passes at beat 6.8.
    let looks = "\
motors(-30, 30)
while abs(heading()) > 2:
    wait(10)
stop()
wait_until_beat(3)
print(distance(0))
wait_until_beat(6.8)
print(distance(0))
";
    let world = run(stage(5.0), looks);
    let readings: Vec<f64> = common::printed(&world.outcome()).iter().map(|l| l.parse().unwrap()).collect();
    assert!(readings[0] > 240.0, "nothing but the far wall before she comes: {readings:?}");
    assert!((130.0..155.0).contains(&readings[1]), "she is about 160 cm - 12 cm away: {readings:?}");
    // A robot standing in her way is pushed aside; she keeps to her path.
    let mut blocked = stage(8.0);
    (blocked.robots[0].x_cm, blocked.robots[0].y_cm) = (0.0, 140.0);
    let world = run(blocked, "motors(100, 100)\n");
    let aiko = world.robot_count();
    let (x, y) = at(&world, aiko, 400);
    assert!(x.abs() < 1.0 && (y - 140.0).abs() < 0.5, "Aiko is at ({x}, {y}) on beat 8");
    let (rx, ry) = at(&world, 0, 500);
    assert!((rx, ry) != (0.0, 140.0), "the robot in her way was moved");
}

#[test]
fn a_pushed_box_moves_and_slides_to_a_stop() {
    // robot1 faces south (the judges); the red gift stands 30 cm in front of it.
    let mut scenario = stage(6.0);
    (scenario.robots[0].x_cm, scenario.robots[0].y_cm) = (-150.0, -80.0);
    let world = run(scenario, "motors(60, 60)\nwait(1500)\nstop()\n");
    let gift = world.robot_count() + 1;
    let (x, y) = at(&world, gift, 0);
    assert_eq!((x, y), (-150.0, -120.0));
    let (_, pushed_y) = at(&world, gift, 300);
    let (_, still_y) = at(&world, gift, 599);
    assert!(pushed_y < -125.0, "the gift was pushed towards the judges: y = {pushed_y}");
    assert!((pushed_y - still_y).abs() < 10.0, "and stops soon after the robot does: {pushed_y} → {still_y}");
}

#[test]
fn a_bad_prop_is_refused_with_its_field_named() {
    let text = sim_core::builtin::SCENARIOS.iter().find(|(n, _, _)| *n == "dance-performer").unwrap().2;
    let no_time = text.replacen("\"beat\": 4", "\"hold\": 4", 1);
    let err = sim_core::data::parse_scenario("my-stage.json", &no_time).unwrap_err().to_string();
    assert!(err.contains("my-stage.json") && err.contains("hold"), "{err}");
    let backwards = text.replacen("\"beat\": 12", "\"beat\": 2", 1);
    let err = sim_core::data::parse_scenario("my-stage.json", &backwards).unwrap_err().to_string();
    assert!(err.contains("props[0].path[2]") && err.contains("forward in time"), "{err}");
    let neither = text.replacen(", \"beat\": 12", "", 1).replacen(",\n          \"beat\": 12", "", 1);
    let err = sim_core::data::parse_scenario("my-stage.json", &neither).unwrap_err().to_string();
    assert!(err.contains("props[0].path[2]") && err.contains("\"secs\""), "{err}");
    let heavy = text.replacen("\"mass_g\": 150", "\"mass_g\": 9000", 1);
    let err = sim_core::data::parse_scenario("my-stage.json", &heavy).unwrap_err().to_string();
    assert!(err.contains("props[1].mass_g"), "{err}");
}

#[test]
fn the_example_waves_at_the_performer_and_brings_the_gift_to_the_judges() {
    let world = run(stage(420.0), include_str!("../../examples/dance/with_aiko.py"));
    let outcome = world.outcome();
    let metric = |name: &str| outcome.score["metrics"][name].as_f64().unwrap();
    assert!(metric("reactions") >= 2.0, "{}", outcome.score);
    assert!(metric("beat_sync") > 0.8 && metric("on_stage_fraction") == 1.0, "{}", outcome.score);
    assert!(outcome.score["automatic_total"].as_f64().unwrap() > 50.0, "{}", outcome.score);
    let gift = world.robot_count() + 1;
    let last = world.recorder().frame_count() - 1;
    let (x, y) = at(&world, gift, last);
    assert!(y < -140.0 && x < -150.0, "the red gift went towards the judges: ({x}, {y})");
    assert!(matches!(world.scenario().props[0], Prop::Performer { .. }));
}
