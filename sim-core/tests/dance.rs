//! Dance: the beat API follows the song's tempo, a routine that moves on the
//! beat scores higher beat sync than the same moves half a beat late, extra
//! robots join only when given a program, the judge ends the routine with the
//! music, and the examples dance on stage.

#![allow(clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;

use common::printed;
use sim_core::events::{DanceRule, EventKind};
use sim_core::{Program, Scenario, World};

fn stage(duration_secs: f32) -> Scenario {
    common::scenario("dance-stage", duration_secs)
}

fn py(source: &str) -> Program {
    Program::Python { file_name: "routine.py".to_owned(), source: source.to_owned() }
}

fn run(scenario: Scenario, programs: &[(&str, Program)]) -> sim_core::Outcome {
    let programs: BTreeMap<String, Program> = programs.iter().map(|(s, p)| ((*s).to_owned(), p.clone())).collect();
    let mut world = World::new(scenario, programs).unwrap();
    world.run_to_end();
    world.outcome()
}

fn metric(outcome: &sim_core::Outcome, name: &str) -> f64 {
    outcome.score["metrics"][name].as_f64().unwrap_or_else(|| panic!("{name} in {}", outcome.score))
}

const ON_THE_BEAT: &str = "\
wait_until_beat(1)
while True:
    motors(40, 40)
    wait_beats(1)
    motors(-40, -40)
    wait_beats(1)
";

#[test]
fn moves_on_the_beat_score_higher_beat_sync_than_the_same_moves_half_a_beat_late() {
    let late = ON_THE_BEAT.replace("wait_until_beat(1)", "wait_until_beat(1.5)");
    let on = run(stage(20.0), &[("robot1", py(ON_THE_BEAT))]);
    let off = run(stage(20.0), &[("robot1", py(&late))]);
    assert!(metric(&on, "beat_sync") > 0.9, "{}", on.score);
    assert!(metric(&off, "beat_sync") < 0.1, "{}", off.score);
}

#[test]
fn beat_bar_and_bpm_follow_the_song() {
    // pop-beat: 120 bpm in 4/4, beat 0 at the start. Beat 6 is at 3 s; the three readings take 1 ms each, so two
    // beats later is 4.003 s.
    let program = "wait_until_beat(6)\nprint(beat(), bar(), bpm())\nwait_beats(2)\nprint(time())\n";
    let outcome = run(stage(5.0), &[("robot1", py(program))]);
    assert_eq!(printed(&outcome), ["6.0 2 120.0", "4003"]);
}

#[test]
fn optional_robots_join_only_with_a_program_and_every_dancer_is_tallied() {
    let solo = run(stage(2.0), &[]);
    assert_eq!(solo.robots.len(), 1, "robot1 dances alone with its default routine");
    let duet = run(stage(6.0), &[("robot1", py(ON_THE_BEAT)), ("robot2", py(ON_THE_BEAT))]);
    assert_eq!(duet.robots.len(), 2);
    assert!(metric(&duet, "coordination") > 0.9, "the same moves at the same time: {}", duet.score);
    assert!(solo.score["metrics"]["coordination"].is_null(), "a solo has no coordination: {}", solo.score);
}

#[test]
fn the_routine_ends_with_the_music_and_a_short_one_scores_nothing() {
    let outcome = run(stage(420.0), &[]);
    let end = outcome
        .events
        .iter()
        .find_map(|e| match &e.kind {
            EventKind::Dance(call) if call.kind == DanceRule::RoutineEnd => Some(e.t_secs),
            _ => None,
        })
        .unwrap();
    assert!((end - 104.0).abs() < 0.05, "pop-beat lasts 208 beats at 120 bpm = 104 s, ended at {end}");
    assert!(outcome.score["automatic_total"].as_f64().unwrap() > 40.0, "{}", outcome.score);
    let beats = outcome.events.iter().filter(|e| matches!(&e.kind, EventKind::Dance(c) if c.kind == DanceRule::Beat));
    assert_eq!(beats.count(), 209, "beats 0 to 208");
    let short = run(stage(30.0), &[]);
    assert_eq!(short.score["automatic_total"], 0.0, "under 90 s: {}", short.score);
}

#[test]
fn a_robot_that_drives_off_the_stage_is_called_and_spends_less_time_on_it() {
    let outcome = run(stage(12.0), &[("robot1", py("motors(80, 80)\nwait(12000)\n"))]);
    let left = outcome.events.iter().any(|e| matches!(&e.kind, EventKind::Dance(c) if c.kind == DanceRule::LeftStage));
    assert!(left);
    assert!(metric(&outcome, "on_stage_fraction") < 0.9, "{}", outcome.score);
}

