//! The lesson-pack format: a pack (id, version, titles in several languages, author, licence) and its ordered
//! lessons (texts, scenario, kit, allowed API, starter program, checks, hints, reference solution, skills, the
//! maths connection, a report question, the time it takes). Plain `serde` types; the JSON Schema in
//! `lessons/schema/lesson-pack.schema.json` is generated from them.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use sim_core::Scenario;

use crate::check::Check;

/// A text in several languages: `{ "en": "…", "ja": "…" }` (Markdown where the field says so).
pub type Text = BTreeMap<String, String>;

/// The text in `language`, else in English, else the first there is.
pub fn localised<'a>(text: &'a Text, language: &str) -> &'a str {
    text.get(language).or_else(|| text.get("en")).or_else(|| text.values().next()).map_or("", String::as_str)
}

/// A lesson pack: a course of lessons a teacher can publish to a class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LessonPack {
    /// The schema the file follows, for editors (e.g. `../schema/lesson-pack.schema.json`); ignored.
    #[serde(rename = "$schema", default, skip_serializing_if = "Option::is_none")]
    pub schema: Option<String>,
    /// Short machine name, e.g. `first-steps`; lessons are named `PACK#LESSON`.
    pub id: String,
    /// Version of the pack, e.g. `1.0.0`: a grade names the version it was given with.
    pub version: String,
    /// The languages every text of the pack is written in, e.g. `["en", "ja"]` (English first).
    pub languages: Vec<String>,
    /// Title per language.
    pub title: Text,
    /// What the pack teaches, per language (Markdown).
    pub description: Text,
    /// Who wrote it.
    pub author: String,
    /// Its licence, e.g. `CC-BY-4.0`.
    pub licence: String,
    /// The lessons, in teaching order.
    pub lessons: Vec<Lesson>,
}

/// One lesson: a goal, a story, a starting point, checks and help.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Lesson {
    /// Short machine name, unique in the pack, e.g. `drive-forward`.
    pub id: String,
    /// Title per language.
    pub title: Text,
    /// The lesson itself per language (Markdown): the story, the goal, what to try.
    pub text: Text,
    /// Which RoboCupJunior challenge it prepares for.
    pub challenge: Challenge,
    /// Where the robot drives: a built-in scenario name or a scenario written out.
    pub scenario: ScenarioRef,
    /// The program slot the student's program goes in (the scenario's first robot when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slot: Option<String>,
    /// A robot kit for that slot instead of the scenario's (a built-in kit name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kit: Option<String>,
    /// Which robot-API functions (and so which blocks) the lesson offers; all when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub allowed: Option<Vec<String>>,
    /// The program students start from.
    pub starter: Program,
    /// What a solution must do; the grade is their weighted share.
    pub checks: Vec<Check>,
    /// Hints, shown one at a time, per language.
    #[serde(default)]
    pub hints: Vec<Text>,
    /// A solution that passes every check (`arena lessons check` proves it).
    pub solution: Program,
    /// The skills it trains.
    pub skills: Vec<Skill>,
    /// The maths in the lesson, made explicit, per language (Markdown).
    pub maths: Text,
    /// A short question for the student's report, per language.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<Text>,
    /// About how long the lesson takes, in minutes.
    pub minutes: u32,
}

/// The RoboCupJunior challenge a lesson prepares for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Challenge {
    /// Driving, sensors and programming basics.
    Basics,
    /// Soccer.
    Soccer,
    /// Rescue Line.
    RescueLine,
    /// Dance (OnStage).
    Dance,
}

/// A program: Python text, and/or the blocks it was made with (Blockly's JSON; the Python is what runs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Program {
    /// The Python source.
    #[serde(default)]
    pub python: String,
    /// The blocks (Blockly workspace JSON), for lessons that start in the block editor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<serde_json::Value>,
}

/// A scenario by built-in name or written out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum ScenarioRef {
    /// The name of a built-in scenario, e.g. `sandbox`.
    Named(String),
    /// A scenario written out in the lesson.
    Inline(Box<Scenario>),
}

impl ScenarioRef {
    /// The scenario, or why there is none.
    pub fn resolve(&self) -> Result<Scenario, String> {
        match self {
            Self::Named(name) => sim_core::builtin::scenario(name)
                .ok_or_else(|| {
                    let known: Vec<&str> = sim_core::builtin::SCENARIOS.iter().map(|(n, _, _)| *n).collect();
                    format!("there is no built-in scenario called '{name}' (built-in: {})", known.join(", "))
                })?
                .map_err(|e| e.to_string()),
            Self::Inline(scenario) => Ok((**scenario).clone()),
        }
    }
}

/// Whether `name` is a robot-API function (or one of the Python dance moves), as a lesson's `allowed` list names them.
pub fn is_robot_function(name: &str) -> bool {
    sim_core::api::FUNCTIONS.iter().any(|f| f.name == name) || sim_core::brain::dance_moves::MOVE_NAMES.contains(&name)
}

/// The skills RoboCupJunior students report learning (Sklar, Eguchi and Johnson, RoboCup 2002).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Skill {
    /// Mathematics.
    Math,
    /// Physics.
    Physics,
    /// Programming.
    Programming,
    /// Mechanical engineering.
    Mechanics,
    /// Electronics.
    Electronics,
    /// General science.
    Science,
    /// Communication (writing, presenting).
    Communication,
    /// Teamwork.
    Teamwork,
    /// Personal development.
    Personal,
}

impl Skill {
    /// Every skill, in the order above.
    pub const ALL: [Self; 9] = [
        Self::Math,
        Self::Physics,
        Self::Programming,
        Self::Mechanics,
        Self::Electronics,
        Self::Science,
        Self::Communication,
        Self::Teamwork,
        Self::Personal,
    ];

    /// The name used in pack files, e.g. `math`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Math => "math",
            Self::Physics => "physics",
            Self::Programming => "programming",
            Self::Mechanics => "mechanics",
            Self::Electronics => "electronics",
            Self::Science => "science",
            Self::Communication => "communication",
            Self::Teamwork => "teamwork",
            Self::Personal => "personal",
        }
    }
}

impl LessonPack {
    /// The lesson called `id`.
    pub fn lesson(&self, id: &str) -> Option<&Lesson> {
        self.lessons.iter().find(|l| l.id == id)
    }
}

impl Lesson {
    /// The scenario the lesson runs in, with its kit applied, or why it cannot be had.
    pub fn scenario(&self) -> Result<Scenario, String> {
        self.scenario_from(&self.scenario)
    }

    /// `reference` (the lesson's scenario or a check's) with the lesson's kit applied.
    pub fn scenario_from(&self, reference: &ScenarioRef) -> Result<Scenario, String> {
        let mut scenario = reference.resolve()?;
        if let Some(kit) = &self.kit {
            let slot = self.slot_in(&scenario)?;
            if let Some(robot) = scenario.robots.iter_mut().find(|r| r.slot == slot) {
                robot.kit = sim_core::data::scenario::KitRef::Named(kit.clone());
            }
        }
        Ok(scenario)
    }

    /// The slot the student's program goes in, checked against `scenario`.
    pub fn slot_in(&self, scenario: &Scenario) -> Result<String, String> {
        match &self.slot {
            Some(slot) if scenario.robots.iter().any(|r| &r.slot == slot) => Ok(slot.clone()),
            Some(slot) => Err(format!("the scenario '{}' has no robot slot '{slot}'", scenario.name)),
            None => {
                scenario.robots.first().map(|r| r.slot.clone()).ok_or_else(|| "the scenario has no robot".to_owned())
            }
        }
    }
}
