//! Python robot programs on the embedded `monty` interpreter.
//!
//! The program runs sequentially, as on a real robot. The interpreter suspends
//! at every robot API call; the simulator answers it and decides when to go
//! on, so robot time only moves through API calls (see [`crate::api`]).
//!
//! # Limits (deterministic where the interpreter allows)
//! - **Steps without a robot call**: the VM polls the print callback every 255
//!   bytecode instructions; [`PythonLimits::checkpoints_per_call`] of those
//!   polls without an API call stop the program. The stop is uncatchable: once
//!   over budget every poll raises again, and the next API call aborts the run.
//!   A wall-clock limit stays as a last backstop; robot time has not moved
//!   when it fires, so the outcome is the same on every machine.
//! - **Recursion depth**, **printed bytes** and (when the host installs
//!   `monty-alloc`) **memory**.

use std::borrow::Cow;
use std::time::Duration;

use monty::{MontyRun, RunProgress};
use monty_types::{
    CallArgs, CompileOptions, DateTimeSource, ExcType, ExtFunctionResult, InlineCall, MontyException, MontyObject,
    NameLookupResult, ObjectRef, OsFunctionCall, OsPolicy, PrintWriter, PrintWriterCallback, RandomSeed, RandomStart,
    ResourceLimits, ResourceTracker, SleepMode,
};

use super::messages::{Fault, failure_from_exception};
use super::{Brain, BrainStatus, ProgramFailure};
use crate::api::{ApiError, FUNCTIONS, RobotApi};
use crate::events::ErrorCode;
use crate::radio::RadioMessage;

/// Resource limits of one Python program.
#[derive(Clone, Debug)]
pub struct PythonLimits {
    /// VM checkpoints (255 instructions each) allowed between two robot API calls.
    pub checkpoints_per_call: u32,
    /// VM checkpoints allowed per second of robot time over the whole run, beyond one stretch of
    /// `checkpoints_per_call` (so a program that computes just under the per-call limit before every robot call
    /// cannot hold a grader for minutes). Counted in steps, the same on every machine.
    pub checkpoints_per_robot_second: u32,
    /// Deepest function-call nesting.
    pub max_recursion_depth: usize,
    /// Bytes a program may print in one run.
    pub max_output_bytes: usize,
    /// Heap ceiling in bytes; enforced only when the process uses `monty-alloc`.
    pub max_memory_bytes: usize,
    /// Wall-clock backstop for one stretch between API calls.
    pub wall_backstop: Duration,
    /// Wall-clock backstop for the interpreter's time over the whole run (robot calls not counted): the steps
    /// budget does not see a single heavy instruction (`[0] * 10**6`, sorting a million numbers), so a program
    /// made of them is stopped here — later on a slow machine than on a fast one, but always, and far beyond what
    /// any robot program needs.
    pub total_wall_backstop: Duration,
    /// Robot calls are answered inside the interpreter's loop while their robot time stays in the current tick
    /// (`vendor/PATCHES.md`): about three times fewer instructions a call, the same results. Off, every call
    /// suspends the interpreter, as monty does by itself: the reference the tests compare the fast path with.
    pub answer_calls_inline: bool,
}

impl Default for PythonLimits {
    fn default() -> Self {
        Self {
            // About 2.5 million bytecode instructions: tens of ms natively.
            checkpoints_per_call: 10_000,
            // About 1 million instructions per robot second: a sensing loop with wait(10) uses a few thousand.
            checkpoints_per_robot_second: 4_000,
            max_recursion_depth: 200,
            max_output_bytes: 64 * 1024,
            max_memory_bytes: 128 * 1024 * 1024,
            wall_backstop: Duration::from_secs(20),
            total_wall_backstop: Duration::from_secs(30),
            answer_calls_inline: true,
        }
    }
}

/// The line of the first place `source` nests deeper than the interpreter's parser allows (brackets, unary
/// operators, blocks), or `None`. Tools that parse a program themselves (the grader's reading of its constructs)
/// ask first, so a program `-` × 100 000 deep gets a syntax error with its line instead of overflowing their stack.
pub fn too_deeply_nested(source: &str) -> Option<u32> {
    let exc = monty::type_check_nesting_exception(source, "robot.py", 0).err()?;
    Some(exc.traceback().first().map_or(1, |frame| frame.start.line.max(1)))
}

