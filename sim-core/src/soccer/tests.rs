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

pub(super) fn calls(world: &World) -> Vec<RefereeCall> {
    world
        .events()
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Referee(call) => Some(call.clone()),
            _ => None,
        })
        .collect()
}

pub(super) fn calls_of(world: &World, rule: RefereeRule) -> Vec<RefereeCall> {
    calls(world).into_iter().filter(|c| c.kind == rule).collect()
}

fn score(world: &World) -> (u64, u64) {
    let s = world.score();
    (s["yellow"].as_u64().unwrap(), s["blue"].as_u64().unwrap())
}

/// The index of `slot` in the scenario (yellow1, yellow2, blue1, blue2 in soccer-2v2).
pub(super) fn index(world: &World, slot: &str) -> usize {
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
fn no_goal_while_a_teammate_of_the_scorer_is_out_of_bounds_on_the_field() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let yellow2 = index(&world, "yellow2");
    // yellow2 touches the north wall at the moment the ball goes in: it is out of bounds and still on the field.
    world.place_robot_for_test(yellow2, -60.0, 91.0 - 10.5, EAST);
    world.place_ball_for_test(113.5, 0.0);
    world.step();
    assert_eq!(score(&world), (0, 0));
    let disallowed = calls_of(&world, RefereeRule::GoalDisallowed);
    assert_eq!(disallowed.len(), 1);
    assert_eq!(disallowed[0].slot.as_deref(), Some("yellow2"));
}

#[test]
fn a_goal_counts_while_a_teammate_serves_its_minute_off_the_field() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let yellow2 = index(&world, "yellow2");
    world.place_robot_for_test(yellow2, -60.0, 91.0 - 10.5, EAST); // touching the north wall
    world.step();
    assert_eq!(calls_of(&world, RefereeRule::OutOfBounds).len(), 1);
    world.place_ball_for_test(113.5, 0.0);
    world.step();
    assert_eq!(score(&world), (1, 0), "the team plays one short; its goals count");
    assert!(calls_of(&world, RefereeRule::GoalDisallowed).is_empty());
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
    let (yellow1, blue2) = (index(&world, "yellow1"), index(&world, "blue2"));
    world.place_robot_for_test(blue2, 40.0, 60.0, WEST); // the goalie out of the way (touching it is pushed out)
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
    // In its own penalty area, moving to and fro (so it makes progress) with its centre inside.
    let step = |world: &mut World, k: u32| {
        world.place_robot_for_test(blue2, 100.0, if k.is_multiple_of(2) { -5.0 } else { 5.0 }, WEST);
        world.step();
    };
    for k in 0..1490 {
        step(&mut world, k);
    }
    assert!(calls_of(&world, RefereeRule::PenaltyAreaStay).is_empty(), "not before 15 s");
    for k in 0..20 {
        step(&mut world, k);
    }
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

/// "The final game score will be trimmed so that there is at most 10-goal difference": play goes on after the
/// tenth goal, and the result says what was scored and what counts.
#[test]
fn the_final_score_is_trimmed_to_a_ten_goal_difference_and_play_goes_on() {
    let mut world = idle_world(scenario("soccer-2v2"), None, Some(2.0));
    world.referee_for_test().unwrap().state.goals = [11, 0];
    world.place_ball_for_test(113.5, 0.0);
    world.step();
    assert!(!world.is_finished(), "a 12-goal difference does not end the match");
    assert_eq!(score(&world), (10, 0));
    assert_eq!(world.score()["scored"], serde_json::json!({ "yellow": 12, "blue": 0 }));
    while !world.is_finished() {
        world.step();
    }
    let full_time = calls_of(&world, RefereeRule::FullTime);
    assert!(full_time[0].explanation.contains("trimmed to a 10-goal difference: yellow 10, blue 0"), "{full_time:?}");
}

