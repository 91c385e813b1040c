//! The physical things on a Rescue Line course, each in a constructed
//! situation: a ramp reads on the tilt sensor and slows a climb (plain DC
//! motors stall on it when driven gently, and run faster down it), an obstacle
//! brick stops a robot, victims start where the seed puts them, and a victim
//! carried in the gripper and dropped on the green evacuation point is rescued
//! and multiplies the score.

#![allow(clippy::unwrap_used)]

mod common;

use common::{printed, python, run};
use sim_core::Scenario;
use sim_core::data::scenario::{BallKind, BallPlacement};
use sim_core::events::{EventKind, RescueRule};

/// A built-in Rescue Line scenario with its robot moved to `(x, y)` facing `heading_deg`, for `secs` seconds.
fn placed(name: &str, x: f32, y: f32, heading_deg: f32, secs: f32) -> Scenario {
    let mut scenario = common::scenario(name, secs);
    let robot = &mut scenario.robots[0];
    (robot.x_cm, robot.y_cm, robot.heading_deg) = (x, y, heading_deg);
    scenario
}

// The ramp of `rescue-obstacles-and-ramps` is tile (4, 1): centre (60, 0), rising toward the south (the line
// runs down the map there).

#[test]
fn the_tilt_sensor_reads_a_ramp_by_the_way_the_robot_faces() {
    let program = "print(tilt())\n";
    let up = run(placed("rescue-obstacles-and-ramps", 60.0, 0.0, 180.0, 0.5), python(program));
    let down = run(placed("rescue-obstacles-and-ramps", 60.0, 0.0, 0.0, 0.5), python(program));
    let level = run(placed("rescue-obstacles-and-ramps", -60.0, 30.0, 0.0, 0.5), python(program));
    assert_eq!(printed(&up), ["20.0"], "facing up the 20° ramp");
    assert_eq!(printed(&down), ["-20.0"]);
    assert_eq!(printed(&level), ["0.0"], "the start tile is level");
}

// Its ramp back down is tile (1, 2): centre (-30, -30); the line runs west there, so driving on (heading 90°) is
// downhill.
#[test]
fn a_ramp_down_tilts_the_other_way() {
    let program = "print(tilt())\n";
    let on = run(placed("rescue-obstacles-and-ramps", -30.0, -30.0, 90.0, 0.5), python(program));
    let back = run(placed("rescue-obstacles-and-ramps", -30.0, -30.0, -90.0, 0.5), python(program));
    assert_eq!(printed(&on), ["-20.0"], "driving on down the ramp");
    assert_eq!(printed(&back), ["20.0"], "facing back up it");
}

