//! Checks: what a submission must do for a lesson. Each is data (a `kind` and its numbers), composable (a lesson
//! lists several, each with a weight) and explained to the student in their language by the grader.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::pack::{ScenarioRef, Text};

/// One check of a lesson: its `kind` and that kind's fields, with the common fields beside them.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct Check {
    /// What is checked.
    #[serde(flatten)]
    pub kind: CheckKind,
    /// Its share of the grade against the other checks' weights (1 when left out).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub weight: f64,
    /// A message per language shown instead of the built-in description of the check.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<Text>,
    /// Run in this scenario instead of the lesson's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<ScenarioRef>,
    /// The seed of the run (the scenario's when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// How long the run lasts, in seconds (the scenario's when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_secs: Option<f32>,
    /// Whether the lesson is not done without this check: when a required check fails the grade is capped, and
    /// the checks that are not required earn only the share of the required ones earned. Left out: the checks of
    /// what the robot does are required (`reach`, `end_in`, `travel`, `on_line`, `laps`, `rescue`, `soccer`,
    /// `dance`, `expression`), the checks of how the program is written are not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub required: Option<bool>,
}

impl Check {
    /// Whether the lesson is not done without this check (see [`Check::required`]).
    pub fn is_required(&self) -> bool {
        self.required.unwrap_or(
            self.kind.needs_a_run() && !matches!(self.kind, CheckKind::WallHits { .. } | CheckKind::NoErrors {}),
        )
    }
}

/// The fields every check may have beside its kind's.
const COMMON_FIELDS: [&str; 6] = ["weight", "message", "scenario", "seed", "duration_secs", "required"];

/// Strict: serde cannot refuse unknown fields next to a flattened enum, so the common fields are taken out first
/// and the rest must be exactly one kind's fields.
impl<'de> Deserialize<'de> for Check {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::Error as _;
        let mut fields = serde_json::Map::<String, serde_json::Value>::deserialize(deserializer)?;
        let mut take = |name: &str| fields.remove(name);
        fn parse<T: serde::de::DeserializeOwned, E: serde::de::Error>(
            name: &str,
            value: serde_json::Value,
        ) -> Result<T, E> {
            serde_json::from_value(value).map_err(|e| E::custom(format!("{name}: {e}")))
        }
        let weight = take(COMMON_FIELDS[0]).map(|v| parse(COMMON_FIELDS[0], v)).transpose()?.unwrap_or(1.0);
        let message = take(COMMON_FIELDS[1]).map(|v| parse(COMMON_FIELDS[1], v)).transpose()?;
        let scenario = take(COMMON_FIELDS[2]).map(|v| parse(COMMON_FIELDS[2], v)).transpose()?;
        let seed = take(COMMON_FIELDS[3]).map(|v| parse(COMMON_FIELDS[3], v)).transpose()?;
        let duration_secs = take(COMMON_FIELDS[4]).map(|v| parse(COMMON_FIELDS[4], v)).transpose()?;
        let required = take(COMMON_FIELDS[5]).map(|v| parse(COMMON_FIELDS[5], v)).transpose()?;
        let kind = CheckKind::deserialize(serde_json::Value::Object(fields))
            .map_err(|e| D::Error::custom(format!("{e} (every check may also have: {})", COMMON_FIELDS.join(", "))))?;
        Ok(Self { kind, weight, message, scenario, seed, duration_secs, required })
    }
}

fn one() -> f64 {
    1.0
}

fn is_one(value: &f64) -> bool {
    *value == 1.0
}

