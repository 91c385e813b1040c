//! The `simulation` rule set against rcj-soccersim's referee (`referee/referee.py`): each test builds the situation
//! its code judges and expects its call. (Its own unit tests are mirrored in `path_progress.rs` and
//! `area_timer.rs`.)

#![allow(clippy::unwrap_used, clippy::float_cmp)]

use std::collections::BTreeMap;

use crate::brain::Program;
use crate::data::scenario::{Scoring, SoccerRuleSet};
use crate::events::RefereeRule;
use crate::{Scenario, World};

use super::tests::{calls, calls_of, index};

fn simulation_world(name: &str, seed: u64) -> World {
    let mut scenario: Scenario = crate::builtin::scenario(name).unwrap().unwrap();
    scenario.seed = seed;
    if let Scoring::Soccer { rules, .. } = &mut scenario.scoring {
        *rules = SoccerRuleSet::Simulation;
    }
    let programs: BTreeMap<String, Program> =
        scenario.robots.iter().map(|r| (r.slot.clone(), Program::Builtin { name: "idle".to_owned() })).collect();
    World::new(scenario, programs).unwrap()
}

fn world(seed: u64) -> World {
    simulation_world("soccer-2v2", seed)
}

const EAST: f32 = -90.0;
const WEST: f32 = 90.0;

/// Steps `ticks` times, each after `before` (which places things by hand).
fn run(world: &mut World, ticks: u32, mut before: impl FnMut(&mut World, u32)) {
    for k in 0..ticks {
        before(world, k);
        world.step();
    }
}

#[test]
fn no_out_of_bounds_multiple_defence_or_pushing_in_the_simulation_league() {
    let mut w = world(1);
    let (yellow1, blue1, blue2) = (index(&w, "yellow1"), index(&w, "blue1"), index(&w, "blue2"));
    // Touching a wall, fully in a penalty area, two defenders in one area, an attacker pushing one at the ball.
    w.place_robot_for_test(yellow1, -30.0, 91.0 - 10.5, EAST);
    w.place_robot_for_test(blue2, 100.0, 0.0, WEST);
    w.place_robot_for_test(blue1, 97.0, -30.0, WEST);
    w.step();
    let kinds: Vec<RefereeRule> = calls(&w).into_iter().map(|c| c.kind).collect();
    for rule in [RefereeRule::OutOfBounds, RefereeRule::MultipleDefence, RefereeRule::Pushing, RefereeRule::Damaged] {
        assert!(!kinds.contains(&rule), "{rule:?} in {kinds:?}");
    }
}

#[test]
fn a_ball_shuffled_to_and_fro_makes_progress_but_one_that_stays_put_does_not() {
    // rcj-soccersim: the ball's path over 10 s must be 0.5 m. Shuffled 3 cm each way every tick, it never leaves a
    // 5 cm circle (the real-robot rules would call lack of progress) but travels metres.
    let mut shuffled = world(1);
    run(&mut shuffled, 1200, |w, k| w.place_ball_for_test(-64.5 + if k.is_multiple_of(2) { 1.5 } else { -1.5 }, 40.0));
    assert!(calls_of(&shuffled, RefereeRule::LackOfProgress).is_empty());

    let mut still = world(1);
    run(&mut still, 1100, |_, _| {});
    let calls = calls_of(&still, RefereeRule::LackOfProgress);
    let ball_calls: Vec<_> = calls.iter().filter(|c| c.slot.is_none()).collect();
    assert_eq!(ball_calls.len(), 1, "{calls:?}");
    assert!(ball_calls[0].explanation.contains("less than 50 cm in 10 s"), "{}", ball_calls[0].explanation);
}

#[test]
fn a_robot_without_progress_is_moved_to_a_neutral_spot_and_plays_on() {
    let mut w = world(1);
    let yellow1 = index(&w, "yellow1");
    // 15 s sampled every 32 ms: 469 samples, a little over 15 s.
    run(&mut w, 1490, |_, _| {});
    assert!(calls_of(&w, RefereeRule::LackOfProgress).iter().all(|c| c.slot.as_deref() != Some("yellow1")));
    run(&mut w, 30, |_, _| {});
    let moved: Vec<_> = calls_of(&w, RefereeRule::LackOfProgress)
        .into_iter()
        .filter(|c| c.slot.as_deref() == Some("yellow1"))
        .collect();
    assert_eq!(moved.len(), 1, "{:?}", calls(&w));
    assert!(calls_of(&w, RefereeRule::Damaged).is_empty(), "no damaged robots in the Simulation league");
    let p = w.robot_position_for_test(yellow1);
    let spots = &w.scenario().arena.soccer.as_ref().unwrap().neutral_spots;
    assert!(spots.iter().any(|s| (s[0] - p.x).abs() < 0.5 && (s[1] - p.y).abs() < 0.5), "on a neutral spot: {p:?}");
}