/// `random` in student programs starts from this mix of the scenario seed and slot,
/// so a program that uses `random` behaves the same on every run of the same scenario.
fn python_seed(seed: u64, robot_index: u32) -> i64 {
    (seed.wrapping_mul(1_000_003).wrapping_add(u64::from(robot_index)) & 0x7fff_ffff_ffff_ffff) as i64
}

/// A fixed instant for `datetime.now()` / `time.time()` (2026-01-01 00:00 UTC):
/// programs must use robot time, `time()`, and runs must not depend on the date.
const FIXED_UNIX_SECONDS: i64 = 1_767_225_600;

/// What the interpreter hands back between turns: print output and budget state.
struct Host {
    limits: PythonLimits,
    /// Complete printed lines not yet given to the world.
    lines: Vec<String>,
    partial: String,
    printed_bytes: usize,
    checkpoints: u32,
    /// Checkpoints over the whole run.
    total_checkpoints: u64,
    /// The robot's clock when the program last got an answer, in µs.
    robot_us: u64,
    fault: Option<Fault>,
}

impl Host {
    fn exceeded(&mut self, fault: Fault) -> MontyException {
        let exc = fault.exception();
        self.fault.get_or_insert(fault);
        exc
    }

    fn write(&mut self, text: &str) -> Result<(), MontyException> {
        if let Some(fault) = self.fault {
            return Err(fault.exception());
        }
        self.printed_bytes += text.len();
        if self.printed_bytes > self.limits.max_output_bytes {
            return Err(self.exceeded(Fault::TooMuchOutput));
        }
        self.partial.push_str(text);
        Ok(())
    }
}

impl Host {
    /// Carries out a robot call: the step budget between calls starts again, and the run's budget grows with the
    /// robot time the call reached. The one place both the inline and the suspended path answer a call.
    fn carry_out(&mut self, api: &mut RobotApi<'_>, function_name: &str, args: &CallArgs) -> Answer {
        self.checkpoints = 0;
        let answer = answer_call(api, function_name, args);
        self.robot_us = api.clock_us();
        answer
    }
}

impl PrintWriterCallback for Host {
    fn stdout_write(&mut self, output: Cow<'_, str>) -> Result<(), MontyException> {
        self.write(&output)
    }

    fn stdout_push(&mut self, end: char) -> Result<(), MontyException> {
        if end == '\n' {
            self.write("")?;
            self.printed_bytes += 1;
            self.lines.push(std::mem::take(&mut self.partial));
            Ok(())
        } else {
            self.write(end.encode_utf8(&mut [0; 4]))
        }
    }

    fn poll_flush(&mut self) -> Result<(), MontyException> {
        self.checkpoints = self.checkpoints.saturating_add(1);
        if self.checkpoints > self.limits.checkpoints_per_call {
            return Err(self.exceeded(Fault::NoRobotCall));
        }
        self.total_checkpoints += 1;
        let allowed = u64::from(self.limits.checkpoints_per_call)
            + u64::from(self.limits.checkpoints_per_robot_second) * self.robot_us / 1_000_000;
        if self.total_checkpoints > allowed {
            return Err(self.exceeded(Fault::TooMuchComputing));
        }
        match self.fault {
            Some(fault) => Err(fault.exception()),
            None => Ok(()),
        }
    }
}

/// The print writer the interpreter runs with during one tick: the [`Host`]'s output and budgets, and the robot,
/// so that a robot call is answered inside the interpreter's loop (no snapshot, see `vendor/PATCHES.md`) as long as
/// robot time stays inside the tick. A call that would cross the tick's end is carried out here and its answer held
/// in [`PythonBrain::held`]; the interpreter then suspends at it as before and is resumed with it when the world
/// has caught up — the same order of robot calls and world steps as when every call suspended.
struct TickHost<'h, 'a, 'w> {
    host: &'h mut Host,
    held: &'h mut Option<Answer>,
    api: &'a mut RobotApi<'w>,
    until_us: u64,
}