/// What a check looks at.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CheckKind {
    /// The robot gets into a zone (its centre inside), within a time.
    Reach {
        /// The zone.
        zone: Zone,
        /// Seconds it may take (the whole run when left out).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        within_secs: Option<f32>,
    },
    /// The robot gets to the ball (the scenario's first): its centre within `within_cm` of the ball's centre, within
    /// a time. Unlike `reach`, the target is wherever the ball is, so a condition that moves the ball tells
    /// looking from driving a fixed route.
    ReachBall {
        /// How near the centres must come, in cm (a Lightweight robot touching the IR ball: about 15).
        within_cm: f32,
        /// Seconds it may take (the whole run when left out).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        within_secs: Option<f32>,
        /// The ball may be moved at most this far from where it started in the whole run, in cm: the robot creeps up
        /// on the ball and stops at it instead of knocking it away (a robot that rams the ball is near it before it
        /// pushes it, so only the whole run tells).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_push_cm: Option<f32>,
    },
    /// The robot is inside a zone when the run ends (parked in a garage, back at the start).
    EndIn {
        /// The zone.
        zone: Zone,
    },
    /// The robot's centre stays inside a zone for at least a share of the run (a goalkeeper near its goal).
    StayIn {
        /// The zone.
        zone: Zone,
        /// Percent of the run, 0–100.
        min_pct: f32,
    },
    /// Dance: the robot moves as the mirror image of another robot across the stage's centre line (left and right
    /// swapped): from their starts, its sideways moves are the other's reversed, its forward and back moves the
    /// same, and its turns the other's the other way round. Measured from the robots' positions and headings, so a
    /// copy that is not mirrored fails whatever the beat metrics say.
    Mirror {
        /// The robot to mirror, e.g. `robot1`.
        of: String,
        /// Percent of the run the two must be mirror images, 0–100.
        min_pct: f32,
        /// How far off a mirror image may be, in cm (10 when left out); headings may be off by 20°.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        within_cm: Option<f32>,
    },
    /// The robot drives at least this far.
    Travel {
        /// Path length in cm.
        min_cm: f32,
    },
    /// Line following: the robot's floor sensors stay on the line at least this share of the run.
    OnLine {
        /// Percent of the run, 0–100.
        min_pct: f32,
    },
    /// Line following: the robot goes round the line's centre (the scenario's `lap_center`) this many times;
    /// part of a lap earns part of the check, so a robot that sits on the line earns nothing.
    Laps {
        /// Laps, e.g. 1 or 0.5 (half way round).
        min: f32,
    },
    /// Rescue Line: the run's score and lack of progress.
    Rescue {
        /// Points at least.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        min_points: Option<u32>,
        /// Lack-of-progress calls at most.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_lack_of_progress: Option<u32>,
        /// The robot must reach the exit.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        exit: bool,
    },
    /// Soccer: matches against a built-in bot over several seeds (match n in the lesson's setup or one of its
    /// conditions, taken in turn).
    Soccer {
        /// The opponent, e.g. `bot:level1`, put in every slot of the other team.
        opponent: String,
        /// How many matches (seeds 1 … n).
        seeds: u32,
        /// Goals scored over all matches, at least.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        min_goals: Option<u32>,
        /// Matches won, at least.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        min_wins: Option<u32>,
        /// Goals let in over all matches, at most (a goalkeeper is judged on what it keeps out).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_conceded: Option<u32>,
        /// Fouls over all matches, at most: out of bounds, pushing, too long in a penalty area and a ball kicked
        /// out called on the student's robot, and multiple defence called on its team (the call names the robot
        /// further from the ball, often the goalkeeper the student's robot crowded); a "pushed out" is no foul.
        /// Lightweight and Open play clean: a robot that is often off the field is no striker.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_fouls: Option<u32>,
        /// Count only the goals the student's own robot scored (it touched the ball last), not a teammate's or an
        /// opponent's own goal: for a striker in a team.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        scored_by_robot: bool,
    },
    /// Soccer, a team of two whose robots both run the student's program (the lesson's `also_in`): matches
    /// against a built-in bot (as `soccer`: the same runs when the seeds and duration agree), watching how the two
    /// share the work. Each robot shows its role with its LED: `attack_led` while it attacks, `guard_led` while it
    /// guards the goal. The goal counts as guarded while one robot shows each colour and the guard is within
    /// `guard_cm` of the middle of its goal line (or on its way back, 3 s after a swap); a swap — the two trading
    /// colours and keeping them for half a second — counts as sensible when the robot taking over the attack is the
    /// nearer to the ball. A team that
    /// swaps on a timer swaps about as often for no reason as for one; one whose LED says one thing while it does
    /// another leaves its goal unguarded. The first second is not judged.
    Roles {
        /// The opponent, e.g. `bot:level2`, put in every slot of the other team.
        opponent: String,
        /// How many matches (seeds 1 … n).
        seeds: u32,
        /// The LED colour of the attacking robot, e.g. `red`.
        attack_led: String,
        /// The LED colour of the robot guarding the goal, e.g. `blue`.
        guard_led: String,
        /// The guard is this near the middle of its own goal line (cm).
        guard_cm: f32,
        /// Percent of the time the goal is guarded, at least (0–100).
        min_guarded_pct: f32,
        /// Swaps over all matches, at least.
        min_swaps: u32,
        /// Percent of the swaps in which the robot taking over the attack was the nearer to the ball (0–100).
        min_sensible_pct: f32,
    },
    /// Dance: one of the routine's feedback metrics reaches a value.
    Dance {
        /// `beat_sync` (changes on the beat, out of all), `bars_danced` (bars of the music with a move started on
        /// the beat, out of all the run's bars: beat sync over the whole routine; the student's own robot's),
        /// `coverage`, `variety`,
        /// `coordination`, `reactions`, `on_stage_fraction` or `duration_secs`.
        metric: String,
        /// The least value it must have.
        min: f64,
    },
    /// Dance: the robot reacts to a prop (a performer, a box): it makes at least `min` more reactions (the
    /// `reactions` metric) with the prop on the stage than in the same run with it taken away. Reactions that
    /// happen either way — a sensor read and ignored, a move on a timer — are not reactions to the prop.
    ReactsTo {
        /// The prop's name, e.g. `Aiko`.
        prop: String,
        /// Reactions more than without it, at least.
        min: u32,
    },
    /// The robot needs a sensor to pass: `check` (one look at a run, e.g. `rescue`) passes in the lesson's setup
    /// and each condition, and the same program with `sensor` frozen — `tilt` reading level floor everywhere —
    /// fails it in at least one of them. A robot that passes anyway (driving hard everywhere instead of where the
    /// tilt sensor says it climbs) shows nothing about the sensor, however well it drives.
    NeedsSensor {
        /// The sensor frozen in the second run: `tilt`.
        sensor: sim_core::data::scenario::FrozenSensor,
        /// What the robot must do with the sensor working, and cannot do without it: a check that looks at one run
        /// (`reach`, `end_in`, `travel`, `on_line`, `laps`, `rescue`, `dance`, `expression`, …), without the common
        /// fields.
        check: Box<CheckKind>,
    },
    /// Rescue Line, for a lesson whose hand-in is a course (`hand_in: course`): the student's course is a valid
    /// Rescue Line course of their own (not a built-in one unchanged), the `weak` robot does not get through it (no
    /// exit, or a lack of progress), and the `strong` robot does (the exit, with at most
    /// `strong_max_lack_of_progress`) — a course that breaks a simple robot and is still fair. Both run with the
    /// lesson's scenario's robot and rules on the course, in the lesson's own setup and every condition.
    BreaksRobot {
        /// The robot the course must stop: a built-in bot, e.g. `bot:line-basic`.
        weak: String,
        /// The robot that must still finish it: a built-in bot, e.g. `bot:line-pro`.
        strong: String,
        /// Lacks of progress the strong robot may have on the way (0 when left out).
        #[serde(default)]
        strong_max_lack_of_progress: u32,
    },
    /// The robot bumps into walls and blocks at most this many times.
    WallHits {
        /// Bumps allowed (0: none).
        max: u32,
    },
    /// The program runs without an error and does not need to be stopped.
    // Braces, so that serde refuses a field it does not have (`"max": 1`) as it does for every other kind.
    NoErrors {},
    /// The program uses a construct.
    Uses {
        /// `loop` (`for` or `while`), `for`, `while`, `if`, `function` (a `def` that is called), `parameter` (a
        /// function that reads its parameter, called with an argument), `variable` (written and read), `list` (a list
        /// that is indexed or walked). Only constructs that do something count: see [`crate::source`].
        construct: Construct,
    },
    /// The blocks program has at most this many blocks.
    BlockBudget {
        /// Blocks allowed.
        max: u32,
    },
    /// The program has at most this many statements (every line that does something, at any depth; comments,
    /// blank lines and docstrings do not count, and neither does cramming with `;`). Typed Python and blocks alike.
    StatementBudget {
        /// Statements allowed.
        max: u32,
    },
    /// A teacher's own rule: an expression over the outcome's numbers that must be true, e.g.
    /// `score.total >= 60 && robots.robot.distance_travelled_cm < 400`.
    Expression {
        /// The expression (numbers, `+ - * /`, comparisons, `&& || !`); names are the outcome's numbers by path:
        /// `score.…`, `robots.SLOT.x_cm` / `y_cm` / `heading_deg` / `distance_travelled_cm` / `wall_hits`,
        /// `sim_secs`, `errors`, and in soccer the referee's calls by rule and robot or team,
        /// `calls.out_of_bounds.yellow1`, `calls.goal.blue` (0 when there were none).
        expr: String,
        /// What the student reads when it is not true, per language, with `{name}` for a number the expression
        /// names, e.g. `{"en": "{score.yellow} goals so far.", "ja": "これまで {score.yellow} 点。"}`; without it
        /// the result lists the numbers by their paths. (The goal is the check's `message`.)
        #[serde(default, skip_serializing_if = "Option::is_none")]
        result: Option<crate::pack::Text>,
    },
}

