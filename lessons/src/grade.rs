//! The grader: a submission and a lesson in, a [`Grade`] out — 0–100 with each check's result explained in the
//! student's language, and a replay of every failed run. It only runs `sim-core`, so the same submission gets
//! the same grade in the browser, in `arena grade` and on a server.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use sim_core::brain::PythonLimits;
use sim_core::data::scenario::FrozenSensor;
use sim_core::events::{ErrorCode, EventKind, ProgramError, RefereeRule};
use sim_core::replay::Replay;
use sim_core::{Outcome, Program, Scenario, World};

use crate::check::{Check, CheckKind, Zone};
use crate::course_hand_in::CourseProblem;
use crate::messages::say;
use crate::pack::{Condition, Lesson, LessonPack, localised};
use crate::roles::{RoleStats, RoleTargets, role_stats};
use crate::source::{SourceFacts, SyntaxProblem};

/// What a student hands in.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    /// The Python that runs (generated from the blocks when the work was done in blocks).
    pub python: String,
    /// The blocks (Blockly workspace JSON), when the work was done in blocks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<serde_json::Value>,
    /// The file name shown in error messages, e.g. `robot.py`.
    #[serde(default = "default_file_name")]
    pub file_name: String,
    /// The course (the course editor's JSON), in a lesson whose hand-in is a course.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub course: Option<serde_json::Value>,
    /// The student's own robot kit (the kit builder's JSON), in a lesson that takes own kits (`own_kit`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kit: Option<serde_json::Value>,
}

fn default_file_name() -> String {
    "robot.py".to_owned()
}

/// A grade: the score, and what each check found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grade {
    /// `PACK#LESSON`.
    pub lesson: String,
    /// The pack's version.
    pub pack_version: String,
    /// The simulator's version: grades are the same for the same pack and engine versions.
    pub engine_version: String,
    /// The language of the messages.
    pub language: String,
    /// 0–100: the weighted share of the checks earned.
    pub score: u32,
    /// Every check passed.
    pub passed: bool,
    /// When a required check failed: the cap the score was held to (the lesson is not done yet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capped_at: Option<u32>,
    /// Each check's result, in the lesson's order (and last, when the lesson limits the API, the check of that).
    pub checks: Vec<CheckResult>,
}

/// One check's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckResult {
    /// The check's kind, e.g. `reach`.
    pub kind: String,
    /// Its weight.
    pub weight: f64,
    /// Whether the lesson is not done without it (see `Check::required`).
    #[serde(default)]
    pub required: bool,
    /// Whether it passed.
    pub passed: bool,
    /// The share of it earned, 0–1 (part of a target reached counts part; a check that is not required earns only
    /// the share of the required checks earned).
    pub earned: f64,
    /// What it asks for.
    pub goal: String,
    /// What happened.
    pub result: String,
    /// The seed of the run it looked at (the failing match, for several).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The program line it points at (an error, a construct, a function not allowed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<u32>,
}

impl CheckResult {
    /// A check of `kind` not passed yet, with nothing said.
    fn new(kind: &str, weight: f64) -> Self {
        Self {
            kind: kind.to_owned(),
            weight,
            required: false,
            passed: false,
            earned: 0.0,
            goal: String::new(),
            result: String::new(),
            seed: None,
            line: None,
        }
    }
}

/// A grade and the replays of the runs behind failed checks.
pub struct GradeReport {
    /// The grade.
    pub grade: Grade,
    /// `(check index, replay)`: one replay per run a failed check looked at, under the first such check (checks
    /// that share a run share its replay).
    pub replays: Vec<(usize, Replay)>,
}

/// A lesson that cannot be graded (its scenario or a check is wrong): the teacher's problem, not the student's.
#[derive(Debug, thiserror::Error)]
#[error("lesson {lesson}: {message}")]
pub struct LessonError {
    /// `PACK#LESSON`.
    pub lesson: String,
    /// What is wrong.
    pub message: String,
}

/// Grades `submission` for `lesson` of `pack`, with messages in `language`.
pub fn grade(
    pack: &LessonPack,
    lesson: &Lesson,
    submission: &Submission,
    language: &str,
) -> Result<GradeReport, LessonError> {
    grade_with_limits(pack, lesson, submission, language, &PythonLimits::default())
}

/// [`grade`] with the interpreter's limits given (tests shorten the time backstops).
pub fn grade_with_limits(
    pack: &LessonPack,
    lesson: &Lesson,
    submission: &Submission,
    language: &str,
    limits: &PythonLimits,
) -> Result<GradeReport, LessonError> {
    let id = format!("{}#{}", pack.id, lesson.id);
    if let Some(refused) = refuse_forged_blocks(submission, language) {
        return Ok(refused_report(id, pack, language, refused));
    }
    // A kit of the student's own: the lesson with that kit, or the one check that says why it is not taken.
    let with_kit;
    let (lesson, kit_note) = match own_kit(lesson, submission, language) {
        Ok(None) => (lesson, None),
        Ok(Some((changed, note))) => {
            with_kit = changed;
            (&with_kit, Some(note))
        }
        Err(refused) => {
            return Ok(refused_report(id, pack, language, refused));
        }
    };
    let fail = |message: String| LessonError { lesson: id.clone(), message };
    let facts = SourceFacts::of(&submission.python);
    let mut grader = Grader { lesson, submission, language, runs: BTreeMap::new(), clock_stop: None, limits };
    let mut checks = Vec::new();
    // Which checks are the robot's task: required, and watching the robot rather than reading the program.
    let mut task = Vec::new();
    let mut replays = Vec::new();
    let mut replayed = std::collections::BTreeSet::new();
    for (index, check) in lesson.checks.iter().enumerate() {
        let (mut result, failed_run) = grader.check(check, &facts).map_err(fail)?;
        result.required = check.is_required();
        task.push(result.required && check.kind.needs_a_run());
        if let Some(message) = &check.message {
            result.goal = localised(message, language).to_owned();
        }
        if let Some(key) = failed_run
            && replayed.insert(key.clone())
        {
            replays.push((index, Replay::from_world(&grader.runs[&key].world)));
        }
        checks.push(result);
    }
    if let Some((key, error)) = &grader.clock_stop {
        // Stopped by the interpreter's clock: how far the robot got depends on the machine, so nothing it did
        // counts, and the grade is the same on every machine.
        let run = &grader.runs[key];
        let result = grader.say("grade.computing_time", &[("message", grader.error_words(error))]);
        let watched: Vec<usize> = (0..checks.len()).filter(|&i| lesson.checks[i].kind.needs_a_run()).collect();
        replays = watched.first().map(|&index| (index, Replay::from_world(&run.world))).into_iter().collect();
        for &index in &watched {
            let check = &mut checks[index];
            check.passed = false;
            check.earned = 0.0;
            check.result.clone_from(&result);
            check.seed = Some(run.outcome.seed);
            check.line = error.line;
        }
    }
    if let Some(allowed) = &lesson.allowed {
        checks.push(grader.allowed_check(allowed, &facts));
        task.push(false);
    }
    if let Some(note) = kit_note {
        checks.push(note);
        task.push(false);
    }
    let (score, capped_at) = score_of(&mut checks, &task, lesson.cap_when_required_fails());
    let grade = Grade {
        lesson: id,
        pack_version: pack.version.clone(),
        engine_version: sim_core::ENGINE_VERSION.to_owned(),
        language: language.to_owned(),
        score,
        passed: checks.iter().all(|c| c.passed),
        capped_at,
        checks,
    };
    Ok(GradeReport { grade, replays })
}

/// A grade of 0 with the one check that says why nothing was run (forged blocks, a kit that is not taken).
fn refused_report(lesson: String, pack: &LessonPack, language: &str, refused: CheckResult) -> GradeReport {
    let grade = Grade {
        lesson,
        pack_version: pack.version.clone(),
        engine_version: sim_core::ENGINE_VERSION.to_owned(),
        language: language.to_owned(),
        score: 0,
        passed: false,
        capped_at: None,
        checks: vec![refused],
    };
    GradeReport { grade, replays: Vec::new() }
}