/// `rescue-obstacles-and-ramps` with its ramp up (tile (4, 1)) at another steepness, as a course file says it.
fn ramp_course(slope: &str) -> String {
    include_str!("../../assets/courses/rescue-obstacles-and-ramps.json")
        .replace(r#""turns": 1, "ramp": true }"#, &format!(r#""turns": 1, "ramp": true{slope} }}"#))
}

#[test]
fn a_course_sets_a_ramp_steepness_and_a_wrong_one_is_named() {
    let course = sim_core::data::parse_course("steep.json", &ramp_course(r#", "ramp_slope_deg": 25"#)).unwrap();
    // `on_course` puts the robot on the start tile and gives the course's time limit: move it back onto the ramp.
    let mut scenario = common::scenario("rescue-obstacles-and-ramps", 0.5).on_course(&course).unwrap();
    let robot = &mut scenario.robots[0];
    (robot.x_cm, robot.y_cm, robot.heading_deg) = (60.0, 0.0, 180.0);
    scenario.duration_secs = 0.5;
    assert_eq!(printed(&run(scenario, python("print(tilt())\n"))), ["25.0"], "facing up a 25° ramp");
    for (bad, expected) in
        [(r#", "ramp_slope_deg": 40"#, "tiles[5].ramp_slope_deg"), (r#", "ramp_slope_deg": -5"#, "from 5 to 25")]
    {
        let error = sim_core::data::parse_course("steep.json", &ramp_course(bad)).unwrap_err().to_string();
        assert!(error.contains(expected), "{bad}: {error}");
    }
    let flat_with_slope = include_str!("../../assets/courses/rescue-obstacles-and-ramps.json").replace(
        r#""tile": "tile-0", "checkpoint": true }"#,
        r#""tile": "tile-0", "checkpoint": true, "ramp_slope_deg": 10 }"#,
    );
    let error = sim_core::data::parse_course("steep.json", &flat_with_slope).unwrap_err().to_string();
    assert!(error.contains("ramp_slope_deg but no ramp"), "{error}");
}

/// A course file asking for a hundred million bricks on one tile made the simulator try to build them all (the
/// grader of a course hand-in ran out of memory): a tile holds a few, and more is refused by name.
#[test]
fn a_tile_with_more_bricks_or_bumps_than_fit_is_refused_by_name() {
    let course = include_str!("../../assets/courses/rescue-obstacles-and-ramps.json");
    assert!(course.contains(r#""obstacles": 1"#));
    for (count, fits) in [("4", true), ("5", false), ("100000000", false)] {
        let many = course.replacen(r#""obstacles": 1"#, &format!(r#""obstacles": {count}"#), 1);
        match sim_core::data::parse_course("bricks.json", &many) {
            Ok(_) => assert!(fits, "{count} bricks on a tile were taken"),
            Err(error) => {
                assert!(!fits, "{count} bricks refused: {error}");
                assert!(error.to_string().contains(".obstacles") && error.to_string().contains("at most 4"), "{error}");
            }
        }
    }
    let bumps = course.replacen(r#""obstacles": 1"#, r#""speed_bumps": 9"#, 1);
    let error = sim_core::data::parse_course("bumps.json", &bumps).unwrap_err().to_string();
    assert!(error.contains(".speed_bumps") && error.contains("9 speed bumps"), "{error}");
}

/// The rules keep checkpoints free of elements: a brick on one made the course unfair for every robot (a robot put
/// back after a lack of progress starts against the brick), and the course editor took it.
#[test]
fn a_checkpoint_with_a_brick_bump_or_ramp_on_it_is_refused_by_name() {
    let course = include_str!("../../assets/courses/rescue-first-line.json");
    let checkpoint = r#""turns": 1, "checkpoint": true }"#;
    assert!(course.contains(checkpoint));
    for element in [r#""obstacles": 1"#, r#""speed_bumps": 1"#, r#""ramp": true"#] {
        let with = course.replace(checkpoint, &format!(r#""turns": 1, "checkpoint": true, {element} }}"#));
        let error = sim_core::data::parse_course("cp.json", &with).unwrap_err().to_string();
        assert!(error.contains("tiles[4].checkpoint") && error.contains("free of elements"), "{element}: {error}");
    }
    assert!(sim_core::data::parse_course("cp.json", course).is_ok(), "a plain checkpoint is fine");
}

#[test]
fn climbing_the_ramp_is_slower_than_driving_on_the_level() {
    let program = "motors(50, 50)\nwait(600)\nstop()\n";
    // Both start 10 cm before the middle of a tile and drive 0.6 s along the line.
    let climb = run(placed("rescue-obstacles-and-ramps", 60.0, 10.0, 180.0, 1.0), python(program));
    let flat = run(placed("rescue-obstacles-and-ramps", -70.0, 30.0, -90.0, 1.0), python(program));
    let climbed = 10.0 - climb.robots[0].y_cm;
    let driven = flat.robots[0].x_cm + 70.0;
    assert!(driven > 9.0, "on the level it drives about 11 cm: {driven}");
    assert!(climbed < driven * 0.9 && climbed > driven * 0.6, "uphill {climbed} cm vs level {driven} cm");
}

// `rescue-ramps` (kit dc-rescue, plain DC motors): its 25° ramp up is tile (2, 0), x 0…30 at y 30, rising east
// (heading −90°); its ramp down is tile (2, 2), x 0…30 at y −30, falling west (heading 90°).

/// How far the robot drives in 0.5 s at `power` from `(x, y)` facing `heading_deg` on `rescue-ramps`.
fn driven_cm(kit: &str, x: f32, y: f32, heading_deg: f32, power: i32) -> f32 {
    let mut scenario = placed("rescue-ramps", x, y, heading_deg, 0.5);
    scenario.robots[0].kit = sim_core::data::scenario::KitRef::Named(kit.to_owned());
    let outcome = run(scenario, python(&format!("motors({power}, {power})\nwait(1000)\n")));
    let robot = &outcome.robots[0];
    ((robot.x_cm - x).powi(2) + (robot.y_cm - y).powi(2)).sqrt()
}

#[test]
fn plain_dc_motors_stall_on_a_climb_when_driven_gently_and_run_faster_downhill() {
    // dc-rescue: 1 kg, stall push 16 N, so a 25° climb takes 9.81 × sin 25° ÷ 16 ≈ 26 % of the top speed off.
    let level = driven_cm("dc-rescue", -55.0, 30.0, -90.0, 25);
    let gentle_climb = driven_cm("dc-rescue", 2.0, 30.0, -90.0, 25);
    let hard_climb = driven_cm("dc-rescue", 2.0, 30.0, -90.0, 75);
    let descent = driven_cm("dc-rescue", 28.0, -30.0, 90.0, 25);
    assert!(level > 4.0, "on the level, 25 % drives about 5 cm in 0.5 s: {level}");
    assert!(gentle_climb < 0.5, "25 % stalls on the 25° ramp: {gentle_climb} cm");
    assert!(hard_climb > 7.0 && hard_climb < 12.0, "75 % climbs at about half the top speed: {hard_climb} cm");
    assert!(descent > level * 1.7, "downhill the slope pushes: {descent} cm vs {level} cm on the level");
    // LEGO's speed-controlled motors hold their speed: the same 25 % climbs.
    let lego_climb = driven_cm("lego-rescue", 2.0, 30.0, -90.0, 25);
    assert!(lego_climb > level * 0.6, "lego-rescue climbs at 25 %: {lego_climb} cm");
}

#[test]
fn a_frozen_tilt_sensor_reads_level_floor_on_a_ramp() {
    let on_ramp = placed("rescue-ramps", 15.0, 30.0, -90.0, 0.1);
    assert_eq!(printed(&run(on_ramp.clone(), python("print(tilt())\n"))), ["25.0"]);
    let mut frozen = on_ramp;
    frozen.robots[0].frozen_sensors = vec![sim_core::data::scenario::FrozenSensor::Tilt];
    assert_eq!(printed(&run(frozen, python("print(tilt())\n"))), ["0.0"]);
}

#[test]
fn a_kit_with_a_stall_push_out_of_range_is_refused_by_name() {
    let kit = include_str!("../../assets/robots/dc-rescue.json");
    for bad in ["0", "-16", "1e9"] {
        let text = kit.replace(r#""stall_push_n": 16"#, &format!(r#""stall_push_n": {bad}"#));
        assert_ne!(text, kit, "the kit file has the field");
        let error = sim_core::data::parse_kit("weak.json", &text).unwrap_err().to_string();
        assert!(error.contains("drive.stall_push_n"), "{bad}: {error}");
    }
    let text = kit.replace(r#""stall_push_n": 16"#, r#""stall_push_n": "strong""#);
    assert!(sim_core::data::parse_kit("weak.json", &text).is_err(), "a word is no force");
}

#[test]
fn an_obstacle_brick_stops_a_robot_that_drives_into_it() {
    // The brick of tile (2, 0) stands on the line at (0, 30); the robot starts 20 cm before it.
    let outcome = run(
        placed("rescue-obstacles-and-ramps", -20.0, 30.0, -90.0, 3.0),
        python("motors(60, 60)\nwait(2500)\nprint(touch(0), distance(0))\n"),
    );
    let robot = &outcome.robots[0];
    assert!(robot.x_cm < -5.0 + 1.0, "the 18 cm robot stops at the 10 cm brick's face: x = {}", robot.x_cm);
    let text = printed(&outcome).join("");
    assert!(text.starts_with("True"), "the bumper feels the brick: {text}");
}

#[test]
fn victims_start_in_the_zone_where_the_seed_puts_them() {
    let course = sim_core::builtin::course("rescue-zone").unwrap();
    let one = sim_core::rescue::zone::victim_placements(&course, 1);
    let world = sim_core::World::new(common::scenario("rescue-zone", 1.0), python("stop()\n")).unwrap();
    let balls = world.ball_views();
    assert_eq!(balls.len(), 3, "two live and one dead victim");
    for (ball, placement) in balls.iter().zip(&one) {
        assert_eq!((ball.0.x, ball.0.y), (placement.x_cm, placement.y_cm));
    }
    let mut other_seed = common::scenario("rescue-zone", 1.0);
    other_seed.seed = 7;
    let other = sim_core::World::new(other_seed, python("stop()\n")).unwrap();
    assert_ne!(other.ball_views()[0].0.x, balls[0].0.x);
}

/// `rescue-zone` with one live victim right in front of the robot, which stands in the zone below the green
/// evacuation point (the triangle in the north-west corner, corner (-45, 30)).
fn victim_in_front(program: &str) -> sim_core::Outcome {
    let mut scenario = placed("rescue-zone", -25.0, -5.0, 0.0, 3.0);
    scenario.balls = vec![BallPlacement {
        x_cm: -25.0,
        y_cm: 7.0,
        diameter_cm: 4.5,
        mass_g: 60.0,
        kind: BallKind::Live,
        velocity_cm_per_s: [0.0, 0.0],
    }];
    run(scenario, python(program))
}

#[test]
fn a_victim_carried_to_the_green_point_and_released_is_rescued() {
    let outcome = victim_in_front(
        "print(grab())\nwait(50)\nprint(holding())\nmotors(50, 50)\nwait(800)\nstop()\nwait(200)\nprint(release())\n\
         wait(200)\nprint(holding())\n",
    );
    assert_eq!(printed(&outcome), ["True", "live", "True", "None"], "{:?}", outcome.errors);
    let rescued: Vec<_> = outcome
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Rescue(call) if call.kind == RescueRule::VictimRescued => Some(call.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(rescued.len(), 1, "{:#?}", outcome.events);
    assert!(rescued[0].explanation.contains("green evacuation point"), "{}", rescued[0].explanation);
    assert_eq!(outcome.score["victims"]["rescued"], 1);
    assert_eq!(outcome.score["multiplier"], 1.4);
}

#[test]
fn a_victim_pushed_nowhere_near_a_point_is_not_rescued_and_grab_needs_a_gripper() {
    // In the middle of the zone, facing the judges' side: the victim is pushed south, far from both points.
    let mut scenario = placed("rescue-zone", 0.0, 15.0, 180.0, 3.0);
    scenario.balls = vec![BallPlacement {
        x_cm: 0.0,
        y_cm: 3.0,
        diameter_cm: 4.5,
        mass_g: 60.0,
        kind: BallKind::Live,
        velocity_cm_per_s: [0.0, 0.0],
    }];
    let world_pushed = {
        let mut world = sim_core::World::new(scenario, python("motors(30, 30)\nwait(300)\nstop()\n")).unwrap();
        world.run_to_end();
        world
    };
    let pushed = world_pushed.outcome();
    assert_eq!(pushed.score["victims"]["rescued"], 0);
    assert!(world_pushed.ball_views()[0].0.y < 0.0, "the victim was pushed: {:?}", world_pushed.ball_views());
    // lego-small has no gripper: a clear message, the run goes on without the program.
    let mut scenario = common::scenario("rescue-first-line", 1.0);
    scenario.robots[0].kit = sim_core::data::scenario::KitRef::Named("lego-small".to_owned());
    let outcome = run(scenario, python("grab()\n"));
    let error = outcome.errors.first().unwrap();
    assert!(error.message.contains("no gripper"), "{}", error.message);
}
