//! Sensor and actuator behaviour in constructed situations.

#![allow(clippy::unwrap_used)]

mod common;

use common::{printed, python, run, scenario};
use sim_core::data::scenario::BallPlacement;

fn number(line: &str) -> f64 {
    line.trim().parse().unwrap()
}

#[test]
fn a_light_sensor_over_the_line_reads_dark_and_off_it_reads_bright() {
    // line-oval's robot starts with its two floor sensors straddling the line's edges;
    // move it so sensor 0 is right over the line's centre, then off it.
    let mut s = scenario("line-oval", 0.05);
    s.robots[0].y_cm = -36.5; // sensor 0 sits 1.5 cm left (north) of the centre
    let over = run(s.clone(), python("print(light(0))\nprint(color(0))\n"));
    assert!(number(&printed(&over)[0]) < 15.0, "{:?}", printed(&over));
    assert_eq!(printed(&over)[1], "black");
    s.robots[0].y_cm = -20.0;
    let off = run(s, python("print(light(0))\nprint(color(0))\n"));
    assert!(number(&printed(&off)[0]) > 80.0);
    assert_eq!(printed(&off)[1], "white");
}

#[test]
fn half_on_the_edge_reads_in_between() {
    let mut s = scenario("line-oval", 0.05);
    s.robots[0].y_cm = -35.0 - 1.5; // sensor 0 on the line's northern edge (y = -34)
    s.robots[0].y_cm += 1.0;
    let outcome = run(s, python("print(light(0))\n"));
    let value = number(&printed(&outcome)[0]);
    assert!((20.0..80.0).contains(&value), "edge reading {value}");
}

#[test]
fn driving_at_50_percent_for_2_s_moves_about_40_cm() {
    // lego-small: 40 cm/s at 100 %, 200 cm/s² acceleration: 0.1 s to reach 20 cm/s.
    let outcome = run(scenario("sandbox", 3.0), python("motors(50, 50)\nwait(2000)\nstop()\n"));
    let robot = &outcome.robots[0];
    assert!((37.0..41.0).contains(&robot.y_cm), "moved to y = {}", robot.y_cm);
    assert!(robot.x_cm.abs() < 0.5 && robot.heading_deg.abs() < 0.5);
}

#[test]
fn wait_500_takes_500_ms_of_robot_time() {
    let outcome = run(scenario("sandbox", 1.0), python("a = time()\nwait(500)\nb = time()\nprint(b - a)\n"));
    // time() itself costs 1 ms, so the difference is the wait plus one call.
    assert_eq!(printed(&outcome), vec!["501"]);
    assert!((outcome.console[0].t_secs - 0.502).abs() < 1e-9);
}

#[test]
fn every_api_call_costs_one_millisecond() {
    let outcome = run(scenario("sandbox", 1.0), python("light()\nlight()\nlight()\nprint(time())\n"));
    assert_eq!(printed(&outcome), vec!["3"]);
}

#[test]
fn turning_left_makes_the_compass_and_gyro_go_positive() {
    let program = "motors(-30, 30)\nwait(500)\nprint(gyro())\nwait(500)\nprint(heading())\n";
    let outcome = run(scenario("sandbox", 1.5), python(program));
    let lines = printed(&outcome);
    assert!(number(&lines[0]) > 30.0, "gyro {}", lines[0]);
    assert!(number(&lines[1]) > 30.0, "heading {}", lines[1]);
}

#[test]
fn the_distance_sensor_sees_the_wall_and_touch_feels_it() {
    // sandbox is 200 × 200 cm; the robot faces north from the centre, sensor 8 cm ahead.
    let program = "print(distance())\nprint(touch())\nmotors(60, 60)\nwait(4000)\nprint(touch())\nprint(distance())\n";
    let outcome = run(scenario("sandbox", 5.0), python(program));
    let lines = printed(&outcome);
    assert!((number(&lines[0]) - 92.0).abs() < 0.5, "distance {}", lines[0]);
    assert_eq!(lines[1], "False");
    assert_eq!(lines[2], "True");
    assert!(number(&lines[3]) < 1.0);
}

