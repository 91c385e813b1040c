//! Grading: the built-in packs are sound, grades are reproducible, every kind of bad submission gets a grade of
//! 0 for what it breaks with a message naming the line, and a broken pack is reported by pack, lesson and field.

#![allow(clippy::unwrap_used)]

use lessons::pack::LessonPack;
use lessons::{Submission, grade};

/// The built-in pack `id`, to change or grade with.
fn builtin(id: &str) -> LessonPack {
    lessons::builtin_packs().iter().find(|p| p.id == id).unwrap().clone()
}

fn first_steps() -> LessonPack {
    builtin("first-steps")
}

fn submit(python: &str) -> Submission {
    Submission { python: python.to_owned(), blocks: None, file_name: "robot.py".to_owned(), course: None, kit: None }
}

fn graded(lesson: &str, python: &str, language: &str) -> lessons::Grade {
    let pack = first_steps();
    let lesson = pack.lesson(lesson).unwrap();
    grade(&pack, lesson, &submit(python), language).unwrap().grade
}

#[test]
fn every_built_in_pack_parses_is_translated_and_its_solutions_pass_and_starters_fail() {
    // Python's math must compute as in the CLI and the browser, or soccer matches go otherwise (float-shim).
    assert!(arena_float_shim::install(), "the float shim is not linked");
    assert_eq!(lessons::builtin_packs().len(), lessons::PACKS.len(), "a built-in pack does not parse");
    for pack in lessons::builtin_packs() {
        assert_eq!(lessons::verify::static_problems(pack), Vec::new(), "{}", pack.id);
        for lesson in &pack.lessons {
            assert_eq!(lessons::verify::run_problems(pack, lesson), Vec::new(), "{}#{}", pack.id, lesson.id);
        }
    }
}

#[test]
fn the_same_submission_gets_the_same_grade_every_time() {
    let program = "motors(50, 50)\nwait(4000)\nstop()\n";
    let once = graded("drive-forward", program, "en");
    let again = graded("drive-forward", program, "en");
    assert_eq!(serde_json::to_string(&once).unwrap(), serde_json::to_string(&again).unwrap());
    assert!(!once.passed && once.score > 0 && once.score < 100, "{once:?}");
    // 4000 ms drives 80 cm of the 100: the zone is 12 cm away.
    assert!(once.checks[0].result.contains("12.0 cm outside"), "{}", once.checks[0].result);
}

/// The grade of lesson `id`'s reference solution (its blocks and their Python) in `language`.
fn solution_grade(id: &str, language: &str) -> lessons::Grade {
    let pack = first_steps();
    let lesson = pack.lesson(id).unwrap();
    let solution = &lesson.solution;
    let submission = Submission { python: solution.python.clone(), blocks: solution.blocks.clone(), ..submit("") };
    grade(&pack, lesson, &submission, language).unwrap().grade
}

#[test]
fn a_solution_passes_with_every_check_explained_in_english_and_japanese() {
    let en = solution_grade("square-dance", "en");
    assert!(en.passed && en.score == 100, "{en:?}");
    assert!(en.checks.iter().any(|c| c.kind == "uses" && c.result == "Found on line 1."));
    let ja = solution_grade("square-dance", "ja");
    assert_eq!(ja.score, 100);
    assert!(ja.checks[0].goal.contains("青い点"), "the zone is named as the student sees it: {}", ja.checks[0].goal);
}

#[test]
fn a_block_budget_counts_the_blocks_a_student_placed_not_the_numbers_in_them() {
    let pack = first_steps();
    let lesson = pack.lesson("square-dance").unwrap();
    let budget = |grade: &lessons::Grade| grade.checks.iter().find(|c| c.kind == "block_budget").unwrap().clone();
    // The loop, four blocks in it and stop: 6 blocks (their 5 number shadows do not count).
    assert_eq!(budget(&solution_grade("square-dance", "en")).result, "Blocks: 6.");
    // The same square with every side written out (and no stop): 16 blocks, over the budget of 8.
    let blocks = lesson.solution.blocks.clone().unwrap();
    let body = blocks["blocks"]["blocks"][0]["inputs"]["DO"]["block"].clone();
    let mut stack = body.clone();
    let mut tail = &mut stack;
    for _ in 0..3 {
        while tail.get("next").is_some() {
            tail = &mut tail["next"]["block"];
        }
        tail["next"] = serde_json::json!({ "block": body.clone() });
    }
    let unrolled = serde_json::json!({ "blocks": { "languageVersion": 0, "blocks": [stack] } });
    let python = "motors(50, 50)\nwait(2500)\nmotors(50, -50)\nwait(440)\n".repeat(4);
    let submission = Submission { python, blocks: Some(unrolled), ..submit("") };
    let graded = grade(&pack, lesson, &submission, "en").unwrap().grade;
    let check = budget(&graded);
    assert!(!check.passed && check.result.starts_with("Blocks: 16, more than 8"), "{check:?}");
    // Typed Python has no blocks to count: the lesson's statement budget judges it instead.
    let typed = grade(&pack, lesson, &submit(&lesson.solution.python), "en").unwrap().grade;
    assert!(budget(&typed).passed && budget(&typed).result.contains("statement budget"), "{:?}", budget(&typed));
    // In a lesson that counts only blocks, typed Python is told how to hand them in.
    let mut blocks_only = pack.clone();
    let lesson = blocks_only.lessons.iter_mut().find(|l| l.id == "square-dance").unwrap();
    lesson.checks.retain(|c| c.kind.name() != "statement_budget");
    let lesson = lesson.clone();
    let typed = grade(&blocks_only, &lesson, &submit(&lesson.solution.python), "en").unwrap().grade;
    assert!(budget(&typed).result.contains("hand in the blocks file"), "{:?}", budget(&typed));
}

#[test]
fn a_program_that_does_not_parse_gets_zero_with_its_line() {
    let grade = graded("drive-forward", "motors(50, 50)\nwhile True\n    wait(10)\n", "en");
    assert_eq!(grade.score, 0, "{grade:?}");
    assert!(grade.checks.iter().all(|c| !c.passed && c.line == Some(2)), "{grade:?}");
    assert!(grade.checks[0].result.contains("Line 2"), "{}", grade.checks[0].result);
}

