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
    /// More slots that run the student's program: a team whose robots all run one program, as RCJ teams often
    /// load the same program on both robots (they tell each other apart by what they sense and say on the team
    /// radio). The checks watch `slot`'s robot; a `roles` check watches the whole team.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub also_in: Vec<String>,
    /// What the student hands in: a program (the default), or a Rescue Line course made in the course editor
    /// (`course`), which only `breaks_robot` checks judge.
    #[serde(default, skip_serializing_if = "HandIn::is_program")]
    pub hand_in: HandIn,
    /// A robot kit for that slot instead of the scenario's: a built-in kit's name, or a kit written out (the kit
    /// builder's JSON).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kit: Option<sim_core::data::scenario::KitRef>,
    /// Students may hand in their own robot kit (built in the kit builder) with their program; without this every
    /// student's program runs on the lesson's robot. A soccer lesson's kits must also pass its league's inspection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub own_kit: Option<OwnKit>,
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
    /// The teacher's guide: objectives, prerequisites, misconceptions, answers, rubric, timing (see
    /// [`crate::guide`]). Not shown in a student's lesson view.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guide: Option<crate::guide::Guide>,
    /// More setups every check that runs the program is also run in (another start, another seed, weaker
    /// motors, another course), so that timing cannot stand in for sensing: a check passes only when it passes in
    /// the lesson's own setup and in every one of these.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub conditions: Vec<Condition>,
    /// The most a submission can earn while a required check fails, 0–100 (50 when left out): a lesson that was
    /// not done is not 80 %.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cap_when_required_fails: Option<u32>,
    /// Submissions that look like solutions but do not show the skill (stand still, time instead of sense, an
    /// unused `def`…): `arena lessons check` proves that each one fails.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub adversarial: Vec<Example>,
    /// Other correct solutions (a `while` instead of a `for`, another route): `arena lessons check` proves that
    /// each one passes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub alternatives: Vec<Example>,
}

/// The cap when a lesson leaves [`Lesson::cap_when_required_fails`] out.
pub const DEFAULT_CAP_WHEN_REQUIRED_FAILS: u32 = 50;

/// Another setup the lesson's runs are repeated in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// What is different, per language, as the student reads it in a result: e.g. "with the robot starting
    /// 40 cm nearer the wall".
    pub name: Text,
    /// Run with this seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The student's robot starts here instead.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<StartPose>,
    /// The student's robot's motors reach only this share of their top speed, 10–100 % (tired batteries); plain DC
    /// motors push with the same share of their stall force, so a climb takes the same speed off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_speed_pct: Option<f32>,
    /// The student's robot carries this much more, 1–2000 g (a bigger battery, a metal frame): plain DC motors feel
    /// it on a climb.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload_g: Option<f32>,
    /// The ball (the scenario's first) starts here instead, `[x, y]` in cm, lying still (unless `shot` rolls it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball: Option<[f32; 2]>,
    /// The ball (the scenario's first) starts rolling at this point at this speed: a shot for a goalkeeper to
    /// save.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shot: Option<Shot>,
    /// Dance: the music is this built-in song instead (`march`, `matsuri`, `waltz`, `pop-beat`), so that a routine
    /// that keeps to the beat with `beat()` and `wait_until_beat()` dances at any tempo and one timed in
    /// milliseconds does not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub music: Option<String>,
    /// Another scenario instead of the lesson's (a check with its own scenario keeps it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<ScenarioRef>,
}

/// A ball rolled at a point, as a coach rolls it at the goal for a keeper to save.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Shot {
    /// The point it rolls towards, `[x, y]` in cm (e.g. a corner of the goal's mouth).
    pub at: [f32; 2],
    /// How fast it starts, in cm/s (it slows as it rolls; a robot's kick is about 250).
    pub speed_cm_per_s: f32,
}

impl Shot {
    /// The velocity of a ball at `from` rolled at this shot's point, in cm/s, or why there is none.
    pub fn velocity_from(&self, from: [f32; 2]) -> Result<[f32; 2], String> {
        let (dx, dy) = (self.at[0] - from[0], self.at[1] - from[1]);
        let length = (dx * dx + dy * dy).sqrt(); // IEEE square root: the same in wasm
        // The scenario's own limit on a ball's start speed: a shot the scenario would refuse is refused here, by name.
        let fastest = sim_core::data::scenario::MAX_BALL_SPEED_CM_PER_S;
        if !(1.0..=fastest).contains(&self.speed_cm_per_s) {
            return Err(format!("shot.speed_cm_per_s {}: give a speed from 1 to {fastest} cm/s", self.speed_cm_per_s));
        }
        if !length.is_finite() || length < 1.0 {
            return Err(format!("shot.at {:?}: the ball starts there; aim the shot somewhere else", self.at));
        }
        Ok([dx / length * self.speed_cm_per_s, dy / length * self.speed_cm_per_s])
    }
}

