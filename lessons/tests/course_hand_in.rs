//! A lesson whose hand-in is a course (`rescue-line#break-the-robot`): the course is graded as the page, `arena
//! grade` and the server read it, and every way a course can fail to be one's own, valid or fair is named.

#![allow(clippy::unwrap_used)]

use lessons::pack::{HandIn, LessonPack};
use lessons::submission::read_submission;
use lessons::{Grade, Submission, grade};
use serde_json::{Value, json};

const LESSON: &str = "break-the-robot";

fn rescue() -> LessonPack {
    lessons::builtin_packs().iter().find(|p| p.id == "rescue-line").unwrap().clone()
}

fn solution() -> Value {
    rescue().lesson(LESSON).unwrap().solution.course.clone().unwrap()
}

fn graded(submission: &Submission, language: &str) -> Grade {
    let pack = rescue();
    grade(&pack, pack.lesson(LESSON).unwrap(), submission, language).unwrap().grade
}

fn course_work(course: Value) -> Submission {
    Submission {
        python: String::new(),
        blocks: None,
        file_name: "my-course.json".to_owned(),
        course: Some(course),
        kit: None,
    }
}

fn result(grade: &Grade) -> &str {
    &grade.checks[0].result
}

#[test]
fn the_reference_course_passes_from_a_course_file_and_from_the_page_s_hand_in_file() {
    let course = solution();
    // The course editor's Save, handed to `arena grade` as it is.
    let read = read_submission("my-course.json", &serde_json::to_string_pretty(&course).unwrap()).unwrap();
    assert_eq!(read.submission.course.as_ref(), Some(&course));
    let from_file = graded(&read.submission, "en");
    assert!(from_file.passed, "{from_file:?}");
    assert!(result(&from_file).contains("bot:line-pro: 0 lack of progress, exit reached: yes"), "{from_file:?}");
    // The page's `.submission.json`, with the course beside an empty program.
    let exported = json!({ "format": "junior-arena-submission", "lesson": "rescue-line#break-the-robot", "python": "", "course": course });
    let read = read_submission("ann.submission.json", &exported.to_string()).unwrap();
    let from_export = graded(&read.submission, "en");
    assert_eq!(from_export, from_file, "the same course gets the same grade however it arrives");
}

#[test]
fn a_built_in_course_renamed_or_moved_is_not_a_course_of_ones_own() {
    let mut course = serde_json::to_value(sim_core::builtin::course("rescue-intersections").unwrap()).unwrap();
    course["name"] = "my-course".into();
    course["description"] = "All my own work.".into();
    for tile in course["tiles"].as_array_mut().unwrap() {
        tile["at"][1] = (tile["at"][1].as_i64().unwrap() + 1).into();
    }
    course["start"][1] = (course["start"][1].as_i64().unwrap() + 1).into();
    let grade = graded(&course_work(course), "en");
    assert!(!grade.passed && grade.score == 0, "{grade:?}");
    assert!(result(&grade).contains("built-in course rescue-intersections"), "{grade:?}");
    let ja =
        graded(&course_work(serde_json::to_value(sim_core::builtin::course("rescue-zone").unwrap()).unwrap()), "ja");
    assert!(result(&ja).contains("組み込みのコース rescue-zone"), "{ja:?}");
}

#[test]
fn too_easy_unfair_random_and_hostile_courses_each_fail_with_their_reason() {
    let with_tile = |index: usize, field: &str, value: Value| {
        let mut course = solution();
        course["tiles"][1]["obstacles"] = 0.into();
        course["tiles"][index][field] = value;
        course_work(course)
    };
    // A speed bump: line-basic drives over it.
    let easy = graded(&with_tile(1, "speed_bumps", 1.into()), "en");
    assert!(!easy.passed && result(&easy).contains("bot:line-basic got through"), "{easy:?}");
    // Four bricks on one straight: line-pro cannot get round them either.
    let unfair = graded(&with_tile(1, "obstacles", 4.into()), "en");
    assert!(!unfair.passed && result(&unfair).contains("Even bot:line-pro did not get through"), "{unfair:?}");
    assert!(unfair.score > 0 && unfair.score < 100, "half the check: it does stop line-basic: {unfair:?}");
    // A hundred million bricks: refused by name before anything is built (it ran the grader out of memory).
    let hostile = graded(&with_tile(1, "obstacles", 100_000_000.into()), "en");
    assert!(result(&hostile).contains("tiles[1].obstacles") && result(&hostile).contains("at most 4"), "{hostile:?}");
    // A random course is the simulator's, not the student's.
    let mut random = solution();
    random["random"] = json!({ "tiles": 12, "difficulty": 3 });
    let random = graded(&course_work(random), "en");
    assert!(result(&random).contains("random course"), "{random:?}");
    // Not a course at all, and a program instead of a course.
    let text = graded(&course_work(Value::from("a long straight line")), "en");
    assert!(result(&text).contains("not a JSON object"), "{text:?}");
    let program = Submission {
        python: "motors(50, 50)\n".to_owned(),
        blocks: None,
        file_name: "robot.py".to_owned(),
        course: None,
        kit: None,
    };
    let program = graded(&program, "ja");
    assert!(result(&program).contains("コースがありません"), "{program:?}");
    for grade in [&easy, &unfair, &hostile, &random, &text, &program] {
        assert!(!grade.passed, "{grade:?}");
    }
}

#[test]
fn a_pack_that_mixes_course_and_program_hand_ins_is_refused_by_field() {
    let mut pack = rescue();
    let course_lesson = pack.lessons.iter().position(|l| l.id == LESSON).unwrap();
    let program_lesson = pack.lessons.iter().position(|l| l.id == "first-course").unwrap();
    let breaks = pack.lessons[course_lesson].checks[0].clone();
    // A course check in a program lesson.
    pack.lessons[program_lesson].checks.push(breaks);
    // A course lesson without a starter course, with a program check, and the same robot twice.
    let lesson = &mut pack.lessons[course_lesson];
    assert_eq!(lesson.hand_in, HandIn::Course);
    lesson.starter.course = None;
    let uses = serde_json::from_value(json!({ "kind": "uses", "construct": "function" })).unwrap();
    lesson.checks.push(uses);
    lesson.checks[0] =
        serde_json::from_value(json!({ "kind": "breaks_robot", "weak": "bot:line-pro", "strong": "bot:line-pro" }))
            .unwrap();
    let problems: Vec<String> = lessons::verify::static_problems(&pack).iter().map(ToString::to_string).collect();
    let has = |at: &str, words: &str| problems.iter().any(|p| p.contains(at) && p.contains(words));
    assert!(has("rescue-line#first-course", "hand_in"), "{problems:?}");
    assert!(has("rescue-line#break-the-robot", "starter.course"), "{problems:?}");
    assert!(has("rescue-line#break-the-robot", "every check judges the course"), "{problems:?}");
    assert!(has("checks[0].strong", "stop one robot and let another through"), "{problems:?}");
    let mut unknown = rescue();
    let lesson = unknown.lessons.iter_mut().find(|l| l.id == LESSON).unwrap();
    lesson.checks[0] =
        serde_json::from_value(json!({ "kind": "breaks_robot", "weak": "bot:nobody", "strong": "line-pro" })).unwrap();
    let problems: Vec<String> = lessons::verify::static_problems(&unknown).iter().map(ToString::to_string).collect();
    assert!(problems.iter().any(|p| p.contains("checks[0].weak") && p.contains("'bot:nobody'")), "{problems:?}");
    assert!(problems.iter().any(|p| p.contains("checks[0].strong") && p.contains("'line-pro'")), "{problems:?}");
}