#[test]
fn a_function_the_lesson_does_not_offer_fails_that_check_and_names_the_line() {
    let grade = graded("drive-forward", "motors(50, 50)\nwait(5000)\nstop()\nkick()\n", "en");
    let allowed = grade.checks.iter().find(|c| c.kind == "allowed").unwrap();
    assert!(!allowed.passed && allowed.line == Some(4), "{allowed:?}");
    assert!(allowed.result.contains("kick()") && allowed.result.contains("motors()"), "{}", allowed.result);
    // A function of the student's own with the same name as a robot function is theirs to call.
    let own = graded("drive-forward", "def kick():\n    pass\nmotors(50, 50)\nwait(5000)\nstop()\nkick()\n", "en");
    assert!(own.checks.iter().find(|c| c.kind == "allowed").unwrap().passed);
}

#[test]
fn a_program_that_runs_forever_without_the_robot_is_stopped_and_explained() {
    let grade = graded("stop-at-the-wall", "while True:\n    pass\n", "ja");
    let end = &grade.checks[0];
    assert!(!end.passed && end.line == Some(1), "{end:?}");
    assert!(end.result.contains("wait()"), "{}", end.result);
    assert!(grade.score < 60, "{grade:?}");
}

#[test]
fn a_broken_pack_names_the_pack_the_lesson_and_the_field() {
    let text = lessons::PACKS[0].2;
    let misspelt = text.replacen("\"radius_cm\": 8", "\"radius\": 8", 1);
    let err = lessons::parse_pack("my-pack.json", &misspelt).unwrap_err().to_string();
    assert!(err.contains("my-pack.json") && err.contains("lessons[0].checks[0]") && err.contains("radius"), "{err}");
    let mut pack = first_steps();
    pack.lessons[1].hints[0].remove("ja");
    pack.lessons[2].scenario = lessons::pack::ScenarioRef::Named("no-such-floor".to_owned());
    let problems: Vec<String> = lessons::verify::static_problems(&pack).iter().map(ToString::to_string).collect();
    assert!(problems.contains(&"first-steps#turn-and-park: hints[0]: has no 'ja' text".to_owned()), "{problems:?}");
    assert!(
        problems.iter().any(|p| p.starts_with("first-steps#square-dance: scenario: there is no built-in scenario")),
        "{problems:?}"
    );
}

#[test]
fn a_pre_solved_starter_is_reported() {
    let mut pack = first_steps();
    let solution = pack.lessons[0].solution.clone();
    pack.lessons[0].starter = solution;
    let problems = lessons::verify::run_problems(&pack, &pack.lessons[0]);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].field, "starter");
}

#[test]
fn teachers_expressions_read_the_outcome() {
    let mut pack = first_steps();
    let lesson = &mut pack.lessons[0];
    lesson.checks = vec![
        serde_json::from_value(serde_json::json!({
            "kind": "expression", "expr": "robots.robot.distance_travelled_cm > 90 && robots.robot.wall_hits == 0"
        }))
        .unwrap(),
    ];
    let lesson = pack.lessons[0].clone();
    let pass = grade(&pack, &lesson, &submit("motors(50, 50)\nwait(5000)\nstop()\n"), "en").unwrap().grade;
    assert!(pass.checks[0].passed, "{pass:?}");
    let fail = grade(&pack, &lesson, &submit("motors(50, 50)\nwait(1000)\nstop()\n"), "en").unwrap().grade;
    assert!(!fail.checks[0].passed && fail.checks[0].seed == Some(1), "{fail:?}");
}

/// Issue 19: a student reads the teacher's sentences, not `robots.robot.distance_travelled_cm`; a pack whose
/// expression has no sentence, or whose sentence quotes a number the expression does not use, is refused.
#[test]
fn an_expression_check_speaks_in_the_teachers_words() {
    let mut pack = first_steps();
    pack.lessons[0].checks = vec![
        serde_json::from_value(serde_json::json!({
            "kind": "expression", "expr": "robots.robot.distance_travelled_cm > 90",
            "message": { "en": "Drive more than 90 cm.", "ja": "90 cm より長く走りましょう。" },
            "result": { "en": "{robots.robot.distance_travelled_cm} cm driven.", "ja": "走ったのは {robots.robot.distance_travelled_cm} cm。" }
        }))
        .unwrap(),
    ];
    let lesson = pack.lessons[0].clone();
    let fail = grade(&pack, &lesson, &submit("motors(50, 50)\nwait(1000)\nstop()\n"), "ja").unwrap().grade;
    let check = &fail.checks[0];
    assert_eq!(check.goal, "90 cm より長く走りましょう。");
    assert!(check.result.starts_with("まだです：走ったのは ") && check.result.ends_with(" cm。"), "{check:?}");
    assert!(!check.result.contains("robots.") && !check.result.contains("{"), "{check:?}");
    assert_eq!(lessons::verify::static_problems(&pack), Vec::new());

    pack.lessons[0].checks = vec![
        serde_json::from_value(serde_json::json!({
            "kind": "expression", "expr": "robots.robot.distance_travelled_cm > 90",
            "result": { "en": "{robots.robot.wall_hits} bumps.", "ja": "{robots.robot.wall_hits} 回。" }
        }))
        .unwrap(),
    ];
    let problems: Vec<String> = lessons::verify::static_problems(&pack).iter().map(ToString::to_string).collect();
    assert!(problems.iter().any(|p| p.contains("checks[0].message")), "{problems:?}");
    assert!(problems.iter().any(|p| p.contains("{robots.robot.wall_hits}") && p.contains("(ja)")), "{problems:?}");
}

/// Issue 19: a lesson that was not done is not 80 %. The checks of how a program is written earn only as much as
/// the robot's task earned, and a failed required check caps the grade.
#[test]
fn a_robot_that_does_nothing_earns_nothing_for_its_loops_and_a_failed_task_caps_the_grade() {
    // A loop, a variable and no errors, but the robot never moves: nothing earned.
    let idle = graded("count-the-wheel", "target = 1023\nwhile encoder(0) < 0:\n    wait(10)\nprint(target)\n", "en");
    assert_eq!(idle.score, 0, "{idle:?}");
    // Parks perfectly in the lesson's own setup by a tuned wait, fails with weaker motors: held to the cap.
    let timed = graded(
        "count-the-wheel",
        "target = 1023\nmotors(30, 30)\nwait(4230)\nstop()\nwhile encoder(0) < 0:\n    wait(10)\nprint(target)\n",
        "en",
    );
    assert!(!timed.passed && timed.score <= 50, "{timed:?}");
    let failed = timed.checks.iter().find(|c| !c.passed).unwrap();
    assert!(failed.required && failed.result.starts_with("With tired batteries"), "{failed:?}");
}

