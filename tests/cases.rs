//! The case runner: every folder under `tests/cases/` is one test.
//!
//! A folder holds `case.json` (what to run and what to expect) and the files
//! it names (a program, a scenario). Run one case with
//! `cargo test -p arena-tests --test cases -- NAME`.

#![forbid(unsafe_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Deserialize;
use sim_core::{Program, World};

/// The interpreter's memory limit is only enforced with monty's allocator, as in the `arena` binary.
#[global_allocator]
static ALLOCATOR: monty_alloc::LimitedAllocator = monty_alloc::LimitedAllocator;

/// `case.json`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    /// What the case checks, in one sentence.
    description: String,
    /// A built-in scenario name, or a file in the case folder.
    scenario: String,
    /// Program files by slot (files in the case folder, or `bot:NAME`).
    #[serde(default)]
    programs: BTreeMap<String, String>,
    /// Override of the scenario's duration.
    #[serde(default)]
    duration_secs: Option<f32>,
    /// What must come out.
    expect: Expect,
    /// Set while a case is known to fail; the runner then fails once it passes.
    #[serde(default)]
    known_failure: bool,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
struct Expect {
    /// Loading the scenario must fail with a message containing all of these.
    data_error_contains: Vec<String>,
    /// The (single) program error's code, e.g. `syntax`.
    error_code: Option<String>,
    /// The program error's line.
    error_line: Option<u32>,
    /// The program error's message must contain all of these.
    message_contains: Vec<String>,
    /// No program may fail.
    no_errors: bool,
    /// Some console line must contain each of these.
    console_contains: Vec<String>,
    /// Minimum values of numbers in the score, by dotted path (`robot.on_line_pct`).
    score_at_least: BTreeMap<String, f64>,
    /// Robot summary fields that must match exactly, by `slot.field`.
    robots: BTreeMap<String, serde_json::Value>,
}

fn run_case(dir: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(dir.join("case.json")).map_err(|e| format!("case.json: {e}"))?;
    let case: Case = serde_json::from_str(&text).map_err(|e| format!("case.json: {e}"))?;
    let result = check_case(dir, &case);
    match (result, case.known_failure) {
        (Ok(()), false) => Ok(()),
        (Err(e), false) => Err(format!("{} — {e}", case.description)),
        (Err(_), true) => Ok(()),
        (Ok(()), true) => Err("passes now: remove \"known_failure\" from case.json".to_owned()),
    }
}

fn check_case(dir: &Path, case: &Case) -> Result<(), String> {
    let loaded = match sim_core::builtin::scenario(&case.scenario) {
        Some(builtin) => builtin.map_err(|e| e.to_string()),
        None => {
            let file = dir.join(&case.scenario);
            let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            sim_core::data::parse_scenario(&case.scenario, &text).map_err(|e| e.to_string())
        }
    };
    if !case.expect.data_error_contains.is_empty() {
        let Err(message) = loaded else {
            return Err("the scenario loaded, but a data error was expected".to_owned());
        };
        return contains_all(&message, &case.expect.data_error_contains);
    }
    let mut scenario = loaded?;
    if let Some(secs) = case.duration_secs {
        scenario.duration_secs = secs;
    }
    let mut programs = BTreeMap::new();
    for (slot, file) in &case.programs {
        let program = match Program::builtin_from_ref(file) {
            Some(program) => program,
            None => Program::Python {
                file_name: file.clone(),
                source: std::fs::read_to_string(dir.join(file)).map_err(|e| format!("{file}: {e}"))?,
            },
        };
        programs.insert(slot.clone(), program);
    }
    let mut world = World::new(scenario, programs).map_err(|e| e.to_string())?;
    world.run_to_end();
    let outcome = world.outcome();
    let expect = &case.expect;
    if expect.no_errors && !outcome.errors.is_empty() {
        return Err(format!("unexpected program errors: {:?}", outcome.errors));
    }
    if expect.error_code.is_some() || expect.error_line.is_some() || !expect.message_contains.is_empty() {
        let [error] = outcome.errors.as_slice() else {
            return Err(format!("expected exactly one program error, got {:?}", outcome.errors));
        };
        if let Some(code) = &expect.error_code {
            let actual = serde_json::to_value(error.code).map_err(|e| e.to_string())?;
            if actual != serde_json::Value::String(code.clone()) {
                return Err(format!("error code {actual}, expected {code}: {}", error.message));
            }
        }
        if expect.error_line.is_some() && error.line != expect.error_line {
            return Err(format!("error on line {:?}, expected {:?}: {}", error.line, expect.error_line, error.message));
        }
        contains_all(&error.message, &expect.message_contains)?;
    }
    for wanted in &expect.console_contains {
        if !outcome.console.iter().any(|line| line.text.contains(wanted.as_str())) {
            return Err(format!("no console line contains {wanted:?}"));
        }
    }
    for (path, min) in &expect.score_at_least {
        let value = path
            .split('.')
            .try_fold(&outcome.score, |v, key| v.get(key))
            .and_then(serde_json::Value::as_f64)
            .ok_or_else(|| format!("score has no number at {path}: {}", outcome.score))?;
        if value < *min {
            return Err(format!("score {path} = {value}, expected at least {min}"));
        }
    }
    let robots = serde_json::to_value(&outcome.robots).map_err(|e| e.to_string())?;
    for (path, wanted) in &expect.robots {
        let (slot, field) = path.split_once('.').ok_or_else(|| format!("robots key {path} is not slot.field"))?;
        let actual =
            robots.as_array().and_then(|list| list.iter().find(|r| r["slot"] == slot)).map(|r| r[field].clone());
        if actual.as_ref() != Some(wanted) {
            return Err(format!("robot {path} = {actual:?}, expected {wanted}"));
        }
    }
    Ok(())
}

fn contains_all(message: &str, parts: &[String]) -> Result<(), String> {
    match parts.iter().find(|part| !message.contains(part.as_str())) {
        Some(missing) => Err(format!("message {message:?} does not contain {missing:?}")),
        None => Ok(()),
    }
}

fn main() -> ExitCode {
    // Python's math module computes exactly as in the browser (float-shim/src/lib.rs).
    arena_float_shim::install();
    let filter: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .map(|entries| entries.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.is_dir()).collect())
        .unwrap_or_default();
    dirs.sort();
    let (mut passed, mut failed) = (0, 0);
    for dir in dirs {
        let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if !filter.is_empty() && !filter.iter().any(|f| name.contains(f.as_str())) {
            continue;
        }
        match run_case(&dir) {
            Ok(()) => {
                passed += 1;
                println!("case {name} ... ok");
            }
            Err(message) => {
                failed += 1;
                println!("case {name} ... FAILED\n    {message}");
            }
        }
    }
    println!("\ncases: {passed} passed, {failed} failed");
    if failed == 0 && passed > 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}