/// "Before a kick-off, all damaged or out-of-bounds robots are allowed to return to the playing field
/// immediately": a robot sent off 2 s before a goal is back at the kick-off, its minute not served.
#[test]
fn a_kick_off_brings_back_robots_still_serving_their_time() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let blue1 = index(&world, "blue1");
    world.place_robot_for_test(blue1, 30.0, 91.0 - 10.5, WEST); // touching the north wall
    world.step();
    assert_eq!(calls_of(&world, RefereeRule::OutOfBounds).len(), 1);
    for _ in 0..200 {
        world.step();
    }
    assert!(world.robot_position_for_test(blue1).y < -91.0, "off the field");
    world.place_ball_for_test(113.5, 0.0); // yellow scores; blue kicks off
    world.step();
    let kickoff = calls_of(&world, RefereeRule::Kickoff).pop().unwrap();
    assert_eq!(kickoff.team.as_deref(), Some("blue"));
    let at = world.robot_position_for_test(blue1);
    assert!((at.x - 50.0).abs() < 0.5 && at.y.abs() < 0.5, "at its kick-off position: {at:?}");
}

/// "Even if repaired, the robot must remain off the field for at least one minute or until the next kick-off is
/// due": a damaged robot comes back after its minute without waiting for a kick-off, on a free neutral spot.
#[test]
fn a_damaged_robot_comes_back_after_a_minute_without_a_kick_off() {
    let mut world = idle_world(scenario("soccer-1v1"), None, None);
    for _ in 0..1501 {
        world.step();
    }
    assert_eq!(calls_of(&world, RefereeRule::Damaged).len(), 2, "both idle robots");
    assert!(calls_of(&world, RefereeRule::Damaged)[0].explanation.contains("60 s or until the next kick-off"));
    for _ in 0..6000 {
        world.step();
    }
    assert_eq!(calls_of(&world, RefereeRule::BackInPlay).len(), 2, "{:?}", calls(&world));
    assert_eq!(calls_of(&world, RefereeRule::Kickoff).len(), 1, "no kick-off meanwhile");
}

fn crashing(slots: &[&str]) -> BTreeMap<String, Program> {
    slots
        .iter()
        .map(|slot| {
            let crash = Program::Python { file_name: "crash.py".to_owned(), source: "x = 1 / 0\n".to_owned() };
            ((*slot).to_owned(), crash)
        })
        .collect()
}

/// "If both robots from the same team are deemed damaged at kick-off, gameplay will be paused and the remaining
/// team will be awarded 1 goal for each elapsed 30 seconds that their opponent's robots remain damaged": no
/// goal spree from kick-offs into an empty half.
#[test]
fn a_team_whose_robots_are_all_damaged_at_kick_off_concedes_a_goal_every_30_s_with_play_paused() {
    let mut programs = crashing(&["blue1", "blue2"]);
    programs.insert("yellow1".to_owned(), Program::Builtin { name: "striker".to_owned() });
    programs.insert("yellow2".to_owned(), Program::Builtin { name: "goalie".to_owned() });
    let mut world = World::new(scenario("soccer-2v2"), programs).unwrap();
    for _ in 0..300 {
        world.step();
    }
    assert_eq!(calls_of(&world, RefereeRule::Damaged).len(), 2);
    // Yellow drives the ball in; blue cannot kick off: play pauses.
    let mut goals = 0;
    while !world.is_finished() && world.tick() < 100 * 120 {
        world.step();
        goals = score(&world).0;
    }
    let paused = calls_of(&world, RefereeRule::Kickoff);
    let pause = paused.iter().find(|c| c.explanation.contains("play is paused")).expect("a pause");
    assert_eq!(pause.team.as_deref(), Some("yellow"));
    let awarded: Vec<f64> = world
        .events()
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Referee(call) if call.kind == RefereeRule::Goal && call.explanation.contains("awarded") => {
                Some(e.t_secs)
            }
            _ => None,
        })
        .collect();
    assert!(!awarded.is_empty(), "{:?}", calls(&world));
    for pair in awarded.windows(2) {
        assert!((pair[1] - pair[0] - 30.0).abs() < 0.02, "a goal every 30 s: {awarded:?}");
    }
    assert!(goals <= 6, "no spree: {goals} goals in 2 minutes");
}

