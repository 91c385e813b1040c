//! One test per rule, each on a constructed situation: robots and ball placed by
//! hand on a real soccer scenario with idle robots, then one or more ticks.

#![allow(clippy::unwrap_used, clippy::float_cmp)]

use std::collections::BTreeMap;

use crate::brain::Program;
use crate::data::scenario::{Scoring, SoccerRuleSet};
use crate::events::{EventKind, RefereeCall, RefereeRule};
use crate::{Scenario, World};

fn scenario(name: &str) -> Scenario {
    crate::builtin::scenario(name).unwrap().unwrap()
}

/// `name` with every robot idle, optionally with other rules or a shorter half.
fn idle_world(mut scenario: Scenario, rules: Option<SoccerRuleSet>, half_secs: Option<f32>) -> World {
    if let Scoring::Soccer { rules: r, half_secs: h, .. } = &mut scenario.scoring {
        *r = rules.unwrap_or(*r);
        *h = half_secs.unwrap_or(*h);
    }
    let programs: BTreeMap<String, Program> =
        scenario.robots.iter().map(|r| (r.slot.clone(), Program::Builtin { name: "idle".to_owned() })).collect();
    World::new(scenario, programs).unwrap()
}

fn calls(world: &World) -> Vec<RefereeCall> {
    world
        .events()
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Referee(call) => Some(call.clone()),
            _ => None,
        })
        .collect()
}

fn calls_of(world: &World, rule: RefereeRule) -> Vec<RefereeCall> {
    calls(world).into_iter().filter(|c| c.kind == rule).collect()
}

fn score(world: &World) -> (u64, u64) {
    let s = world.score();
    (s["yellow"].as_u64().unwrap(), s["blue"].as_u64().unwrap())
}

/// The index of `slot` in the scenario (yellow1, yellow2, blue1, blue2 in soccer-2v2).
fn index(world: &World, slot: &str) -> usize {
    world.scenario().robots.iter().position(|r| r.slot == slot).unwrap()
}

const EAST: f32 = -90.0;
const WEST: f32 = 90.0;

#[test]
fn kickoff_places_everyone_and_calibrates_compasses_to_the_attacked_goal() {
    let world = idle_world(scenario("soccer-2v2"), None, None);
    let kickoffs = calls_of(&world, RefereeRule::Kickoff);
    assert_eq!(kickoffs.len(), 1);
    assert_eq!(kickoffs[0].team.as_deref(), Some("yellow"));
    assert_eq!(world.ball_position_for_test().length(), 0.0);
    let yellow1 = index(&world, "yellow1");
    let blue1 = index(&world, "blue1");
    // Both face the goal they attack at kick-off, so both compasses read 0.
    assert!(world.heading_for_test(yellow1).abs() < 0.1);
    assert!(world.heading_for_test(blue1).abs() < 0.1);
    // Nobody starts inside the centre circle.
    for i in 0..4 {
        assert!(world.robot_position_for_test(i).length() > 30.0);
    }
}

#[test]
fn a_goal_counts_for_the_attacking_team_and_the_other_team_kicks_off() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    // East goal: goal line at 109.5, back wall at 116.9; the ball (r 3.7) touching it.
    world.place_ball_for_test(113.5, 5.0);
    world.step();
    assert_eq!(score(&world), (1, 0));
    let goals = calls_of(&world, RefereeRule::Goal);
    assert_eq!(goals.len(), 1);
    assert_eq!(goals[0].team.as_deref(), Some("yellow"));
    assert!(goals[0].explanation.contains("east (blue) goal"), "{}", goals[0].explanation);
    let kickoffs = calls_of(&world, RefereeRule::Kickoff);
    assert_eq!(kickoffs.last().unwrap().team.as_deref(), Some("blue"), "the team scored against kicks off");
    assert!(world.ball_position_for_test().length() < 0.5, "ball back on the centre spot");
}

#[test]
fn a_ball_in_the_goal_mouth_is_not_yet_a_goal() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    world.place_ball_for_test(108.0, 0.0);
    world.step();
    assert_eq!(score(&world), (0, 0));
}

