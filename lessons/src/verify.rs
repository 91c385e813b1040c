//! Checking a pack before a class meets it (`arena lessons check`): ids unique, every text in every language of
//! the pack, scenarios that load, checks that make sense, every reference solution passing and every starter
//! program failing at least one check (so no lesson is solved before it starts). Each problem names the pack,
//! the lesson and the field.

use crate::check::CheckKind;
use crate::grade::{Submission, grade};
use crate::pack::{Lesson, LessonPack, Program, Text};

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

/// The dance metrics a check may name.
const DANCE_METRICS: &[&str] =
    &["beat_sync", "coverage", "variety", "coordination", "reactions", "on_stage_fraction", "duration_secs"];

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
        for language in &pack.languages {
            if text.get(language).is_none_or(|t| t.trim().is_empty()) {
                report(at, field, format!("has no '{language}' text"));
            }
        }
    };
    texts(&pack.id, "title", &pack.title, &mut report);
    texts(&pack.id, "description", &pack.description, &mut report);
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
                if let Err(message) = lesson.slot_in(&scenario) {
                    report(&at, "slot", message);
                }
            }
        }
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
            match &check.kind {
                CheckKind::Expression { expr } => {
                    if let Err(message) = crate::expression::parses(expr) {
                        report(&at, &format!("{field}.expr"), message);
                    }
                }
                CheckKind::Soccer { opponent, seeds, .. } => {
                    let known = opponent
                        .strip_prefix("bot:")
                        .is_some_and(|name| sim_core::brain::BUILTIN_BOTS.iter().any(|(n, _)| *n == name));
                    if !known {
                        report(
                            &at,
                            &format!("{field}.opponent"),
                            format!("'{opponent}' is not a built-in bot (bot:NAME)"),
                        );
                    }
                    if !(1..=50).contains(seeds) {
                        report(&at, &format!("{field}.seeds"), format!("{seeds} matches: play 1 to 50"));
                    }
                }
                CheckKind::Dance { metric, .. } if !DANCE_METRICS.contains(&metric.as_str()) => {
                    report(
                        &at,
                        &format!("{field}.metric"),
                        format!("'{metric}' is not a dance metric ({})", DANCE_METRICS.join(", ")),
                    );
                }
                _ => {}
            }
        }
    }
    problems
}

/// Runs the reference solution (it must pass every check) and the starter (it must fail one) of `lesson`.
pub fn run_problems(pack: &LessonPack, lesson: &Lesson) -> Vec<PackProblem> {
    let at = format!("{}#{}", pack.id, lesson.id);
    let submit = |program: &Program| Submission {
        python: program.python.clone(),
        blocks: program.blocks.clone(),
        file_name: "lesson.py".to_owned(),
    };
    let mut problems = Vec::new();
    match grade(pack, lesson, &submit(&lesson.solution), "en") {
        Err(e) => problems.push(PackProblem { at: at.clone(), field: "solution".to_owned(), message: e.message }),
        Ok(report) if !report.grade.passed => {
            let failed: Vec<String> = report
                .grade
                .checks
                .iter()
                .filter(|c| !c.passed)
                .map(|c| format!("{} ({}: {})", c.goal, c.kind, c.result))
                .collect();
            problems.push(PackProblem {
                at: at.clone(),
                field: "solution".to_owned(),
                message: format!("the reference solution fails: {}", failed.join("; ")),
            });
        }
        Ok(_) => {}
    }
    match grade(pack, lesson, &submit(&lesson.starter), "en") {
        Err(e) => problems.push(PackProblem { at, field: "starter".to_owned(), message: e.message }),
        Ok(report) if report.grade.passed => problems.push(PackProblem {
            at,
            field: "starter".to_owned(),
            message: "the starter program already passes every check: the lesson is solved before it starts".to_owned(),
        }),
        Ok(_) => {}
    }
    problems
}