/// A place on the floor: a circle (`radius_cm`) or a rectangle (`size_cm`, e.g. a penalty area).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// Centre `[x, y]` in cm.
    pub center: [f32; 2],
    /// A circle of this radius, in cm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_cm: Option<f32>,
    /// A rectangle `[width along x, height along y]` in cm instead of a circle; it needs a `label`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_cm: Option<[f32; 2]>,
    /// What the student sees there, per language, e.g. `{"en": "the third blue dot", "ja": "3 つ目の青い点"}`:
    /// the check names the zone so instead of by its coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<crate::pack::Text>,
}

impl Zone {
    /// How far a robot centred at `(x, y)` is outside the zone, in cm: the distance to its edge, 0 or less
    /// inside (minus the distance to the nearest edge).
    pub fn gap_cm(&self, x: f32, y: f32) -> f32 {
        let (dx, dy) = (x - self.center[0], y - self.center[1]);
        match (self.size_cm, self.radius_cm) {
            (Some([width, height]), _) => {
                let (over_x, over_y) = (dx.abs() - width / 2.0, dy.abs() - height / 2.0);
                if over_x <= 0.0 && over_y <= 0.0 {
                    over_x.max(over_y)
                } else {
                    let (ox, oy) = (over_x.max(0.0), over_y.max(0.0));
                    (ox * ox + oy * oy).sqrt()
                }
            }
            (None, radius) => (dx * dx + dy * dy).sqrt() - radius.unwrap_or(0.0),
        }
    }