#[test]
fn a_function_nobody_calls_is_named_with_its_line_in_the_students_language() {
    let program = "def turn_right(degrees):\n    wait(degrees * 4.89)\n\nmotors(50, 50)\nwait(2500)\n";
    let grade = graded("triangle-function", program, "ja");
    let uses = grade.checks.iter().find(|c| c.kind == "uses").unwrap();
    assert_eq!(uses.line, Some(1));
    assert!(uses.result.contains("呼び出していません"), "{uses:?}");
    assert!(grade.score <= 50);
}

#[test]
fn every_lesson_keeps_adversarial_submissions_and_they_fail() {
    for pack in lessons::builtin_packs() {
        for lesson in &pack.lessons {
            assert!(lesson.adversarial.len() >= 2, "{}#{} keeps too few adversarial submissions", pack.id, lesson.id);
        }
    }
}

#[test]
fn a_pack_check_names_a_starter_that_scores_too_much_and_an_adversarial_that_passes() {
    let mut pack = first_steps();
    let lesson = pack.lessons.iter_mut().find(|l| l.id == "drive-forward").unwrap();
    lesson.starter.python = "motors(50, 50)\nwait(4900)\nstop()\n".to_owned();
    lesson.starter.blocks = None;
    lesson.adversarial.push(lessons::pack::Example {
        name: "the solution itself".to_owned(),
        python: lesson.solution.python.clone(),
        blocks: None,
        course: None,
    });
    let lesson = pack.lesson("drive-forward").unwrap().clone();
    let problems: Vec<String> = lessons::verify::run_problems(&pack, &lesson).iter().map(ToString::to_string).collect();
    assert!(problems.iter().any(|p| p.contains("starter") && p.contains("passes every check")), "{problems:?}");
    assert!(
        problems.iter().any(|p| p.contains("the solution itself") && p.contains("passes every check")),
        "{problems:?}"
    );
}

#[test]
fn an_empty_pack_is_refused_by_the_pack_check() {
    let mut pack = first_steps();
    pack.lessons.clear();
    let problems: Vec<String> = lessons::verify::static_problems(&pack).iter().map(ToString::to_string).collect();
    assert!(problems.iter().any(|p| p.contains("no lessons")), "{problems:?}");
}

/// Issue 19: a blocks hand-in whose Python was edited outside the block editor is refused; the grader makes the
/// Python again from the blocks.
#[test]
fn a_blocks_hand_in_with_edited_python_is_refused_and_an_honest_one_is_graded() {
    let pack = first_steps();
    let lesson = pack.lesson("square-dance").unwrap();
    let blocks = lesson.solution.blocks.clone();
    let hand_in = |python: &str, blocks: Option<serde_json::Value>| {
        let submission =
            Submission { python: python.to_owned(), blocks, file_name: "robot.py".to_owned(), course: None, kit: None };
        grade(&pack, lesson, &submission, "en").unwrap().grade
    };
    let honest = hand_in(&lesson.solution.python, blocks.clone());
    assert!(honest.passed, "{honest:?}");
    // The starter's blocks (few, under the budget) with a square written out by hand next to them.
    let side = "motors(50, 50)\nwait(2500)\nmotors(50, -50)\nwait(440)\n";
    let forged = hand_in(&side.repeat(4), lesson.starter.blocks.clone());
    assert_eq!((forged.score, forged.passed), (0, false), "{forged:?}");
    assert!(forged.checks[0].result.contains("not what its blocks make"), "{forged:?}");
    // Spacing and comments are no edit.
    let respaced = format!("# my square\n{}", lesson.solution.python.replace("(50, 50)", "(50,50)"));
    assert!(hand_in(&respaced, blocks).passed);
    // A block the editor does not have.
    let unknown = serde_json::json!({"blocks": {"languageVersion": 0, "blocks": [{"type": "python_exec", "id": "x"}]}});
    let refused = hand_in("stop()\n", Some(unknown));
    assert!(refused.checks[0].result.contains("python_exec"), "{refused:?}");
}

/// Issue 19: one Japanese word per concept across lessons, interface, blocks and grader, so a student never
/// wonders whether two words mean two things.
#[test]
fn japanese_uses_one_word_per_concept() {
    let ja = lessons::messages::LANGUAGES.iter().find(|(l, _)| *l == "ja").unwrap().1;
    let packs: String = lessons::PACKS.iter().map(|(_, _, text)| *text).collect();
    // (the word not to use, the word used instead)
    let variants = [
        ("体をゆらす", "シェイク"),
        ("光センサー", "床センサー"),
        ("明るさセンサー", "床センサー"),
        ("ギャップ", "すき間"),
        ("そろい具合", "連携"),
        ("繰り返", "くり返"),
        ("緑のコーナー", "緑の避難場所"),
        ("ブロックを置きます", "レンガを置きます"),
    ];
    for (text, what) in [(ja, "assets/i18n/ja.json"), (packs.as_str(), "the built-in packs")] {
        for (avoid, instead) in variants {
            assert!(!text.contains(avoid), "{what} says {avoid}: write {instead}");
        }
        assert!(!text.replace("コンピューター", "").contains("コンピュータ"), "{what}: write コンピューター");
    }
}

