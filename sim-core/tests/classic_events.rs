//! The seed's classic events: RoboCupJunior 2000's soccer on a 150 × 75 cm greyscale mat with an IR ball.

#![allow(clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;

use common::{run, scenario};
use sim_core::Program;
use sim_core::floor::FloorMap;
use sim_core::geometry::Vec2;

#[test]
fn the_greyscale_mat_shades_evenly_from_white_at_the_yellow_goal_to_black_at_the_blue_goal() {
    let field = scenario("soccer-2000", 1.0).arena;
    assert_eq!((field.width_cm, field.height_cm), (170.0, 95.0), "150 × 75 cm and a 10 cm outer area for the goals");
    let floor = FloorMap::new(field.floor.clone());
    let light = |x: f32, y: f32| floor.paint_at(Vec2::new(x, y)).reflectance();
    assert!(light(-75.0, 0.0) > 93.0 && light(75.0, 0.0) < 7.0, "{} … {}", light(-75.0, 0.0), light(75.0, 0.0));
    // The reading says where along the field a robot is, to about 2 cm, anywhere across it.
    let mut previous = f32::INFINITY;
    for step in 0..75 {
        let x = -74.0 + step as f32 * 2.0;
        let at = light(x, 0.0);
        assert!(at < previous, "the shade darkens towards the blue goal ({x} cm: {at} after {previous})");
        previous = at;
        for y in [-36.0, 20.0, 36.0] {
            assert_eq!(light(x, y), at, "the same shade across the field at {x} cm");
        }
        let estimate = (95.0 - at) / 90.0 * 150.0 - 75.0;
        assert!((estimate - x).abs() <= 1.5, "at {x} cm the shade {at} says {estimate} cm");
    }
    // Inside the goals, the shade of their end; no lines, no marks.
    assert!(light(-78.0, 0.0) > 93.0 && light(78.0, 0.0) < 7.0);
    assert!(field.floor.shapes.iter().all(|s| matches!(s, sim_core::data::arena::FloorShape::Rect { .. })));
}

#[test]
fn a_classic_match_is_played_with_goals_and_no_out_of_bounds() {
    let outcome = run(
        scenario("soccer-2000", 300.0),
        BTreeMap::from([("yellow1".to_owned(), Program::Builtin { name: "greyscale".to_owned() })]),
    );
    assert!(outcome.errors.is_empty(), "{:?}", outcome.errors);
    let kinds: Vec<String> = outcome
        .events
        .iter()
        .filter_map(|e| serde_json::to_value(&e.kind).ok()?.get("kind")?.as_str().map(str::to_owned))
        .collect();
    assert!(kinds.iter().filter(|k| *k == "goal").count() >= 2, "{kinds:?}");
    for never in ["out_of_bounds", "multiple_defence", "pushing", "ball_out"] {
        assert!(!kinds.iter().any(|k| k == never), "the 2000 rules have no {never}: {kinds:?}");
    }
}

#[test]
fn a_student_robot_reads_the_mat_to_know_how_far_it_is_from_the_goals() {
    let source = "x = (95 - light(0)) / 90 * 150 - 75\nprint(round(x))\n";
    let mut scenario = scenario("soccer-2000", 0.5);
    scenario.robots.retain(|r| r.slot == "yellow1");
    let outcome = run(
        scenario,
        BTreeMap::from([(
            "yellow1".to_owned(),
            Program::Python { file_name: "where.py".to_owned(), source: source.to_owned() },
        )]),
    );
    // yellow1 starts 25 cm west of the centre.
    let printed: i64 = outcome.console[0].text.trim().parse().unwrap();
    assert!((printed + 25).abs() <= 2, "the mat says {printed} cm");
}

/// Runs `source` as yellow1 alone on `scenario_name` for a moment and returns what it printed.
fn printed_alone(scenario_name: &str, source: &str) -> Vec<String> {
    let mut scenario = scenario(scenario_name, 0.2);
    scenario.robots.retain(|r| r.slot == "yellow1");
    let outcome = run(
        scenario,
        BTreeMap::from([(
            "yellow1".to_owned(),
            Program::Python { file_name: "look.py".to_owned(), source: source.to_owned() },
        )]),
    );
    let mut lines = common::printed(&outcome);
    lines.extend(outcome.errors.iter().map(|e| format!("error: {}", e.message)));
    lines
}

#[test]
fn a_light_seeker_sees_the_glowing_ball_and_the_beacons_and_an_ir_seeker_does_not() {
    // yellow1 starts at (-30, 20) facing the blue goal (east), which it attacks.
    let lines = printed_alone(
        "soccer-japan-2001",
        "b = ball()\nprint(b is not None and abs(b[0]) < 40)\nblue = beacon('blue')\nyellow = beacon('yellow')\n\
         print(blue is not None and abs(blue[0]) < 20, yellow is not None and abs(yellow[0]) > 160)\n\
         print(blue[1] < yellow[1])\n",
    );
    assert_eq!(lines, ["True", "True True", "True"], "the far beacon is weaker");
    // The 2000 field's IR robots do not see a glowing ball; a light seeker has no IR pulses to count.
    let lines = printed_alone("soccer-japan-2001", "print(ball_pulses())\n");
    assert!(lines[0].contains("IR ball seeker"), "{lines:?}");
    let lines = printed_alone("soccer-2000", "print(ball() is not None)\nprint(beacon('blue'))\n");
    assert!(lines[0] == "True" && lines[1].contains("light seeker"), "{lines:?}");
}

#[test]
fn a_beacon_hidden_behind_a_robot_is_not_seen_and_a_wrong_colour_is_named() {
    let mut scenario = scenario("soccer-japan-2001", 0.2);
    // blue1 stands between yellow1 and the blue goal's beacon, on yellow1's line of sight.
    scenario.robots.retain(|r| r.slot == "yellow1" || r.slot == "blue1");
    scenario.robots[0].y_cm = 0.0;
    scenario.robots[1].x_cm = 40.0;
    scenario.robots[1].y_cm = 0.0;
    scenario.scoring = sim_core::data::scenario::Scoring::Free;
    let outcome = run(
        scenario,
        BTreeMap::from([
            (
                "yellow1".to_owned(),
                Program::Python {
                    file_name: "look.py".to_owned(),
                    source: "print(beacon('blue'))\nbeacon('red')\n".to_owned(),
                },
            ),
            ("blue1".to_owned(), Program::Builtin { name: "idle".to_owned() }),
        ]),
    );
    assert_eq!(common::printed(&outcome), ["None"]);
    let error = &outcome.errors[0];
    assert!(error.message.contains("\"yellow\" and \"blue\", not \"red\"") && error.line == Some(2), "{error:?}");
}

#[test]
fn the_classic_bots_play_a_whole_japan_2001_match() {
    let outcome = run(scenario("soccer-japan-2001", 300.0), BTreeMap::new());
    assert!(outcome.errors.is_empty(), "{:?}", outcome.errors);
    let goals = outcome
        .events
        .iter()
        .filter(|e| {
            matches!(&e.kind, sim_core::events::EventKind::Referee(call) if call.kind == sim_core::events::RefereeRule::Goal)
        })
        .count();
    assert!(goals >= 1, "{:?}", outcome.score);
}