impl PrintWriterCallback for TickHost<'_, '_, '_> {
    fn stdout_write(&mut self, output: Cow<'_, str>) -> Result<(), MontyException> {
        self.host.stdout_write(output)
    }

    fn stdout_push(&mut self, end: char) -> Result<(), MontyException> {
        self.host.stdout_push(end)
    }

    fn poll_flush(&mut self) -> Result<(), MontyException> {
        self.host.poll_flush()
    }

    fn answers_calls(&self) -> bool {
        self.host.limits.answer_calls_inline
    }

    fn call_external(&mut self, function_name: &str, args: &CallArgs) -> InlineCall {
        // Lines printed since the last call get the robot's time now, as after a suspension.
        for line in self.host.lines.drain(..) {
            self.api.print(line);
        }
        // Over budget (the student caught the error), or no robot time left in this tick: suspend, and the
        // suspended path stops the program or waits for the world.
        if self.host.fault.is_some() || self.api.clock_us() >= self.until_us {
            return InlineCall::Suspend;
        }
        match self.host.carry_out(self.api, function_name, args) {
            Answer::Value(value) if self.api.clock_us() < self.until_us => InlineCall::Return(value),
            Answer::Raise(exc) if self.api.clock_us() < self.until_us => InlineCall::Error(exc),
            held => {
                *self.held = Some(held);
                InlineCall::Suspend
            }
        }
    }
}

/// Where the program is.
enum State {
    /// Compiled, not yet started.
    Ready(Box<MontyRun>),
    /// Suspended (at an API call, name lookup, …); the interpreter is in [`PythonBrain::suspended`].
    Suspended,
    /// The suspended API call has been carried out, but its robot time (a `wait`, say)
    /// reaches past the current tick: resume with this answer once the world catches up.
    Answered(ExtFunctionResult),
    /// Failed to compile; reported on the first run.
    CompileError(Box<MontyException>),
    /// Finished or failed.
    Done,
}

/// A Python program driving one robot.
pub struct PythonBrain {
    state: State,
    /// The interpreter while suspended. One allocation for the whole run: the suspended
    /// state is about 2 KB and is handed back at every robot call.
    suspended: Box<Option<RunProgress>>,
    host: Host,
    /// The answer of the call the interpreter is suspended at, already carried out inside the interpreter's loop
    /// (its robot time crossed the tick, or it stops the program): given when the program resumes.
    held: Option<Answer>,
    /// Lines of the dance-move helpers put before the program (0 when it uses none); error lines are the program's.
    prelude_lines: u32,
    seed: i64,
}

impl PythonBrain {
    /// Compiles `source`; errors (syntax, …) are reported when the robot first runs.
    pub fn new(file_name: &str, source: &str, scenario_seed: u64, robot_index: u32, limits: PythonLimits) -> Self {
        let input_names: Vec<String> = api_names().map(str::to_owned).collect();
        let (full_source, prelude_lines) = super::dance_moves::with_moves(source);
        let state = match MontyRun::new(full_source, file_name, input_names, CompileOptions::default()) {
            Ok(run) => State::Ready(Box::new(run)),
            Err(exc) => State::CompileError(Box::new(exc)),
        };
        Self {
            state,
            suspended: Box::new(None),
            held: None,
            host: Host {
                limits,
                lines: Vec::new(),
                partial: String::new(),
                printed_bytes: 0,
                checkpoints: 0,
                total_checkpoints: 0,
                robot_us: 0,
                fault: None,
            },
            prelude_lines,
            seed: python_seed(scenario_seed, robot_index),
        }
    }

    fn tracker(&self) -> ResourceTracker {
        let limits = ResourceLimits {
            max_recursion_depth: self.host.limits.max_recursion_depth,
            max_suspensions: usize::MAX,
            max_turn_duration: Some(self.host.limits.wall_backstop),
            max_feed_duration: Some(self.host.limits.total_wall_backstop),
            max_memory: Some(self.host.limits.max_memory_bytes),
            ..ResourceLimits::default()
        };
        ResourceTracker::new(limits)
    }