/// Where a robot starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    /// x in cm.
    pub x_cm: f32,
    /// y in cm.
    pub y_cm: f32,
    /// Heading in degrees (0 = facing +y, 90 = facing −x).
    #[serde(default)]
    pub heading_deg: f32,
}

/// What a lesson's students hand in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum HandIn {
    /// A program (Python, or blocks and the Python they make).
    #[default]
    Program,
    /// A Rescue Line course made in the course editor (its JSON).
    Course,
}

impl HandIn {
    /// Whether it is the default, a program.
    pub fn is_program(&self) -> bool {
        *self == Self::Program
    }
}

/// A submission kept with a lesson to test its checks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Example {
    /// What it is, e.g. "stands still" or "waits a tuned time instead of reading the sensor".
    pub name: String,
    /// The Python (none in a lesson whose hand-in is a course).
    #[serde(default)]
    pub python: String,
    /// The blocks, when it is a blocks hand-in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<serde_json::Value>,
    /// The course, in a lesson whose hand-in is a course (the course editor's JSON).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub course: Option<serde_json::Value>,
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
    /// The course (the course editor's JSON), for a lesson whose hand-in is a course: the starter's is the course
    /// the editor opens with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub course: Option<serde_json::Value>,
}

/// A scenario by built-in name or written out.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum ScenarioRef {
    /// The name of a built-in scenario, e.g. `sandbox`.
    Named(String),
    /// A scenario written out in the lesson.
    Inline(Box<Scenario>),
}

/// A name is a string; anything else is read as a scenario, and its own error (the field inside the scenario and
/// what is wrong with it) is the error — not serde's "did not match any variant of untagged enum".
impl<'de> Deserialize<'de> for ScenarioRef {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let value = serde_json::Value::deserialize(deserializer)?;
        if let serde_json::Value::String(name) = value {
            return Ok(Self::Named(name));
        }
        let mut scenario: Scenario = serde_path_to_error::deserialize(value).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            if path == "." {
                serde::de::Error::custom(format!("a scenario (its name, or the scenario written out): {inner}"))
            } else {
                serde::de::Error::custom(format!("at `{path}` in the scenario: {inner}"))
            }
        })?;
        // As a scenario file is loaded: a random Rescue course is made from the scenario's own seed (serde alone
        // leaves the course of the default seed under a scenario that says another).
        scenario
            .remake_random_course()
            .map_err(|e| serde::de::Error::custom(format!("at `arena` in the scenario: {e}")))?;
        Ok(Self::Inline(Box::new(scenario)))
    }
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

/// What a lesson asks of a student's own robot kit, beyond being a valid kit.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OwnKit {
    /// The largest robot: it must fit a cylinder of this diameter (chassis, wheels and sensors), in cm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_diameter_cm: Option<f32>,
    /// The heaviest robot, in grams.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_mass_g: Option<f32>,
}

impl OwnKit {
    /// Why `kit` does not meet these limits, if it does not.
    pub fn refuses(&self, kit: &sim_core::data::kit::RobotKit) -> Option<String> {
        sim_core::soccer::RobotLimits { max_diameter_cm: self.max_diameter_cm, max_mass_g: self.max_mass_g }
            .inspect(kit)
    }
}

impl Lesson {
    /// The lesson as a student with their own `kit` has it: that kit on the student's robot. Refused when the
    /// lesson does not take own kits, or the kit breaks the lesson's limits or its league's inspection.
    pub fn with_own_kit(&self, kit: sim_core::data::kit::RobotKit) -> Result<Lesson, String> {
        let Some(own) = &self.own_kit else {
            return Err(
                "this lesson gives everyone the same robot: hand in your program without a kit of your own".to_owned()
            );
        };
        if let Some(message) = own.refuses(&kit) {
            return Err(message);
        }
        let lesson = Lesson { kit: Some(sim_core::data::scenario::KitRef::Inline(Box::new(kit))), ..self.clone() };
        // Inspected where it will play: in every setup of every check (another scenario's rules, a condition's
        // payload, a costume's weight), so the grader never meets a robot the referee turns away.
        let references: Vec<Option<&ScenarioRef>> =
            std::iter::once(None).chain(self.checks.iter().map(|c| c.scenario.as_ref())).collect();
        for reference in references {
            for condition in lesson.setups() {
                let Ok(scenario) = lesson.scenario_in(reference, condition) else { continue };
                if let Err(sim_core::world::WorldError::Inspection { message, .. }) =
                    sim_core::World::new(scenario, BTreeMap::new())
                {
                    return Err(message);
                }
            }
        }
        Ok(lesson)
    }