    /// Whether `(x, y)` is in the zone (on its edge counts).
    pub fn contains(&self, x: f32, y: f32) -> bool {
        self.gap_cm(x, y) <= 0.0
    }

    /// What is wrong with the zone as written, if anything.
    pub fn problem(&self) -> Option<String> {
        let sizes = |values: &[f32]| values.iter().all(|v| v.is_finite() && (0.5..=2000.0).contains(v));
        match (self.radius_cm, self.size_cm) {
            (Some(_), Some(_)) => Some("give a radius_cm (a circle) or a size_cm (a rectangle), not both".to_owned()),
            (None, None) => Some("give the zone a radius_cm (a circle) or a size_cm (a rectangle)".to_owned()),
            (Some(r), None) if !sizes(&[r]) => Some(format!("radius_cm {r}: give a radius from 0.5 to 2000 cm")),
            (None, Some(size)) if !sizes(&size) => {
                Some(format!("size_cm {size:?}: give a width and a height from 0.5 to 2000 cm"))
            }
            (None, Some(_)) if self.label.is_none() => {
                Some("a rectangle needs a label saying what it is (e.g. \"your penalty area\")".to_owned())
            }
            _ if !self.center.iter().all(|v| v.is_finite()) => Some("center: give two numbers in cm".to_owned()),
            _ => None,
        }
    }
}