    fn policy(&self) -> OsPolicy {
        OsPolicy {
            datetime: DateTimeSource::Fixed { unix_seconds: FIXED_UNIX_SECONDS, microsecond: 0 },
            sleep: SleepMode::CallHost,
            random_start: RandomStart::Seed(RandomSeed::Int(self.seed.into())),
            ..OsPolicy::default()
        }
    }

    /// Hands printed lines to the world's console at the robot's current time.
    fn flush_console(&mut self, api: &mut RobotApi<'_>) {
        for line in self.host.lines.drain(..) {
            api.print(line);
        }
    }

    fn fail(&mut self, api: &mut RobotApi<'_>, exc: &MontyException) -> ProgramFailure {
        if !self.host.partial.is_empty() {
            self.host.lines.push(std::mem::take(&mut self.host.partial));
        }
        self.flush_console(api);
        self.state = State::Done;
        failure_from_exception(exc, self.host.fault, &self.host.limits, self.prelude_lines)
    }
}

/// What one step of [`PythonBrain::run_until`] leads to.
enum Step {
    /// The interpreter ran on to its next suspension.
    Ran,
    /// Robot time has reached the end of the tick: let the world move first.
    WaitForWorld,
    /// The program ended normally.
    Finished,
    /// The program stopped with this failure.
    Failed(ProgramFailure),
}

impl PythonBrain {
    /// Answers the suspended interpreter and runs it on, unless the answer's robot time reaches past `until_us`.
    fn step(&mut self, api: &mut RobotApi<'_>, until_us: u64) -> Step {
        let waiting = match &*self.suspended {
            // A held call that stops the program stops it now, as it would have when it was carried out.
            Some(RunProgress::FunctionCall(_)) => !matches!(self.held, Some(Answer::Abort(..))),
            _ => matches!(self.state, State::Answered(_)),
        };
        if waiting && api.clock_us() >= until_us {
            return Step::WaitForWorld;
        }
        match std::mem::replace(&mut self.state, State::Done) {
            State::Done => Step::Finished,
            State::CompileError(exc) => Step::Failed(self.fail(api, &exc)),
            State::Ready(run) => {
                let run = run.with_os_policy(self.policy());
                let inputs = api_names().map(|name| MontyObject::function(name, None)).collect();
                let tracker = self.tracker();
                let mut tick = TickHost { host: &mut self.host, held: &mut self.held, api: &mut *api, until_us };
                let started = run.start(inputs, tracker, PrintWriter::Callback(&mut tick));
                self.ran(api, started)
            }
            State::Answered(answer) => self.resume(api, answer, until_us),
            State::Suspended => self.answer_suspended(api, until_us),
        }
    }

    /// Carries out the call the interpreter is suspended at.
    fn answer_suspended(&mut self, api: &mut RobotApi<'_>, until_us: u64) -> Step {
        let answer = match self.suspended.as_ref() {
            Some(RunProgress::FunctionCall(call)) => {
                let answer = match self.held.take() {
                    Some(held) => held,
                    None => {
                        if let Some(fault) = self.host.fault {
                            // Over budget and the student caught the error: stop for good.
                            return self.abort(api, fault.exception(), None);
                        }
                        self.host.carry_out(api, &call.function_name, &call.args)
                    }
                };
                match answer {
                    Answer::Value(value) => ExtFunctionResult::Return(value),
                    Answer::Raise(exc) => ExtFunctionResult::Error(exc),
                    Answer::Abort(exc, code) => return self.abort(api, exc, Some(code)),
                }
            }
            // `time.sleep(s)` is treated as `wait(s * 1000)`.
            Some(RunProgress::OsCall(call)) => match &call.function_call {
                OsFunctionCall::Sleep(duration) => match api.wait(duration.as_secs_f64() * 1000.0) {
                    Ok(()) => ExtFunctionResult::Return(MontyObject::none()),
                    Err(err) => {
                        ExtFunctionResult::Error(MontyException::new(ExcType::ValueError, Some(err.to_string())))
                    }
                },
                other => ExtFunctionResult::Error(MontyException::new(
                    ExcType::OSError,
                    Some(format!(
                        "'{}' is not available on the robot: it has no files, network or operating system",
                        <&'static str>::from(other)
                    )),
                )),
            },
            Some(RunProgress::NameLookup(_)) => {
                let Some(RunProgress::NameLookup(lookup)) = self.suspended.take() else { unreachable!() };
                let mut tick = TickHost { host: &mut self.host, held: &mut self.held, api: &mut *api, until_us };
                let resumed = lookup.resume(NameLookupResult::Undefined, PrintWriter::Callback(&mut tick));
                return self.ran(api, resumed);
            }
            Some(RunProgress::ResolveFutures(_)) => {
                let Some(RunProgress::ResolveFutures(futures)) = self.suspended.take() else { unreachable!() };
                let exc = MontyException::new(
                    ExcType::NotImplementedError,
                    Some("async/await is not supported in robot programs".to_owned()),
                );
                let exc = futures.abort(exc.clone(), PrintWriter::Callback(&mut self.host)).err().unwrap_or(exc);
                let mut failure = self.fail(api, &exc);
                failure.code = ErrorCode::Unsupported;
                return Step::Failed(failure);
            }
            Some(RunProgress::Complete(_)) | None => {
                self.flush_console(api);
                return Step::Finished;
            }
        };
        if api.clock_us() >= until_us {
            self.state = State::Answered(answer);
            return Step::WaitForWorld;
        }
        self.resume(api, answer, until_us)
    }