#[test]
fn encoders_count_wheel_degrees() {
    // 20 cm at 5.6 cm wheels is 20 / (π · 5.6) · 360 ≈ 409°.
    let outcome =
        run(scenario("sandbox", 2.0), python("motors(50, 50)\nwait(1000)\nprint(encoder(0))\nprint(encoder(1))\n"));
    let lines = printed(&outcome);
    let left = number(&lines[0]);
    assert!((380.0..420.0).contains(&left), "encoder {left}");
    assert_eq!(lines[0], lines[1]);
}

fn soccer_sandbox() -> sim_core::Scenario {
    let mut s = scenario("sandbox", 2.0);
    s.robots[0].kit = sim_core::data::scenario::KitRef::Named("omni-soccer".to_owned());
    s.balls.push(BallPlacement {
        x_cm: -40.0,
        y_cm: 0.0,
        diameter_cm: 7.4,
        mass_g: 80.0,
        kind: Default::default(),
        velocity_cm_per_s: [0.0, 0.0],
    });
    s
}

#[test]
fn the_ir_seeker_points_at_the_ball() {
    // The robot faces north; the ball is 40 cm to the west, i.e. to its left.
    let outcome = run(soccer_sandbox(), python("print(ball())\n"));
    let text = &printed(&outcome)[0];
    let inner = text.trim_matches(|c| c == '(' || c == ')');
    let (direction, strength) = inner.split_once(", ").unwrap();
    assert!((number(direction) - 90.0).abs() < 1.0, "{text}");
    assert!((30..=90).contains(&(number(strength) as i64)), "{text}");
}

#[test]
fn the_ir_receiver_counts_fewer_of_the_balls_stepped_pulses_the_further_it_is() {
    // Seeker range 300 cm: all 20 pulses within 37.5 cm, 16 within 75, 12 within 150, the 8 bright ones beyond.
    for (robot_x, ball_x, pulses) in [(0.0, -30.0, 20), (0.0, -60.0, 16), (0.0, -90.0, 12), (80.0, -90.0, 8)] {
        let mut s = soccer_sandbox();
        s.robots[0].x_cm = robot_x;
        s.balls[0].x_cm = ball_x;
        let outcome = run(s, python("print(ball_pulses())\n"));
        assert_eq!(printed(&outcome)[0], pulses.to_string(), "ball {} cm away", robot_x - ball_x);
    }
}

#[test]
fn omni_robots_drive_sideways_and_kick() {
    let mut s = soccer_sandbox();
    s.balls[0].x_cm = -16.0; // just left of the robot (radius 10.5 cm)
    let program = "drive(90, 0, 0)\nfor i in range(9):\n    drive(0, 0, 20)\n    wait(100)\nstop()\nwait(300)\nkick()\nwait(200)\nprint(ball())\n";
    let outcome = run(s, python(program));
    assert!(outcome.errors.is_empty(), "{:?}", outcome.errors);
    assert!(outcome.events.iter().any(|e| matches!(e.kind, sim_core::events::EventKind::Kick { .. })));
}

#[test]
fn a_differential_robot_cannot_drive_sideways() {
    let outcome = run(scenario("sandbox", 0.5), python("drive(90, 50)\n"));
    assert!(outcome.errors[0].message.contains("can only drive straight"), "{:?}", outcome.errors);
}

#[test]
fn sensor_noise_is_seeded_and_off_means_exact() {
    let program = "for i in range(5):\n    print(distance())\n";
    let exact = run(scenario("sandbox", 0.1), python(program));
    assert!(printed(&exact).iter().all(|l| l == &printed(&exact)[0]));
    let mut noisy = scenario("sandbox", 0.1);
    noisy.sensor_noise.distance_cm = 3.0;
    let a = run(noisy.clone(), python(program));
    let b = run(noisy, python(program));
    assert_eq!(printed(&a), printed(&b));
    assert!(printed(&a).iter().any(|l| l != &printed(&a)[0]));
}

#[test]
fn led_and_sound_become_events() {
    let outcome = run(scenario("sandbox", 0.1), python("led('green')\nsound(440, 200)\nled('off')\n"));
    let kinds: Vec<String> =
        outcome.events.iter().map(|e| serde_json::to_value(e).unwrap()["kind"].as_str().unwrap().to_owned()).collect();
    assert_eq!(kinds, ["led", "sound", "led", "program_finished"]);
}

#[test]
fn time_sleep_is_robot_time_too() {
    let outcome = run(
        scenario("sandbox", 1.0),
        python("import time as clock\nclock.sleep(0.25)\nprint(clock.time() > 0)\nprint(time())\n"),
    );
    assert_eq!(printed(&outcome), vec!["True", "250"]);
}