#[test]
fn an_own_goal_counts_for_the_other_team_and_says_so() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let blue2 = index(&world, "blue2");
    // blue2 touches the ball in front of its own goal ...
    world.place_robot_for_test(blue2, 90.0, 0.0, WEST);
    world.place_ball_for_test(90.0 + 10.5 + 3.7 + 0.2, 0.0);
    world.step();
    // ... and then it is in the goal.
    world.place_ball_for_test(113.5, 0.0);
    world.step();
    assert_eq!(score(&world), (1, 0));
    let goal = &calls_of(&world, RefereeRule::Goal)[0];
    assert!(goal.explanation.contains("own goal by blue2"), "{}", goal.explanation);
}

#[test]
fn no_goal_while_a_teammate_of_the_scorer_is_out_of_bounds() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let yellow2 = index(&world, "yellow2");
    world.place_robot_for_test(yellow2, -60.0, 91.0 - 10.5, EAST); // touching the north wall
    world.step();
    assert_eq!(calls_of(&world, RefereeRule::OutOfBounds).len(), 1);
    world.place_ball_for_test(113.5, 0.0);
    world.step();
    assert_eq!(score(&world), (0, 0));
    let disallowed = calls_of(&world, RefereeRule::GoalDisallowed);
    assert_eq!(disallowed.len(), 1);
    assert_eq!(disallowed[0].slot.as_deref(), Some("yellow2"));
}

#[test]
fn half_time_swaps_sides_and_blue_kicks_off_then_full_time_ends_the_match() {
    let mut world = idle_world(scenario("soccer-2v2"), None, Some(2.0));
    let yellow1 = index(&world, "yellow1");
    let start = world.robot_position_for_test(yellow1);
    for _ in 0..200 {
        world.step();
    }
    assert_eq!(calls_of(&world, RefereeRule::HalfTime).len(), 1);
    assert_eq!(calls_of(&world, RefereeRule::Kickoff).last().unwrap().team.as_deref(), Some("blue"));
    let now = world.robot_position_for_test(yellow1);
    assert!((now.x + start.x).abs() < 0.5 && (now.y + start.y).abs() < 0.5, "mirrored: {start:?} → {now:?}");
    // Yellow now attacks west, and faces it: its compass still reads 0.
    assert!(world.heading_for_test(yellow1).abs() < 0.1);
    // A goal in the east goal now counts for blue.
    world.place_ball_for_test(113.5, 0.0);
    world.step();
    assert_eq!(score(&world), (0, 1));
    while !world.is_finished() {
        world.step();
    }
    assert_eq!(world.tick(), 400, "two halves of 2 s");
    assert_eq!(calls_of(&world, RefereeRule::FullTime).len(), 1);
}

#[test]
fn touching_the_wall_is_out_of_bounds_for_a_minute_then_back_on_the_furthest_free_spot() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let yellow1 = index(&world, "yellow1");
    world.place_robot_for_test(yellow1, -30.0, -91.0 + 10.5 + 0.2, EAST);
    world.place_ball_for_test(-64.5, 40.0); // on a neutral spot (NW)
    world.step();
    let out = calls_of(&world, RefereeRule::OutOfBounds);
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].slot.as_deref(), Some("yellow1"));
    assert!(world.robot_position_for_test(yellow1).y < -91.0, "waits beside the field");
    for _ in 0..6000 {
        world.step();
    }
    let back = calls_of(&world, RefereeRule::BackInPlay);
    let back = back.iter().find(|c| c.slot.as_deref() == Some("yellow1")).unwrap();
    // The ball moved to a neutral spot meanwhile (lack of progress) — either way, yellow1 returns on a
    // neutral spot far from the ball, facing its own (west) goal.
    let spot = crate::geometry::Vec2::new(back.at_cm[0], back.at_cm[1]);
    assert!(world.scenario().arena.soccer.as_ref().unwrap().neutral_spots.contains(&back.at_cm));
    assert!(spot.distance(world.robot_position_for_test(yellow1)) < 1.0);
    assert!((world.heading_for_test(yellow1).abs() - 180.0).abs() < 0.5, "faces its own goal");
}

#[test]
fn fully_inside_the_opponents_penalty_area_is_out_of_bounds_partly_is_not() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let yellow1 = index(&world, "yellow1");
    // East penalty area: x from 84.5 to 109.5, y ±40. Partly inside first.
    world.place_robot_for_test(yellow1, 84.5 + 5.0, 0.0, EAST);
    world.step();
    assert!(calls_of(&world, RefereeRule::OutOfBounds).is_empty());
    world.place_robot_for_test(yellow1, 97.0, 0.0, EAST);
    world.step();
    assert_eq!(calls_of(&world, RefereeRule::OutOfBounds).len(), 1);
}

