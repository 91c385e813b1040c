//! The teacher's guide of a lesson: what students learn, what they need first, where they usually go wrong, the
//! answers to the lesson's maths and report questions, a rubric and a timing. It is data in the pack (the
//! lesson's `guide`), shown on the teacher's dashboard, beside the lesson to a signed-in teacher, and printed by
//! `arena lessons guide`; never in a student's lesson view.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::pack::{Lesson, LessonPack, Text, localised};

/// A lesson's page for the teacher.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Guide {
    /// What a student can do after the lesson, per language (Markdown, a short list).
    pub objectives: Text,
    /// Lessons to have done first: `LESSON` in this pack or `PACK#LESSON`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub prerequisites: Vec<String>,
    /// Where students usually go wrong and what to say, per language (Markdown).
    pub misconceptions: Text,
    /// The answers to the lesson's maths note and report question, per language (Markdown).
    pub answers: Text,
    /// How to judge the report and the program beyond the grade, per language (Markdown: levels).
    pub rubric: Text,
    /// How the lesson's minutes are spent, per language, e.g. "5 min demo · 25 min coding · 10 min report".
    pub timing: Text,
}

impl Guide {
    /// The guide's texts with their field names, for checks that every one is written in every language.
    pub fn texts(&self) -> [(&'static str, &Text); 5] {
        [
            ("objectives", &self.objectives),
            ("misconceptions", &self.misconceptions),
            ("answers", &self.answers),
            ("rubric", &self.rubric),
            ("timing", &self.timing),
        ]
    }
}

/// A lesson's guide as Markdown in `language`, headed by the lesson's id, title and minutes.
pub fn guide_markdown(pack: &LessonPack, lesson: &Lesson, language: &str) -> String {
    // The headings are the page's (`guide.*` in `assets/i18n/LANG.json`): a new language is one more file.
    let say = |key: &str| crate::messages::say(language, key, &[]);
    let mut out = format!("## {}\n\n", lesson_line(pack, lesson, language));
    let Some(guide) = &lesson.guide else {
        out.push_str(&say("guide.none"));
        out.push_str("\n\n");
        return out;
    };
    let section = |out: &mut String, key: &str, body: &str| {
        out.push_str(&format!("### {}\n\n{}\n\n", say(&format!("guide.{key}")), body.trim()));
    };
    section(&mut out, "objectives", localised(&guide.objectives, language));
    if !guide.prerequisites.is_empty() {
        section(&mut out, "prerequisites", &guide.prerequisites.join(", "));
    }
    section(&mut out, "misconceptions", localised(&guide.misconceptions, language));
    if let Some(question) = &lesson.report {
        section(&mut out, "report", localised(question, language));
    }
    section(&mut out, "answers", localised(&guide.answers, language));
    section(&mut out, "rubric", localised(&guide.rubric, language));
    section(&mut out, "timing", localised(&guide.timing, language));
    out
}

/// A lesson as one line in `language`: its title, `PACK#LESSON` id and minutes.
pub fn lesson_line(pack: &LessonPack, lesson: &Lesson, language: &str) -> String {
    let params = [
        ("title", localised(&lesson.title, language).to_owned()),
        ("id", format!("{}#{}", pack.id, lesson.id)),
        ("minutes", lesson.minutes.to_string()),
    ];
    crate::messages::say(language, "guide.heading", &params)
}

/// A prerequisite as a full `PACK#LESSON` id (a bare `LESSON` is in `pack`).
pub fn full_id(pack: &LessonPack, prerequisite: &str) -> String {
    if prerequisite.contains('#') { prerequisite.to_owned() } else { format!("{}#{prerequisite}", pack.id) }
}
