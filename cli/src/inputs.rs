//! Reading what the user names on the command line: scenarios, programs, replays.

use std::collections::BTreeMap;
use std::path::Path;

use sim_core::{Program, Scenario};

use crate::InputError;

/// Reads a text file, with an error naming it.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    std::fs::read_to_string(path).map_err(|err| InputError(format!("cannot read {}: {err}", path.display())))
}

/// A built-in scenario by name, or a scenario file.
pub fn load_scenario(name_or_file: &str) -> Result<Scenario, InputError> {
    if let Some(builtin) = sim_core::builtin::scenario(name_or_file) {
        return builtin.map_err(|err| InputError(err.to_string()));
    }
    let path = Path::new(name_or_file);
    if !path.exists() {
        return Err(InputError(format!(
            "there is no built-in scenario or file called '{name_or_file}' (built-in: {}; see `arena scenarios`)",
            sim_core::builtin::scenario_names()
        )));
    }
    let text = read_text(path)?;
    sim_core::data::parse_scenario(&path.display().to_string(), &text).map_err(|err| InputError(err.to_string()))
}

/// Parses `SLOT=FILE.py` / `SLOT=bot:NAME` arguments.
pub fn load_programs(specs: &[String]) -> Result<BTreeMap<String, Program>, InputError> {
    let mut programs = BTreeMap::new();
    for spec in specs {
        let Some((slot, target)) = spec.split_once('=') else {
            return Err(InputError(format!(
                "--program {spec}: write it as SLOT=FILE, for example --program robot=examples/line_follower.py"
            )));
        };
        let program = match Program::builtin_from_ref(target) {
            Some(program) => program,
            None => {
                let path = Path::new(target);
                let source = read_text(path)?;
                let file_name =
                    path.file_name().map_or_else(|| target.to_owned(), |n| n.to_string_lossy().into_owned());
                Program::Python { file_name, source }
            }
        };
        if programs.insert(slot.to_owned(), program).is_some() {
            return Err(InputError(format!("--program: slot '{slot}' is given twice")));
        }
    }
    Ok(programs)
}