#[test]
fn entry_rules_let_robots_touch_the_wall() {
    let mut world = idle_world(scenario("soccer-1v1"), None, None);
    let yellow1 = index(&world, "yellow1");
    let half_y = world.scenario().arena.height_cm / 2.0;
    world.place_robot_for_test(yellow1, -30.0, half_y - 10.5, EAST);
    world.step();
    assert!(calls_of(&world, RefereeRule::OutOfBounds).is_empty());
}

#[test]
fn multiple_defence_moves_the_defender_further_from_the_ball() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let (blue1, blue2) = (index(&world, "blue1"), index(&world, "blue2"));
    world.place_robot_for_test(blue1, 88.0, 25.0, WEST);
    world.place_robot_for_test(blue2, 100.0, -20.0, WEST);
    world.place_ball_for_test(70.0, 25.0);
    world.step();
    let calls = calls_of(&world, RefereeRule::MultipleDefence);
    assert_eq!(calls.len(), 1);
    assert_eq!(calls[0].slot.as_deref(), Some("blue2"), "blue2 is further from the ball");
    let p = world.robot_position_for_test(blue2);
    assert!(
        world
            .scenario()
            .arena
            .soccer
            .as_ref()
            .unwrap()
            .neutral_spots
            .iter()
            .any(|s| (s[0] - p.x).abs() < 0.5 && (s[1] - p.y).abs() < 0.5)
    );
}

#[test]
fn pushing_a_defender_in_its_penalty_area_at_the_ball_sends_the_ball_away() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let (yellow1, blue2) = (index(&world, "yellow1"), index(&world, "blue2"));
    // blue2 defends the east goal at (100, 0); yellow1 pushes it from the west with the ball beside them.
    world.place_robot_for_test(blue2, 100.0, 0.0, WEST);
    world.place_robot_for_test(yellow1, 100.0 - 21.2, 0.0, EAST);
    world.place_ball_for_test(100.0 - 10.6, 10.5);
    world.step();
    let calls = calls_of(&world, RefereeRule::Pushing);
    assert_eq!(calls.len(), 1, "{:?}", self::calls(&world));
    assert_eq!(calls[0].slot.as_deref(), Some("yellow1"));
    assert!(world.ball_position_for_test().x < 0.0, "the furthest free spot is on the other half");
}

#[test]
fn touching_an_opponent_outside_the_penalty_areas_is_no_foul() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let (yellow1, blue1) = (index(&world, "yellow1"), index(&world, "blue1"));
    world.place_robot_for_test(blue1, 20.0, 40.0, WEST);
    world.place_robot_for_test(yellow1, 20.0 - 21.2, 40.0, EAST);
    world.place_ball_for_test(20.0 - 10.6, 40.0 - 10.5);
    world.step();
    assert!(calls_of(&world, RefereeRule::Pushing).is_empty());
}

#[test]
fn simulation_rules_move_a_robot_that_stays_in_a_penalty_area_for_15_s() {
    let mut world = idle_world(scenario("soccer-2v2"), Some(SoccerRuleSet::Simulation), None);
    let blue2 = index(&world, "blue2");
    world.place_robot_for_test(blue2, 100.0, 0.0, WEST); // in its own penalty area
    for _ in 0..1499 {
        world.step();
    }
    assert!(calls_of(&world, RefereeRule::PenaltyAreaStay).is_empty(), "not before 15 s");
    world.step();
    world.step();
    let calls = calls_of(&world, RefereeRule::PenaltyAreaStay);
    assert_eq!(calls.first().and_then(|c| c.slot.as_deref()), Some("blue2"), "{calls:?}");
    let lightweight = idle_world(scenario("soccer-2v2"), None, None);
    assert!(calls_of(&lightweight, RefereeRule::PenaltyAreaStay).is_empty());
}

#[test]
fn lack_of_progress_moves_the_ball_to_the_nearest_free_neutral_spot() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    world.place_ball_for_test(50.0, 45.0);
    for _ in 0..999 {
        world.step();
    }
    assert!(calls_of(&world, RefereeRule::LackOfProgress).is_empty(), "not before 10 s");
    world.step();
    world.step();
    assert_eq!(calls_of(&world, RefereeRule::LackOfProgress).len(), 1);
    let ball = world.ball_position_for_test();
    assert!((ball.x - 64.5).abs() < 0.5 && (ball.y - 40.0).abs() < 0.5, "nearest spot is (64.5, 40): {ball:?}");
}