/// A construct a program may be asked to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Construct {
    /// A `for` or a `while` loop.
    Loop,
    /// A `for` loop.
    For,
    /// A `while` loop.
    While,
    /// An `if`.
    If,
    /// A function of the student's own (`def`) that the program calls.
    Function,
    /// A function that reads its parameter, called with an argument.
    Parameter,
    /// A variable that is written and read.
    Variable,
    /// A list that the program indexes, walks with `for` or measures with `len`.
    List,
}

impl Construct {
    /// The name used in pack files and messages.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Loop => "loop",
            Self::For => "for",
            Self::While => "while",
            Self::If => "if",
            Self::Function => "function",
            Self::Parameter => "parameter",
            Self::Variable => "variable",
            Self::List => "list",
        }
    }
}

impl CheckKind {
    /// The `kind` name used in pack files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Reach { .. } => "reach",
            Self::ReachBall { .. } => "reach_ball",
            Self::EndIn { .. } => "end_in",
            Self::StayIn { .. } => "stay_in",
            Self::Mirror { .. } => "mirror",
            Self::Travel { .. } => "travel",
            Self::OnLine { .. } => "on_line",
            Self::Laps { .. } => "laps",
            Self::Rescue { .. } => "rescue",
            Self::Soccer { .. } => "soccer",
            Self::Roles { .. } => "roles",
            Self::Dance { .. } => "dance",
            Self::WallHits { .. } => "wall_hits",
            Self::NoErrors {} => "no_errors",
            Self::Uses { .. } => "uses",
            Self::BlockBudget { .. } => "block_budget",
            Self::StatementBudget { .. } => "statement_budget",
            Self::Expression { .. } => "expression",
            Self::ReactsTo { .. } => "reacts_to",
            Self::BreaksRobot { .. } => "breaks_robot",
            Self::NeedsSensor { .. } => "needs_sensor",
        }
    }

    /// The zone the check is about, if it has one.
    pub fn zone(&self) -> Option<&Zone> {
        match self {
            Self::Reach { zone, .. } | Self::EndIn { zone } | Self::StayIn { zone, .. } => Some(zone),
            _ => None,
        }
    }

    /// Whether the check judges a course handed in rather than a program.
    pub fn judges_a_course(&self) -> bool {
        matches!(self, Self::BreaksRobot { .. })
    }

    /// Whether the check looks at one run at a time (in the lesson's setup and each condition), rather than at the
    /// program or at several runs together.
    pub fn looks_at_one_run(&self) -> bool {
        self.needs_a_run()
            && !matches!(
                self,
                Self::Soccer { .. }
                    | Self::Roles { .. }
                    | Self::ReactsTo { .. }
                    | Self::BreaksRobot { .. }
                    | Self::NeedsSensor { .. }
            )
    }

    /// Whether the check needs the program to be run (the others read the program itself).
    pub fn needs_a_run(&self) -> bool {
        !matches!(self, Self::Uses { .. } | Self::BlockBudget { .. } | Self::StatementBudget { .. })
    }
}