    /// Resumes the suspended call with its answer; the program runs on to the end of the tick at `until_us`.
    fn resume(&mut self, api: &mut RobotApi<'_>, answer: ExtFunctionResult, until_us: u64) -> Step {
        let mut tick = TickHost { host: &mut self.host, held: &mut self.held, api: &mut *api, until_us };
        let print = PrintWriter::Callback(&mut tick);
        let resumed = match self.suspended.take() {
            Some(RunProgress::FunctionCall(call)) => call.resume(answer, print),
            Some(RunProgress::OsCall(call)) => call.resume(answer, print),
            _ => Err(MontyException::new(ExcType::RuntimeError, Some("no robot call to answer".to_owned()))),
        };
        self.ran(api, resumed)
    }

    /// Keeps the interpreter where it suspended next, or stops the program with its exception.
    fn ran(&mut self, api: &mut RobotApi<'_>, result: Result<RunProgress, MontyException>) -> Step {
        match result {
            Ok(progress) => {
                self.flush_console(api);
                *self.suspended = Some(progress);
                self.state = State::Suspended;
                Step::Ran
            }
            Err(exc) => Step::Failed(self.fail(api, &exc)),
        }
    }

    /// Stops the program at the suspended call with an uncatchable `exc`; `code`, when given, is the failure's code.
    fn abort(&mut self, api: &mut RobotApi<'_>, exc: MontyException, code: Option<ErrorCode>) -> Step {
        let Some(RunProgress::FunctionCall(call)) = self.suspended.take() else { unreachable!() };
        let exc = call.abort(exc.clone(), PrintWriter::Callback(&mut self.host)).err().unwrap_or(exc);
        let mut failure = self.fail(api, &exc);
        if let Some(code) = code {
            failure.code = code;
        }
        Step::Failed(failure)
    }
}

impl Brain for PythonBrain {
    fn run_until(&mut self, api: &mut RobotApi<'_>, until_us: u64) -> Result<BrainStatus, ProgramFailure> {
        loop {
            match self.step(api, until_us) {
                Step::Ran => {}
                Step::WaitForWorld => return Ok(BrainStatus::Running),
                Step::Finished => return Ok(BrainStatus::Finished),
                Step::Failed(failure) => return Err(failure),
            }
        }
    }
}

/// The robot API function names, as the program sees them.
fn api_names() -> impl Iterator<Item = &'static str> {
    FUNCTIONS.iter().map(|f| f.name).filter(|name| *name != "print")
}

/// How to answer a suspended API call.
enum Answer {
    /// Return this value.
    Value(MontyObject),
    /// Raise this (catchable) exception at the call.
    Raise(MontyException),
    /// Stop the program at the call (uncatchable).
    Abort(MontyException, ErrorCode),
}

