//! Checking a pack before a class meets it (`arena lessons check`): ids unique, every text in every language of
//! the pack, scenarios that load, checks that make sense — and that the checks prove the skill: the reference
//! solution and every stored alternative pass in every condition, while the starter (at most
//! [`STARTER_MAX_SCORE`]), a program that does nothing (at most [`NOTHING_MAX_SCORE`]) and every stored
//! adversarial submission (at least [`MIN_ADVERSARIAL`] per lesson) fail. Each problem names the pack, the lesson
//! and the field.

use crate::check::{Check, CheckKind};
use crate::grade::{Submission, grade};
use crate::pack::{Challenge, HandIn, Lesson, LessonPack, Text};

/// One problem with a pack.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PackProblem {
    /// `PACK` or `PACK#LESSON`.
    pub at: String,
    /// The field, e.g. `hints[1]` or `solution`.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for PackProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}: {}", self.at, self.field, self.message)
    }
}

/// The most the starter program may score: it is where the student begins, not half the lesson.
pub const STARTER_MAX_SCORE: u32 = 50;
/// The most a program that does nothing may score.
pub const NOTHING_MAX_SCORE: u32 = 20;
/// How many adversarial submissions each lesson keeps (the cheats its checks must catch).
pub const MIN_ADVERSARIAL: usize = 2;
/// The program that does nothing.
const NOTHING: &str = "";

/// The dance metrics a check may name.
const DANCE_METRICS: &[&str] = &[
    "beat_sync",
    "bars_danced",
    "coverage",
    "variety",
    "coordination",
    "reactions",
    "on_stage_fraction",
    "duration_secs",
];

/// The languages of `languages` that `text` has no (or only a blank) text in.
pub(crate) fn untranslated<'a>(languages: &'a [String], text: &'a Text) -> impl Iterator<Item = &'a str> {
    languages.iter().map(String::as_str).filter(|language| text.get(*language).is_none_or(|t| t.trim().is_empty()))
}