#[test]
fn docs_robot_api_lists_every_function_and_nothing_else() {
    let doc = include_str!("../../docs/robot-api.md");
    for function in sim_core::api::FUNCTIONS {
        assert!(
            doc.contains(&format!("### {}\n`{}`", function.name, function.signature)),
            "docs/robot-api.md lacks {}",
            function.signature
        );
    }
    let documented = doc.lines().filter(|l| l.starts_with("### ")).count();
    assert_eq!(
        documented,
        sim_core::api::FUNCTIONS.len(),
        "docs/robot-api.md documents functions the API does not have"
    );
    assert!(
        doc.contains(sim_core::brain::dance_moves::MOVES_PY),
        "docs/robot-api.md shows the dance moves' code as it is"
    );
}

#[test]
fn position_reads_where_the_robot_is_in_the_frame_of_the_goal_it_attacks() {
    // soccer-sim: yellow1 starts at (-30, -30) ±7.5 cm and attacks east; blue1 at (30, 30) ±7.5 attacks west, so it
    // reads itself mirrored: also about (-30, -30). Both print position() at once.
    let mut scenario = scenario("soccer-sim", 0.05);
    scenario.sensor_noise.distance_cm = 0.0;
    let program = "x, y = position()\nprint(round(x), round(y))\n";
    let programs: std::collections::BTreeMap<String, sim_core::Program> = ["yellow1", "blue1"]
        .iter()
        .map(|slot| {
            ((*slot).to_owned(), sim_core::Program::Python { file_name: "p.py".to_owned(), source: program.to_owned() })
        })
        .collect();
    let mut world = sim_core::World::new(scenario, programs).unwrap();
    world.run_to_end();
    let outcome = world.outcome();
    for line in &outcome.console {
        let [x, y]: [f64; 2] = line.text.split(' ').map(number).collect::<Vec<_>>().try_into().unwrap();
        assert!((x + 30.0).abs() <= 8.0 && (y + 30.0).abs() <= 8.0, "{}: {}", line.slot, line.text);
    }
    assert_eq!(outcome.console.len(), 2);
    // A robot without the sensor is told so.
    let outcome = run(scenario_named("sandbox"), python("print(position())\n"));
    let error = outcome.errors.first().map(|e| e.message.clone()).unwrap_or_default();
    assert!(error.contains("position"), "{error}");
}

fn scenario_named(name: &str) -> sim_core::Scenario {
    scenario(name, 1.0)
}

#[test]
fn on_a_soccer_field_only_the_boundary_and_the_penalty_areas_are_white() {
    // As the rules' field specification says: the centre circle and the neutral spots are thin black marker, and
    // there is no halfway line; a floor sensor seeing white is at the edge of the field or of a penalty area.
    let reading_at = |x: f32, y: f32| {
        let mut scenario = scenario("soccer-empty-goal", 0.02);
        let robot = &mut scenario.robots[0];
        (robot.x_cm, robot.y_cm, robot.heading_deg) = (x, y, -90.0);
        let program = sim_core::Program::Python {
            file_name: "test.py".to_owned(),
            source: "print(light(0), light(1), light(2), light(3))\n".to_owned(),
        };
        let outcome = run(scenario, std::collections::BTreeMap::from([("yellow1".to_owned(), program)]));
        printed(&outcome)[0].split(' ').map(|v| v.parse::<i64>().unwrap()).collect::<Vec<_>>()
    };
    // The robot's middle on the centre spot: its four sensors 9 cm away, two of them where a halfway line would be.
    assert!(reading_at(0.0, 0.0).iter().all(|&v| v < 40), "green all round: {:?}", reading_at(0.0, 0.0));
    // Its back sensor on the centre circle: a thin black line, a little darker than the green (the white line read 90).
    let on_circle = reading_at(39.0, 0.0)[2];
    assert!(on_circle <= 22, "the centre circle is black marker, no darker green than the floor: {on_circle}");
    // The front sensor on the boundary line (x = 108.5) and on a penalty area's front line (x = 84.5) reads white.
    assert!(reading_at(99.5, 60.0)[0] > 60, "the boundary is white");
    assert!(reading_at(75.5, 0.0)[0] > 60, "a penalty area's line is white");
}