#[test]
fn lack_of_progress_draws_one_of_the_three_nearest_free_spots() {
    let mut chosen = std::collections::BTreeSet::new();
    for seed in 1..=12 {
        let mut w = world(seed);
        // Robots out of the way along the walls, the ball still at (30, 20): its three nearest spots are the
        // centre (36 cm) and the two east ones (40 and 69 cm); the west ones are 97 cm and more away.
        for (k, slot) in ["yellow1", "yellow2", "blue1", "blue2"].iter().enumerate() {
            let i = index(&w, slot);
            w.place_robot_for_test(i, -60.0 + 40.0 * k as f32, -91.0 + 12.0, EAST);
        }
        w.place_ball_for_test(30.0, 20.0);
        run(&mut w, 1100, |_, _| {});
        assert_eq!(calls_of(&w, RefereeRule::LackOfProgress).iter().filter(|c| c.slot.is_none()).count(), 1);
        let p = w.ball_position_for_test();
        chosen.insert((p.x.round() as i32, p.y.round() as i32));
    }
    let allowed = [(0, 0), (65, 40), (65, -40)];
    assert!(chosen.iter().all(|p| allowed.contains(p)), "only among the three nearest: {chosen:?}");
    assert!(chosen.len() >= 2, "a seeded choice, not always the nearest: {chosen:?}");
}

#[test]
fn three_seconds_pass_between_a_goal_and_the_kick_off() {
    let mut w = world(1);
    w.place_ball_for_test(113.5, 0.0);
    w.step();
    let goal_tick = w.tick();
    assert_eq!(calls_of(&w, RefereeRule::Goal).len(), 1);
    let kickoffs_before = calls_of(&w, RefereeRule::Kickoff).len();
    run(&mut w, 298, |_, _| {});
    assert_eq!(calls_of(&w, RefereeRule::Kickoff).len(), kickoffs_before, "still waiting after 2.98 s");
    assert_eq!(calls_of(&w, RefereeRule::Goal).len(), 1, "the ball in the goal is not a second goal");
    run(&mut w, 3, |_, _| {});
    assert_eq!(calls_of(&w, RefereeRule::Kickoff).len(), kickoffs_before + 1);
    assert!(w.tick() - goal_tick <= 301);
}

#[test]
fn the_first_kick_off_is_drawn_and_robots_start_near_their_positions() {
    let mut teams = std::collections::BTreeSet::new();
    let mut starts = std::collections::BTreeSet::new();
    for seed in 1..=16 {
        let w = world(seed);
        let kickoff = &calls_of(&w, RefereeRule::Kickoff)[0];
        teams.insert(kickoff.team.clone().unwrap());
        let yellow1 = index(&w, "yellow1");
        let home = &w.scenario().robots[yellow1];
        let p = w.robot_position_for_test(yellow1);
        assert!((p.x - home.x_cm).abs() <= 7.5 && (p.y - home.y_cm).abs() <= 7.5, "±7.5 cm: {p:?}");
        starts.insert(((p.x * 10.0) as i32, (p.y * 10.0) as i32));
    }
    assert_eq!(teams.len(), 2, "both teams kick off first on some seed");
    assert!(starts.len() > 8, "the start noise differs by seed");
    // The same seed, the same draw.
    let (a, b) = (world(5), world(5));
    assert_eq!(calls_of(&a, RefereeRule::Kickoff), calls_of(&b, RefereeRule::Kickoff));
}

#[test]
fn back_in_the_penalty_area_within_two_seconds_the_first_entry_time_stands() {
    let mut w = world(1);
    let blue2 = index(&w, "blue2");
    // In its area 10 s (moving, so it makes progress), out 1.5 s, back in: the call comes 15 s after the first entry.
    let place = |w: &mut World, k: u32, inside: bool| {
        let y = if k.is_multiple_of(2) { -5.0 } else { 5.0 };
        w.place_robot_for_test(blue2, if inside { 100.0 } else { 60.0 }, y, WEST);
    };
    run(&mut w, 1000, |w, k| place(w, k, true));
    run(&mut w, 150, |w, k| place(w, k, false));
    run(&mut w, 340, |w, k| place(w, k, true));
    assert!(calls_of(&w, RefereeRule::PenaltyAreaStay).is_empty(), "14.9 s since the first entry");
    run(&mut w, 20, |w, k| place(w, k, true));
    assert_eq!(calls_of(&w, RefereeRule::PenaltyAreaStay).len(), 1, "{:?}", calls(&w));

    // Out for longer than 2 s: the timer starts afresh.
    let mut w = world(1);
    let place = |w: &mut World, k: u32, inside: bool| {
        let y = if k.is_multiple_of(2) { -5.0 } else { 5.0 };
        w.place_robot_for_test(blue2, if inside { 100.0 } else { 60.0 }, y, WEST);
    };
    run(&mut w, 1000, |w, k| place(w, k, true));
    run(&mut w, 250, |w, k| place(w, k, false));
    run(&mut w, 1000, |w, k| place(w, k, true));
    assert!(calls_of(&w, RefereeRule::PenaltyAreaStay).is_empty(), "10 s since it came back");
}

