//! `arena tournament`: a class or league competition played offline. Teams come
//! from a folder; every pairing is played over N seeds with sides swapped; the
//! results are standings (round robin, groups) and a knockout bracket, printed
//! and written as JSON, CSV and an HTML report with a replay per match. The same
//! inputs give the same results whatever `--jobs`.

mod knockout;
mod play;
mod report;
mod teams;

use std::path::PathBuf;

use serde::Serialize;

use crate::InputError;
use competition::{Row, schedule, standings};
use play::Played;

/// Tournament formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Format {
    /// Everyone plays everyone; the table decides.
    RoundRobin,
    /// Single elimination, seeded by team name order.
    Knockout,
    /// Round-robin groups of about four, then the top two of each group play a knockout.
    GroupsKnockout,
}

impl Format {
    /// The name on the command line, e.g. `groups-knockout`.
    pub fn name(self) -> &'static str {
        match self {
            Self::RoundRobin => "round-robin",
            Self::Knockout => "knockout",
            Self::GroupsKnockout => "groups-knockout",
        }
    }
}

/// Arguments of `arena tournament`.
#[derive(clap::Args)]
pub struct TournamentArgs {
    /// Folder of teams: one sub-folder per team with a team.json ({"name": …, "programs": ["a.py", "b.py"]}),
    /// or one .py file per team that plays every robot.
    #[arg(long, value_name = "DIR")]
    teams: PathBuf,
    /// The scenario every match is played in.
    #[arg(long, default_value = "soccer-2v2")]
    scenario: String,
    /// How teams meet.
    #[arg(long, value_enum, default_value_t = Format::RoundRobin)]
    format: Format,
    /// Seeds per pairing; each seed is played twice, with sides swapped.
    #[arg(long, default_value_t = 1)]
    seeds: u64,
    /// Matches played at once (default: one per core). Results do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Simulated seconds per match (default: the scenario's, two 10-minute halves for soccer).
    #[arg(long)]
    duration: Option<f32>,
    /// Where the results, report and replays go.
    #[arg(long, value_name = "DIR", default_value = "tournament-results")]
    out: PathBuf,
    /// Print the final standings and results as JSON.
    #[arg(long)]
    json: bool,
}

/// A group's table (groups-knockout).
#[derive(Serialize)]
struct Group {
    name: String,
    standings: Vec<Row>,
}

/// Everything the tournament produced (also `results.json`).
#[derive(Serialize)]
pub struct Results {
    format: Format,
    scenario: String,
    seeds: u64,
    teams: Vec<String>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    standings: Vec<Row>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    groups: Vec<Group>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    bracket: Vec<knockout::Round>,
    champion: String,
    matches: Vec<Played>,
}

/// `arena tournament`.
pub fn run(args: &TournamentArgs) -> anyhow::Result<std::process::ExitCode> {
    let mut scenario = crate::inputs::load_scenario(&args.scenario)?;
    scenario.override_run(None, args.duration).map_err(|message| InputError(format!("--{message}")))?;
    if !scenario.robots.iter().all(|r| r.slot.starts_with("yellow") || r.slot.starts_with("blue")) {
        return Err(InputError(format!(
            "--scenario {}: a tournament needs a scenario with yellow and blue slots (soccer), e.g. soccer-2v2",
            args.scenario
        ))
        .into());
    }
    if args.seeds == 0 {
        return Err(InputError("--seeds 0: play at least one seed per pairing".to_owned()).into());
    }
    let teams = teams::load_teams(&args.teams)?;
    let names: Vec<String> = teams.iter().map(|t| t.name.clone()).collect();
    std::fs::create_dir_all(args.out.join("replays"))
        .map_err(|err| InputError(format!("--out {}: cannot create it: {err}", args.out.display())))?;
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let everyone: Vec<usize> = (0..teams.len()).collect();
    let ctx = knockout::Context { scenario: &scenario, teams: &teams, jobs, out: &args.out, seeds: args.seeds };
    let mut results = Results {
        format: args.format,
        scenario: scenario.name.clone(),
        seeds: args.seeds,
        teams: names.clone(),
        standings: Vec::new(),
        groups: Vec::new(),
        bracket: Vec::new(),
        champion: String::new(),
        matches: Vec::new(),
    };
    match args.format {
        Format::RoundRobin => {
            let fixtures = schedule::round_robin("rr", "round-robin", &everyone, args.seeds);
            results.matches = ctx.play("round robin", &fixtures)?;
            results.standings = standings::table(&everyone, &names, &results.matches);
            results.champion = results.standings[0].team.clone();
        }
        Format::Knockout => {
            let (bracket, matches, champion) = knockout::run(&ctx, &everyone)?;
            (results.bracket, results.matches, results.champion) = (bracket, matches, names[champion].clone());
        }
        Format::GroupsKnockout => {
            let count = teams.len().div_ceil(4).max(2).min(teams.len() / 2);
            let mut qualified = [Vec::new(), Vec::new()];
            for (g, members) in schedule::groups(&everyone, count).into_iter().enumerate() {
                let name = char::from(b'A' + (g % 26) as u8).to_string();
                let stage = format!("group {name}");
                let fixtures = schedule::round_robin(&format!("group{name}-"), &stage, &members, args.seeds);
                let played = ctx.play(&stage, &fixtures)?;
                let table = standings::table(&members, &names, &played);
                for (place, row) in table.iter().take(2).enumerate() {
                    qualified[place].push(row.index);
                }
                results.matches.extend(played);
                results.groups.push(Group { name, standings: table });
            }
            // Group winners are the top seeds, runners-up the next.
            let seeded: Vec<usize> = qualified.concat();
            let (bracket, matches, champion) = knockout::run(&ctx, &seeded)?;
            results.bracket = bracket;
            results.matches.extend(matches);
            results.champion = names[champion].clone();
        }
    }
    report::write(&args.out, &results)?;
    if args.json {
        crate::emit(&(serde_json::to_string_pretty(&results)? + "\n"));
    } else {
        crate::emit(&report::summary(&results, &args.out));
    }
    Ok(std::process::ExitCode::SUCCESS)
}