/// The lesson as graded with the student's own kit, and a note (weight 0) saying which kit it was, or the
/// refused check: a lesson that gives everyone the same robot, a kit that is not a valid kit (named by field), or
/// one over the lesson's limits or its league's inspection. `Ok(None)`: no kit of their own.
fn own_kit(
    lesson: &Lesson,
    submission: &Submission,
    language: &str,
) -> Result<Option<(Lesson, CheckResult)>, CheckResult> {
    let Some(value) = &submission.kit else { return Ok(None) };
    let mut result = CheckResult::new("kit", 0.0);
    let taken = sim_core::data::parse_kit("your kit", &value.to_string())
        .map_err(|e| e.to_string())
        .and_then(|kit| lesson.with_own_kit(kit.clone()).map(|lesson| (lesson, kit)));
    match taken {
        Ok((lesson, kit)) => {
            result.passed = true;
            result.earned = 1.0;
            result.goal = say(language, "grade.kit.goal", &[]);
            let size = format!("{:.1}", kit.footprint_diameter_cm());
            result.result = say(
                language,
                "grade.kit.used",
                &[("name", kit.name.clone()), ("cm", size), ("g", kit.mass_g.to_string())],
            );
            Ok(Some((lesson, result)))
        }
        Err(problem) => {
            result.weight = 1.0;
            result.required = true;
            result.goal = say(language, "grade.kit.goal", &[]);
            result.result = say(language, "grade.kit.refused", &[("problem", problem)]);
            Err(result)
        }
    }
}

/// A blocks hand-in is graded only when its Python is what its blocks make (the grader makes it again from the
/// blocks): otherwise the one check that says why, and nothing else is run.
fn refuse_forged_blocks(submission: &Submission, language: &str) -> Option<CheckResult> {
    let blocks = submission.blocks.as_ref()?;
    let mut result = CheckResult::new("blocks", 1.0);
    result.required = true;
    result.goal = say(language, "grade.blocks.goal", &[]);
    match crate::blocks::python_of(blocks) {
        Err(problem) => {
            result.result = say(language, "grade.blocks.invalid", &[("problem", problem)]);
            Some(result)
        }
        Ok(python) if crate::blocks::same_program(&submission.python, &python) == Some(true) => None,
        Ok(_) => {
            result.result = say(language, "grade.blocks.mismatch", &[]);
            Some(result)
        }
    }
}

/// The grade of `checks`, 0–100, and the cap it was held to. The required checks (what the robot must do) earn
/// their weighted share; the others (how the program is written) earn only as much of their weight as the
/// required checks earned, so a loop around nothing, or no errors from a robot that does nothing, pays nothing.
/// While a required check fails the grade is at most `cap`.
///
/// `task[i]` says whether check `i` is part of the robot's task: required, and about what the robot did. How the
/// program is written (`uses`, a budget, the allowed functions) earns only as much as the task did — an empty
/// program is within every budget — and so do the checks that are not required.
fn score_of(checks: &mut [CheckResult], task: &[bool], cap: u32) -> (u32, Option<u32>) {
    let in_task = || checks.iter().zip(task).filter(|(_, task)| **task).map(|(c, _)| c);
    let required_weight: f64 = in_task().map(|c| c.weight).sum();
    let required_earned: f64 = in_task().map(|c| c.weight * c.earned).sum();
    let share = if required_weight > 0.0 { required_earned / required_weight } else { 1.0 };
    for (check, _) in checks.iter_mut().zip(task).filter(|(_, task)| !**task) {
        check.earned *= share;
    }
    let total_weight: f64 = checks.iter().map(|c| c.weight).sum();
    let earned: f64 = checks.iter().map(|c| c.weight * c.earned).sum();
    let score = if total_weight > 0.0 { (100.0 * earned / total_weight).round() as u32 } else { 0 };
    let unfinished = checks.iter().any(|c| c.required && !c.passed);
    if unfinished && score > cap { (cap, Some(cap)) } else { (score, None) }
}

/// What a soccer check asks for over its matches.
#[derive(Clone, Copy)]
struct SoccerTargets {
    min_goals: Option<u32>,
    min_wins: Option<u32>,
    max_conceded: Option<u32>,
    max_fouls: Option<u32>,
    scored_by_robot: bool,
}

/// The calls that are fouls by the robot they name (a "pushed out" is not: an opponent did it).
const FOULS: [RefereeRule; 5] = [
    RefereeRule::OutOfBounds,
    RefereeRule::MultipleDefence,
    RefereeRule::Pushing,
    RefereeRule::PenaltyAreaStay,
    RefereeRule::BallOut,
];

/// The share of a soccer check earned with `count` goals let in (or fouls) against a limit of `most`: all of it
/// within the limit, then less for each one over, nothing at twice the limit plus one.
fn share_within(count: u32, most: u32) -> f64 {
    let over = f64::from(count.saturating_sub(most));
    (1.0 - over / (f64::from(most) + 1.0)).clamp(0.0, 1.0)
}

/// A finished run, kept so that several checks can look at it.
struct Run {
    world: World,
    outcome: Outcome,
    slot: String,
}

struct Grader<'a> {
    lesson: &'a Lesson,
    submission: &'a Submission,
    language: &'a str,
    /// Finished runs by scenario, seed and duration.
    runs: BTreeMap<String, Run>,
    /// The first run the interpreter's clock stopped (its key, and the error): the runs after it are not made,
    /// since each would burn the same time again (see [`ErrorCode::ComputingTime`]).
    clock_stop: Option<(String, ProgramError)>,
    limits: &'a PythonLimits,
}

