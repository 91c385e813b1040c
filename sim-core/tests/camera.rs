//! The Open league camera: it finds the orange ball and the goals by angle and
//! distance, only inside its field of view, and not through robots.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use sim_core::{Program, Scenario, World};

/// The outcome of a short run of `scenario_name` with yellow1 running `source`, after `setup`.
fn outcome(scenario_name: &str, source: &str, setup: impl FnOnce(&mut Scenario)) -> sim_core::Outcome {
    let mut scenario = sim_core::builtin::scenario(scenario_name).unwrap().unwrap();
    scenario.duration_secs = 0.05;
    setup(&mut scenario);
    let programs = BTreeMap::from([(
        "yellow1".to_owned(),
        Program::Python { file_name: "camera.py".to_owned(), source: source.to_owned() },
    )]);
    let mut world = World::new(scenario, programs).unwrap();
    world.run_to_end();
    world.outcome()
}

/// The console of a short `soccer-open-2v2` run with yellow1 running `source`, after `setup`.
fn run(source: &str, setup: impl FnOnce(&mut Scenario)) -> Vec<String> {
    let outcome = outcome("soccer-open-2v2", source, setup);
    assert!(outcome.errors.is_empty(), "{:?}", outcome.errors);
    outcome.console.iter().map(|l| l.text.clone()).collect()
}

fn pair(text: &str) -> (f64, f64) {
    let inner = text.trim_matches(|c| c == '(' || c == ')');
    let (a, b) = inner.split_once(", ").unwrap();
    (a.parse().unwrap(), b.parse().unwrap())
}

/// No noise, and every robot but yellow1 out of the sight line along y = 0.
fn quiet(scenario: &mut Scenario) {
    scenario.sensor_noise = Default::default();
    for robot in scenario.robots.iter_mut().filter(|r| r.slot != "yellow1") {
        robot.y_cm = 50.0;
    }
}

#[test]
fn the_camera_finds_the_orange_ball_with_angle_and_distance() {
    // yellow1 starts at (-50, 0) facing east; the ball is on the centre spot, 50 cm ahead.
    let printed = run("print(camera_ball())", quiet);
    let (angle, distance) = pair(&printed[0]);
    assert!(angle.abs() < 0.5, "{angle}");
    assert!((distance - 50.0).abs() < 1.0, "{distance}");
}

#[test]
fn the_camera_finds_both_goals_and_angles_are_relative_to_the_robot() {
    let printed = run("print(camera_goal('blue'))\nprint(camera_goal('yellow'))", quiet);
    let (blue_angle, blue_distance) = pair(&printed[0]);
    assert!(blue_angle.abs() < 1.0 && (blue_distance - (109.5 + 3.7 + 50.0)).abs() < 1.5, "{printed:?}");
    let (yellow_angle, _) = pair(&printed[1]);
    assert!((yellow_angle.abs() - 180.0).abs() < 1.0, "behind the robot: {printed:?}");
}

#[test]
fn a_narrow_camera_does_not_see_behind_it() {
    let printed = run("print(camera_goal('yellow'))\nprint(camera_goal('blue'))", |scenario| {
        quiet(scenario);
        let mut kit = sim_core::builtin::kit("omni-open-camera").unwrap();
        for sensor in &mut kit.sensors {
            if let sim_core::data::kit::SensorKind::Camera { fov_deg, .. } = &mut sensor.kind {
                *fov_deg = 90.0;
            }
        }
        scenario.robots[0].kit = sim_core::data::scenario::KitRef::Inline(Box::new(kit));
    });
    assert_eq!(printed[0], "None", "the yellow goal is behind");
    assert_ne!(printed[1], "None", "the blue goal is ahead");
}

#[test]
fn a_robot_in_between_hides_the_ball() {
    let printed = run("print(camera_ball())", |scenario| {
        quiet(scenario);
        // blue1 stands between yellow1 (-50, 0) and the ball (0, 0).
        let blue1 = scenario.robots.iter_mut().find(|r| r.slot == "blue1").unwrap();
        blue1.x_cm = -25.0;
        blue1.y_cm = 0.0;
    });
    assert_eq!(printed[0], "None");
}

#[test]
fn the_ir_seeker_does_not_see_the_orange_ball_and_a_camera_needs_a_camera() {
    let outcome = outcome("soccer-2v2", "print(camera_ball())", |_| {});
    let error = &outcome.errors[0];
    assert!(error.message.contains("camera"), "{}", error.message);
}

#[test]
fn an_unknown_goal_colour_is_explained() {
    let outcome = outcome("soccer-open-2v2", "camera_goal('red')", |_| {});
    let error = &outcome.errors[0];
    assert!(error.message.contains("\"yellow\" and \"blue\""), "{}", error.message);
    assert_eq!(error.line, Some(1));
}