/// Everything wrong with `pack` that can be seen without running anything.
pub fn static_problems(pack: &LessonPack) -> Vec<PackProblem> {
    let mut problems = Vec::new();
    let mut report = |at: &str, field: &str, message: String| {
        problems.push(PackProblem { at: at.to_owned(), field: field.to_owned(), message });
    };
    if pack.languages.first().map(String::as_str) != Some("en") {
        report(&pack.id, "languages", "list the pack's languages with English first, e.g. [\"en\", \"ja\"]".to_owned());
    }
    for language in &pack.languages {
        if !crate::messages::speaks(language) {
            report(
                &pack.id,
                "languages",
                format!("the grader has no messages in '{language}' yet (add assets/i18n/{language}.json)"),
            );
        }
    }
    let texts = |at: &str, field: &str, text: &Text, report: &mut dyn FnMut(&str, &str, String)| {
        untranslated_in(&pack.languages, field, text, &mut |field, message| report(at, field, message));
    };
    texts(&pack.id, "title", &pack.title, &mut report);
    texts(&pack.id, "description", &pack.description, &mut report);
    if pack.lessons.is_empty() {
        report(&pack.id, "lessons", "the pack has no lessons: add at least one".to_owned());
    }
    for (i, lesson) in pack.lessons.iter().enumerate() {
        let at = format!("{}#{}", pack.id, lesson.id);
        if pack.lessons[..i].iter().any(|other| other.id == lesson.id) {
            report(&at, "id", "two lessons have this id".to_owned());
        }
        texts(&at, "title", &lesson.title, &mut report);
        texts(&at, "text", &lesson.text, &mut report);
        texts(&at, "maths", &lesson.maths, &mut report);
        for (h, hint) in lesson.hints.iter().enumerate() {
            texts(&at, &format!("hints[{h}]"), hint, &mut report);
        }
        if let Some(question) = &lesson.report {
            texts(&at, "report", question, &mut report);
        }
        if let Some(guide) = &lesson.guide {
            for (name, text) in guide.texts() {
                texts(&at, &format!("guide.{name}"), text, &mut report);
            }
            for (p, prerequisite) in guide.prerequisites.iter().enumerate() {
                let id = crate::guide::full_id(pack, prerequisite);
                let field = format!("guide.prerequisites[{p}]");
                let earlier = match crate::split_id(&id) {
                    Some((pack_id, lesson_id)) if pack_id == pack.id => {
                        pack.lessons[..i].iter().any(|other| other.id == lesson_id)
                    }
                    _ => crate::find(crate::builtin_packs(), &id).is_ok(),
                };
                if !earlier {
                    let message =
                        format!("'{prerequisite}' is not an earlier lesson of this pack or a built-in lesson");
                    report(&at, &field, message);
                }
            }
        }
        if lesson.skills.is_empty() {
            report(&at, "skills", "name at least one skill the lesson trains".to_owned());
        }
        if lesson.checks.is_empty() {
            report(&at, "checks", "a lesson needs at least one check".to_owned());
        }
        match lesson.scenario() {
            Err(message) => report(&at, "scenario", message),
            Ok(scenario) => {
                // An inline scenario gets the same range checks as a scenario file (a built-in one had them).
                if matches!(lesson.scenario, crate::pack::ScenarioRef::Inline(_))
                    && let Ok(text) = serde_json::to_string(&scenario)
                    && let Err(e) = sim_core::data::parse_scenario(&format!("{at} scenario"), &text)
                {
                    report(&at, "scenario", e.to_string());
                }
                match lesson.slot_in(&scenario) {
                    Err(message) => report(&at, "slot", message),
                    Ok(slot) => {
                        for (i, also) in lesson.also_in.iter().enumerate() {
                            let field = format!("also_in[{i}]");
                            if also == &slot {
                                report(&at, &field, format!("'{also}' is the lesson's own slot already"));
                            } else if lesson.also_in[..i].contains(also) {
                                report(&at, &field, format!("'{also}' is listed twice"));
                            } else if !scenario.robots.iter().any(|r| &r.slot == also) {
                                report(
                                    &at,
                                    &field,
                                    format!("the scenario '{}' has no robot slot '{also}'", scenario.name),
                                );
                            }
                        }
                    }
                }
            }
        }
        for (c, condition) in lesson.conditions.iter().enumerate() {
            let field = format!("conditions[{c}]");
            texts(&at, &format!("{field}.name"), &condition.name, &mut report);
            if let Err(message) = lesson.scenario_in(None, Some(condition)) {
                report(&at, &field, message);
            }
        }
        if let Some(cap) = lesson.cap_when_required_fails
            && cap > 100
        {
            report(&at, "cap_when_required_fails", format!("{cap} is not a grade from 0 to 100"));
        }
        if !lesson.checks.is_empty() && !lesson.checks.iter().any(crate::check::Check::is_required) {
            report(
                &at,
                "checks",
                "no check is required: mark the check that shows the skill with \"required\": true".to_owned(),
            );
        }
        hand_in_problems(lesson, &mut |field, text| report(&at, field, text));
        if let Some(allowed) = &lesson.allowed {
            for name in allowed {
                if !crate::pack::is_robot_function(name) {
                    report(&at, "allowed", format!("'{name}' is not a robot-API function"));
                }
            }
        }
        for (c, check) in lesson.checks.iter().enumerate() {
            let field = format!("checks[{c}]");
            if !(check.weight > 0.0 && check.weight <= 100.0) {
                report(
                    &at,
                    &format!("{field}.weight"),
                    format!("{} is not a weight from above 0 to 100", check.weight),
                );
            }
            if let Some(message) = &check.message {
                texts(&at, &format!("{field}.message"), message, &mut report);
            }
            if let Some(reference) = &check.scenario
                && let Err(message) = reference.resolve()
            {
                report(&at, &format!("{field}.scenario"), message);
            }
            kind_problems(lesson, &pack.languages, check, &check.kind, &field, &mut |name, text| {
                report(&at, name, text)
            });
        }
    }
    problems
}

