//! Teams for a tournament: each is a folder with a `team.json` naming its
//! programs (robot 1, robot 2, …), or a single `.py` file that plays every robot.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use sim_core::Program;

use crate::InputError;
use crate::inputs::read_text;

/// A team's `team.json`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TeamFile {
    /// Shown in standings and reports; the folder name when left out.
    #[serde(default)]
    name: Option<String>,
    /// Programs for robot 1, robot 2, …: a `.py` file in the folder or `bot:NAME`.
    /// With fewer programs than robots, the last one plays the rest.
    programs: Vec<String>,
}

/// One team, ready to play.
#[derive(Clone, Debug)]
pub struct Team {
    /// Its name.
    pub name: String,
    /// Where it came from (for messages).
    pub source: PathBuf,
    /// Programs for robot 1, 2, …
    pub programs: Vec<Program>,
}

/// Every team in `dir`, sorted by name, ignoring case (the seeding order of a knockout).
pub fn load_teams(dir: &Path) -> Result<Vec<Team>, InputError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|err| InputError(format!("--teams {}: cannot read the folder: {err}", dir.display())))?;
    let mut paths: Vec<PathBuf> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
    paths.sort();
    let mut teams = Vec::new();
    for path in paths {
        if path.is_dir() {
            teams.push(load_team_folder(&path)?);
        } else if path.extension().is_some_and(|e| e == "py") {
            let name = stem(&path);
            teams.push(Team { name, source: path.clone(), programs: vec![python(&path)?] });
        }
    }
    teams.sort_by(|a, b| a.name.to_lowercase().cmp(&b.name.to_lowercase()).then(a.name.cmp(&b.name)));
    if let Some(pair) = teams.windows(2).find(|w| w[0].name == w[1].name) {
        return Err(InputError(format!(
            "two teams are called '{}' ({} and {}): give one a different \"name\" in its team.json",
            pair[0].name,
            pair[0].source.display(),
            pair[1].source.display()
        )));
    }
    if teams.len() < 2 {
        return Err(InputError(format!(
            "--teams {}: a tournament needs at least two teams (folders with a team.json, or .py files); found {}",
            dir.display(),
            teams.len()
        )));
    }
    Ok(teams)
}

fn load_team_folder(dir: &Path) -> Result<Team, InputError> {
    let file = dir.join("team.json");
    let text = read_text(&file)?;
    let mut deserializer = serde_json::Deserializer::from_str(&text);
    let parsed: Result<TeamFile, _> = serde_path_to_error::deserialize(&mut deserializer);
    let team = parsed.map_err(|err| {
        InputError(format!(
            "{}: at `{}`: {} — a team.json looks like {{\"name\": \"Rockets\", \"programs\": [\"striker.py\", \"goalie.py\"]}}",
            file.display(),
            err.path(),
            err.inner()
        ))
    })?;
    if team.programs.is_empty() {
        return Err(InputError(format!("{}: at `programs`: name at least one program", file.display())));
    }
    let mut programs = Vec::new();
    for spec in &team.programs {
        let program = match Program::builtin_from_ref(spec) {
            Some(program) => program,
            None => python(&dir.join(spec))?,
        };
        programs.push(program);
    }
    Ok(Team { name: team.name.unwrap_or_else(|| stem(dir)), source: dir.to_path_buf(), programs })
}

fn python(path: &Path) -> Result<Program, InputError> {
    let source = read_text(path)?;
    let file_name = path.file_name().map_or_else(|| "program.py".to_owned(), |n| n.to_string_lossy().into_owned());
    Ok(Program::Python { file_name, source })
}

fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(|| "team".to_owned(), |s| s.to_string_lossy().into_owned())
}