/// A student's long blocks program (a stack of 80 blocks nests 160 JSON levels, past serde_json's default of
/// 128) is read from the hand-in file and graded from its blocks, not refused or read as typed Python.
#[test]
fn a_hand_in_of_a_long_blocks_program_is_read_and_graded() {
    let mut stack = serde_json::json!({ "type": "robot_stop", "id": "end" });
    let mut python = String::from("stop()\n");
    for i in 0..80 {
        stack = serde_json::json!({ "type": "robot_wait", "id": format!("w{i}"),
            "inputs": { "MS": { "shadow": { "type": "math_number", "id": format!("n{i}"), "fields": { "NUM": 10 } } } },
            "next": { "block": stack } });
        python.insert_str(0, "wait(10)\n");
    }
    let blocks = serde_json::json!({ "blocks": { "languageVersion": 0, "blocks": [stack] } });
    let file = serde_json::json!({ "format": "junior-arena-submission", "lesson": "first-steps#drive-forward",
        "python": python, "blocks": blocks });
    let read = lessons::submission::read_submission("long.submission.json", &file.to_string()).unwrap();
    assert!(read.submission.blocks.is_some());
    let pack = first_steps();
    let grade = grade(&pack, pack.lesson("drive-forward").unwrap(), &read.submission, "en").unwrap().grade;
    assert_ne!(grade.checks[0].kind, "blocks", "the blocks agree with their Python: {grade:?}");
}

/// Blockly's own "change x by" block imported `numbers`, which the robot does not have: a student using it got an
/// error on line 1. The page and the grader write it with the built-in types instead, and it runs.
#[test]
fn the_change_by_block_runs_on_the_robot() {
    let change = serde_json::json!({ "type": "math_change", "id": "c", "fields": { "VAR": { "id": "v" } },
        "inputs": { "DELTA": { "shadow": { "type": "math_number", "id": "n", "fields": { "NUM": 1000 } } } },
        "next": { "block": { "type": "robot_wait", "id": "w", "inputs": { "MS": { "block":
            { "type": "variables_get", "id": "g", "fields": { "VAR": { "id": "v" } } } } } } } });
    let blocks = serde_json::json!({ "blocks": { "languageVersion": 0, "blocks": [change] },
        "variables": [{ "name": "time_ms", "id": "v" }] });
    let python = lessons::blocks::python_of(&blocks).unwrap();
    assert!(!python.contains("import"), "{python}");
    let pack = first_steps();
    let submission =
        Submission { python, blocks: Some(blocks), file_name: "robot.py".to_owned(), course: None, kit: None };
    let grade = grade(&pack, pack.lesson("drive-forward").unwrap(), &submission, "en").unwrap().grade;
    let errors = grade.checks.iter().find(|c| c.kind == "no_errors").unwrap();
    assert!(errors.passed, "{errors:?}");
}

/// Issue 19: a reaction follows what the robot sensed. The grader runs the dance again with the prop off the stage;
/// reading a sensor and moving whatever it read reacts as much without the prop, so it is no reaction to it.
#[test]
fn a_reaction_to_a_prop_is_one_that_does_not_happen_without_it() {
    let pack = builtin("dance");
    let lesson = pack.lesson("react-to-aiko").unwrap();
    let ignores = "n = 1\nwhile True:\n    wait_until_beat(n)\n    motors(20, -20)\n    wait_until_beat(n + 0.5)\n    \
                   distance(0)\n    motors(-20, 20)\n    wait_until_beat(n + 1)\n    motors(20, -20)\n    n = n + 2\n";
    let grade = grade(&pack, lesson, &submit(ignores), "en").unwrap().grade;
    let check = grade.checks.iter().find(|c| c.kind == "reacts_to").unwrap();
    assert!(!check.passed && check.result.starts_with("0 reactions to Aiko"), "{check:?}");
    assert!(check.result.contains("happen without Aiko too"), "{check:?}");

    let mut broken = pack.clone();
    let lesson = broken.lessons.iter_mut().find(|l| l.id == "react-to-aiko").unwrap();
    lesson.checks.retain(|c| c.kind.name() != "reacts_to");
    lesson
        .checks
        .push(serde_json::from_value(serde_json::json!({ "kind": "reacts_to", "prop": "Aikoo", "min": 2 })).unwrap());
    let problems: Vec<String> = lessons::verify::static_problems(&broken).iter().map(ToString::to_string).collect();
    assert!(
        problems.iter().any(|p| p.contains("'Aikoo' is not a prop of the stage (Aiko, gift, gift)")),
        "{problems:?}"
    );
}

/// Issue 19: an empty program is within every budget and finishes where it started; neither earns it anything.
#[test]
fn an_empty_program_earns_nothing_for_budgets_or_for_never_leaving_the_start() {
    let grade = graded("square-dance", "", "en");
    assert_eq!(grade.score, 0, "{grade:?}");
    let back = grade.checks.iter().find(|c| c.kind == "end_in").unwrap();
    assert!(!back.passed && back.result.contains("never left"), "{back:?}");
    // Typed Python is judged by the statement budget, not refused by the block budget.
    let typed = graded("square-dance", &first_steps().lesson("square-dance").unwrap().solution.python.clone(), "en");
    assert_eq!(typed.score, 100, "{typed:?}");
}

/// Issue 20: a program nested 100 000 deep (brackets, `-` signs) overflowed the grader's stack and took the worker
/// down; now it is a syntax error with its line, in the grader as in the interpreter — for a blocks hand-in too.
#[test]
fn a_program_nested_thousands_deep_is_a_syntax_error_not_a_crash() {
    for program in [
        format!("x = {}1\n", "-".repeat(100_000)),
        format!("x = {}{}\n", "[".repeat(50_000), "]".repeat(50_000)),
        format!("motors(50, 50)\ny = {}1{}\n", "(".repeat(30_000), ")".repeat(30_000)),
    ] {
        let grade = graded("square-dance", &program, "en");
        assert_eq!(grade.score, 0);
        let uses = grade.checks.iter().find(|c| c.kind == "uses").unwrap();
        assert!(uses.line.is_some() && uses.result.contains("nested too deeply"), "{uses:?}");
    }
    let pack = first_steps();
    let lesson = pack.lesson("square-dance").unwrap();
    let forged = Submission {
        python: format!("x = {}1\n", "-".repeat(100_000)),
        blocks: lesson.solution.blocks.clone(),
        file_name: "robot.py".to_owned(),
        course: None,
        kit: None,
    };
    let grade = grade(&pack, lesson, &forged, "en").unwrap().grade;
    assert_eq!((grade.score, grade.checks[0].kind.as_str()), (0, "blocks"), "{grade:?}");
}