/// Positional and keyword arguments of one call, checked against a signature.
struct Args<'a> {
    function: &'static str,
    signature: &'static str,
    args: &'a CallArgs,
}

impl<'a> Args<'a> {
    fn new(function: &'static str, args: &'a CallArgs) -> Self {
        let signature = FUNCTIONS.iter().find(|f| f.name == function).map_or(function, |f| f.signature);
        Self { function, signature, args }
    }

    /// Checks the argument count against `params` (the first `required` are required).
    fn check_count(&self, params: &[&str], required: usize) -> Result<(), MontyException> {
        let positional = self.args.args().len();
        let unknown = self
            .args
            .kwargs()
            .filter_map(|(key, _)| key.as_str().map(str::to_owned))
            .find(|key| !params.contains(&key.as_str()));
        if let Some(key) = unknown {
            return Err(type_error(format!(
                "{}() has no setting called '{key}'. Write it like this: {}",
                self.function, self.signature
            )));
        }
        let given = positional + self.args.kwargs().len();
        if positional > params.len() || given < required {
            let needs = match (required, params.len()) {
                (0, 0) => "no values".to_owned(),
                (r, p) if r == p => format!("{r} value{}", if r == 1 { "" } else { "s" }),
                (r, p) => format!("{r} to {p} values"),
            };
            return Err(type_error(format!(
                "{}() needs {needs} in the brackets but got {given}. Write it like this: {}",
                self.function, self.signature
            )));
        }
        Ok(())
    }

    fn get(&self, index: usize, name: &str) -> Option<ObjectRef<'a>> {
        self.args.arg(index).or_else(|| self.args.kwarg(name))
    }

    fn number(&self, index: usize, name: &str, default: Option<f64>) -> Result<f64, MontyException> {
        match self.get(index, name) {
            None => default
                .ok_or_else(|| type_error(format!("{}() is missing '{name}': {}", self.function, self.signature))),
            Some(value) if value.type_name() == "bool" => Err(type_error(format!(
                "{}(): '{name}' must be a number, but you gave {} (True/False). Write it like this: {}",
                self.function,
                describe(&value),
                self.signature
            ))),
            Some(value) => value.as_float().ok_or_else(|| {
                type_error(format!(
                    "{}(): '{name}' must be a number, but you gave {}. Write it like this: {}",
                    self.function,
                    describe(&value),
                    self.signature
                ))
            }),
        }
    }

    fn index(&self, name: &str, default: Option<i64>) -> Result<i64, MontyException> {
        let Some(value) = self.get(0, name) else {
            return default
                .ok_or_else(|| type_error(format!("{}() is missing '{name}': {}", self.function, self.signature)));
        };
        match value.as_int() {
            Some(i) if value.type_name() != "bool" => Ok(i),
            _ => Err(type_error(format!(
                "{}(): the sensor number must be a whole number such as 0 or 1, but you gave {}",
                self.function,
                describe(&value)
            ))),
        }
    }

    /// `send()`'s message: a number or a text (a long text is refused by the API with its length).
    fn radio_message(&self) -> Result<RadioMessage, MontyException> {
        let wrong = |value: &ObjectRef<'_>| {
            type_error(format!(
                "send(): the message must be a number or a text such as \"attack\", but you gave {}",
                describe(value)
            ))
        };
        let Some(value) = self.get(0, "message") else {
            return Err(type_error(format!("send() is missing 'message': {}", self.signature)));
        };
        match value.type_name() {
            "int" => value.as_int().map(RadioMessage::Int).ok_or_else(|| wrong(&value)),
            "float" => value.as_float().map(RadioMessage::Float).ok_or_else(|| wrong(&value)),
            "str" => value.as_str().map(|text| RadioMessage::Text(text.to_owned())).ok_or_else(|| wrong(&value)),
            _ => Err(wrong(&value)),
        }
    }

    fn text(&self, index: usize, name: &str) -> Result<String, MontyException> {
        match self.get(index, name) {
            Some(value) => value.as_str().map(str::to_owned).ok_or_else(|| {
                type_error(format!(
                    "{}(): '{name}' must be text in quotes such as \"red\", but you gave {}",
                    self.function,
                    describe(&value)
                ))
            }),
            None => Err(type_error(format!("{}() is missing '{name}': {}", self.function, self.signature))),
        }
    }
}

