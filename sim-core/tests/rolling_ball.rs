//! A ball that starts rolling (`velocity_cm_per_s`): a shot rolled at a goal for a keeper to save. It rolls from
//! the first tick — also through a soccer drill's first kick-off, which puts the ball down — slows as it rolls,
//! and every later kick-off puts it down at rest. Speeds out of range are refused with the field named.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use sim_core::{Program, Scenario, World};

/// The penalty drill with nobody playing, the ball at `at` rolling at `velocity`.
fn drill(at: [f32; 2], velocity: [f32; 2], secs: f32) -> Scenario {
    let mut scenario = sim_core::builtin::scenario("soccer-penalty").unwrap().unwrap();
    scenario.duration_secs = secs;
    let ball = &mut scenario.balls[0];
    (ball.x_cm, ball.y_cm, ball.velocity_cm_per_s) = (at[0], at[1], velocity);
    scenario
}

fn idle() -> BTreeMap<String, Program> {
    ["yellow1", "blue1"].iter().map(|s| ((*s).to_owned(), Program::Builtin { name: "idle".to_owned() })).collect()
}

fn ball_after(scenario: Scenario) -> (f32, f32) {
    let mut world = World::new(scenario, idle()).unwrap();
    world.run_to_end();
    let (at, _) = world.ball_views()[0];
    (at.x, at.y)
}

#[test]
fn a_ball_at_rest_stays_put_and_a_rolled_one_rolls_and_slows() {
    // Rolled sideways from the middle of the field, away from both robots and the goals.
    let (x, y) = ball_after(drill([0.0, -20.0], [0.0, 0.0], 1.0));
    assert!(x.abs() < 0.01 && (y + 20.0).abs() < 0.01, "a ball at rest moved to ({x}, {y})");
    let (x, y) = ball_after(drill([0.0, -20.0], [0.0, 60.0], 1.0));
    // 60 cm/s slowed by rolling friction: less than 60 cm in the first second, but well on its way.
    assert!(x.abs() < 0.5, "it rolled off its line: x = {x}");
    assert!((25.0..60.0).contains(&(y + 20.0)), "rolled {} cm in 1 s", y + 20.0);
}

#[test]
fn a_shot_at_an_empty_corner_goes_in_and_the_next_kick_off_puts_the_ball_down() {
    // From 40 cm in front of the centre at the blue goal's top corner; the idle keeper stands in the middle.
    let (from, to) = ([40.0f32, 0.0f32], [109.5f32, 22.0f32]);
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    let length = (dx * dx + dy * dy).sqrt();
    let mut world = World::new(drill(from, [dx / length * 110.0, dy / length * 110.0], 4.0), idle()).unwrap();
    let mut at_three_secs = None;
    while !world.is_finished() {
        world.step();
        if world.tick() == 300 {
            at_three_secs = Some(world.ball_views()[0].0);
        }
    }
    let outcome = world.outcome();
    assert_eq!(outcome.score["yellow"], 1, "{:?}", outcome.score);
    // After the goal the ball is put back where the drill started it, at rest: it lies still for the last second.
    let (at, _) = world.ball_views()[0];
    assert!(at.x < 50.0, "the ball is back up the field: {at:?}");
    assert_eq!(Some(at), at_three_secs, "the ball lies still after the kick-off");
    // The same shot twice: the same run.
    let mut again = World::new(drill(from, [dx / length * 110.0, dy / length * 110.0], 4.0), idle()).unwrap();
    again.run_to_end();
    assert_eq!(again.outcome().state_hash, outcome.state_hash);
}

#[test]
fn a_ball_faster_than_a_bullet_train_is_refused_with_its_field() {
    let mut scenario: serde_json::Value =
        serde_json::from_str(sim_core::builtin::SCENARIOS.iter().find(|(n, _, _)| *n == "soccer-penalty").unwrap().2)
            .unwrap();
    scenario["balls"][0]["velocity_cm_per_s"] = serde_json::json!([100, -9000]);
    let err = sim_core::data::parse_scenario("shot.json", &scenario.to_string()).unwrap_err().to_string();
    assert!(err.contains("shot.json") && err.contains("balls[0].velocity_cm_per_s[1]"), "{err}");
    assert!(err.contains("-9000") && err.contains("600"), "{err}");
    // Not three numbers, not a word.
    for wrong in [serde_json::json!([1, 2, 3]), serde_json::json!("fast")] {
        scenario["balls"][0]["velocity_cm_per_s"] = wrong;
        let err = sim_core::data::parse_scenario("shot.json", &scenario.to_string()).unwrap_err().to_string();
        assert!(err.contains("velocity_cm_per_s"), "{err}");
    }
}

#[test]
fn a_ball_at_rest_is_written_without_a_velocity() {
    // Scenario files and replays written before the field existed read and write the same.
    let scenario = sim_core::builtin::scenario("soccer-penalty").unwrap().unwrap();
    let text = serde_json::to_string(&scenario).unwrap();
    assert!(!text.contains("velocity_cm_per_s"), "{text}");
}