/// Issue 20: a program of heavy single steps (a list of a million numbers, again and again) is stopped by the
/// interpreter's clock, not by its step count, so how far its robot got depended on the machine, and each of a
/// lesson's runs burnt the whole backstop again. Now the first such run ends the grading: nothing the robot did
/// earns points, the same on every machine, with one replay and a message that says what to change.
#[test]
fn a_program_stopped_by_the_interpreters_clock_gets_the_same_grade_on_every_machine() {
    use std::time::Duration;
    let soccer = &builtin("soccer");
    let lesson = soccer.lesson("beat-level1").unwrap();
    let between_calls = "while True:\n    for k in range(20):\n        x = [0] * 1000000\n    wait(10)\n";
    let never_calls = "x = 0\nwhile True:\n    x = [0] * 1000000\n";
    let whole_run = (Duration::from_secs(20), Duration::from_secs(1));
    let one_stretch = (Duration::from_secs(1), Duration::from_secs(30));
    for (python, (stretch, total), language, words) in [
        (between_calls, whole_run, "en", "more than 1 s in all"),
        (between_calls, whole_run, "ja", "コンピューターの速さ"),
        (never_calls, one_stretch, "en", "more than 1 s without calling a robot function"),
    ] {
        let limits = sim_core::brain::PythonLimits {
            wall_backstop: stretch,
            total_wall_backstop: total,
            ..sim_core::brain::PythonLimits::default()
        };
        let report = lessons::grade::grade_with_limits(soccer, lesson, &submit(python), language, &limits).unwrap();
        let grade = &report.grade;
        assert_eq!(grade.score, 0, "{grade:#?}");
        let watched: Vec<_> = grade.checks.iter().filter(|c| c.kind == "soccer").collect();
        assert!(!watched.is_empty(), "{grade:#?}");
        for check in watched {
            assert!(!check.passed && check.earned == 0.0, "{check:?}");
            assert!(check.result.contains(words), "{words}: {}", check.result);
        }
        assert_eq!(report.replays.len(), 1, "one replay: the run the clock stopped");
    }
}

/// Issue 23: a striker is judged on fouls too. A robot that drives into the side wall is called out of bounds
/// (a foul); the result counts it, in the student's language, and points at the match with the foul. The
/// referee's calls can also be counted by a teacher's expression, 0 for a rule nobody broke.
#[test]
fn a_striker_that_fouls_fails_a_clean_play_check_and_is_shown_the_match_with_the_foul() {
    let mut pack = builtin("soccer");
    let lesson = pack.lessons.iter_mut().find(|l| l.id == "team-striker").unwrap();
    lesson.conditions.clear();
    lesson.checks = vec![
        serde_json::from_value(serde_json::json!({
            "kind": "soccer", "opponent": "bot:level1", "seeds": 1, "max_fouls": 0, "duration_secs": 8
        }))
        .unwrap(),
        serde_json::from_value(serde_json::json!({
            "kind": "expression", "duration_secs": 8,
            "expr": "calls.out_of_bounds.yellow1 == 0 && calls.penalty_area_stay.yellow == 0",
            "message": { "en": "No out of bounds.", "ja": "アウトオブバウンズなし。" },
            "result": { "en": "Out of bounds: {calls.out_of_bounds.yellow1}.", "ja": "{calls.out_of_bounds.yellow1} 回。" }
        }))
        .unwrap(),
    ];
    let lesson = lesson.clone();
    // Sideways into the wall on the left (drive's direction 90 = left), facing the attacked goal.
    let into_the_wall = submit("while True:\n    drive(90, 80, -heading())\n    wait(20)\n");
    let fouled = grade(&pack, &lesson, &into_the_wall, "en").unwrap().grade;
    let soccer = &fouled.checks[0];
    assert!(!soccer.passed && soccer.result.contains("Fouls: 1 (at most 0)."), "{soccer:?}");
    assert!(soccer.result.contains("match with a foul") && soccer.seed == Some(1), "{soccer:?}");
    assert!(
        !fouled.checks[1].passed && fouled.checks[1].result.contains("Out of bounds: 1."),
        "{:?}",
        fouled.checks[1]
    );
    let ja = grade(&pack, &lesson, &into_the_wall, "ja").unwrap().grade;
    assert!(ja.checks[0].result.contains("反則：1 回"), "{:?}", ja.checks[0]);
    let standing = grade(&pack, &lesson, &submit("while True:\n    drive(0, 0, -heading())\n    wait(20)\n"), "en");
    let standing = standing.unwrap().grade;
    assert!(standing.checks[1].passed, "no call is 0 calls: {:?}", standing.checks[1]);
}

/// Issue 23: a condition can play another song, so a routine timed in milliseconds is caught; a song that does not
/// exist, or a song for a scenario that is not a dance, is refused with a message naming it.
#[test]
fn a_condition_plays_another_song_only_in_a_dance() {
    let dance = &builtin("dance");
    let on_the_beat = dance.lesson("on-the-beat").unwrap();
    let condition = |music: &str| -> lessons::pack::Condition {
        serde_json::from_value(serde_json::json!({ "name": { "en": "x", "ja": "x" }, "music": music })).unwrap()
    };
    let march = on_the_beat.scenario_in(None, Some(&condition("march"))).unwrap();
    let own = on_the_beat.scenario_in(None, None).unwrap();
    assert_ne!(march.song().bpm_at(0.0), own.song().bpm_at(0.0), "the march is another tempo");
    assert!(on_the_beat.scenario_in(None, Some(&condition("polka"))).unwrap_err().contains("polka"));
    let not_a_dance = first_steps();
    let error = not_a_dance.lessons[0].scenario_in(None, Some(&condition("march"))).unwrap_err();
    assert!(error.contains("'march'") && error.contains("not a dance"), "{error}");
}