impl Grader<'_> {
    fn say(&self, key: &str, params: &[(&str, String)]) -> String {
        say(self.language, key, params)
    }

    /// Runs one check; with its result, the key of the run it failed on (none when it passed or ran nothing).
    fn check(
        &mut self,
        check: &Check,
        facts: &Result<SourceFacts, SyntaxProblem>,
    ) -> Result<(CheckResult, Option<String>), String> {
        let mut result = CheckResult::new(check.kind.name(), check.weight);
        match &check.kind {
            CheckKind::Uses { construct } => {
                result.goal = self.say(&format!("grade.uses.{}", construct.as_str()), &[]);
                match facts {
                    Ok(facts) => match facts.uses(*construct) {
                        Some(line) => {
                            result.line = Some(line);
                            self.pass(&mut result, "grade.uses.pass", &[("line", line.to_string())]);
                        }
                        None => match facts.idle(*construct) {
                            Some(line) => {
                                result.line = Some(line);
                                result.result = self.say(
                                    &format!("grade.uses.idle.{}", construct.as_str()),
                                    &[("line", line.to_string())],
                                );
                            }
                            None => result.result = self.say("grade.uses.fail", &[]),
                        },
                    },
                    Err(problem) => self.syntax_failure(&mut result, problem),
                }
                return Ok((result, None));
            }
            CheckKind::BlockBudget { max } => {
                result.goal = self.say("grade.block_budget.goal", &[("max", max.to_string())]);
                match &self.submission.blocks {
                    Some(blocks) => {
                        let count = crate::blocks::count(blocks);
                        let params = [("count", count.to_string()), ("max", max.to_string())];
                        if count <= *max {
                            self.pass(&mut result, "grade.block_budget.pass", &params);
                        } else {
                            result.result = self.say("grade.block_budget.fail", &params);
                        }
                    }
                    // Typed Python is not worse than blocks: where the lesson also counts statements, that count
                    // judges it, and this check does not take points from it.
                    None if self.lesson.checks.iter().any(|c| matches!(c.kind, CheckKind::StatementBudget { .. })) => {
                        self.pass(&mut result, "grade.block_budget.typed", &[]);
                    }
                    None => result.result = self.say("grade.block_budget.no_blocks", &[]),
                }
                return Ok((result, None));
            }
            CheckKind::StatementBudget { max } => {
                result.goal = self.say("grade.statement_budget.goal", &[("max", max.to_string())]);
                match facts {
                    Ok(facts) => {
                        let params = [("count", facts.statements.to_string()), ("max", max.to_string())];
                        if facts.statements <= *max {
                            self.pass(&mut result, "grade.statement_budget.pass", &params);
                        } else {
                            result.result = self.say("grade.statement_budget.fail", &params);
                        }
                    }
                    Err(problem) => self.syntax_failure(&mut result, problem),
                }
                return Ok((result, None));
            }
            CheckKind::Soccer { opponent, seeds, min_goals, min_wins, max_conceded, max_fouls, scored_by_robot } => {
                let targets = SoccerTargets {
                    min_goals: *min_goals,
                    min_wins: *min_wins,
                    max_conceded: *max_conceded,
                    max_fouls: *max_fouls,
                    scored_by_robot: *scored_by_robot,
                };
                let failed_run = self.soccer(check, &mut result, opponent, *seeds, targets)?;
                return Ok((result, failed_run));
            }
            CheckKind::Roles {
                opponent,
                seeds,
                attack_led,
                guard_led,
                guard_cm,
                min_guarded_pct,
                min_swaps,
                min_sensible_pct,
            } => {
                let targets = RoleTargets {
                    opponent: opponent.clone(),
                    seeds: *seeds,
                    attack_led: attack_led.clone(),
                    guard_led: guard_led.clone(),
                    guard_cm: *guard_cm,
                    min_guarded_pct: *min_guarded_pct,
                    min_swaps: *min_swaps,
                    min_sensible_pct: *min_sensible_pct,
                };
                let failed_run = self.roles(check, &mut result, &targets)?;
                return Ok((result, failed_run));
            }
            CheckKind::ReactsTo { prop, min } => {
                let failed_run = self.reacts_to(check, &mut result, prop, *min)?;
                return Ok((result, failed_run));
            }
            CheckKind::NeedsSensor { sensor, check: inner } => {
                let failed_run = self.needs_sensor(check, &mut result, *sensor, inner)?;
                return Ok((result, failed_run));
            }
            CheckKind::BreaksRobot { weak, strong, strong_max_lack_of_progress } => {
                let failed_run = self.breaks_robot(check, &mut result, weak, strong, *strong_max_lack_of_progress)?;
                return Ok((result, failed_run));
            }
            _ => {}
        }
        // The lesson's own setup, then each of its conditions: a check passes only when it passes in all of them.
        let setups = self.lesson.setups();
        let mut earned_sum = 0.0;
        let mut first: Option<(CheckResult, String)> = None;
        let mut failure: Option<(CheckResult, String)> = None;
        for condition in &setups {
            let key = self.run(check, *condition)?;
            let run = &self.runs[&key];
            let mut one = CheckResult::new(check.kind.name(), check.weight);
            one.seed = Some(run.outcome.seed);
            let (goal, outcome) = self.judge(&check.kind, run);
            one.goal = goal;
            match outcome {
                Judged::Pass(text) => {
                    one.passed = true;
                    one.earned = 1.0;
                    one.result = text;
                }
                Judged::Fail(text, earned) => {
                    one.earned = earned.clamp(0.0, 0.99);
                    one.result = text;
                    if let Some(error) = run.outcome.errors.first() {
                        one.line = error.line;
                        one.result.push(' ');
                        one.result.push_str(&self.explain(error));
                    }
                    if let Some(condition) = condition {
                        let name = localised(&condition.name, self.language).to_owned();
                        one.result =
                            self.say("grade.condition", &[("condition", name), ("result", one.result.clone())]);
                    }
                }
            }
            earned_sum += one.earned;
            if !one.passed && failure.is_none() {
                failure = Some((one.clone(), key.clone()));
            }
            if first.is_none() {
                first = Some((one, key));
            }
        }
        let share = earned_sum / setups.len() as f64;
        match failure {
            Some((mut failed, key)) => {
                failed.earned = share.min(0.99);
                Ok((failed, Some(key)))
            }
            None => {
                let (mut passed, _) = first.ok_or("a check ran in no setup")?;
                if setups.len() > 1 {
                    let count = setups.len().to_string();
                    passed.result = self.say("grade.all_conditions", &[("count", count), ("result", passed.result)]);
                }
                result = passed;
                Ok((result, None))
            }
        }
    }

    /// A program error in the student's language: English has the simulator's own sentence (with its line and
    /// hint); other languages the translated explanation of its code, then the English words.
    fn explain(&self, error: &ProgramError) -> String {
        let key = if error.line.is_some() || self.language == "en" {
            "grade.program_error"
        } else {
            "grade.program_error_no_line"
        };
        let line = error.line.map_or_else(String::new, |l| l.to_string());
        self.say(key, &[("line", line), ("message", self.error_words(error))])
    }

    /// What `error` says, in the student's language (see [`Grader::explain`]).
    fn error_words(&self, error: &ProgramError) -> String {
        if self.language == "en" {
            return error.message.clone();
        }
        let code =
            serde_json::to_value(error.code).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default();
        format!("{}（{}）", self.say(&format!("error.{code}"), &[]), error.message)
    }

    /// The goal of a zone check: by the zone's label when it has one (`KEY.goal_named`), else by its coordinates.
    fn zone_goal(&self, key: &str, zone: &Zone, params: &[(&'static str, String)]) -> String {
        match &zone.label {
            Some(label) => {
                let mut params = params.to_vec();
                params.push(("zone", localised(label, self.language).to_owned()));
                self.say(&format!("{key}.goal_named"), &params)
            }
            None => self.say(&format!("{key}.goal"), params),
        }
    }

    fn pass(&self, result: &mut CheckResult, key: &str, params: &[(&str, String)]) {
        result.passed = true;
        result.earned = 1.0;
        result.result = self.say(key, params);
    }

    fn syntax_failure(&self, result: &mut CheckResult, problem: &SyntaxProblem) {
        result.line = Some(problem.line);
        result.result =
            self.say("grade.syntax_error", &[("line", problem.line.to_string()), ("message", problem.message.clone())]);
    }

    /// Runs the submission for `check` in `condition` (once per scenario, seed and duration); returns the run's key.
    fn run(&mut self, check: &Check, condition: Option<&Condition>) -> Result<String, String> {
        let scenario = self.scenario_of(check, condition)?;
        self.run_with(scenario, BTreeMap::new())
    }

    /// The scenario `check` runs in, in `condition`, with the check's seed and duration.
    fn scenario_of(&self, check: &Check, condition: Option<&Condition>) -> Result<Scenario, String> {
        let mut scenario = self.lesson.scenario_in(check.scenario.as_ref(), condition)?;
        scenario.override_run(check.seed, check.duration_secs)?;
        Ok(scenario)
    }

    /// Runs the submission in `scenario` with `others` in other slots; returns the run's key.
    fn run_with(&mut self, scenario: Scenario, others: BTreeMap<String, Program>) -> Result<String, String> {
        let key = serde_json::to_string(&(&scenario, &others)).map_err(|e| e.to_string())?;
        if self.runs.contains_key(&key) {
            return Ok(key);
        }
        let slot = self.lesson.slot_in(&scenario)?;
        let mut programs = others;
        let student =
            Program::Python { file_name: self.submission.file_name.clone(), source: self.submission.python.clone() };
        for also in &self.lesson.also_in {
            if !scenario.robots.iter().any(|r| &r.slot == also) {
                return Err(format!(
                    "the lesson's also_in names the slot '{also}', and the scenario has no such robot"
                ));
            }
            programs.insert(also.clone(), student.clone());
        }
        programs.insert(slot.clone(), student);
        let mut world = World::with_limits(scenario, programs, self.limits.clone()).map_err(|e| e.to_string())?;
        if self.clock_stop.is_none() {
            world.run_to_end();
        }
        let outcome = world.outcome();
        if self.clock_stop.is_none()
            && let Some(error) = outcome.errors.iter().find(|e| e.code == ErrorCode::ComputingTime)
        {
            self.clock_stop = Some((key.clone(), error.clone()));
        }
        self.runs.insert(key.clone(), Run { world, outcome, slot });
        Ok(key)
    }

    /// Runs `programs` (slot → program, none of them the student's) in `scenario`; returns the run's key.
    fn run_bots(&mut self, scenario: Scenario, programs: BTreeMap<String, Program>) -> Result<String, String> {
        let key = serde_json::to_string(&("bots", &scenario, &programs)).map_err(|e| e.to_string())?;
        if !self.runs.contains_key(&key) {
            let slot = self.lesson.slot_in(&scenario)?;
            let mut world = World::with_limits(scenario, programs, self.limits.clone()).map_err(|e| e.to_string())?;
            world.run_to_end();
            let outcome = world.outcome();
            self.runs.insert(key.clone(), Run { world, outcome, slot });
        }
        Ok(key)
    }

    /// A `breaks_robot` check: the handed-in course, with the `weak` and then the `strong` robot driving it in each
    /// of the lesson's setups (see [`CheckKind::BreaksRobot`]).
    fn breaks_robot(
        &mut self,
        check: &Check,
        result: &mut CheckResult,
        weak: &str,
        strong: &str,
        strong_max: u32,
    ) -> Result<Option<String>, String> {
        let bot = |name: &str| {
            Program::builtin_from_ref(name)
                .ok_or_else(|| format!("the breaks_robot check's robot '{name}' is not a built-in bot (bot:NAME)"))
        };
        let (weak_program, strong_program) = (bot(weak)?, bot(strong)?);
        let names = [("weak", weak.to_owned()), ("strong", strong.to_owned()), ("max", strong_max.to_string())];
        let goal = if strong_max == 0 { "grade.breaks_robot.goal_clean" } else { "grade.breaks_robot.goal" };
        result.goal = self.say(goal, &names);
        let course = match crate::course_hand_in::read(self.submission.course.as_ref()) {
            Ok(course) => course,
            Err(problem) => {
                result.result = match problem {
                    CourseProblem::Missing => self.say("grade.breaks_robot.missing", &[]),
                    CourseProblem::Invalid(message) if message.contains("tiles[") => {
                        self.say("grade.breaks_robot.invalid_tile", &[("message", message)])
                    }
                    CourseProblem::Invalid(message) => self.say("grade.breaks_robot.invalid", &[("message", message)]),
                    CourseProblem::BuiltIn(name) => self.say("grade.breaks_robot.built_in", &[("name", name)]),
                };
                return Ok(None);
            }
        };
        let setups: Vec<Option<Condition>> =
            self.lesson.setups().into_iter().map(Option::<&Condition>::cloned).collect();
        let (mut broken, mut fair) = (0_usize, 0_usize);
        let mut shown: Option<(String, Option<String>, u64)> = None;
        for condition in &setups {
            let scenario = self.lesson.scenario_in(check.scenario.as_ref(), condition.as_ref())?;
            let mut scenario = match scenario.on_course(&course) {
                Ok(scenario) => scenario,
                Err(message) => {
                    result.result = self.say("grade.breaks_robot.invalid", &[("message", message)]);
                    return Ok(None);
                }
            };
            scenario.override_run(check.seed, check.duration_secs)?;
            let slot = self.lesson.slot_in(&scenario)?;
            let weak_key = self.run_bots(scenario.clone(), BTreeMap::from([(slot.clone(), weak_program.clone())]))?;
            let strong_key = self.run_bots(scenario, BTreeMap::from([(slot, strong_program.clone())]))?;
            let (weak_exit, weak_lack) = rescue_run(&self.runs[&weak_key].outcome);
            let (strong_exit, strong_lack) = rescue_run(&self.runs[&strong_key].outcome);
            let weak_broken = !weak_exit || weak_lack > 0;
            let strong_fair = strong_exit && strong_lack <= u64::from(strong_max);
            broken += usize::from(weak_broken);
            fair += usize::from(strong_fair);
            let say_run = |exit: bool, lack: u64| {
                let exit = self.say(if exit { "grade.yes" } else { "grade.no" }, &[]);
                self.say("grade.breaks_robot.run", &[("lop", lack.to_string()), ("exit", exit)])
            };
            let text = self.say(
                "grade.breaks_robot.result",
                &[
                    ("weak", weak.to_owned()),
                    ("weak_run", say_run(weak_exit, weak_lack)),
                    ("strong", strong.to_owned()),
                    ("strong_run", say_run(strong_exit, strong_lack)),
                ],
            );
            let seed = self.runs[&weak_key].outcome.seed;
            let why = match (weak_broken, strong_fair) {
                (true, true) => None,
                (false, _) => Some((self.say("grade.breaks_robot.too_easy", &[("weak", weak.to_owned())]), weak_key)),
                (true, false) => {
                    Some((self.say("grade.breaks_robot.unfair", &[("strong", strong.to_owned())]), strong_key))
                }
            };
            let failed = why.is_some();
            if shown.is_none() || (failed && shown.as_ref().is_some_and(|(_, key, _)| key.is_none())) {
                let (text, key) = match why {
                    Some((why, key)) => (format!("{text} {why}"), Some(key)),
                    None => (text, None),
                };
                shown = Some((text, key, seed));
            }
        }
        let (text, failed_run, seed) = shown.ok_or("a check ran in no setup")?;
        let count = setups.len();
        result.seed = Some(seed);
        result.passed = broken == count && fair == count;
        result.earned = if result.passed { 1.0 } else { ((broken + fair) as f64 / (2 * count) as f64).min(0.99) };
        result.result = if result.passed && count > 1 {
            self.say("grade.all_conditions", &[("count", count.to_string()), ("result", text)])
        } else {
            text
        };
        Ok(failed_run)
    }

    /// Match `seed` of a soccer check against `opponent` (in every slot of the other team): the lesson's setups
    /// taken in turn (seed 1 the lesson's own, seed 2 its first condition, …). Returns the run's key, the student's
    /// team and whether the other team has any robot.
    fn play_match(
        &mut self,
        check: &Check,
        setups: &[Option<Condition>],
        opponent: &Program,
        seed: u64,
    ) -> Result<(String, String, bool), String> {
        let condition = setups[(seed as usize - 1) % setups.len()].as_ref();
        let mut scenario = self.lesson.scenario_in(check.scenario.as_ref(), condition)?;
        scenario.override_run(Some(seed), check.duration_secs)?;
        let slot = self.lesson.slot_in(&scenario)?;
        let team = slot.trim_end_matches(|c: char| c.is_ascii_digit()).to_owned();
        let others: BTreeMap<String, Program> = scenario
            .robots
            .iter()
            .filter(|r| !r.slot.starts_with(team.as_str()))
            .map(|r| (r.slot.clone(), opponent.clone()))
            .collect();
        let has_opponents = !others.is_empty();
        Ok((self.run_with(scenario, others)?, team, has_opponents))
    }

    /// A `roles` check: the matches of a team whose two robots run the student's program, and how they share
    /// guarding the goal and going for the ball (see [`CheckKind::Roles`]).
    fn roles(
        &mut self,
        check: &Check,
        result: &mut CheckResult,
        targets: &RoleTargets,
    ) -> Result<Option<String>, String> {
        let opponent_program = Program::builtin_from_ref(&targets.opponent).ok_or_else(|| {
            format!("the roles check's opponent '{}' is not a built-in bot (bot:NAME)", targets.opponent)
        })?;
        let setups: Vec<Option<Condition>> =
            self.lesson.setups().into_iter().map(Option::<&Condition>::cloned).collect();
        let mut total = RoleStats::default();
        let mut worst: Option<(f64, u64, String)> = None;
        for seed in 1..=u64::from(targets.seeds.max(1)) {
            let (key, team, _) = self.play_match(check, &setups, &opponent_program, seed)?;
            let run = &self.runs[&key];
            let stats = role_stats(&run.world, &run.outcome, &team, targets)?;
            let guarded = stats.guarded_pct();
            if worst.as_ref().is_none_or(|(pct, _, _)| guarded < *pct) {
                worst = Some((guarded, seed, key));
            }
            total.add(&stats);
        }
        let guarded = total.guarded_pct();
        let sensible = total.sensible_pct();
        let params = [
            ("opponent", targets.opponent.clone()),
            ("seeds", targets.seeds.to_string()),
            ("guard", format!("{}", targets.guard_cm)),
            ("attack_led", targets.attack_led.clone()),
            ("guard_led", targets.guard_led.clone()),
            ("min_guarded", format!("{}", targets.min_guarded_pct)),
            ("min_swaps", targets.min_swaps.to_string()),
            ("min_sensible", format!("{}", targets.min_sensible_pct)),
            ("guarded", format!("{guarded:.0}")),
            ("swaps", total.swaps.to_string()),
            ("sensible", format!("{sensible:.0}")),
        ];
        result.goal = self.say("grade.roles.goal", &params);
        result.result = if total.shown == 0 {
            self.say("grade.roles.no_leds", &params)
        } else {
            self.say("grade.roles.result", &params)
        };
        let share = |got: f64, want: f64| if want <= 0.0 { 1.0 } else { (got / want).clamp(0.0, 1.0) };
        let guard_share = share(guarded, f64::from(targets.min_guarded_pct));
        let swap_share = share(f64::from(total.swaps), f64::from(targets.min_swaps));
        let sensible_share = match (targets.min_swaps, total.swaps) {
            (0, _) => 1.0,
            (_, 0) => 0.0,
            _ => share(sensible, f64::from(targets.min_sensible_pct)),
        };
        result.passed = guard_share >= 1.0 && swap_share >= 1.0 && sensible_share >= 1.0;
        result.earned = if result.passed { 1.0 } else { (guard_share * swap_share * sensible_share).min(0.99) };
        if result.passed {
            return Ok(None);
        }
        let Some((_, seed, key)) = worst else { return Ok(None) };
        result.seed = Some(seed);
        Ok(Some(key))
    }

    fn soccer(
        &mut self,
        check: &Check,
        result: &mut CheckResult,
        opponent: &str,
        seeds: u32,
        targets: SoccerTargets,
    ) -> Result<Option<String>, String> {
        let SoccerTargets { min_goals, min_wins, max_conceded, max_fouls, scored_by_robot } = targets;
        let opponent_program = Program::builtin_from_ref(opponent)
            .ok_or_else(|| format!("the soccer check's opponent '{opponent}' is not a built-in bot (bot:NAME)"))?;
        let (mut goals, mut wins, mut conceded, mut fouls, mut failed, mut fouled) =
            (0u32, 0u32, 0u32, 0u32, None, None);
        let mut kept_out = 0u32;
        // A drill has no other team (or one that does nothing, a taker standing aside): its "matches" are drills,
        // and winning one means nothing.
        let mut drill = true;
        let mut team = String::new();
        // The matches take the lesson's conditions in turn (seed 1 the lesson's own setup, seed 2 the first
        // condition, …), so a condition's start, ball or motors also change a match; each match keeps its own seed.
        let setups: Vec<Option<Condition>> =
            self.lesson.setups().into_iter().map(Option::<&Condition>::cloned).collect();
        for seed in 1..=u64::from(seeds.max(1)) {
            let (key, match_team, has_opponents) = self.play_match(check, &setups, &opponent_program, seed)?;
            team = match_team;
            drill &= !has_opponents || opponent == "bot:idle";
            let score = &self.runs[&key].outcome.score;
            let ours = score[team.as_str()].as_u64().unwrap_or(0) as u32;
            let theirs = score.as_object().map_or(0, |s| {
                s.iter().filter(|(k, _)| *k != &team).filter_map(|(_, v)| v.as_u64()).sum::<u64>() as u32
            });
            let run = &self.runs[&key];
            let calls_on_robot = |rules: &[RefereeRule]| {
                let calls = run.outcome.events.iter().filter(|event| match &event.kind {
                    EventKind::Referee(call) if rules.contains(&call.kind) => match call.kind {
                        // A goal names the robot that touched the ball last: ours only when it was for our team.
                        RefereeRule::Goal => {
                            call.slot.as_deref() == Some(run.slot.as_str())
                                && call.team.as_deref() == Some(team.as_str())
                        }
                        // Multiple defence names the robot further from the ball, often the goalkeeper the student's
                        // robot crowded: it is the team's foul, and a lesson's team is the student's robot and bots.
                        RefereeRule::MultipleDefence => call.team.as_deref() == Some(team.as_str()),
                        _ => call.slot.as_deref() == Some(run.slot.as_str()),
                    },
                    _ => false,
                });
                u32::try_from(calls.count()).unwrap_or(u32::MAX)
            };
            goals += if scored_by_robot { calls_on_robot(&[RefereeRule::Goal]) } else { ours };
            let fouls_here = calls_on_robot(&FOULS);
            fouls += fouls_here;
            conceded += theirs;
            // A match counts against the robot when it is not won, or (for a goalkeeper) when it let goals in; the
            // first match with a foul is kept apart, the replay to show when only the fouls fail.
            let good = match (min_wins, max_conceded) {
                (None, Some(_)) => theirs == 0,
                _ => ours > theirs,
            };
            if fouls_here > 0 && fouled.is_none() {
                fouled = Some((seed, key.clone()));
            }
            if ours > theirs {
                wins += 1;
            }
            if theirs == 0 {
                kept_out += 1;
            }
            if !good && failed.is_none() {
                failed = Some((seed, key));
            }
        }
        let params = [
            ("opponent", opponent.to_owned()),
            ("seeds", seeds.to_string()),
            ("goals", goals.to_string()),
            ("wins", wins.to_string()),
            ("min_goals", min_goals.unwrap_or(0).to_string()),
            ("min_wins", min_wins.unwrap_or(0).to_string()),
            ("conceded", conceded.to_string()),
            ("kept", kept_out.to_string()),
            ("max_conceded", max_conceded.unwrap_or(0).to_string()),
            ("fouls", fouls.to_string()),
            ("max_fouls", max_fouls.unwrap_or(0).to_string()),
            ("team", team),
        ];
        let mut goal = match (min_goals, min_wins) {
            (Some(_), None) if drill => self.say("grade.soccer.goal_goals_drill", &params),
            (Some(_), Some(_)) => self.say("grade.soccer.goal_goals_wins", &params),
            (Some(_), None) if scored_by_robot => self.say("grade.soccer.goal_own_goals", &params),
            (Some(_), None) => self.say("grade.soccer.goal_goals", &params),
            (None, Some(_)) => self.say("grade.soccer.goal_wins", &params),
            (None, None) => String::new(),
        };
        let keeper = min_goals.is_none() && min_wins.is_none();
        if max_conceded.is_some() {
            let key = if drill { "grade.soccer.goal_conceded_drill" } else { "grade.soccer.goal_conceded" };
            let keep = self.say(key, &params);
            goal = if goal.is_empty() { keep } else { format!("{goal} {keep}") };
        }
        if let Some(most) = max_fouls {
            let key = if most == 0 { "grade.soccer.goal_no_fouls" } else { "grade.soccer.goal_fouls" };
            let clean = self.say(key, &params);
            goal = if goal.is_empty() { clean } else { format!("{goal} {clean}") };
        }
        result.goal = goal;
        let goal_share = min_goals.map_or(1.0, |g| if g == 0 { 1.0 } else { f64::from(goals) / f64::from(g) });
        let win_share = min_wins.map_or(1.0, |w| if w == 0 { 1.0 } else { f64::from(wins) / f64::from(w) });
        // Each goal let in over the limit costs a share, down to nothing at twice the limit plus one.
        let keep_share = max_conceded.map_or(1.0, |most| share_within(conceded, most));
        // Each foul over the limit costs a share the same way.
        let clean_share = max_fouls.map_or(1.0, |most| share_within(fouls, most));
        let others_met = goal_share >= 1.0 && win_share >= 1.0 && max_conceded.is_none_or(|most| conceded <= most);
        let passed = others_met && max_fouls.is_none_or(|most| fouls <= most);
        result.passed = passed;
        result.earned =
            if passed { 1.0 } else { (goal_share.min(1.0) * win_share.min(1.0) * keep_share * clean_share).min(0.99) };
        // Only the fouls failed: the replay to watch is a match with a foul, not one that was lost.
        let only_fouls = !passed && max_fouls.is_some_and(|most| fouls > most) && others_met;
        result.result = match (passed || only_fouls, keeper) {
            (true, true) if drill => self.say("grade.soccer.drills_keeper", &params),
            (false, true) if drill => self.say("grade.soccer.drills_keeper_fail", &params),
            (true, _) if drill => self.say("grade.soccer.drills", &params),
            (false, _) if drill => self.say("grade.soccer.drills_fail", &params),
            (true, _) => self.say("grade.soccer.pass", &params),
            (false, false) => self.say("grade.soccer.fail", &params),
            (false, true) => self.say("grade.soccer.fail_keeper", &params),
        };
        if only_fouls {
            failed = fouled;
        }
        if max_conceded.is_some() {
            result.result = format!("{} {}", result.result, self.say("grade.soccer.conceded", &params));
        }
        if max_fouls.is_some() {
            result.result = format!("{} {}", result.result, self.say("grade.soccer.fouls", &params));
        }
        if only_fouls {
            let key = if drill { "grade.soccer.fail_fouls_drill" } else { "grade.soccer.fail_fouls" };
            result.result = format!("{} {}", result.result, self.say(key, &params));
        }
        if passed {
            return Ok(None);
        }
        let Some((seed, key)) = failed else { return Ok(None) };
        result.seed = Some(seed);
        Ok(Some(key))
    }

    /// A `reacts_to` check: in the lesson's setup and each condition, the student's robot's reactions with the prop
    /// on the stage and without it; it passes when, everywhere, at least `min` of them happen only with the prop.
    fn reacts_to(
        &mut self,
        check: &Check,
        result: &mut CheckResult,
        prop: &str,
        min: u32,
    ) -> Result<Option<String>, String> {
        let setups = self.lesson.setups();
        result.goal = self.say("grade.reacts_to.goal", &[("prop", prop.to_owned()), ("min", min.to_string())]);
        let mut earned = 0.0;
        let mut failure: Option<(String, u64, String)> = None;
        let mut shown = String::new();
        for condition in &setups {
            let scenario = self.scenario_of(check, *condition)?;
            let mut alone = scenario.clone();
            let before = alone.props.len();
            alone.props.retain(|p| p.name() != prop);
            if alone.props.len() == before {
                return Err(format!("the reacts_to check's prop '{prop}' is not on the lesson's stage"));
            }
            let with_key = self.run_with(scenario, BTreeMap::new())?;
            let without_key = self.run_with(alone, BTreeMap::new())?;
            let reactions = |key: &str| {
                let run = &self.runs[key];
                run.outcome.score["robots"][run.slot.as_str()]["reactions"].as_u64().unwrap_or(0)
            };
            let (with, without) = (reactions(&with_key), reactions(&without_key));
            let to_prop = with.saturating_sub(without);
            let params = [
                ("prop", prop.to_owned()),
                ("with", with.to_string()),
                ("without", without.to_string()),
                ("count", to_prop.to_string()),
            ];
            let mut text = self.say("grade.reacts_to.result", &params);
            if without > 0 {
                text.push(' ');
                text.push_str(&self.say("grade.reacts_to.anyway", &params));
            }
            if let Some(condition) = condition {
                let name = localised(&condition.name, self.language).to_owned();
                text = self.say("grade.condition", &[("condition", name), ("result", text)]);
            }
            earned += if min == 0 { 1.0 } else { (to_prop as f64 / f64::from(min)).min(1.0) };
            if to_prop < u64::from(min) && failure.is_none() {
                failure = Some((text.clone(), self.runs[&with_key].outcome.seed, with_key));
            }
            if shown.is_empty() {
                shown = text;
            }
        }
        match failure {
            Some((text, seed, key)) => {
                result.result = text;
                result.seed = Some(seed);
                result.earned = (earned / setups.len() as f64).min(0.99);
                Ok(Some(key))
            }
            None => {
                result.passed = true;
                result.earned = 1.0;
                result.result = shown;
                Ok(None)
            }
        }
    }

    /// A `needs_sensor` check: in the lesson's setup and each condition, `inner` judged on the student's run and on
    /// the same run with `sensor` frozen; it passes when `inner` passes everywhere with the sensor and fails
    /// somewhere without it.
    fn needs_sensor(
        &mut self,
        check: &Check,
        result: &mut CheckResult,
        sensor: FrozenSensor,
        inner: &CheckKind,
    ) -> Result<Option<String>, String> {
        if !inner.looks_at_one_run() {
            return Err(format!("the needs_sensor check's check '{}' does not look at one run", inner.name()));
        }
        let sensor_key = match sensor {
            FrozenSensor::Tilt => "tilt",
        };
        let sensor_name = self.say(&format!("grade.needs_sensor.sensor.{sensor_key}"), &[]);
        let named = |grader: &Self, condition: Option<&Condition>, text: String| match condition {
            Some(condition) => {
                let name = localised(&condition.name, grader.language).to_owned();
                grader.say("grade.condition", &[("condition", name), ("result", text)])
            }
            None => text,
        };
        let mut inner_goal = String::new();
        let mut passes_without: Vec<String> = Vec::new();
        let mut needed: Option<String> = None;
        for condition in &self.lesson.setups() {
            let scenario = self.scenario_of(check, *condition)?;
            let mut frozen = scenario.clone();
            let slot = self.lesson.slot_in(&frozen)?;
            for robot in frozen.robots.iter_mut().filter(|r| r.slot == slot || self.lesson.also_in.contains(&r.slot)) {
                robot.frozen_sensors.push(sensor);
            }
            let with_key = self.run_with(scenario, BTreeMap::new())?;
            let (goal, with) = self.judge(inner, &self.runs[&with_key]);
            inner_goal = goal;
            if let Judged::Fail(text, _) = with {
                // Without the sensor working first, there is nothing to take away.
                let mut text = named(self, *condition, text);
                let run = &self.runs[&with_key];
                if let Some(error) = run.outcome.errors.first() {
                    result.line = error.line;
                    text = format!("{text} {}", self.explain(error));
                }
                result.goal = self.say("grade.needs_sensor.goal", &[("goal", inner_goal), ("sensor", sensor_name)]);
                result.result = self.say("grade.needs_sensor.first", &[("result", text)]);
                result.seed = Some(run.outcome.seed);
                return Ok(Some(with_key));
            }
            let without_key = self.run_with(frozen, BTreeMap::new())?;
            match self.judge(inner, &self.runs[&without_key]).1 {
                Judged::Fail(text, _) => {
                    needed.get_or_insert_with(|| named(self, *condition, text));
                }
                Judged::Pass(text) => passes_without.push(named(self, *condition, text)),
            }
        }
        result.goal = self.say("grade.needs_sensor.goal", &[("goal", inner_goal), ("sensor", sensor_name.clone())]);
        match needed {
            Some(text) => {
                result.passed = true;
                result.earned = 1.0;
                result.result = self.say("grade.needs_sensor.pass", &[("sensor", sensor_name), ("result", text)]);
                Ok(None)
            }
            None => {
                // It does the task, so half of it is earned; what it does not show is the sensor at work.
                result.earned = 0.5;
                let first = passes_without.into_iter().next().unwrap_or_default();
                let key = format!("grade.needs_sensor.anyway.{sensor_key}");
                result.result = self.say(&key, &[("sensor", sensor_name), ("result", first)]);
                Ok(None)
            }
        }
    }

    /// What a run-based check asks and what the run shows.
    fn judge(&self, kind: &CheckKind, run: &Run) -> (String, Judged) {
        let robot = run.outcome.robots.iter().find(|r| r.slot == run.slot);
        let score = &run.outcome.score;
        let f1 = |v: f64| format!("{:.1}", v);
        match kind {
            CheckKind::Reach { zone, within_secs } => {
                let mut params = zone_params(zone);
                let within = within_secs.map(|s| self.say("grade.within", &[("secs", f1(f64::from(s)))]));
                params.push(("within", within.unwrap_or_default()));
                let goal = self.zone_goal("grade.reach", zone, &params);
                let (reached, closest) = reach(run, zone, *within_secs);
                match reached {
                    Some(secs) => (goal, Judged::Pass(self.say("grade.reach.pass", &[("secs", f1(secs))]))),
                    None => {
                        // Half the check at most, for the share of the way from the start that the robot came.
                        let earned = progress(start_gap(run, zone), closest) * 0.5;
                        (goal, Judged::Fail(self.say("grade.reach.fail", &[("cm", f1(f64::from(closest)))]), earned))
                    }
                }
            }
            CheckKind::ReachBall { within_cm, within_secs, max_push_cm } => {
                let within =
                    within_secs.map(|s| self.say("grade.within", &[("secs", f1(f64::from(s)))])).unwrap_or_default();
                let goal = match max_push_cm {
                    Some(cm) => {
                        self.say("grade.reach_ball.goal_gently", &[("within", within), ("cm", f1(f64::from(*cm)))])
                    }
                    None => self.say("grade.reach_ball.goal", &[("within", within)]),
                };
                let (reached, start, closest) = reach_ball(run, *within_cm, *within_secs);
                // The push is only looked at when the robot got there: getting there is the first thing asked.
                let pushed_too_far = match (reached, max_push_cm) {
                    (Some(_), Some(max)) => Some((ball_pushed_cm(run), *max)).filter(|(pushed, max)| pushed > max),
                    _ => None,
                };
                match (reached, pushed_too_far) {
                    (Some(_), Some((pushed, max))) => {
                        let params = [("moved", f1(f64::from(pushed))), ("cm", f1(f64::from(max)))];
                        (goal, Judged::Fail(self.say("grade.reach_ball.pushed", &params), 0.5))
                    }
                    (Some(secs), None) => {
                        (goal, Judged::Pass(self.say("grade.reach_ball.pass", &[("secs", f1(secs))])))
                    }
                    (None, _) => {
                        let earned = progress(start, closest) * 0.5;
                        (
                            goal,
                            Judged::Fail(self.say("grade.reach_ball.fail", &[("cm", f1(f64::from(closest)))]), earned),
                        )
                    }
                }
            }
            CheckKind::EndIn { zone } => {
                let goal = self.zone_goal("grade.end_in", zone, &zone_params(zone));
                let Some(robot) = robot else { return (goal, Judged::Fail(String::new(), 0.0)) };
                let gap = zone.gap_cm(robot.x_cm, robot.y_cm);
                let place = [("x", f1(f64::from(robot.x_cm))), ("y", f1(f64::from(robot.y_cm)))];
                // Finishing where it started is coming back, not staying put: a robot that never left the zone
                // earns nothing for being in it.
                if start_gap(run, zone) <= 0.0 && !leaves(run, zone) {
                    (goal, Judged::Fail(self.say("grade.end_in.never_left", &[]), 0.0))
                } else if gap <= 0.0 {
                    (goal, Judged::Pass(self.say("grade.end_in.pass", &place)))
                } else {
                    let mut params = place.to_vec();
                    params.push(("cm", f1(f64::from(gap))));
                    let earned = progress(start_gap(run, zone), gap) * 0.5;
                    (goal, Judged::Fail(self.say("grade.end_in.fail", &params), earned))
                }
            }
            CheckKind::StayIn { zone, min_pct } => {
                let mut params = zone_params(zone);
                params.push(("min", f1(f64::from(*min_pct))));
                let goal = self.zone_goal("grade.stay_in", zone, &params);
                let pct = time_in(run, zone);
                let text = self.say("grade.stay_in.result", &[("pct", f1(pct))]);
                at_least(goal, pct, f64::from(*min_pct), text)
            }
            CheckKind::Mirror { of, min_pct, within_cm } => {
                let params = [("of", of.clone()), ("min", f1(f64::from(*min_pct)))];
                let goal = self.say("grade.mirror.goal", &params);
                let pct = mirrored_pct(run, of, within_cm.unwrap_or(10.0));
                let text = self.say("grade.mirror.result", &[("pct", f1(pct)), ("of", of.clone())]);
                at_least(goal, pct, f64::from(*min_pct), text)
            }
            CheckKind::Travel { min_cm } => {
                let goal = self.say("grade.travel.goal", &[("min", f1(f64::from(*min_cm)))]);
                let travelled = robot.map_or(0.0, |r| r.distance_travelled_cm);
                let params = [("cm", f1(f64::from(travelled))), ("min", f1(f64::from(*min_cm)))];
                at_least(goal, f64::from(travelled), f64::from(*min_cm), self.say("grade.travel.result", &params))
            }
            CheckKind::OnLine { min_pct } => {
                let goal = self.say("grade.on_line.goal", &[("min", f1(f64::from(*min_pct)))]);
                let pct = score[run.slot.as_str()]["on_line_pct"].as_f64().unwrap_or(0.0);
                // Sitting (or spinning) on the line is not following it: the robot must also drive along it.
                let travelled = f64::from(robot.map_or(0.0, |r| r.distance_travelled_cm));
                let moving = (travelled / ON_LINE_MIN_TRAVEL_CM).min(1.0);
                let text = self.say("grade.on_line.result", &[("pct", f1(pct))]);
                if travelled < ON_LINE_MIN_TRAVEL_CM {
                    let params = [("pct", f1(pct)), ("cm", f1(travelled)), ("min", f1(ON_LINE_MIN_TRAVEL_CM))];
                    let text = self.say("grade.on_line.not_moving", &params);
                    (goal, Judged::Fail(text, moving * (pct / f64::from(*min_pct).max(1.0)).min(1.0)))
                } else {
                    at_least(goal, pct, f64::from(*min_pct), text)
                }
            }
            CheckKind::Laps { min } => {
                let key = if (*min - 1.0).abs() < f32::EPSILON { "grade.laps.goal_one" } else { "grade.laps.goal" };
                let goal = self.say(key, &[("min", format!("{min}"))]);
                let laps = score[run.slot.as_str()]["lap_progress"].as_f64().unwrap_or(0.0);
                let text = self.say("grade.laps.result", &[("laps", format!("{laps:.2}"))]);
                at_least(goal, laps, f64::from(*min), text)
            }
            CheckKind::Rescue { min_points, max_lack_of_progress, exit } => {
                self.rescue(score, *min_points, *max_lack_of_progress, *exit)
            }
            CheckKind::Dance { metric, min } => {
                let name = self.say(&format!("grade.dance.metric.{metric}"), &[]);
                // Shares in percent, the routine in seconds, reactions as a count: as a judge would say them.
                let shown = |v: f64| match metric.as_str() {
                    "duration_secs" => self.say("grade.dance.secs", &[("secs", f1(v))]),
                    "reactions" => format!("{v}"),
                    _ => format!("{} %", (v * 100.0).round()),
                };
                let goal = self.say("grade.dance.goal", &[("metric", name.clone()), ("min", shown(*min))]);
                // The student's own robot's value where the judge gives one per robot (a duet partner dancing
                // to the end is not the student's robot dancing), else the routine's.
                let own = &score["robots"][run.slot.as_str()][metric.as_str()];
                let value = own.as_f64().or_else(|| score["metrics"][metric.as_str()].as_f64()).unwrap_or(0.0);
                let mut text = self.say("grade.dance.result", &[("metric", name), ("value", shown(value))]);
                if metric == "variety" {
                    let moves: Vec<String> = score["robots"][run.slot.as_str()]["moves"]
                        .as_array()
                        .into_iter()
                        .flatten()
                        .filter_map(Value::as_str)
                        .filter(|m| *m != "still")
                        .map(|m| self.say(&format!("grade.dance.move.{m}"), &[]))
                        .collect();
                    let used = if moves.is_empty() { self.say("grade.dance.no_moves", &[]) } else { moves.join(", ") };
                    text = self.say("grade.dance.variety", &[("count", moves.len().to_string()), ("moves", used)]);
                }
                at_least(goal, value, *min, text)
            }
            CheckKind::WallHits { max } => {
                let goal = self.say("grade.wall_hits.goal", &[("max", max.to_string())]);
                let hits = robot.map_or(0, |r| r.wall_hits);
                let text = self.say("grade.wall_hits.result", &[("hits", hits.to_string())]);
                if hits <= *max { (goal, Judged::Pass(text)) } else { (goal, Judged::Fail(text, 0.0)) }
            }
            CheckKind::NoErrors {} => {
                let goal = self.say("grade.no_errors.goal", &[]);
                if run.outcome.errors.is_empty() {
                    (goal, Judged::Pass(self.say("grade.no_errors.pass", &[])))
                } else {
                    // The error itself is added below, as for every failed run.
                    (goal, Judged::Fail(self.say("grade.no_errors.fail", &[]), 0.0))
                }
            }
            CheckKind::Expression { expr, result } => {
                let goal = self.say("grade.expression.goal", &[("expr", expr.clone())]);
                match crate::expression::holds(expr, &run.outcome) {
                    Ok(true) => (goal, Judged::Pass(self.say("grade.expression.pass", &[]))),
                    // The teacher's sentence, so a student reads "3 goals so far", not `score.yellow = 3`.
                    Ok(false) => {
                        let text = match result {
                            Some(sentence) => {
                                let said = crate::expression::fill(localised(sentence, self.language), &run.outcome);
                                self.say("grade.expression.fail_said", &[("result", said)])
                            }
                            None => {
                                let values = crate::expression::values_in(expr, &run.outcome);
                                self.say("grade.expression.fail", &[("values", values)])
                            }
                        };
                        (goal, Judged::Fail(text, 0.0))
                    }
                    Err(message) => (goal, Judged::Fail(message, 0.0)),
                }
            }
            CheckKind::Uses { .. }
            | CheckKind::BlockBudget { .. }
            | CheckKind::StatementBudget { .. }
            | CheckKind::ReactsTo { .. }
            | CheckKind::BreaksRobot { .. }
            | CheckKind::NeedsSensor { .. }
            | CheckKind::Soccer { .. }
            | CheckKind::Roles { .. } => (String::new(), Judged::Fail(String::new(), 0.0)),
        }
    }

    fn rescue(
        &self,
        score: &serde_json::Value,
        min_points: Option<u32>,
        max_lack_of_progress: Option<u32>,
        exit: bool,
    ) -> (String, Judged) {
        let mut goals = Vec::new();
        if let Some(points) = min_points {
            goals.push(self.say("grade.rescue.goal_points", &[("min", points.to_string())]));
        }
        if let Some(max) = max_lack_of_progress {
            goals.push(self.say("grade.rescue.goal_lop", &[("max", max.to_string())]));
        }
        if exit {
            goals.push(self.say("grade.rescue.goal_exit", &[]));
        }
        let goal = self.say("grade.rescue.goal", &[("goals", goals.join(self.say("grade.and", &[]).as_str()))]);
        // The sentence starts with a capital letter whichever part comes first.
        let goal =
            goal.chars().next().map_or_else(String::new, |c| c.to_uppercase().chain(goal.chars().skip(1)).collect());
        let points = score["total"].as_f64().unwrap_or(0.0);
        let lack = score["lack_of_progress"].as_u64().unwrap_or(0);
        let reached_exit = score["exit"].as_bool().unwrap_or(false);
        let text = self.say(
            "grade.rescue.result",
            &[
                ("points", format!("{points}")),
                ("lop", lack.to_string()),
                ("exit", self.say(if reached_exit { "grade.yes" } else { "grade.no" }, &[])),
            ],
        );
        let points_share = min_points.map_or(1.0, |m| if m == 0 { 1.0 } else { points / f64::from(m) });
        let lack_ok = max_lack_of_progress.is_none_or(|m| lack <= u64::from(m));
        let exit_ok = !exit || reached_exit;
        if points_share >= 1.0 && lack_ok && exit_ok {
            (goal, Judged::Pass(text))
        } else {
            // Partial credit only for progress made: the share of the course's path the robot got along (a robot
            // that never moves had no lack of progress and earns nothing for it), and of the points asked for.
            let tiles = score["tiles_reached"].as_f64().unwrap_or(0.0);
            let path = score["path_tiles"].as_f64().unwrap_or(0.0);
            let along = if path > 1.0 { (tiles / (path - 1.0)).clamp(0.0, 1.0) } else { 0.0 };
            let share =
                along * points_share.min(1.0) * if lack_ok { 1.0 } else { 0.5 } * if exit_ok { 1.0 } else { 0.8 };
            (goal, Judged::Fail(text, share))
        }
    }
}

/// A Rescue Line run's end: whether the robot reached the exit, and how many lacks of progress it had.
fn rescue_run(outcome: &Outcome) -> (bool, u64) {
    let score = &outcome.score;
    (score["exit"].as_bool().unwrap_or(false), score["lack_of_progress"].as_u64().unwrap_or(0))
}

/// How far a robot must drive for an `on_line` check to count: staying on the line by standing on it is not
/// following it.
const ON_LINE_MIN_TRAVEL_CM: f64 = 50.0;

/// What a run-based check found: passed with this text, or failed with this text and this share earned.
enum Judged {
    Pass(String),
    Fail(String, f64),
}

fn at_least(goal: String, value: f64, target: f64, text: String) -> (String, Judged) {
    if value >= target {
        (goal, Judged::Pass(text))
    } else {
        let share = if target > 0.0 { value / target } else { 0.0 };
        (goal, Judged::Fail(text, share))
    }
}

fn zone_params(zone: &Zone) -> Vec<(&'static str, String)> {
    vec![
        ("x", format!("{}", zone.center[0])),
        ("y", format!("{}", zone.center[1])),
        ("r", zone.radius_cm.map_or_else(String::new, |r| format!("{r}"))),
    ]
}

/// When the robot of `run` first came within `within_cm` of the first ball (within `within_secs`), how far beyond
/// that it started, and how near it came.
fn reach_ball(run: &Run, within_cm: f32, within_secs: Option<f32>) -> (Option<f64>, f32, f32) {
    let robots = run.world.scenario().robots.len();
    let Some(index) = run.world.scenario().robots.iter().position(|r| r.slot == run.slot) else {
        return (None, 0.0, f32::MAX);
    };
    if run.world.scenario().balls.is_empty() {
        return (None, 0.0, f32::MAX);
    }
    let frames = run.world.recorder();
    let (mut start, mut closest) = (None, f32::MAX);
    for tick in 0..frames.frame_count() {
        let secs = tick as f64 * sim_core::SimParams::STANDARD.tick_us as f64 / 1e6;
        if within_secs.is_some_and(|limit| secs > f64::from(limit)) {
            break;
        }
        let (Some((rx, ry)), Some((bx, by))) = (frames.position_cm(tick, index), frames.position_cm(tick, robots))
        else {
            break;
        };
        let gap = ((rx - bx).powi(2) + (ry - by).powi(2)).sqrt() - within_cm;
        let start = *start.get_or_insert(gap);
        if gap <= 0.0 {
            return (Some(secs), start, 0.0);
        }
        closest = closest.min(gap);
    }
    (None, start.unwrap_or(0.0), closest)
}

/// The furthest the scenario's first ball got from where it started in `run`, in cm (0 without a ball).
fn ball_pushed_cm(run: &Run) -> f32 {
    let robots = run.world.scenario().robots.len();
    if run.world.scenario().balls.is_empty() {
        return 0.0;
    }
    let frames = run.world.recorder();
    let Some((x0, y0)) = frames.position_cm(0, robots) else { return 0.0 };
    (1..frames.frame_count())
        .map_while(|tick| frames.position_cm(tick, robots))
        .map(|(x, y)| ((x - x0).powi(2) + (y - y0).powi(2)).sqrt())
        .fold(0.0, f32::max)
}

/// Headings of a mirror image may be this far off, in degrees.
const MIRROR_HEADING_DEG: f32 = 20.0;

/// The share of `run`'s frames, in percent, in which the robot's moves since its start are the mirror image of
/// `of`'s (sideways reversed, forward the same, turns reversed), within `within_cm` and [`MIRROR_HEADING_DEG`].
/// Frames before either robot has moved do not count for it.
fn mirrored_pct(run: &Run, of: &str, within_cm: f32) -> f64 {
    let robots = &run.world.scenario().robots;
    let (Some(ours), Some(theirs)) =
        (robots.iter().position(|r| r.slot == run.slot), robots.iter().position(|r| r.slot == of))
    else {
        return 0.0;
    };
    let frames = run.world.recorder();
    let (Some(start_ours), Some(start_theirs)) = (frames.pose(0, ours), frames.pose(0, theirs)) else { return 0.0 };
    let count = frames.frame_count();
    let mirrored = (0..count)
        .filter(|&tick| {
            let (Some(a), Some(b)) = (frames.pose(tick, ours), frames.pose(tick, theirs)) else { return false };
            let (dx_a, dy_a, turn_a) = (a.0 - start_ours.0, a.1 - start_ours.1, a.2 - start_ours.2);
            let (dx_b, dy_b, turn_b) = (b.0 - start_theirs.0, b.1 - start_theirs.1, b.2 - start_theirs.2);
            let off_cm = ((dx_a + dx_b).powi(2) + (dy_a - dy_b).powi(2)).sqrt();
            let off_deg = (turn_a + turn_b + 540.0).rem_euclid(360.0) - 180.0;
            off_cm <= within_cm && off_deg.abs() <= MIRROR_HEADING_DEG
        })
        .count();
    if count == 0 { 0.0 } else { 100.0 * mirrored as f64 / count as f64 }
}

/// The share of `run`'s frames, in percent, with the robot's centre in `zone`.
fn time_in(run: &Run, zone: &Zone) -> f64 {
    let track = track_of(run);
    let inside = track.iter().filter(|(x, y)| zone.contains(*x, *y)).count();
    if track.is_empty() { 0.0 } else { 100.0 * inside as f64 / track.len() as f64 }
}

/// Where the student's robot of `run` was in each recorded frame, in cm (none when the slot has no robot).
fn track_of(run: &Run) -> Vec<(f32, f32)> {
    let Some(index) = student_body(run) else { return Vec::new() };
    let frames = run.world.recorder();
    (0..frames.frame_count()).map_while(|frame| frames.position_cm(frame, index)).collect()
}

/// The student's robot's body in `run`'s recording (robots come first, in scenario order).
fn student_body(run: &Run) -> Option<usize> {
    run.world.scenario().robots.iter().position(|r| r.slot == run.slot)
}

/// How far from `zone`'s edge the robot of `run` started (its first recorded frame).
fn start_gap(run: &Run, zone: &Zone) -> f32 {
    let start = student_body(run).and_then(|index| run.world.recorder().position_cm(0, index));
    start.map_or(0.0, |(x, y)| zone.gap_cm(x, y))
}

/// Whether the robot is ever outside `zone`.
fn leaves(run: &Run, zone: &Zone) -> bool {
    track_of(run).iter().any(|(x, y)| !zone.contains(*x, *y))
}

/// The share of the way from `start_gap` to 0 that was made, ending `gap` away (0 when no nearer).
fn progress(start_gap: f32, gap: f32) -> f64 {
    if start_gap <= 0.0 { 0.0 } else { f64::from(((start_gap - gap) / start_gap).clamp(0.0, 1.0)) }
}

/// When the robot of `run` first had its centre in `zone` (within `within_secs`), and how close to the zone's
/// edge it came, from the recorded frames.
fn reach(run: &Run, zone: &Zone, within_secs: Option<f32>) -> (Option<f64>, f32) {
    let mut closest = f32::MAX;
    for (tick, (x, y)) in track_of(run).into_iter().enumerate() {
        let secs = tick as f64 * sim_core::SimParams::STANDARD.tick_us as f64 / 1e6;
        if within_secs.is_some_and(|limit| secs > f64::from(limit)) {
            break;
        }
        let gap = zone.gap_cm(x, y);
        if gap <= 0.0 {
            return (Some(secs), 0.0);
        }
        closest = closest.min(gap);
    }
    (None, closest)
}

impl Grader<'_> {
    /// The check a lesson with a limited API adds: every robot-API function the program calls is one it offers.
    fn allowed_check(&self, allowed: &[String], facts: &Result<SourceFacts, SyntaxProblem>) -> CheckResult {
        let offered = allowed.iter().map(|f| format!("{f}()")).collect::<Vec<_>>().join(", ");
        let mut result = CheckResult::new("allowed", 1.0);
        result.goal = self.say("grade.allowed.goal", &[("functions", offered.clone())]);
        let facts = match facts {
            Ok(facts) => facts,
            Err(problem) => {
                self.syntax_failure(&mut result, problem);
                return result;
            }
        };
        // `print` is always allowed: looking inside a program is never wrong.
        let not_offered = facts
            .calls
            .iter()
            .filter(|(name, _)| {
                name.as_str() != "print"
                    && crate::pack::is_robot_function(name)
                    && !allowed.contains(name)
                    && !facts.defined.contains(name)
            })
            .min_by_key(|(_, line)| **line);
        match not_offered {
            None => self.pass(&mut result, "grade.allowed.pass", &[]),
            Some((name, line)) => {
                result.line = Some(*line);
                result.result = self.say(
                    "grade.allowed.fail",
                    &[("line", line.to_string()), ("function", format!("{name}()")), ("functions", offered)],
                );
            }
        }
        result
    }
}
