//! `arena dance`: the judges' side of Dance — a printable performance sheet
//! pre-filled with a routine's automatic feedback, and a panel's sheets (CSV)
//! combined into each team's performance score (`sim_core::dance::sheet`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use lessons::export::spreadsheet_safe;
use sim_core::World;
use sim_core::dance::sheet::{self, JudgeSheet};

use crate::InputError;
use crate::inputs::{apply_music, load_programs, load_scenario};

/// The `arena dance` subcommands.
#[derive(clap::Subcommand)]
pub enum DanceCommand {
    /// Run a routine and write the judges' printable performance sheets (HTML) with its automatic feedback.
    Sheet {
        /// The team's name, printed on the sheets.
        #[arg(long)]
        team: String,
        /// A program for a robot slot: `SLOT=FILE.py` or `SLOT=bot:NAME`. Repeat for several robots.
        #[arg(long = "program", value_name = "SLOT=FILE")]
        programs: Vec<String>,
        /// The song (see `arena music`) or a song JSON file.
        #[arg(long)]
        music: Option<String>,
        /// The scenario (default `dance-stage`).
        #[arg(long, default_value = "dance-stage")]
        scenario: String,
        /// How many judges' sheets to print.
        #[arg(long, default_value_t = 3)]
        judges: u32,
        /// Write the HTML here.
        #[arg(long)]
        out: PathBuf,
    },
    /// Combine judges' sheets (CSV: team, judge, visual, interaction, f1 … f4, restarts, interventions,
    /// overtime_10s, duration_secs, and optionally performance (1, 2, …), comments and length_override, the head
    /// judge's reason for counting a routine under 90 s) into each team's performance score — the best of its
    /// performances, each the mean of its judges' totals — best first.
    Combine {
        /// The judges' sheets as CSV, one row per judge and team.
        file: PathBuf,
        /// Also write the results as CSV here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Runs an `arena dance` subcommand.
pub fn run(command: &DanceCommand) -> anyhow::Result<ExitCode> {
    match command {
        DanceCommand::Sheet { team, programs, music, scenario, judges, out } => {
            let mut scenario = load_scenario(scenario)?;
            if let Some(music) = music {
                apply_music(&mut scenario, music)?;
            }
            let programs = load_programs(programs)?;
            let mut world = World::new(scenario, programs).map_err(|err| InputError(err.to_string()))?;
            world.run_to_end();
            let html = sim_core::dance::sheet_html::sheets_html(team, world.scenario(), &world.outcome(), *judges);
            std::fs::write(out, html).map_err(|err| anyhow::anyhow!("cannot write {}: {err}", out.display()))?;
            println!("{} judges' sheets for {team} written to {}", judges.clamp(&1, &12), out.display());
            Ok(ExitCode::SUCCESS)
        }
        DanceCommand::Combine { file, out } => combine(file, out.as_deref()),
    }
}

/// One CSV row of a judge's sheet.
#[derive(serde::Deserialize)]
struct Row {
    team: String,
    #[serde(default = "first_performance")]
    performance: u32,
    judge: String,
    visual: f64,
    interaction: f64,
    f1: f64,
    f2: f64,
    f3: f64,
    f4: f64,
    #[serde(default)]
    restarts: u32,
    #[serde(default)]
    interventions: u32,
    #[serde(default)]
    overtime_10s: u32,
    duration_secs: f64,
    #[serde(default)]
    comments: String,
    #[serde(default)]
    length_override: String,
}

fn first_performance() -> u32 {
    1
}

fn combine(file: &Path, out: Option<&Path>) -> anyhow::Result<ExitCode> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(file)
        .map_err(|err| InputError(format!("cannot read {}: {err}", file.display())))?;
    let mut sheets = Vec::new();
    for (i, row) in reader.deserialize::<Row>().enumerate() {
        let row = row.map_err(|err| {
            InputError(format!(
                "{} line {}: {err} (the columns are team, judge, visual, interaction, f1, f2, f3, f4, restarts, \
                 interventions, overtime_10s, duration_secs, and optionally performance, comments and length_override)",
                file.display(),
                i + 2
            ))
        })?;
        sheets.push(JudgeSheet {
            team: row.team,
            performance: row.performance,
            judge: row.judge,
            visual: row.visual,
            interaction: row.interaction,
            features: [row.f1, row.f2, row.f3, row.f4],
            restarts: row.restarts,
            interventions: row.interventions,
            overtime_10s: row.overtime_10s,
            duration_secs: row.duration_secs,
            comments: row.comments,
            length_override: row.length_override,
        });
    }
    for counted in sheets.iter().filter(|s| s.duration_secs < sheet::MIN_ROUTINE_SECS && !s.too_short()) {
        eprintln!(
            "note: {} (judge {}): a routine of {:.1} s counted by the head judge: {}",
            counted.team,
            counted.judge,
            counted.duration_secs,
            counted.length_override.trim()
        );
    }
    let results = sheet::combine(&sheets).map_err(|err| InputError(format!("{}: {err}", file.display())))?;
    let mut table = csv::Writer::from_writer(Vec::new());
    table.write_record(["rank", "team", "judges", "performance", "performances"])?;
    println!("{:<5} {:<24} {:>7} {:>12}  performances (the best counts)", "rank", "team", "judges", "performance");
    for (rank, team) in results.iter().enumerate() {
        let each: Vec<String> = team.performances.iter().map(|(n, score)| format!("{n}: {score:.2}")).collect();
        let each = each.join("; ");
        println!("{:<5} {:<24} {:>7} {:>12.2}  {each}", rank + 1, team.team, team.judges.len(), team.performance);
        table.write_record([
            (rank + 1).to_string().as_str(),
            &spreadsheet_safe(&team.team),
            &team.judges.len().to_string(),
            &format!("{:.2}", team.performance),
            &each,
        ])?;
    }
    let commented: Vec<&JudgeSheet> = sheets.iter().filter(|s| !s.comments.trim().is_empty()).collect();
    if !commented.is_empty() {
        println!("\nComments for the teams:");
        for s in commented {
            println!("  {} (judge {}): {}", s.team, s.judge, s.comments.trim().replace('\n', " / "));
        }
    }
    let per_judge: BTreeMap<&str, usize> = results.iter().map(|t| (t.team.as_str(), t.judges.len())).collect();
    if per_judge.values().collect::<std::collections::BTreeSet<_>>().len() > 1 {
        eprintln!("note: teams were marked by different numbers of judges: {per_judge:?}");
    }
    if let Some(out) = out {
        let table = table.into_inner().map_err(|err| anyhow::anyhow!("{err}"))?;
        std::fs::write(out, table).map_err(|err| anyhow::anyhow!("cannot write {}: {err}", out.display()))?;
        println!("Results written to {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}
