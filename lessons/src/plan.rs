//! Course plans: a suggested ten-week course per league (`lessons/plans/*.json`, schema
//! `lessons/schema/course-plan.schema.json`). Each week names its lessons (`PACK#LESSON`) and a note for the
//! teacher; the plan ends with a class tournament the dashboard starts in one click. Data, checked by
//! `arena lessons check` like the packs: every lesson a plan names exists, none is taught twice, and a week fits
//! a club's time.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::pack::{Challenge, LessonPack, Text};
use crate::verify::PackProblem;

/// A suggested course.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CoursePlan {
    /// The schema the file follows, for editors; ignored.
    #[serde(rename = "$schema", default, skip_serializing_if = "Option::is_none")]
    pub schema: Option<String>,
    /// Short machine name, e.g. `soccer-ten-weeks`.
    pub id: String,
    /// The languages every text is written in (English first).
    pub languages: Vec<String>,
    /// Title per language.
    pub title: Text,
    /// The league the course prepares for.
    pub challenge: Challenge,
    /// Who it is for and what it reaches, per language (Markdown).
    pub description: Text,
    /// How long one club meeting is, in minutes (a week's lessons should fit in it).
    pub minutes_per_week: u32,
    /// The weeks, in order.
    pub weeks: Vec<Week>,
    /// The class tournament that ends the course.
    pub final_tournament: FinalTournament,
}

/// One week of a course.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Week {
    /// What the week is about, per language.
    pub title: Text,
    /// Its lessons, `PACK#LESSON`, in order.
    pub lessons: Vec<String>,
    /// A note for the teacher, per language (Markdown).
    pub notes: Text,
}

/// The tournament at the end of a course, started from the dashboard with the students' hand-ins.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FinalTournament {
    /// The lesson whose hand-ins play, `PACK#LESSON`.
    pub lesson: String,
    /// `round-robin`, `knockout` or `friendship` for Soccer; left out for Rescue and Dance (time trial, showcase).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub format: Option<String>,
    /// Seeds (runs per team, or rounds), 1–5.
    pub seeds: u32,
    /// Minutes of one match or run, 1–20.
    pub minutes: u32,
    /// How to run the day, per language (Markdown).
    pub notes: Text,
}

/// `(file, JSON text)` of every built-in plan.
pub const PLANS: &[(&str, &str)] = &[
    ("lessons/plans/rescue-line.json", include_str!("../plans/rescue-line.json")),
    ("lessons/plans/soccer.json", include_str!("../plans/soccer.json")),
    ("lessons/plans/dance.json", include_str!("../plans/dance.json")),
];

/// The most a week may ask beyond the meeting's minutes (a lesson can finish at home or the next week).
pub const WEEK_SLACK_MINUTES: u32 = 15;

/// Every built-in plan, parsed once (a broken one is a bug a test catches).
pub fn builtin_plans() -> &'static [CoursePlan] {
    static PARSED: std::sync::OnceLock<Vec<CoursePlan>> = std::sync::OnceLock::new();
    PARSED
        .get_or_init(|| PLANS.iter().filter_map(|(file, text)| sim_core::data::parse_strict(file, text).ok()).collect())
}

/// The JSON Schema of a course plan, as committed in `lessons/schema/course-plan.schema.json`.
pub fn plan_schema() -> String {
    let mut text = serde_json::to_string_pretty(&schemars::schema_for!(CoursePlan)).unwrap_or_default();
    text.push('\n');
    text
}