/// Issue 23 (`ball_pulses`): getting to the ball is not stopping at it. A robot that rams the ball is near it before
/// it pushes it, so the push is judged over the whole run; a robot that stops short of the ball fails as before.
#[test]
fn a_robot_that_knocks_the_ball_away_has_not_stopped_at_it() {
    let pack = builtin("soccer");
    let mut lesson = pack.lessons.iter().find(|l| l.id == "creep-up").unwrap().clone();
    lesson.conditions.clear();
    let ram = submit("while True:\n    seen = ball()\n    if seen:\n        drive(seen[0], 100)\n    wait(10)\n");
    let rammed = grade(&pack, &lesson, &ram, "en").unwrap().grade;
    let reach = &rammed.checks[0];
    assert!(
        !reach.passed && reach.result.contains("it was pushed") && reach.result.contains("(at most 3.0 cm)"),
        "{reach:?}"
    );
    assert!(reach.earned > 0.0 && reach.earned < 1.0, "half for getting there: {reach:?}");
    let ja = grade(&pack, &lesson, &ram, "ja").unwrap().grade;
    assert!(ja.checks[0].result.contains("押してしまいました"), "{:?}", ja.checks[0]);
    // Stopping 20 cm early is not at the ball; pushing is not the only way to fail.
    let shy = "while True:\n    seen = ball()\n    if seen and seen[1] < 70:\n        drive(seen[0], 40)\n    else:\n        stop()\n    wait(10)\n";
    let shy = grade(&pack, &lesson, &submit(shy), "en").unwrap().grade;
    assert!(!shy.checks[0].passed && shy.checks[0].result.contains("Not at the ball"), "{:?}", shy.checks[0]);
    // Without `max_push_cm` the same ramming robot is at the ball.
    let mut lenient = lesson.clone();
    lenient.checks[0] = serde_json::from_value(serde_json::json!({
        "kind": "reach_ball", "within_cm": 20, "within_secs": 2.8, "duration_secs": 8
    }))
    .unwrap();
    let lenient = grade(&pack, &lenient, &ram, "en").unwrap().grade;
    assert!(lenient.checks[0].passed, "{:?}", lenient.checks[0]);
}

/// The keeper drill of *Save the shot* with only its first `shots` shots.
fn penalty_save(shots: usize) -> (LessonPack, lessons::Lesson) {
    let pack = builtin("soccer");
    let mut lesson = pack.lessons.iter().find(|l| l.id == "penalty-save").unwrap().clone();
    lesson.conditions.truncate(shots);
    for check in &mut lesson.checks {
        if let lessons::check::CheckKind::Soccer { seeds, .. } = &mut check.kind {
            *seeds = shots as u32 + 1;
        }
    }
    (pack, lesson)
}

#[test]
fn a_keeper_drill_counts_the_shots_kept_out_and_a_keeper_fully_in_its_area_is_called_out() {
    let (pack, lesson) = penalty_save(2);
    // Standing still: the ball lying on the spot stays out, both corner shots go in.
    let still = submit("while True:\n    stop()\n    wait(100)\n");
    let graded = grade(&pack, &lesson, &still, "en").unwrap().grade;
    let drill = &graded.checks[0];
    assert!(!drill.passed, "{drill:?}");
    assert!(drill.goal.starts_with("Over 3 drills: let in at most 1 in all."), "{}", drill.goal);
    assert!(drill.result.contains("Kept the ball out in 1 of 3 drills") && drill.result.contains("Goals let in: 2"));
    assert_eq!(drill.seed, Some(2), "the replay shown is the first shot that went in");
    let ja = grade(&pack, &lesson, &still, "ja").unwrap().grade;
    assert!(ja.checks[0].result.contains("3 回の練習のうち 1 回"), "{:?}", ja.checks[0]);
    // The reference saves both; the same keeper parked on the goal line is fully inside its penalty area.
    let solution = submit(lesson.solution.python.as_str());
    let saved = grade(&pack, &lesson, &solution, "en").unwrap().grade;
    assert!(saved.checks.iter().all(|c| c.passed), "{:?}", saved.checks);
    let deep = lesson.solution.python.replace("KEEP_BACK = 18", "KEEP_BACK = 4");
    let deep = grade(&pack, &lesson, &submit(&deep), "en").unwrap().grade;
    let called = &deep.checks[0];
    assert!(!called.passed && called.result.contains("Watch the replay of a drill with a foul."), "{called:?}");
    assert!(called.goal.contains("Play clean: no fouls at all"), "{}", called.goal);
}

#[test]
fn a_rectangle_zone_measures_from_its_edges_and_a_circle_from_its_centre() {
    let area: lessons::check::Zone = serde_json::from_value(serde_json::json!({
        "center": [89.5, 0], "size_cm": [40, 100], "label": {"en": "in front of the goal", "ja": "ゴールの前"}
    }))
    .unwrap();
    assert!(area.contains(89.5, 0.0) && area.contains(69.5, 50.0), "the middle and a corner are in");
    assert!((area.gap_cm(89.5, 0.0) + 20.0).abs() < 1e-4, "20 cm from the nearest edge");
    assert!((area.gap_cm(59.5, 0.0) - 10.0).abs() < 1e-4, "10 cm in front of it");
    assert!((area.gap_cm(66.5, 54.0) - 5.0).abs() < 1e-4, "3-4-5 from the corner");
    assert!(!area.contains(89.5, 50.01));
    let circle: lessons::check::Zone =
        serde_json::from_value(serde_json::json!({"center": [0, 0], "radius_cm": 10})).unwrap();
    assert!((circle.gap_cm(30.0, 40.0) - 40.0).abs() < 1e-4 && circle.contains(6.0, 8.0));
}