/// A drill with robots of one team only: their kick-offs are neutral, not the empty team's.
#[test]
fn a_team_with_no_robots_gets_a_neutral_kick_off() {
    let mut world = idle_world(scenario("soccer-empty-goal"), None, None);
    world.place_ball_for_test(113.5, 0.0); // yellow scores: blue, with no robot, would kick off
    world.step();
    let kickoffs = calls_of(&world, RefereeRule::Kickoff);
    assert!(kickoffs.iter().any(|k| k.team.is_none() && k.explanation.contains("neutral kick-off")), "{kickoffs:?}");
}

/// A robot coming back never lands on another one: a spot counts as free only with both radii and a margin
/// between them (robots 15 cm from a spot block it; the old rule let them).
#[test]
fn a_robot_coming_back_keeps_two_radii_and_a_margin_from_every_robot_and_the_ball() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let (yellow1, yellow2, blue1, blue2) =
        (index(&world, "yellow1"), index(&world, "yellow2"), index(&world, "blue1"), index(&world, "blue2"));
    world.place_robot_for_test(yellow1, 30.0, 91.0 - 10.5, WEST); // out of bounds
    world.step();
    let spots = world.scenario().arena.soccer.as_ref().unwrap().neutral_spots.clone();
    let corners: Vec<[f32; 2]> = spots.iter().copied().filter(|s| s[0] != 0.0 || s[1] != 0.0).collect();
    assert_eq!(corners.len(), 4);
    for (robot, spot) in [(yellow2, corners[0]), (blue1, corners[1]), (blue2, corners[2])] {
        world.place_robot_for_test(robot, spot[0] - spot[0].signum() * 15.0, spot[1], WEST);
    }
    world.place_ball_for_test(15.0, 0.0); // 15 cm from the centre spot
    world.referee_for_test().unwrap().state.off[yellow1].as_mut().unwrap().back_at_tick = world.tick() + 1;
    world.step();
    let back = calls_of(&world, RefereeRule::BackInPlay);
    assert_eq!(back.len(), 1, "{:?}", calls(&world));
    assert_eq!(back[0].at_cm, corners[3], "the only spot with room");
    let at = world.robot_position_for_test(yellow1);
    for other in [yellow2, blue1, blue2] {
        assert!(at.distance(world.robot_position_for_test(other)) >= 2.0 * 10.5 + 2.0 - 0.5);
    }
}

/// Timers start again at a kick-off: a robot 10 s in a penalty area before half time is not moved 5 s after it.
#[test]
fn the_penalty_area_timer_starts_again_at_a_kick_off() {
    let mut world = idle_world(scenario("soccer-2v2"), Some(SoccerRuleSet::Simulation), Some(10.0));
    let blue2 = index(&world, "blue2");
    world.place_robot_for_test(blue2, 100.0, 0.0, WEST);
    for _ in 0..1000 {
        world.step();
    }
    assert_eq!(calls_of(&world, RefereeRule::HalfTime).len(), 1);
    // Second half: blue defends the west goal; put blue2 in that penalty area for 6 s.
    world.place_robot_for_test(blue2, -100.0, 0.0, EAST);
    for _ in 0..600 {
        world.step();
    }
    assert!(calls_of(&world, RefereeRule::PenaltyAreaStay).is_empty(), "{:?}", calls(&world));
}

/// A kick that reaches the ball from a few cm away is a touch: the kicker, not the robot that touched it before,
/// is the one that sent it out.
#[test]
fn a_kick_from_a_few_cm_away_counts_as_a_touch() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let yellow1 = index(&world, "yellow1");
    world.place_robot_for_test(yellow1, 0.0, 40.0, EAST);
    world.step();
    world.referee_for_test().unwrap().state.last_touch = Some(index(&world, "blue1"));
    // The ball 2 cm in front of the robot's front (within the kicker's reach, beyond the 1 cm touch), then a kick.
    let front = world.robot_front_cm_for_test(yellow1);
    world.place_ball_for_test(front + 3.7 + 2.0, 40.0);
    world.request_kick_for_test(yellow1);
    world.step();
    assert_eq!(world.referee_for_test().unwrap().state.last_touch, Some(yellow1));
}