/// What is wrong with a check's kind and its fields (`field` names its place, e.g. `checks[2]`); a `needs_sensor`
/// check's own check is looked at the same way.
fn kind_problems(
    lesson: &Lesson,
    languages: &[String],
    check: &Check,
    kind: &CheckKind,
    field: &str,
    report: &mut dyn FnMut(&str, String),
) {
    if let Some(zone) = kind.zone() {
        if let Some(problem) = zone.problem() {
            report(&format!("{field}.zone"), problem);
        }
        if let Some(label) = &zone.label {
            untranslated_in(languages, &format!("{field}.zone.label"), label, report);
        }
    }
    match kind {
        CheckKind::Expression { expr, result } => {
            if let Err(message) = crate::expression::parses(expr) {
                report(&format!("{field}.expr"), message);
            }
            // Students read sentences, not `score.robots.robot1.move_changes`.
            if check.message.is_none() {
                let hint = "give it a 'message' saying in words what the student must do";
                report(&format!("{field}.message"), hint.to_owned());
            }
            if let Some(result) = result {
                untranslated_in(languages, &format!("{field}.result"), result, report);
                for (language, sentence) in result.iter() {
                    for name in crate::expression::unknown_names_in(sentence, expr) {
                        let text = format!("'{{{name}}}' ({language}) is not a number the expression uses");
                        report(&format!("{field}.result"), text);
                    }
                }
            }
        }
        CheckKind::Roles {
            opponent,
            seeds,
            attack_led,
            guard_led,
            guard_cm,
            min_guarded_pct,
            min_sensible_pct,
            ..
        } => {
            check_matches(opponent, *seeds, &mut |name, text| report(&format!("{field}.{name}"), text));
            if attack_led == guard_led || attack_led == "off" || guard_led == "off" {
                let text = format!("'{attack_led}' and '{guard_led}': give two different LED colours (not \"off\")");
                report(&format!("{field}.guard_led"), text);
            }
            if !(guard_cm.is_finite() && (5.0..=300.0).contains(guard_cm)) {
                report(&format!("{field}.guard_cm"), format!("{guard_cm}: give a distance from 5 to 300 cm"));
            }
            for (name, pct) in [("min_guarded_pct", min_guarded_pct), ("min_sensible_pct", min_sensible_pct)] {
                if !(pct.is_finite() && (0.0..=100.0).contains(pct)) {
                    report(&format!("{field}.{name}"), format!("{pct}: give a percentage from 0 to 100"));
                }
            }
            if lesson.also_in.is_empty() {
                let text = "a roles check watches a team that runs the student's program: list the team-mate's slot in the lesson's also_in".to_owned();
                report(&format!("{field}.kind"), text);
            }
        }
        CheckKind::Soccer { opponent, seeds, .. } => {
            check_matches(opponent, *seeds, &mut |name, text| report(&format!("{field}.{name}"), text));
        }
        CheckKind::BreaksRobot { weak, strong, .. } => {
            for (name, bot) in [("weak", weak), ("strong", strong)] {
                if !is_builtin_bot(bot) {
                    report(&format!("{field}.{name}"), format!("'{bot}' is not a built-in bot (bot:NAME)"));
                }
            }
            if weak == strong {
                let text = format!("'{weak}' both: the course must stop one robot and let another through");
                report(&format!("{field}.strong"), text);
            }
        }
        CheckKind::Dance { metric, .. } if !DANCE_METRICS.contains(&metric.as_str()) => {
            report(
                &format!("{field}.metric"),
                format!("'{metric}' is not a dance metric ({})", DANCE_METRICS.join(", ")),
            );
        }
        CheckKind::ReactsTo { prop, .. } => {
            let scenario = match &check.scenario {
                Some(reference) => lesson.scenario_from(reference),
                None => lesson.scenario(),
            };
            if let Ok(scenario) = scenario
                && !scenario.props.iter().any(|p| p.name() == prop)
            {
                let names: Vec<&str> = scenario.props.iter().map(|p| p.name()).collect();
                let there = if names.is_empty() { "none".to_owned() } else { names.join(", ") };
                report(&format!("{field}.prop"), format!("'{prop}' is not a prop of the stage ({there})"));
            }
        }
        CheckKind::NeedsSensor { check: inner, .. } => {
            let field = format!("{field}.check");
            if inner.looks_at_one_run() {
                kind_problems(lesson, languages, check, inner, &field, report);
            } else {
                let text =
                    format!("'{}' does not look at one run: give a check such as rescue, reach or laps", inner.name());
                report(&format!("{field}.kind"), text);
            }
        }
        _ => {}
    }
}

/// Reports `field` for each of `languages` that `text` has no translation in.
fn untranslated_in(languages: &[String], field: &str, text: &Text, report: &mut dyn FnMut(&str, String)) {
    for language in untranslated(languages, text) {
        report(field, format!("has no '{language}' text"));
    }
}