#[test]
fn a_zone_or_a_shot_written_wrong_is_named_by_the_pack_check() {
    let (mut pack, mut lesson) = penalty_save(1);
    let zone = |value: serde_json::Value| serde_json::from_value::<lessons::check::Zone>(value).unwrap();
    let wrong = [
        (zone(serde_json::json!({"center": [0, 0], "radius_cm": 5, "size_cm": [5, 5]})), "not both"),
        (zone(serde_json::json!({"center": [0, 0]})), "give the zone a radius_cm"),
        (zone(serde_json::json!({"center": [0, 0], "size_cm": [40, 100]})), "needs a label"),
        (zone(serde_json::json!({"center": [0, 0], "radius_cm": -3})), "radius_cm -3"),
        (zone(serde_json::json!({"center": [0, 0], "size_cm": [0, 9], "label": {"en": "x", "ja": "x"}})), "size_cm"),
    ];
    for (zone, expected) in wrong {
        if let lessons::check::CheckKind::StayIn { zone: z, .. } = &mut lesson.checks[1].kind {
            *z = zone;
        }
        pack.lessons = vec![lesson.clone()];
        let problems: Vec<String> = lessons::verify::static_problems(&pack).iter().map(ToString::to_string).collect();
        assert!(
            problems.iter().any(|p| p.contains("soccer#penalty-save: checks[1].zone:") && p.contains(expected)),
            "{expected}: {problems:?}"
        );
    }
    // A shot of no speed, or aimed at where the ball already is, cannot be rolled.
    let (mut pack, mut lesson) = penalty_save(1);
    lesson.conditions[0].ball = Some([50.0, 0.0]);
    for (shot, expected) in [
        (serde_json::json!({"at": [109.5, 0], "speed_cm_per_s": 0}), "speed from 1 to 600"),
        (serde_json::json!({"at": [50, 0], "speed_cm_per_s": 100}), "the ball starts there"),
    ] {
        lesson.conditions[0].shot = Some(serde_json::from_value(shot).unwrap());
        pack.lessons = vec![lesson.clone()];
        let problems: Vec<String> = lessons::verify::static_problems(&pack).iter().map(ToString::to_string).collect();
        assert!(problems.iter().any(|p| p.contains("conditions[0]") && p.contains(expected)), "{problems:?}");
    }
    // A shot where there is no ball to roll.
    let mut pack = builtin("first-steps");
    let mut lesson = pack.lessons.iter().find(|l| l.id == "drive-forward").unwrap().clone();
    let condition: lessons::pack::Condition = serde_json::from_value(serde_json::json!({
        "name": {"en": "with a shot", "ja": "シュート"}, "shot": {"at": [0, 0], "speed_cm_per_s": 100}
    }))
    .unwrap();
    lesson.conditions = vec![condition];
    pack.lessons = vec![lesson];
    let problems: Vec<String> = lessons::verify::static_problems(&pack).iter().map(ToString::to_string).collect();
    assert!(
        problems.iter().any(|p| p.contains("conditions[0]") && p.contains("the scenario has none")),
        "{problems:?}"
    );
}

#[test]
fn a_random_course_written_out_in_a_lesson_is_laid_from_its_own_seed() {
    // Before, serde left the default seed's course (and the robot where the file put it) under a scenario that
    // said seed 3: a lesson graded "on seed 3" ran another course than `arena run --seed 3` and the page showed.
    let text = sim_core::builtin::SCENARIOS.iter().find(|(n, _, _)| *n == "rescue-random-easy").unwrap().2;
    let mut json: serde_json::Value = serde_json::from_str(text).unwrap();
    json["seed"] = 3.into();
    let from_file = sim_core::data::parse_scenario("seed-3.json", &json.to_string()).unwrap();
    let in_lesson: lessons::pack::ScenarioRef = serde_json::from_value(json.clone()).unwrap();
    let in_lesson = in_lesson.resolve().unwrap();
    assert_eq!(in_lesson.arena, from_file.arena);
    assert_eq!(in_lesson.robots, from_file.robots, "on the course's start tile");
    json["seed"] = 1.into();
    let first = sim_core::data::parse_scenario("seed-1.json", &json.to_string()).unwrap();
    assert_ne!(first.arena, from_file.arena, "seed 1 is another course");
}

/// Issue 23 (2 v 2 roles): a team lesson's `also_in` and its `roles` check are checked when the pack loads, each
/// mistake named by its field.
#[test]
fn a_team_lessons_slots_and_role_colours_are_checked_on_load() {
    let pack = builtin("soccer");
    let problems_with = |change: &dyn Fn(&mut lessons::pack::Lesson)| -> Vec<String> {
        let mut broken = pack.clone();
        change(broken.lessons.iter_mut().find(|l| l.id == "switch-roles").unwrap());
        lessons::verify::static_problems(&broken).iter().map(ToString::to_string).collect()
    };
    let own = problems_with(&|l| l.also_in = vec!["yellow1".to_owned()]);
    assert!(own.iter().any(|p| p.contains("also_in[0]") && p.contains("own slot")), "{own:?}");
    let twice = problems_with(&|l| l.also_in = vec!["yellow2".to_owned(), "yellow2".to_owned()]);
    assert!(twice.iter().any(|p| p.contains("also_in[1]") && p.contains("twice")), "{twice:?}");
    let missing = problems_with(&|l| l.also_in = vec!["yellow3".to_owned()]);
    assert!(missing.iter().any(|p| p.contains("also_in[0]") && p.contains("no robot slot 'yellow3'")), "{missing:?}");
    let alone = problems_with(&|l| l.also_in.clear());
    assert!(alone.iter().any(|p| p.contains("checks[1].kind") && p.contains("also_in")), "{alone:?}");
    let colours = problems_with(&|l| {
        if let lessons::check::CheckKind::Roles { guard_led, .. } = &mut l.checks[1].kind {
            *guard_led = "red".to_owned();
        }
    });
    assert!(colours.iter().any(|p| p.contains("checks[1].guard_led")), "{colours:?}");
    let matches = problems_with(&|l| {
        if let lessons::check::CheckKind::Roles { opponent, seeds, .. } = &mut l.checks[1].kind {
            *opponent = "bot:nobody".to_owned();
            *seeds = 0;
        }
    });
    assert!(matches.iter().any(|p| p.contains("checks[1].opponent") && p.contains("bot:nobody")), "{matches:?}");
    assert!(matches.iter().any(|p| p.contains("checks[1].seeds") && p.contains("1 to 50")), "{matches:?}");
}

/// Issue 23 (2 v 2 roles): a team that never shows its roles is told to, not given "0 % of 0 swaps".
#[test]
fn a_team_without_role_lights_is_told_to_show_them() {
    let pack = builtin("soccer");
    let lesson = pack.lesson("switch-roles").unwrap();
    let solution = &lesson.solution.python;
    let dark = solution.replace("led(\"red\")", "pass").replace("led(\"blue\")", "pass");
    let grade = grade(&pack, lesson, &submit(&dark), "en").unwrap().grade;
    let roles = grade.checks.iter().find(|c| c.kind == "roles").unwrap();
    assert!(!roles.passed, "{roles:?}");
    assert!(roles.result.contains("led(\"red\")") && roles.result.contains("led(\"blue\")"), "{roles:?}");
}

fn ramps_lesson() -> (LessonPack, lessons::Lesson) {
    let pack = builtin("rescue-line");
    let lesson = pack.lesson("ramps").unwrap().clone();
    (pack, lesson)
}

