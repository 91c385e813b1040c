//! The inspection before kick-off measures the whole robot (chassis, wheels, sensors) against each league's
//! limits. Hostile kits — a sensor on a pole, wheels wider than the chassis, a kit a gram or a millimetre over —
//! are caught, and the referee refuses them by name.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use sim_core::data::kit::{BodyShape, Drive, RobotKit, SensorKind, SensorMount};
use sim_core::data::scenario::{KitRef, SoccerRuleSet};
use sim_core::soccer::{Measure, RuleParams, inspect_everywhere};
use sim_core::world::{World, WorldError};

fn kit(name: &str) -> RobotKit {
    sim_core::builtin::kit(name).expect("built-in kit")
}

fn lightweight() -> RuleParams {
    RuleParams::of(SoccerRuleSet::Lightweight2v2)
}

fn floor_sensor(x_cm: f32, y_cm: f32) -> SensorMount {
    SensorMount { kind: SensorKind::Floor { spot_radius_cm: 0.6 }, x_cm, y_cm, angle_deg: 0.0 }
}

#[test]
fn built_in_soccer_kits_pass_their_leagues() {
    assert!(lightweight().inspect(&kit("omni-soccer")).is_none());
    assert!(RuleParams::of(SoccerRuleSet::Open2v2).inspect(&kit("omni-open-camera")).is_none());
    // The chassis of a built-in kit holds all its wheels and sensors: the footprint is the chassis.
    for (name, _, _) in sim_core::builtin::KITS {
        let k = kit(name);
        assert!((k.footprint_diameter_cm() - k.body.enclosing_diameter_cm()).abs() < 1e-3, "{name}");
    }
}

#[test]
fn a_sensor_on_a_pole_counts_in_the_size() {
    // omni-soccer is a 21 cm disc; a floor sensor 6 cm past its front edge makes the robot about 24 cm long.
    let mut k = kit("omni-soccer");
    k.sensors.push(floor_sensor(16.5, 0.0));
    let checks = lightweight().inspection(&k);
    let size = checks.iter().find(|c| c.measure == Measure::Diameter).expect("a size check");
    assert!(!size.passes());
    // The smallest cylinder is not centred on the robot: it spans the disc's back to the sensor (27 cm / 2 + a bit).
    assert!(size.measured > 21.0 && size.measured < 27.5 && size.measured > 24.0, "{}", size.measured);
    let message = lightweight().inspect(&k).expect("refused");
    assert!(message.contains("omni-soccer") && message.contains("22 cm"), "{message}");
}

#[test]
fn a_sensor_just_inside_passes_and_one_just_outside_fails() {
    // A 15 cm disc with its wheels tucked in, and one floor sensor ahead of it.
    let mut k = kit("omni-soccer");
    k.body = BodyShape::Circle { diameter_cm: 15.0 };
    let Drive::Omni { base_radius_cm, .. } = &mut k.drive else { panic!("omni-soccer is omni") };
    *base_radius_cm = 5.0;
    k.sensors = vec![floor_sensor(14.4, 0.0)];
    // Back edge at -7.5, sensor at 14.4: a 21.9 cm cylinder.
    assert!(lightweight().inspect(&k).is_none(), "{:?}", lightweight().inspection(&k));
    k.sensors = vec![floor_sensor(14.6, 0.0)];
    assert!(lightweight().inspect(&k).is_some());
}

#[test]
fn wheels_wider_than_the_chassis_count_in_the_size() {
    let mut k = kit("lego-small");
    let Drive::Differential { track_width_cm, .. } = &mut k.drive else { panic!("lego-small is differential") };
    *track_width_cm = 30.0;
    let size = k.footprint_diameter_cm();
    assert!(size >= 30.0, "{size}");
    assert!(lightweight().inspect(&k).is_some());
}

#[test]
fn the_mass_limit_is_exact_to_the_gram() {
    let mut k = kit("omni-soccer");
    k.mass_g = 1400.0;
    assert!(lightweight().inspect(&k).is_none());
    k.mass_g = 1401.0;
    let message = lightweight().inspect(&k).expect("refused");
    assert!(message.contains("1401 g") && message.contains("1400 g"), "{message}");
}

#[test]
fn every_league_is_listed_and_the_simulation_league_has_no_limits() {
    let all = inspect_everywhere(&kit("fischer-large"));
    assert_eq!(all.len(), SoccerRuleSet::ALL.len());
    let by_rules: BTreeMap<&str, bool> = all.iter().map(|l| (l.rules.file_name(), l.passes())).collect();
    assert!(!by_rules["lightweight-2v2"], "a 32.8 cm robot is too big for Lightweight");
    assert!(by_rules["simulation"]);
    assert!(all.iter().find(|l| l.rules == SoccerRuleSet::Simulation).unwrap().checks.is_empty());
    for rules in SoccerRuleSet::ALL {
        let json = serde_json::to_value(rules).unwrap();
        assert_eq!(json.as_str(), Some(rules.file_name()));
    }
}

#[test]
fn the_referee_refuses_a_robot_whose_sensor_sticks_out() {
    let mut scenario = sim_core::builtin::scenario("soccer-1v1").unwrap().unwrap();
    let mut k = kit("omni-soccer");
    k.name = "pole-bot".into();
    k.sensors.push(floor_sensor(20.0, 0.0));
    scenario.robots[0].kit = KitRef::Inline(Box::new(k));
    let err = World::new(scenario, BTreeMap::new()).err().expect("refused at inspection");
    let WorldError::Inspection { message, .. } = &err else { panic!("not an inspection: {err}") };
    assert!(message.contains("pole-bot") && message.contains("sensors"), "{message}");
}

#[test]
fn every_problem_of_a_hostile_kit_file_is_named_by_its_field() {
    let mut kit: serde_json::Value =
        serde_json::from_str(sim_core::builtin::KITS.iter().find(|(n, _, _)| *n == "omni-soccer").unwrap().2).unwrap();
    kit["name"] = "   ".into();
    kit["description"] = "x".repeat(1001).into();
    // 1e39 does not fit an f32: it is read as infinity, which no range takes.
    kit["sensors"][0] = serde_json::json!({ "kind": "distance", "x_cm": 5.0, "angle_deg": 1e39, "range_cm": 100.0 });
    kit["drive"]["wheel_angles_deg"][1] = 720.into();
    kit["kicker"]["reload_ms"] = 4_000_000_000u32.into();
    let problems = sim_core::data::check_kit("evil.json", &kit.to_string()).expect_err("refused");
    let paths: Vec<&str> = problems.iter().map(|p| p.path()).collect();
    for field in ["name", "description", "sensors[0].angle_deg", "drive.wheel_angles_deg[1]", "kicker.reload_ms"] {
        assert!(paths.contains(&field), "{field} not named in {paths:?}");
    }
    // The shape being wrong (a word for a number) is one problem, naming its field, before any range is looked at.
    kit["mass_g"] = "heavy".into();
    let problems = sim_core::data::check_kit("evil.json", &kit.to_string()).expect_err("refused");
    assert_eq!(problems.len(), 1);
    assert_eq!(problems[0].path(), "mass_g");
    assert!(problems[0].to_string().contains("evil.json"));
}