/// Runs the lesson's programs through its checks: the reference solution and the alternatives must pass, the
/// starter, a program that does nothing and the adversarial submissions must fail (and score no more than they
/// may).
pub fn run_problems(pack: &LessonPack, lesson: &Lesson) -> Vec<PackProblem> {
    let at = format!("{}#{}", pack.id, lesson.id);
    let mut problems = Vec::new();
    let mut problem = |field: &str, message: String| {
        problems.push(PackProblem { at: at.clone(), field: field.to_owned(), message });
    };
    let graded = |python: &str, blocks: Option<&serde_json::Value>, course: Option<&serde_json::Value>| {
        let submission = Submission {
            python: python.to_owned(),
            blocks: blocks.cloned(),
            file_name: "lesson.py".to_owned(),
            course: course.cloned(),
            kit: None,
        };
        grade(pack, lesson, &submission, "en").map(|report| report.grade)
    };
    let failures = |grade: &crate::Grade| {
        let failed: Vec<String> = grade
            .checks
            .iter()
            .filter(|c| !c.passed)
            .map(|c| format!("{} ({}: {})", c.goal, c.kind, c.result))
            .collect();
        failed.join("; ")
    };
    // Programs that must pass.
    let solution = &lesson.solution;
    let mut passing =
        vec![("solution".to_owned(), &solution.python, solution.blocks.as_ref(), solution.course.as_ref())];
    for (i, example) in lesson.alternatives.iter().enumerate() {
        let field = format!("alternatives[{i}] ({})", example.name);
        passing.push((field, &example.python, example.blocks.as_ref(), example.course.as_ref()));
    }
    for (field, python, blocks, course) in passing {
        match graded(python, blocks, course) {
            Err(e) => problem(&field, e.message),
            Ok(grade) if !grade.passed => problem(&field, format!("it should pass but fails: {}", failures(&grade))),
            Ok(_) => {}
        }
    }
    // Programs that must fail, each with the most it may score.
    let cap = lesson.cap_when_required_fails();
    let mut failing = vec![(
        "starter".to_owned(),
        "the starter".to_owned(),
        &lesson.starter.python,
        lesson.starter.blocks.as_ref(),
        lesson.starter.course.as_ref(),
        STARTER_MAX_SCORE,
    )];
    let nothing = NOTHING.to_owned();
    failing.push((
        "(a program that does nothing)".to_owned(),
        "a program that does nothing".to_owned(),
        &nothing,
        None,
        None,
        NOTHING_MAX_SCORE,
    ));
    for (i, example) in lesson.adversarial.iter().enumerate() {
        let what = format!("the adversarial submission '{}'", example.name);
        let (blocks, course) = (example.blocks.as_ref(), example.course.as_ref());
        failing.push((format!("adversarial[{i}]"), what, &example.python, blocks, course, cap));
    }
    for (field, what, python, blocks, course, most) in failing {
        match graded(python, blocks, course) {
            Err(e) => problem(&field, e.message),
            Ok(grade) if grade.passed => {
                problem(&field, format!("{what} passes every check: the checks do not tell it from a solution"))
            }
            Ok(grade) if grade.score > most => problem(
                &field,
                format!(
                    "{what} scores {} where it may score at most {most}: a check pays for what it already does",
                    grade.score
                ),
            ),
            Ok(_) => {}
        }
    }
    if lesson.adversarial.len() < MIN_ADVERSARIAL {
        problem(
            "adversarial",
            format!(
                "{} adversarial submissions: keep at least {MIN_ADVERSARIAL} programs that look like solutions without the skill (stand still, time instead of sense, an unused def…), so the checks are proved to catch them",
                lesson.adversarial.len()
            ),
        );
    }
    problems
}

/// What a lesson's hand-in must go with: a course lesson is a Rescue Line lesson whose starter and solution are
/// courses and whose checks all judge the course; a program lesson has no check that judges a course.
fn hand_in_problems(lesson: &Lesson, report: &mut dyn FnMut(&str, String)) {
    let course_checks = lesson.checks.iter().filter(|c| c.kind.judges_a_course()).count();
    match lesson.hand_in {
        HandIn::Program => {
            if course_checks > 0 {
                let text = "a breaks_robot check judges a course: give the lesson \"hand_in\": \"course\"";
                report("hand_in", text.to_owned());
            }
        }
        HandIn::Course => {
            if lesson.challenge != Challenge::RescueLine {
                report("hand_in", "a course hand-in is a Rescue Line course: the challenge must be rescue_line".into());
            }
            for (field, course) in
                [("starter.course", &lesson.starter.course), ("solution.course", &lesson.solution.course)]
            {
                if course.is_none() {
                    report(
                        field,
                        "a course lesson's starter and solution are courses (the course editor's JSON)".into(),
                    );
                }
            }
            if course_checks == 0 || course_checks < lesson.checks.len() {
                let text = "in a course lesson every check judges the course (breaks_robot): there is no program";
                report("checks", text.to_owned());
            }
        }
    }
}

/// Whether `reference` names a built-in bot (`bot:NAME`).
fn is_builtin_bot(reference: &str) -> bool {
    reference.strip_prefix("bot:").is_some_and(|name| sim_core::brain::BUILTIN_BOTS.iter().any(|(n, _)| *n == name))
}

/// A soccer or roles check's matches: the opponent is a built-in bot, and 1 to 50 of them are played; `report` gets
/// the field's name and what is wrong.
fn check_matches(opponent: &str, seeds: u32, report: &mut dyn FnMut(&str, String)) {
    if !is_builtin_bot(opponent) {
        report("opponent", format!("'{opponent}' is not a built-in bot (bot:NAME)"));
    }
    if !(1..=50).contains(&seeds) {
        report("seeds", format!("{seeds} matches: play 1 to 50"));
    }
}