/// "No robots are allowed to be fully inside the penalty area": its own too, so a goalie keeps part of itself out.
#[test]
fn fully_inside_its_own_penalty_area_is_out_of_bounds() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let yellow2 = index(&world, "yellow2");
    world.step();
    assert!(calls_of(&world, RefereeRule::OutOfBounds).is_empty(), "the goalie's start is partly outside");
    world.place_robot_for_test(yellow2, -97.0, 0.0, EAST);
    world.step();
    let out = calls_of(&world, RefereeRule::OutOfBounds);
    assert_eq!(out.len(), 1);
    assert!(out[0].explanation.contains("its own penalty area"), "{out:?}");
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

/// "A wedge (10 cm base, ~2 cm rise) at the walls rolls the ball back": a ball left against the side wall does not
/// stay there (it stayed, and lack of progress was called there again and again).
#[test]
fn the_wedge_at_the_wall_rolls_a_resting_ball_back_into_play() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    world.place_ball_for_test(20.0, 91.0 - 3.8);
    for _ in 0..100 {
        world.step();
    }
    let ball = world.ball_position_for_test();
    assert!(ball.y < 91.0 - 10.0, "rolled off the wedge: {ball:?}");
    // Not across a goal's mouth: there is no wedge inside the goal.
    let marks = world.scenario().arena.soccer.clone().unwrap();
    assert_eq!(marks.wedge_push([121.5, 91.0], [115.0, 0.0]), [0.0, 0.0]);
    assert!(marks.wedge_push([121.5, 91.0], [115.0, 50.0])[0] < 0.0);
}

#[test]
fn a_robot_pushed_against_the_wall_by_an_opponent_is_pushed_out_not_out_of_bounds() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let (yellow1, blue1) = (index(&world, "yellow1"), index(&world, "blue1"));
    // blue1 touches the north wall with yellow1 pressed against it from the south.
    world.place_robot_for_test(blue1, 20.0, 91.0 - 10.5, WEST);
    world.place_robot_for_test(yellow1, 20.0, 91.0 - 10.5 - 21.2, EAST);
    world.place_ball_for_test(-64.5, -40.0);
    world.step();
    let pushed = calls_of(&world, RefereeRule::PushedOut);
    assert_eq!(pushed.len(), 1, "{:?}", calls(&world));
    assert_eq!(pushed[0].slot.as_deref(), Some("blue1"));
    assert!(calls_of(&world, RefereeRule::OutOfBounds).is_empty());
    // Still pressed a moment later: no second call, still in play.
    world.step();
    assert_eq!(calls_of(&world, RefereeRule::PushedOut).len(), 1);
    assert!(world.robot_position_for_test(blue1).y < 91.0, "still on the field");
    // The opponent goes; blue1 has 2 s to drive clear, then a robot still at the wall is out of bounds.
    world.place_robot_for_test(yellow1, -30.0, 0.0, EAST);
    for _ in 0..150 {
        world.step();
        world.place_robot_for_test(blue1, 20.0, 91.0 - 10.5, WEST);
    }
    assert!(calls_of(&world, RefereeRule::OutOfBounds).is_empty(), "within the grace");
    for _ in 0..100 {
        world.step();
        world.place_robot_for_test(blue1, 20.0, 91.0 - 10.5, WEST);
    }
    let out = calls_of(&world, RefereeRule::OutOfBounds);
    assert_eq!(out.len(), 1, "{:?}", calls(&world));
    assert_eq!(out[0].slot.as_deref(), Some("blue1"));
}