#[test]
fn a_crashed_program_makes_its_robot_damaged() {
    let mut scenario = scenario("soccer-2v2");
    scenario.scoring = Scoring::Soccer { rules: SoccerRuleSet::Lightweight2v2, half_secs: 600.0, drill: false };
    let mut programs: BTreeMap<String, Program> = BTreeMap::new();
    programs.insert(
        "yellow1".to_owned(),
        Program::Python { file_name: "crash.py".to_owned(), source: "drive(0, 50, 0)\nx = 1 / 0\n".to_owned() },
    );
    let mut world = World::new(scenario, programs).unwrap();
    world.step();
    world.step();
    let damaged = calls_of(&world, RefereeRule::Damaged);
    assert_eq!(damaged.len(), 1, "{:?}", calls(&world));
    assert_eq!(damaged[0].slot.as_deref(), Some("yellow1"));
    assert!(damaged[0].explanation.contains("program stopped with an error"));
}

#[test]
fn a_robot_that_never_moves_is_called_damaged_after_15_s() {
    let mut world = idle_world(scenario("soccer-1v1"), None, None);
    for _ in 0..1499 {
        world.step();
    }
    assert!(calls_of(&world, RefereeRule::Damaged).is_empty());
    world.step();
    world.step();
    assert_eq!(calls_of(&world, RefereeRule::Damaged).len(), 2, "both idle robots");
}

#[test]
fn the_match_ends_when_the_goal_difference_reaches_ten() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    world.referee_for_test().unwrap().state.goals = [9, 0];
    world.place_ball_for_test(113.5, 0.0);
    world.step();
    assert_eq!(score(&world), (10, 0));
    assert!(world.is_finished());
    assert!(calls_of(&world, RefereeRule::FullTime)[0].explanation.contains("goal difference reached 10"));
}

#[test]
fn calls_are_events_with_the_rule_as_their_kind() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    world.place_ball_for_test(113.5, 0.0);
    world.step();
    let json = serde_json::to_value(world.events()).unwrap();
    let goal = json.as_array().unwrap().iter().find(|e| e["kind"] == "goal").unwrap();
    assert_eq!(goal["team"], "yellow");
    assert!(goal["t_secs"].as_f64().unwrap() > 0.0);
    assert!(goal["at_cm"].is_array() && goal["explanation"].is_string());
}

#[test]
fn a_ball_that_hits_the_wall_too_hard_leaves_the_field_and_its_kicker_is_damaged() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let yellow1 = index(&world, "yellow1");
    world.referee_for_test().unwrap().state.last_touch = Some(yellow1);
    // North wall at y = 79 + 12 = 91; the ball (r 3.7) 10 cm from it, flying at it at 400 cm/s.
    world.place_ball_for_test(10.0, 77.3);
    world.push_ball_for_test(0.0, 400.0);
    for _ in 0..5 {
        world.step();
    }
    let out = calls_of(&world, RefereeRule::BallOut);
    assert_eq!(out.len(), 1, "{:?}", calls(&world));
    assert_eq!(out[0].slot.as_deref(), Some("yellow1"));
    assert!(out[0].explanation.contains("flew over it"), "{}", out[0].explanation);
    let damaged = calls_of(&world, RefereeRule::Damaged);
    assert_eq!(damaged.len(), 1);
    assert_eq!(damaged[0].slot.as_deref(), Some("yellow1"));
    assert!(!world.robot_in_play_for_test(yellow1));
    // The free neutral spot nearest to where it left (about (10, 87)): (64.5, 40), 72 cm away (the centre is 87).
    let ball = world.ball_position_for_test();
    assert!((ball.x - 64.5).abs() < 0.5 && (ball.y - 40.0).abs() < 0.5, "{ball:?}");
}

#[test]
fn a_ball_that_bounces_off_the_wall_gently_stays_in_play() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    world.place_ball_for_test(10.0, 77.3);
    world.push_ball_for_test(0.0, 200.0);
    for _ in 0..20 {
        world.step();
    }
    assert!(calls_of(&world, RefereeRule::BallOut).is_empty(), "{:?}", calls(&world));
    assert!(world.ball_position_for_test().y < 87.3, "it bounced back");
}
