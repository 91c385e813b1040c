//! Reading what the user names on the command line: scenarios, programs, replays.

use std::collections::BTreeMap;
use std::path::Path;

use sim_core::data::scenario::KitRef;
use sim_core::{Program, Scenario};

use crate::InputError;

/// The largest file `arena` reads (a replay of a 7-minute dance is ≈ 20 MB): larger ones, and endless ones such as
/// `/dev/zero`, are refused with a message before they fill the memory.
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;
/// The largest program file: a robot program is a few KiB (the classroom server takes 64 KiB).
pub const MAX_PROGRAM_BYTES: u64 = 4 * 1024 * 1024;

/// Reads a text file of at most [`MAX_FILE_BYTES`], with an error naming it.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    read_text_at_most(path, MAX_FILE_BYTES)
}

/// Reads a UTF-8 text file of at most `max` bytes, with an error naming it; a byte-order mark at the start (some
/// Windows editors write one) is dropped.
pub fn read_text_at_most(path: &Path, max: u64) -> Result<String, InputError> {
    use std::io::Read as _;
    let cannot = |err: std::io::Error| InputError(format!("cannot read {}: {err}", path.display()));
    let too_big = || {
        InputError(format!(
            "{} is larger than {} MiB, too large to be a robot program, scenario or replay (is it the right file?)",
            path.display(),
            max / (1024 * 1024)
        ))
    };
    let file = std::fs::File::open(path).map_err(cannot)?;
    if file.metadata().is_ok_and(|m| m.is_file() && m.len() > max) {
        return Err(too_big());
    }
    let mut bytes = Vec::new();
    file.take(max + 1).read_to_end(&mut bytes).map_err(cannot)?;
    if bytes.len() as u64 > max {
        return Err(too_big());
    }
    let text = String::from_utf8(bytes)
        .map_err(|_| InputError(format!("{} is not a text file (save it as UTF-8 text)", path.display())))?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_owned(),
        None => text,
    })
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
    let file = path.display().to_string();
    if is_course(&text) {
        return course_scenario(&file, &text);
    }
    sim_core::data::parse_scenario(&file, &text).map_err(|err| InputError(err.to_string()))
}

/// Whether a file is a Rescue Line course (ours or a CMS export) rather than a scenario.
fn is_course(text: &str) -> bool {
    sim_core::rescue::convert::looks_like_cms_map(text)
        || serde_json::from_str::<serde_json::Value>(text)
            .is_ok_and(|v| v.get("tiles").is_some() && v.get("robots").is_none())
}

/// A course file run on its own: the course template scenario's robot, kit and rules on that course.
fn course_scenario(file: &str, text: &str) -> Result<Scenario, InputError> {
    let course = sim_core::rescue::convert::course_from_text(file, text).map_err(InputError)?;
    sim_core::builtin::course_scenario(&course).map_err(|err| InputError(format!("{file}: {err}")))
}

/// Largest program file `--program` reads as JSON (a recorded drive: ~60 bytes an input, at most
/// [`sim_core::brain::remote::MAX_REMOTE_INPUTS`] of them).
const MAX_PROGRAM_JSON_BYTES: u64 = 16 << 20;

/// Parses `SLOT=FILE.py` / `SLOT=bot:NAME` / `SLOT=FILE.json` arguments. A `.json` file is a drive by hand as a
/// replay stores it: `{"kind": "remote", "inputs": [{"at_us": 0, "forward": 60, "turn": 0}, …]}`.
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
            None if target.ends_with(".json") => {
                let text = read_text_at_most(Path::new(target), MAX_PROGRAM_JSON_BYTES)?;
                let mut reader = serde_json::Deserializer::from_str(&text);
                let program: Program = serde_path_to_error::deserialize(&mut reader).map_err(|err| {
                    InputError(format!(
                        "--program {spec}: {target} is not a drive (a replay's {{\"kind\": \"remote\", \"inputs\": [...]}}): at `{}`: {}",
                        err.path(),
                        err.inner()
                    ))
                })?;
                if !matches!(program, Program::Remote { .. }) {
                    return Err(InputError(format!(
                        "--program {spec}: a .json program is a drive by hand (\"kind\": \"remote\"); give Python as a .py file and a bot as bot:NAME"
                    )));
                }
                program
            }
            None => {
                let path = Path::new(target);
                let source = read_text_at_most(path, MAX_PROGRAM_BYTES)?;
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

/// `--music NAME|FILE.json`: the song a dance scenario is danced to.
pub fn apply_music(scenario: &mut Scenario, name_or_file: &str) -> Result<(), InputError> {
    let sim_core::data::scenario::Scoring::Dance { music, .. } = &mut scenario.scoring else {
        return Err(InputError(format!(
            "--music {name_or_file}: scenario '{}' is not a dance; music goes with a dance scenario such as dance-stage",
            scenario.name
        )));
    };
    *music = if sim_core::builtin::MUSIC.iter().any(|(n, _, _)| *n == name_or_file) {
        sim_core::builtin::song(name_or_file).map_err(|err| InputError(err.to_string()))?
    } else {
        let path = Path::new(name_or_file);
        if !path.exists() {
            return Err(InputError(format!(
                "--music {name_or_file}: there is no built-in song or file called that (built-in: {})",
                sim_core::builtin::music_names()
            )));
        }
        let text = read_text(path)?;
        sim_core::data::parse_song(&path.display().to_string(), &text).map_err(|err| InputError(err.to_string()))?
    };
    Ok(())
}

/// Applies `SLOT=NAME` / `SLOT=FILE.json` kit choices to the scenario's robots.
pub fn apply_kits(scenario: &mut Scenario, specs: &[String]) -> Result<(), InputError> {
    for spec in specs {
        let Some((slot, kit)) = spec.split_once('=') else {
            return Err(InputError(format!(
                "--kit {spec}: write it as SLOT=KIT, for example --kit yellow1=omni-soccer"
            )));
        };
        let known = || scenario.robots.iter().map(|r| r.slot.as_str()).collect::<Vec<_>>().join(", ");
        let Some(index) = scenario.robots.iter().position(|r| r.slot == slot) else {
            return Err(InputError(format!(
                "--kit {spec}: scenario '{}' has no robot slot '{slot}' (its slots: {})",
                scenario.name,
                known()
            )));
        };
        let kit_ref = if kit.ends_with(".json") {
            KitRef::Inline(Box::new(crate::kits::read_kit(Path::new(kit))?))
        } else {
            sim_core::builtin::kit(kit).map_err(|err| InputError(format!("--kit {spec}: {}", err.message())))?;
            KitRef::Named(kit.to_owned())
        };
        scenario.robots[index].kit = kit_ref;
    }
    Ok(())
}