#[test]
fn an_opponent_pushing_through_the_ball_pushes_out_too() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let (yellow1, blue1) = (index(&world, "yellow1"), index(&world, "blue1"));
    world.place_robot_for_test(blue1, 20.0, 91.0 - 10.5, WEST);
    world.place_ball_for_test(20.0, 91.0 - 21.0 - 3.7);
    world.place_robot_for_test(yellow1, 20.0, 91.0 - 21.0 - 7.4 - 10.5, EAST);
    world.step();
    assert_eq!(calls_of(&world, RefereeRule::PushedOut).len(), 1, "{:?}", calls(&world));
    assert!(calls_of(&world, RefereeRule::OutOfBounds).is_empty());
}

#[test]
fn a_teammate_touching_does_not_make_it_pushed_out() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let (blue1, blue2) = (index(&world, "blue1"), index(&world, "blue2"));
    world.place_robot_for_test(blue1, 20.0, 91.0 - 10.5, WEST);
    world.place_robot_for_test(blue2, 20.0, 91.0 - 10.5 - 21.2, WEST);
    world.step();
    assert!(calls_of(&world, RefereeRule::PushedOut).is_empty());
    assert_eq!(calls_of(&world, RefereeRule::OutOfBounds).len(), 1);
}

#[test]
fn two_attackers_partly_in_the_opponents_penalty_area_are_multiple_defence_too() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let (yellow1, yellow2, blue2) = (index(&world, "yellow1"), index(&world, "yellow2"), index(&world, "blue2"));
    world.place_robot_for_test(blue2, 40.0, 60.0, WEST); // the goalie out of the way
    // Yellow attacks the east goal; its area runs from x 84.5. Both partly inside, yellow2 further from the ball.
    world.place_robot_for_test(yellow1, 84.5, 20.0, EAST);
    world.place_robot_for_test(yellow2, 84.5, -25.0, EAST);
    world.place_ball_for_test(98.0, 20.0);
    world.step();
    let calls = calls_of(&world, RefereeRule::MultipleDefence);
    assert_eq!(calls.len(), 1, "{:?}", self::calls(&world));
    assert_eq!(calls[0].slot.as_deref(), Some("yellow2"));
    assert!(calls[0].explanation.contains("the opponents' penalty area"), "{}", calls[0].explanation);
}

#[test]
fn pushing_is_resolved_before_multiple_defence_in_the_same_moment() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let (yellow1, blue1, blue2) = (index(&world, "yellow1"), index(&world, "blue1"), index(&world, "blue2"));
    world.place_robot_for_test(blue2, 100.0, 0.0, WEST);
    world.place_robot_for_test(blue1, 95.0, -35.0, WEST);
    world.place_robot_for_test(yellow1, 100.0 - 21.2, 0.0, EAST);
    world.place_ball_for_test(100.0 - 10.6, 10.5);
    world.step();
    let order: Vec<RefereeRule> = calls(&world)
        .into_iter()
        .map(|c| c.kind)
        .filter(|k| matches!(k, RefereeRule::Pushing | RefereeRule::MultipleDefence))
        .collect();
    assert_eq!(order, [RefereeRule::Pushing, RefereeRule::MultipleDefence]);
}

#[test]
fn a_ball_pushed_by_a_robot_that_went_out_of_bounds_scores_no_goal() {
    let mut world = idle_world(scenario("soccer-2v2"), None, None);
    let (yellow1, blue2) = (index(&world, "yellow1"), index(&world, "blue2"));
    world.place_robot_for_test(blue2, 40.0, 60.0, WEST);
    // yellow1 plays the ball, then goes fully into the opponents' area (out of bounds) ...
    world.place_robot_for_test(yellow1, 80.0, 0.0, EAST);
    world.place_ball_for_test(80.0 + 10.5 + 3.7 + 0.2, 0.0);
    world.step();
    world.place_robot_for_test(yellow1, 97.0, 0.0, EAST);
    world.place_ball_for_test(104.0, 20.0);
    world.step();
    assert_eq!(calls_of(&world, RefereeRule::OutOfBounds).len(), 1);
    // ... and the ball it pushed rolls in.
    world.place_ball_for_test(113.5, 0.0);
    world.step();
    assert_eq!(score(&world), (0, 0));
    assert_eq!(calls_of(&world, RefereeRule::GoalDisallowed).len(), 1);
}