/// Everything wrong with `plan` against the lessons in `packs`.
pub fn plan_problems(plan: &CoursePlan, packs: &[LessonPack]) -> Vec<PackProblem> {
    let mut problems = Vec::new();
    let at = format!("plan {}", plan.id);
    let mut report = |field: String, message: String| problems.push(PackProblem { at: at.clone(), field, message });
    let texts = |field: String, text: &Text, report: &mut dyn FnMut(String, String)| {
        for language in crate::verify::untranslated(&plan.languages, text) {
            report(field.clone(), format!("has no '{language}' text"));
        }
    };
    if plan.languages.first().map(String::as_str) != Some("en") {
        report("languages".into(), "list the plan's languages with English first, e.g. [\"en\", \"ja\"]".into());
    }
    texts("title".into(), &plan.title, &mut report);
    texts("description".into(), &plan.description, &mut report);
    if plan.weeks.is_empty() {
        report("weeks".into(), "a plan needs at least one week".into());
    }
    let mut seen: Vec<&str> = Vec::new();
    for (w, week) in plan.weeks.iter().enumerate() {
        let field = format!("weeks[{w}]");
        texts(format!("{field}.title"), &week.title, &mut report);
        texts(format!("{field}.notes"), &week.notes, &mut report);
        let mut minutes = 0;
        for (l, id) in week.lessons.iter().enumerate() {
            match crate::find(packs, id) {
                Err(message) => report(format!("{field}.lessons[{l}]"), message),
                Ok((_, lesson)) => minutes += lesson.minutes,
            }
            if seen.contains(&id.as_str()) {
                report(format!("{field}.lessons[{l}]"), format!("'{id}' is already taught in an earlier week"));
            }
            seen.push(id);
        }
        if minutes > plan.minutes_per_week + WEEK_SLACK_MINUTES {
            report(
                format!("{field}.lessons"),
                format!(
                    "the lessons take {minutes} min, more than a {} min meeting: move one to another week",
                    plan.minutes_per_week
                ),
            );
        }
    }
    let tournament = &plan.final_tournament;
    texts("final_tournament.notes".into(), &tournament.notes, &mut report);
    match crate::find(packs, &tournament.lesson) {
        Err(message) => report("final_tournament.lesson".into(), message),
        Ok((_, lesson)) => {
            let soccer = lesson.challenge == Challenge::Soccer;
            match (&tournament.format, soccer) {
                (Some(format), true) if !["round-robin", "knockout", "friendship"].contains(&format.as_str()) => {
                    report(
                        "final_tournament.format".into(),
                        format!("'{format}' is not round-robin, knockout or friendship"),
                    )
                }
                (None, true) => report("final_tournament.format".into(), "a Soccer tournament needs a format".into()),
                (Some(_), false) => report(
                    "final_tournament.format".into(),
                    "only Soccer tournaments have a format (Rescue is a time trial, Dance a showcase)".into(),
                ),
                _ => {}
            }
            if !seen.contains(&tournament.lesson.as_str()) {
                report("final_tournament.lesson".into(), "the course never teaches this lesson".into());
            }
        }
    }
    if !(1..=5).contains(&tournament.seeds) {
        report("final_tournament.seeds".into(), format!("{}: play 1 to 5", tournament.seeds));
    }
    if !(1..=20).contains(&tournament.minutes) {
        report("final_tournament.minutes".into(), format!("{}: 1 to 20 minutes", tournament.minutes));
    }
    problems
}

/// A plan as Markdown in `language`: the weeks with their lessons and notes, then every lesson's guide. The words
/// around the plan's own texts are the dashboard's (`teacher.plan_*` in `assets/i18n/LANG.json`).
pub fn plan_markdown(plan: &CoursePlan, packs: &[LessonPack], language: &str) -> String {
    use crate::pack::localised;
    let say = |key: &str, params: &[(&str, String)]| crate::messages::say(language, key, params);
    let mut out =
        format!("# {}\n\n{}\n\n", localised(&plan.title, language), localised(&plan.description, language).trim());
    let weeks: Vec<Vec<_>> = plan
        .weeks
        .iter()
        .map(|week| week.lessons.iter().filter_map(|id| crate::find(packs, id).ok()).collect())
        .collect();
    for (w, (week, found)) in plan.weeks.iter().zip(&weeks).enumerate() {
        let minutes: u32 = found.iter().map(|(_, l)| l.minutes).sum();
        let params = [
            ("n", (w + 1).to_string()),
            ("title", localised(&week.title, language).to_owned()),
            ("minutes", minutes.to_string()),
        ];
        out.push_str(&format!("## {}\n\n", say("teacher.plan_week", &params)));
        for (pack, lesson) in found {
            out.push_str(&format!("- {}\n", crate::guide::lesson_line(pack, lesson, language)));
        }
        out.push_str(&format!("\n{}\n\n", localised(&week.notes, language).trim()));
    }
    let tournament = &plan.final_tournament;
    out.push_str(&format!(
        "## {}\n\n{} — {}\n\n",
        say("teacher.plan_final", &[]),
        tournament.lesson,
        localised(&tournament.notes, language).trim()
    ));
    for (pack, lesson) in weeks.iter().flatten() {
        out.push_str(&crate::guide::guide_markdown(pack, lesson, language));
    }
    out
}