#[test]
fn the_penalty_area_is_judged_on_the_robots_centre() {
    let mut w = world(1);
    let blue2 = index(&w, "blue2");
    // Part of the robot in the area, its centre 1 cm in front of the area's front line (84.5): never called.
    run(&mut w, 2000, |w, k| w.place_robot_for_test(blue2, 83.5, if k.is_multiple_of(2) { -5.0 } else { 5.0 }, WEST));
    assert!(calls_of(&w, RefereeRule::PenaltyAreaStay).is_empty());
}

/// The `soccer-sim` field's marks (rcj-soccersim's `x, y` in metres are `y, x` in cm here: its long axis is y).
fn sim_marks() -> crate::data::field::SoccerMarks {
    crate::builtin::field("soccer-sim").unwrap().marks()
}

#[test]
fn goals_where_rcj_soccersims_test_utils_find_them() {
    // test_is_in_yellow_goal / test_is_in_blue_goal, point by point (yellow's goal is west here, at -x).
    let marks = sim_marks();
    // Points in cm (x along the long axis), written from its metres: rcj's (x, y) is (y, x) here.
    let in_goal =
        |y_cm: f32, x_cm: f32| super::goal::centre_in_goal(&marks, crate::geometry::Vec2::new(x_cm, y_cm), -0.5);
    assert_eq!(in_goal(0.0, -80.0), Some(-1.0));
    assert_eq!(in_goal(0.0, 0.0), None);
    assert_eq!(in_goal(0.0, -74.5), None, "GOAL_YELLOW_Y_LIMIT itself is not in");
    assert_eq!(in_goal(20.0, -80.0), None, "GOAL_X_UPPER_LIMIT");
    assert_eq!(in_goal(-20.9, -80.0), None, "GOAL_X_LOWER_LIMIT");
    assert_eq!(in_goal(0.0, -84.9), None, "GOAL_YELLOW_BACK_WALL_Y_LIMIT");
    assert_eq!(in_goal(0.0, 80.0), Some(1.0));
    assert_eq!(in_goal(0.0, 74.5), None);
    assert_eq!(in_goal(20.0, 80.0), None);
    assert_eq!(in_goal(0.0, 84.9), None);
}

#[test]
fn penalty_areas_where_rcj_soccersims_checker_finds_them() {
    // test_is_in_yellow_penalty / test_is_in_blue_penalty: YELLOW_PENALTY_AREA = (-0.59, -0.35, 0.35).
    let marks = sim_marks();
    let inside = |side: f32, y_cm: f32, x_cm: f32| {
        super::penalty_stay::centre_in_area(&marks, side, crate::geometry::Vec2::new(x_cm, y_cm))
    };
    assert!(!inside(-1.0, 0.0, 0.0));
    assert!(!inside(-1.0, 35.0, -59.0), "the corner itself is outside");
    assert!(inside(-1.0, 34.9, -59.1));
    assert!(!inside(1.0, 0.0, 0.0));
    assert!(!inside(1.0, 35.0, 59.0));
    assert!(inside(1.0, 34.9, 59.1));
}

#[test]
fn the_soccer_sim_scenario_is_rcj_soccersims_three_a_side_with_its_kick_off() {
    let w = simulation_world("soccer-sim", 3);
    assert_eq!(w.scenario().robots.len(), 6);
    let kickoff = &calls_of(&w, RefereeRule::Kickoff)[0];
    let team = kickoff.team.clone().unwrap();
    // "Always kickoff with the third robot": 10 cm from the centre spot on its own side.
    let third = index(&w, &format!("{team}3"));
    let p = w.robot_position_for_test(third);
    let own = if team == "yellow" { -1.0 } else { 1.0 };
    assert!((p.x - own * 10.0).abs() < 0.01 && p.y.abs() < 0.01, "{p:?}");
    let spots = &w.scenario().arena.soccer.as_ref().unwrap().neutral_spots;
    assert_eq!(spots.len(), 7, "rcj-soccersim's seven neutral spots");
}