fn describe(value: &ObjectRef<'_>) -> String {
    let repr = value.to_owned().to_string();
    let short: String = repr.chars().take(40).collect();
    match value.type_name() {
        "str" => format!("the text '{short}'"),
        "NoneType" => "None (nothing)".to_owned(),
        other => format!("a {other} ({short})"),
    }
}

fn type_error(message: String) -> MontyException {
    MontyException::new(ExcType::TypeError, Some(message))
}

/// Carries out one robot API call.
fn answer_call(api: &mut RobotApi<'_>, function_name: &str, args: &CallArgs) -> Answer {
    match run_call(api, function_name, args) {
        Ok(value) => Answer::Value(value),
        Err(CallError::Python(exc)) => Answer::Raise(exc),
        Err(CallError::Api(err)) => {
            let code = match err {
                ApiError::BadValue { .. } => {
                    return Answer::Raise(MontyException::new(ExcType::ValueError, Some(err.to_string())));
                }
                ApiError::MissingSensor { .. }
                | ApiError::NeedsOmni { .. }
                | ApiError::NoKicker { .. }
                | ApiError::NoGripper { .. } => ErrorCode::MissingHardware,
            };
            Answer::Abort(MontyException::new(ExcType::RuntimeError, Some(err.to_string())), code)
        }
    }
}

enum CallError {
    Python(MontyException),
    Api(ApiError),
}

impl From<MontyException> for CallError {
    fn from(exc: MontyException) -> Self {
        Self::Python(exc)
    }
}

impl From<ApiError> for CallError {
    fn from(err: ApiError) -> Self {
        Self::Api(err)
    }
}

fn none() -> MontyObject {
    MontyObject::none()
}