    /// The scenario the lesson runs in, with its kit applied, or why it cannot be had.
    pub fn scenario(&self) -> Result<Scenario, String> {
        self.scenario_from(&self.scenario)
    }

    /// The most a submission earns while a required check fails.
    pub fn cap_when_required_fails(&self) -> u32 {
        self.cap_when_required_fails.unwrap_or(DEFAULT_CAP_WHEN_REQUIRED_FAILS).min(100)
    }

    /// The setups every run-based check is tried in: the lesson's own (`None`), then each of its conditions.
    pub fn setups(&self) -> Vec<Option<&Condition>> {
        std::iter::once(None).chain(self.conditions.iter().map(Some)).collect()
    }

    /// `reference` (a check's scenario, or none for the lesson's) in `condition`: its scenario, seed, start and
    /// motors applied on top of the lesson's kit.
    pub fn scenario_in(
        &self,
        reference: Option<&ScenarioRef>,
        condition: Option<&Condition>,
    ) -> Result<Scenario, String> {
        let reference = reference.or_else(|| condition.and_then(|c| c.scenario.as_ref())).unwrap_or(&self.scenario);
        let mut scenario = self.scenario_from(reference)?;
        let Some(condition) = condition else { return Ok(scenario) };
        if let Some(seed) = condition.seed {
            scenario.override_run(Some(seed), None)?;
        }
        if let Some([x, y]) = condition.ball {
            let ball = scenario.balls.first_mut().ok_or("the condition moves the ball, and the scenario has none")?;
            ball.x_cm = x;
            ball.y_cm = y;
            // Moved, it lies still unless the condition rolls it too: the scenario's own roll was aimed from where
            // the scenario put the ball.
            ball.velocity_cm_per_s = [0.0, 0.0];
        }
        if let Some(shot) = &condition.shot {
            let ball = scenario.balls.first_mut().ok_or("the condition rolls the ball, and the scenario has none")?;
            ball.velocity_cm_per_s = shot.velocity_from([ball.x_cm, ball.y_cm])?;
        }
        if let Some(name) = &condition.music {
            let sim_core::data::scenario::Scoring::Dance { music, .. } = &mut scenario.scoring else {
                return Err(format!("the condition plays the song '{name}', and the scenario is not a dance"));
            };
            *music = sim_core::builtin::song(name).map_err(|e| e.message())?;
        }
        let slot = self.slot_in(&scenario)?;
        let Some(robot) = scenario.robots.iter_mut().find(|r| r.slot == slot) else { return Ok(scenario) };
        if let Some(start) = condition.start {
            robot.x_cm = start.x_cm;
            robot.y_cm = start.y_cm;
            robot.heading_deg = start.heading_deg;
        }
        if condition.motor_speed_pct.is_none() && condition.payload_g.is_none() {
            return Ok(scenario);
        }
        let mut kit = robot.kit.resolve().map_err(|e| e.to_string())?;
        if let Some(pct) = condition.motor_speed_pct {
            if !(10.0..=100.0).contains(&pct) {
                return Err(format!("motor_speed_pct {pct}: give a share of the top speed from 10 to 100"));
            }
            let motor = kit.drive.motor_mut();
            motor.max_wheel_speed_cm_per_s *= pct / 100.0;
            if let Some(push) = &mut motor.stall_push_n {
                *push *= pct / 100.0;
            }
            kit.name = format!("{} ({pct} % motors)", kit.name);
        }
        if let Some(grams) = condition.payload_g {
            if !(1.0..=2000.0).contains(&grams) {
                return Err(format!("payload_g {grams}: give a load from 1 to 2000 g"));
            }
            kit.mass_g += grams;
            kit.name = format!("{} (+{grams} g)", kit.name);
        }
        robot.kit = sim_core::data::scenario::KitRef::Inline(Box::new(kit));
        Ok(scenario)
    }

    /// `reference` (the lesson's scenario or a check's) with the lesson's kit applied.
    pub fn scenario_from(&self, reference: &ScenarioRef) -> Result<Scenario, String> {
        let mut scenario = reference.resolve()?;
        if let Some(kit) = &self.kit {
            let slot = self.slot_in(&scenario)?;
            if let Some(robot) = scenario.robots.iter_mut().find(|r| r.slot == slot) {
                robot.kit = kit.clone();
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
