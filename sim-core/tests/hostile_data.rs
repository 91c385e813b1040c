//! Issue 20: data files written to break the loader — thousands of robots, sensors or shapes, a byte-order mark —
//! get a message naming the field, quickly, instead of a long stall or a confusing error.

#![allow(clippy::unwrap_used)]

use sim_core::data::parse_scenario;

fn sandbox() -> serde_json::Value {
    let text = sim_core::builtin::SCENARIOS.iter().find(|(n, _, _)| *n == "sandbox").unwrap().2;
    serde_json::from_str(text).unwrap()
}

#[test]
fn a_scenario_with_thousands_of_robots_is_refused_by_count() {
    let mut scenario = sandbox();
    let robot = scenario["robots"][0].clone();
    scenario["robots"] = (0..2000)
        .map(|i| {
            let mut r = robot.clone();
            r["slot"] = format!("r{i}").into();
            r
        })
        .collect();
    let err = parse_scenario("crowd.json", &scenario.to_string()).unwrap_err().to_string();
    assert!(err.contains("crowd.json") && err.contains("robots") && err.contains("2000 robots: at most 16"), "{err}");
}

#[test]
fn a_kit_with_thousands_of_sensors_and_a_floor_of_a_million_points_are_refused() {
    let mut scenario = sandbox();
    let kit: serde_json::Value =
        serde_json::from_str(sim_core::builtin::KITS.iter().find(|(n, _, _)| *n == "lego-small").unwrap().2).unwrap();
    let mut kit = kit;
    let sensor = kit["sensors"][0].clone();
    kit["sensors"] = (0..500).map(|_| sensor.clone()).collect();
    scenario["robots"][0]["kit"] = kit;
    let err = parse_scenario("sensors.json", &scenario.to_string()).unwrap_err().to_string();
    assert!(err.contains("robots[0].kit.sensors") && err.contains("500 sensors: at most 32"), "{err}");

    let mut scenario = sandbox();
    let points: Vec<[f32; 2]> = (0..20_000).map(|i| [(i % 100) as f32, 0.0]).collect();
    scenario["arena"]["floor"]["shapes"] =
        serde_json::json!([{ "kind": "line", "points": points, "width_cm": 2, "paint": { "color": "black" } }]);
    let err = parse_scenario("floor.json", &scenario.to_string()).unwrap_err().to_string();
    assert!(err.contains("arena.floor.shapes[0].points") && err.contains("20000 points"), "{err}");
}

#[test]
fn a_byte_order_mark_at_the_start_is_accepted() {
    let text = format!("\u{feff}{}", sandbox());
    assert!(parse_scenario("windows.json", &text).is_ok());
}

/// Issue 20: single heavy instructions (a list of a million numbers, twenty times between robot calls) are few
/// steps, so the steps budget does not see them; the run's total time backstop stops such a program (here set to
/// 1 s to keep the test short; 30 s by default) with a message that says what to change.
#[test]
fn a_program_of_heavy_single_instructions_is_stopped_by_the_runs_time_backstop() {
    use std::collections::BTreeMap;
    let program = "while True:\n    for k in range(20):\n        x = [0] * 1000000\n    light(0)\n";
    let text = sim_core::builtin::SCENARIOS.iter().find(|(n, _, _)| *n == "line-oval").unwrap().2;
    let scenario = parse_scenario("line-oval.json", text).unwrap();
    let programs = BTreeMap::from([(
        "robot".to_owned(),
        sim_core::Program::Python { file_name: "heavy.py".into(), source: program.into() },
    )]);
    let limits = sim_core::brain::PythonLimits {
        total_wall_backstop: std::time::Duration::from_secs(1),
        ..sim_core::brain::PythonLimits::default()
    };
    let mut world = sim_core::World::with_limits(scenario, programs, limits.clone()).unwrap();
    world.run_to_end();
    let outcome = world.outcome();
    let error = outcome.errors.first().expect("the program is stopped");
    assert_eq!(error.code, sim_core::events::ErrorCode::ComputingTime, "{error:?}");
    assert!(error.message.contains("a list of a million numbers"), "{}", error.message);
    // Where the clock stops it depends on the machine: `replay verify` says so instead of calling it an edit.
    let replay = sim_core::replay::Replay::from_world(&world);
    let check = replay.verify_with_limits("heavy.json", limits).unwrap();
    assert!(check.stopped_by_clock, "{check:?}");
}