#[test]
fn a_robot_that_climbs_without_reading_the_tilt_is_told_so_in_english_and_japanese() {
    let (pack, lesson) = ramps_lesson();
    let hard_everywhere =
        "while True:\n    turn = (light(3) - light(1)) * 0.45\n    motors(70 - turn, 70 + turn)\n    wait(10)\n";
    for (language, words) in [("en", "frozen too"), ("ja", "止めてもできてしまいます")] {
        let grade = grade(&pack, &lesson, &submit(hard_everywhere), language).unwrap().grade;
        let course = grade.checks.iter().find(|c| c.kind == "rescue").unwrap();
        assert!(course.passed, "it does get through: {course:?}");
        let needs = grade.checks.iter().find(|c| c.kind == "needs_sensor").unwrap();
        assert!(!needs.passed && needs.earned == 0.5 && needs.result.contains(words), "{language}: {needs:?}");
        assert!(!grade.passed, "{grade:?}");
    }
}

#[test]
fn a_sensor_check_must_wrap_a_check_of_one_run_and_a_payload_must_be_a_weight() {
    let (mut pack, lesson) = ramps_lesson();
    let problems_with = |pack: &mut LessonPack, lesson: &lessons::Lesson| {
        pack.lessons = vec![lesson.clone()];
        lessons::verify::static_problems(pack).iter().map(ToString::to_string).collect::<Vec<String>>()
    };
    let needs = |inner: serde_json::Value| {
        serde_json::from_value::<lessons::check::Check>(
            serde_json::json!({"kind": "needs_sensor", "sensor": "tilt", "check": inner}),
        )
        .unwrap()
    };
    let mut wrapped = lesson.clone();
    wrapped.checks[1] = needs(serde_json::json!({"kind": "uses", "construct": "if"}));
    let problems = problems_with(&mut pack, &wrapped);
    assert!(
        problems.iter().any(|p| p.contains("checks[1].check.kind") && p.contains("does not look at one run")),
        "{problems:?}"
    );
    wrapped.checks[1] = needs(serde_json::json!({"kind": "reach", "zone": {"center": [0, 0], "radius_cm": -3}}));
    let problems = problems_with(&mut pack, &wrapped);
    assert!(problems.iter().any(|p| p.contains("checks[1].check.zone") && p.contains("-3")), "{problems:?}");
    // Only a sensor that can be frozen; a check inside cannot carry the common fields of a check.
    for bad in [
        serde_json::json!({"kind": "needs_sensor", "sensor": "compass", "check": {"kind": "no_errors"}}),
        serde_json::json!({"kind": "needs_sensor", "sensor": "tilt", "check": {"kind": "wall_hits", "max": 0, "weight": 2}}),
        serde_json::json!({"kind": "needs_sensor", "sensor": "tilt", "check": {"kind": "no_errors", "weight": 2}}),
        // A kind without fields of its own refuses one as well (it once took any).
        serde_json::json!({"kind": "no_errors", "max": 1}),
    ] {
        assert!(serde_json::from_value::<lessons::check::Check>(bad.clone()).is_err(), "{bad}");
    }
    for grams in [0.0, 3000.0, f32::NAN] {
        let mut heavy = lesson.clone();
        heavy.conditions[1].payload_g = Some(grams);
        let problems = problems_with(&mut pack, &heavy);
        assert!(
            problems.iter().any(|p| p.contains("conditions[1]") && p.contains("payload_g")),
            "{grams}: {problems:?}"
        );
    }
}

#[test]
fn a_ball_a_condition_moves_lies_still_unless_the_condition_rolls_it_too() {
    // *Stay inside the white line* rolls its own ball at the left side line; its corner drills move the ball into
    // a corner, where it must lie (the roll was aimed from the lesson's own start, not from the corner).
    let pack = &builtin("soccer");
    let lesson = pack.lesson("white-line").unwrap();
    assert_ne!(lesson.scenario_in(None, None).unwrap().balls[0].velocity_cm_per_s, [0.0, 0.0]);
    let corner = lesson.conditions.iter().find(|c| c.shot.is_none() && c.ball.is_some()).unwrap();
    let ball = lesson.scenario_in(None, Some(corner)).unwrap().balls[0].clone();
    assert_eq!(([ball.x_cm, ball.y_cm], ball.velocity_cm_per_s), (corner.ball.unwrap(), [0.0, 0.0]));
    let rolled = lesson.conditions.iter().find(|c| c.shot.is_some()).unwrap();
    let [vx, vy] = lesson.scenario_in(None, Some(rolled)).unwrap().balls[0].velocity_cm_per_s;
    let speed = rolled.shot.unwrap().speed_cm_per_s;
    assert!(((vx * vx + vy * vy).sqrt() - speed).abs() < 1e-3, "rolled at {speed} cm/s");
}

#[test]
fn a_lightweight_robot_without_the_white_line_goes_out_and_one_that_stops_at_it_scores_too_little() {
    let pack = &builtin("soccer");
    let lesson = pack.lesson("white-line").unwrap();
    let run = |python: &str, language: &str| grade(pack, lesson, &submit(python), language).unwrap().grade;
    let solution = run(lesson.solution.python.as_str(), "en");
    assert!(solution.passed, "{:?}", solution.checks);
    // The starter goes round the ball as well, but never looks at the floor: out of bounds again and again.
    let starter = run(lesson.starter.python.as_str(), "en");
    let drills = &starter.checks[0];
    let fouls: u32 = drills.result.split("Fouls: ").nth(1).and_then(|r| r.split(' ').next()).unwrap().parse().unwrap();
    assert!(!drills.passed && fouls > 4, "{drills:?}");
    let ja = run(lesson.starter.python.as_str(), "ja");
    assert!(ja.checks[0].result.contains(&format!("反則：{fouls} 回（最大 1 回）")), "{:?}", ja.checks[0]);
    // Never out, because it stops for good at the first white it sees: too few goals.
    let timid = lesson.adversarial.iter().find(|a| a.name.contains("stops for good")).unwrap();
    let timid = run(&timid.python, "en");
    assert!(!timid.passed && timid.checks[0].result.contains("Fouls: 0"), "{:?}", timid.checks[0]);
}
