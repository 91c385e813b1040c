//! A lesson that takes own robot kits (`own_kit`) grades the student's program on the kit they built, after the
//! kit passes the lesson's limits and its league's inspection; every other lesson, and every kit that is not a
//! kit or does not pass, is refused with the one check that says why, and nothing is run.

#![allow(clippy::unwrap_used)]

use lessons::pack::LessonPack;
use lessons::{Grade, Submission, grade};
use serde_json::{Value, json};

fn soccer() -> LessonPack {
    lessons::builtin_packs().iter().find(|p| p.id == "soccer").unwrap().clone()
}

fn omni_soccer() -> Value {
    serde_json::to_value(sim_core::builtin::kit("omni-soccer").unwrap()).unwrap()
}

fn graded(pack: &LessonPack, lesson: &str, kit: Value, language: &str) -> Grade {
    let lesson = pack.lesson(lesson).unwrap();
    let work = Submission {
        python: lesson.solution.python.clone(),
        blocks: None,
        file_name: "robot.py".to_owned(),
        course: None,
        kit: Some(kit),
    };
    grade(pack, lesson, &work, language).unwrap().grade
}

/// The grade refused the kit: score 0, one check, and its message says `why`.
fn assert_refused(grade: &Grade, why: &str) {
    assert_eq!(grade.score, 0, "{grade:?}");
    assert_eq!(grade.checks.len(), 1, "{grade:?}");
    assert_eq!(grade.checks[0].kind, "kit");
    assert!(grade.checks[0].result.contains(why), "{:?} lacks {why:?}", grade.checks[0].result);
}

#[test]
fn the_solution_on_a_kit_of_ones_own_is_graded_on_that_kit() {
    let pack = soccer();
    let mut kit = omni_soccer();
    kit["name"] = "my-striker".into();
    kit["mass_g"] = 1350.into();
    let grade = graded(&pack, "beat-level1", kit, "en");
    assert!(grade.passed, "{grade:?}");
    let note = grade.checks.iter().find(|c| c.kind == "kit").expect("the kit is named in the grade");
    assert!(note.passed && note.weight == 0.0 && note.result.contains("my-striker") && note.result.contains("1350 g"));
}

#[test]
fn a_kit_over_the_leagues_inspection_is_refused() {
    let pack = soccer();
    // A floor sensor on a pole 20 cm ahead: the robot no longer fits Soccer Entry's 22 cm cylinder.
    let mut pole = omni_soccer();
    pole["sensors"].as_array_mut().unwrap().push(json!({ "kind": "floor", "x_cm": 20.0, "y_cm": 0.0 }));
    assert_refused(&graded(&pack, "beat-level1", pole, "en"), "cylinder");
    let mut heavy = omni_soccer();
    heavy["mass_g"] = 1401.into();
    assert_refused(&graded(&pack, "beat-level1", heavy, "ja"), "1401 g");
}

#[test]
fn a_lesson_that_gives_everyone_the_same_robot_refuses_a_kit() {
    assert_refused(&graded(&soccer(), "score-empty-goal", omni_soccer(), "en"), "same robot");
}

#[test]
fn a_kit_that_is_not_a_kit_is_refused_naming_the_field() {
    let pack = soccer();
    let mut typo = omni_soccer();
    typo["mass_gram"] = 900.into();
    assert_refused(&graded(&pack, "beat-level1", typo, "en"), "mass_gram");
    let mut fast = omni_soccer();
    fast["drive"]["max_wheel_speed_cm_per_s"] = 1e9.into();
    assert_refused(&graded(&pack, "beat-level1", fast, "en"), "drive.max_wheel_speed_cm_per_s");
    assert_refused(&graded(&pack, "beat-level1", json!("omni-soccer"), "en"), "your kit");
    let mut nameless = omni_soccer();
    nameless["name"] = "   ".into();
    assert_refused(&graded(&pack, "beat-level1", nameless, "en"), "name");
}

#[test]
fn a_lessons_own_limits_apply_too() {
    let mut pack = soccer();
    let lesson = pack.lessons.iter_mut().find(|l| l.id == "beat-level1").unwrap();
    lesson.own_kit = Some(lessons::pack::OwnKit { max_diameter_cm: Some(20.0), max_mass_g: None });
    assert_refused(&graded(&pack, "beat-level1", omni_soccer(), "en"), "20 cm");
}

#[test]
fn an_exported_submission_carries_its_kit() {
    let text = json!({
        "format": "junior-arena-submission",
        "lesson": "soccer#beat-level1",
        "python": "motors(50, 50)\n",
        "kit": omni_soccer(),
    })
    .to_string();
    let read = lessons::submission::read_submission("me.submission.json", &text).unwrap();
    assert_eq!(read.submission.kit, Some(omni_soccer()));
}

#[test]
fn a_kit_is_inspected_in_every_setup_it_plays_in() {
    // A condition that loads the robot with 200 g: a 1300 g kit plays at 1500 g there, over Entry's 1400 g. The
    // grade refuses it up front instead of the grader meeting a robot the referee turns away.
    let mut pack = soccer();
    let lesson = pack.lessons.iter_mut().find(|l| l.id == "beat-level1").unwrap();
    lesson.conditions.push(
        serde_json::from_value(json!({ "name": { "en": "carrying a load", "ja": "荷物を積んで" }, "payload_g": 200 }))
            .unwrap(),
    );
    assert_refused(&graded(&pack, "beat-level1", omni_soccer(), "en"), "1500 g");
}