#[test]
fn dance_moves_are_python_helpers_and_errors_keep_the_programs_own_lines() {
    let outcome = run(stage(6.0), &[("robot1", py("spin(2)\narc(1)\nshake(1)\nprint('done')\n"))]);
    assert_eq!(printed(&outcome), ["done"]);
    let moves = outcome.score["robots"]["robot1"]["moves"].as_array().unwrap().len();
    assert!(moves >= 3, "{}", outcome.score);
    let broken = run(stage(2.0), &[("robot1", py("spin(1)\nprint(undefined_name)\n"))]);
    assert_eq!(broken.errors[0].line, Some(2), "{:?}", broken.errors);
}

#[test]
fn a_move_made_off_the_beat_right_after_reading_a_sensor_is_a_reaction() {
    // Drives toward the judges' side wall and turns away when it sees it: not on any beat, because of the sensor.
    let program = "motors(40, 40)\nwhile distance(0) > 60:\n    wait(30)\nmotors(-40, 40)\nwait(2000)\nstop()\n";
    let outcome = run(stage(20.0), &[("robot1", py(program))]);
    assert!(metric(&outcome, "reactions") >= 1.0, "{}", outcome.score);
    // The same moves on the beat, with no sensor, are no reaction.
    let on_beat = run(stage(20.0), &[("robot1", py(ON_THE_BEAT))]);
    assert_eq!(metric(&on_beat, "reactions"), 0.0);
}

#[test]
fn a_costume_is_checked_and_only_its_mass_reaches_the_physics() {
    let text = sim_core::builtin::SCENARIOS.iter().find(|(n, _, _)| *n == "dance-stage").unwrap().2;
    let bad = text.replacen("\"color\": \"yellow\"", "\"color\": \"sparkly\"", 1);
    let err = sim_core::data::parse_scenario("my-stage.json", &bad).unwrap_err().to_string();
    assert!(err.contains("robots[0].costume.color") && err.contains("'sparkly' is not a colour"), "{err}");
    // robot1 drives into robot2, which stands in front of it: a heavy costume makes robot2 harder to push.
    let pushed = |costume_g: f32| {
        let mut s = stage(3.0);
        (s.robots[1].x_cm, s.robots[1].y_cm) = (-60.0, -25.0);
        s.robots[1].costume.as_mut().unwrap().mass_g = costume_g;
        let outcome = run(s, &[("robot1", py("motors(80, 80)\nwait(3000)\n")), ("robot2", py("stop()\n"))]);
        -25.0 - outcome.robots[1].y_cm
    };
    let (light, heavy) = (pushed(0.0), pushed(500.0));
    assert!(light > 5.0, "robot2 is pushed {light} cm");
    assert!(heavy < light, "a 500 g costume: pushed {heavy} cm, without: {light} cm");
}

/// Issue 19: beat sync over the whole routine. Sixteen moves on the beat and then nothing are all on the beat (beat
/// sync 100 %) but dance only the first bars; dancing to the end covers them all.
#[test]
fn bars_danced_counts_the_bars_of_the_whole_run_with_a_move_on_the_beat() {
    let burst = "for i in range(8):\n    wait_until_beat(2 * i)\n    motors(50, 50)\n    wait_until_beat(2 * i + 1)\n    motors(-50, -50)\nstop()\n";
    let short = run(stage(30.0), &[("robot1", py(burst))]);
    let full = run(stage(30.0), &[("robot1", py(ON_THE_BEAT))]);
    assert!(metric(&short, "beat_sync") > 0.9, "{}", short.score);
    // 30 s at 120 bpm: 60 beats, 15 bars; the burst dances 4 (beats 0–15) and its stop lands on beat 16.
    assert!((0.2..0.4).contains(&metric(&short, "bars_danced")), "{}", short.score);
    assert!(metric(&full, "bars_danced") > 0.9, "{}", full.score);
    // Per robot too: the student's own robot in a duet.
    assert_eq!(full.score["robots"]["robot1"]["bars_danced"], full.score["metrics"]["bars_danced"]);
    let still = run(stage(30.0), &[("robot1", py("wait(30000)\n"))]);
    assert_eq!(metric(&still, "bars_danced"), 0.0, "{}", still.score);
}