fn run_call(api: &mut RobotApi<'_>, function_name: &str, args: &CallArgs) -> Result<MontyObject, CallError> {
    let Some(function) = FUNCTIONS.iter().find(|f| f.name == function_name) else {
        return Err(CallError::Python(MontyException::new(
            ExcType::NameError,
            Some(format!("name '{function_name}' is not defined")),
        )));
    };
    let a = Args::new(function.name, args);
    let value = match function.name {
        "motors" => {
            a.check_count(&["left", "right"], 2)?;
            api.motors(a.number(0, "left", None)?, a.number(1, "right", None)?)?;
            none()
        }
        "drive" => {
            a.check_count(&["direction_deg", "speed", "turn"], 2)?;
            let (direction, speed) = (a.number(0, "direction_deg", None)?, a.number(1, "speed", None)?);
            api.drive(direction, speed, a.number(2, "turn", Some(0.0))?)?;
            none()
        }
        "stop" => {
            a.check_count(&[], 0)?;
            api.stop();
            none()
        }
        "wait" => {
            a.check_count(&["ms"], 1)?;
            api.wait(a.number(0, "ms", None)?)?;
            none()
        }
        "time" => {
            a.check_count(&[], 0)?;
            MontyObject::int(api.time_ms())
        }
        "light" => {
            a.check_count(&["i"], 0)?;
            MontyObject::int(api.light(a.index("i", Some(0))?)?)
        }
        "color" => {
            a.check_count(&["i"], 0)?;
            MontyObject::string(api.color(a.index("i", Some(0))?)?)
        }
        "distance" => {
            a.check_count(&["i"], 0)?;
            MontyObject::float(api.distance(a.index("i", Some(0))?)?)
        }
        "heading" => {
            a.check_count(&[], 0)?;
            MontyObject::float(api.heading()?)
        }
        "position" => {
            a.check_count(&[], 0)?;
            pair_or_none(Some(api.position()?))
        }
        "gyro" => {
            a.check_count(&[], 0)?;
            MontyObject::float(api.gyro()?)
        }
        "tilt" => {
            a.check_count(&[], 0)?;
            MontyObject::float(api.tilt()?)
        }
        "touch" => {
            a.check_count(&["i"], 0)?;
            MontyObject::bool(api.touch(a.index("i", Some(0))?)?)
        }
        "encoder" => {
            a.check_count(&["i"], 1)?;
            MontyObject::int(api.encoder(a.index("i", None)?)?)
        }
        "ball" => {
            a.check_count(&[], 0)?;
            seeker_or_none(api.ball()?)
        }
        "beacon" => {
            a.check_count(&["color"], 1)?;
            seeker_or_none(api.beacon(&a.text(0, "color")?)?)
        }
        "ball_pulses" => {
            a.check_count(&[], 0)?;
            MontyObject::int(api.ball_pulses()?)
        }
        "camera_ball" => {
            a.check_count(&[], 0)?;
            pair_or_none(api.camera_ball()?)
        }
        "camera_goal" => {
            a.check_count(&["color"], 1)?;
            pair_or_none(api.camera_goal(&a.text(0, "color")?)?)
        }
        "camera_victim" => {
            a.check_count(&[], 0)?;
            api.camera_victim()?.map_or_else(none, |(angle, distance, kind)| {
                MontyObject::tuple([MontyObject::float(angle), MontyObject::float(distance), MontyObject::string(kind)])
            })
        }
        "camera_corner" => {
            a.check_count(&["color"], 1)?;
            pair_or_none(api.camera_corner(&a.text(0, "color")?)?)
        }
        "kick" => {
            a.check_count(&[], 0)?;
            api.kick()?;
            none()
        }
        "grab" => {
            a.check_count(&[], 0)?;
            MontyObject::bool(api.grab()?)
        }
        "release" => {
            a.check_count(&[], 0)?;
            MontyObject::bool(api.release()?)
        }
        "holding" => {
            a.check_count(&[], 0)?;
            api.holding()?.map_or_else(none, MontyObject::string)
        }
        "led" => {
            a.check_count(&["color"], 1)?;
            api.led(&a.text(0, "color")?)?;
            none()
        }
        "sound" => {
            a.check_count(&["freq_hz", "ms"], 2)?;
            api.sound(a.number(0, "freq_hz", None)?, a.number(1, "ms", None)?)?;
            none()
        }
        "send" => {
            a.check_count(&["message"], 1)?;
            api.send(a.radio_message()?)?;
            none()
        }
        "receive" => {
            a.check_count(&[], 0)?;
            match api.receive() {
                None => none(),
                Some(RadioMessage::Int(value)) => MontyObject::int(value),
                Some(RadioMessage::Float(value)) => MontyObject::float(value),
                Some(RadioMessage::Text(text)) => MontyObject::string(text),
            }
        }
        "beat" => {
            a.check_count(&[], 0)?;
            MontyObject::float(api.beat())
        }
        "bar" => {
            a.check_count(&[], 0)?;
            MontyObject::int(api.bar())
        }
        "bpm" => {
            a.check_count(&[], 0)?;
            MontyObject::float(api.bpm())
        }
        "wait_beats" => {
            a.check_count(&["n"], 1)?;
            api.wait_beats(a.number(0, "n", None)?)?;
            none()
        }
        "wait_until_beat" => {
            a.check_count(&["n"], 1)?;
            api.wait_until_beat(a.number(0, "n", None)?)?;
            none()
        }
        _ => {
            return Err(CallError::Python(MontyException::new(
                ExcType::NameError,
                Some(format!("name '{}' is not defined", function.name)),
            )));
        }
    };
    Ok(value)
}

/// A seeker's `(direction_deg, strength)` (a float and an int), or `None`.
fn seeker_or_none(seen: Option<(f64, i64)>) -> MontyObject {
    seen.map_or_else(none, |(direction, strength)| {
        MontyObject::tuple([MontyObject::float(direction), MontyObject::int(strength)])
    })
}

/// `(a, b)` as a Python tuple of floats, or `None`.
fn pair_or_none(pair: Option<(f64, f64)>) -> MontyObject {
    pair.map_or_else(none, |(a, b)| MontyObject::tuple([MontyObject::float(a), MontyObject::float(b)]))
}
