//! `arena`: run, replay and benchmark Junior Arena simulations headlessly.
//!
//! Exit codes: 0 when the simulation ran (program errors are part of the
//! result), 1 when a replay does not verify, 2 on invalid input.

#![forbid(unsafe_code)]

mod bench;
#[cfg(not(target_family = "wasm"))]
mod classroom;
mod course;
mod course_score;
mod dance;
mod inputs;
mod kits;
mod lessons;
mod report;
mod svg;
mod tournament;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Lets the Python interpreter enforce its memory ceiling (see `sim_core::brain::PythonLimits`).
#[cfg(not(target_family = "wasm"))]
#[global_allocator]
static ALLOCATOR: monty_alloc::LimitedAllocator = monty_alloc::LimitedAllocator;

/// Junior Arena: a RoboCupJunior simulator for classrooms.
#[derive(Parser)]
#[command(name = "arena", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the built-in scenarios.
    Scenarios,
    /// List the built-in robot kits, or check kit files (the kit builder's Save) and show each league's
    /// inspection of them.
    Kits {
        /// Kit files to check and measure.
        files: Vec<PathBuf>,
    },
    /// List the built-in bots (usable as `--program SLOT=bot:NAME`).
    Bots,
    /// List the built-in songs for Dance (usable as `--music NAME`).
    Music,
    /// Run a scenario headlessly and print what happened.
    Run(RunArgs),
    /// Check or show a replay file.
    Replay {
        #[command(subcommand)]
        command: ReplayCommand,
    },
    /// Rescue Line courses: check, draw, and convert to and from the official CMS's map format.
    Course {
        #[command(subcommand)]
        command: course::CourseCommand,
    },
    /// Dance: the judges' printable performance sheets and a panel's marks combined.
    Dance {
        #[command(subcommand)]
        command: dance::DanceCommand,
    },
    /// Lesson packs: list the lessons, check packs before a class meets them.
    Lessons {
        #[command(subcommand)]
        command: lessons::LessonsCommand,
    },
    /// Grade a submission, or a class folder of them, for a lesson (a CSV and replays of failed runs).
    Grade(lessons::GradeArgs),
    /// Play a class or league tournament offline: standings, a bracket, a report and a replay per match.
    Tournament(tournament::TournamentArgs),
    /// Measure simulation speed (simulated seconds per wall second, one core).
    Bench(bench::BenchArgs),
    /// The classroom server: the web app, the API, classes, submissions and grading workers (SQLite by default).
    #[cfg(not(target_family = "wasm"))]
    Serve(classroom::ServeArgs),
    /// A grading worker: takes jobs from the classroom server's queue (run more on other machines with Postgres).
    #[cfg(not(target_family = "wasm"))]
    Worker(classroom::WorkerArgs),
    /// Teacher accounts of the classroom server.
    #[cfg(not(target_family = "wasm"))]
    Teacher {
        #[command(subcommand)]
        command: classroom::TeacherCommand,
    },
    /// Copy the classroom server's SQLite store to a file (safe while it runs).
    #[cfg(not(target_family = "wasm"))]
    Backup(classroom::BackupArgs),
    /// Print the JSON Schema of a data format.
    Schema {
        /// `scenario`, `kit`, `course`, `song`, `lesson-pack` or `course-plan`.
        #[arg(value_parser = ["scenario", "kit", "course", "song", "lesson-pack", "course-plan"])]
        format: String,
    },
}

/// Arguments of `arena run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// A built-in scenario name (see `arena scenarios`) or a scenario JSON file.
    pub scenario: String,
    /// A program for a robot slot: `SLOT=FILE.py` or `SLOT=bot:NAME`. Repeat for several robots.
    #[arg(long = "program", value_name = "SLOT=FILE")]
    pub programs: Vec<String>,
    /// Another robot kit for a slot: `SLOT=NAME` (a built-in kit, see `arena kits`) or `SLOT=FILE.json`.
    /// Soccer checks it against the rule set's size and weight limits before kick-off.
    #[arg(long = "kit", value_name = "SLOT=KIT")]
    pub kits: Vec<String>,
    /// Seed for every random choice (defaults to the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Simulated seconds to run (defaults to the scenario's).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f32>,
    /// Dance: the song, a built-in name (see `arena music`) or a song JSON file (e.g. your own recording's beat map).
    #[arg(long, value_name = "SONG")]
    pub music: Option<String>,
    /// Write a replay file here.
    #[arg(long, value_name = "OUT")]
    pub replay: Option<PathBuf>,
    /// Rescue Line: write the run record the referee kept, in the official CMS's format (`arena course score`
    /// scores it; the CMS's judge screen has the same fields).
    #[arg(long, value_name = "OUT")]
    pub cms_run: Option<PathBuf>,
    /// Draw the arena and the robots' paths into this SVG file.
    #[arg(long, value_name = "OUT")]
    pub svg: Option<PathBuf>,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
}

#[derive(Subcommand)]
enum ReplayCommand {
    /// Re-simulate a replay and check that it gives the same state hash.
    Verify {
        /// The replay file.
        file: PathBuf,
    },
    /// Print the events of a replay.
    Show {
        /// The replay file.
        file: PathBuf,
    },
}

/// Prints `text` to standard output. When the reader has gone (`arena run … | head`), the program ends quietly
/// instead of panicking on the broken pipe.
pub fn emit(text: &str) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    if let Err(error) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if error.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write the output: {error}");
        std::process::exit(1);
    }
}

/// An error the user can fix, reported as `error: …` with exit code 2.
#[derive(Debug)]
pub struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

fn main() -> ExitCode {
    // Python's math module computes exactly as in the browser (float-shim/src/lib.rs).
    arena_float_shim::install();
    let cli = Cli::parse();
    // The classroom server never runs student code (its workers do, in processes of their own): it must not die
    // of the interpreter's memory ceiling when many requests need memory at once.
    #[cfg(not(target_family = "wasm"))]
    if !matches!(cli.command, Command::Serve(_)) {
        arm_memory_limit();
    }
    match dispatch(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            if err.downcast_ref::<InputError>().is_some() { ExitCode::from(2) } else { ExitCode::FAILURE }
        }
    }
}

/// Sets the process's hard memory ceiling well above the interpreter's soft
/// limit, so a runaway program gets a `MemoryError` rather than exhausting the machine.
#[cfg(not(target_family = "wasm"))]
fn arm_memory_limit() {
    let soft = sim_core::brain::PythonLimits::default().max_memory_bytes;
    // Failing to arm only means the soft limit is not enforced.
    let _ = monty_alloc::set_hard_limit(Some(soft.saturating_mul(4)));
}

fn dispatch(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Scenarios => {
            for (name, file, text) in sim_core::builtin::SCENARIOS {
                let scenario = sim_core::data::parse_scenario(file, text)?;
                println!("{name:<18} {}", scenario.description);
            }
        }
        Command::Kits { files } => kits::run(&files)?,
        Command::Bots => {
            for (name, description) in sim_core::brain::BUILTIN_BOTS {
                println!("bot:{name:<14} {description}");
            }
        }
        Command::Music => {
            for (name, file, text) in sim_core::builtin::MUSIC {
                let song = sim_core::data::parse_song(file, text)?;
                let bpm = song.tempo.first().map_or(0.0, |t| t.bpm);
                println!(
                    "{name:<10} {:>3.0} bpm, {}/4, {:>4.0} s  {}",
                    bpm,
                    song.beats_per_bar,
                    song.duration_secs(),
                    song.description
                );
            }
        }
        Command::Run(args) => return report::run(&args),
        Command::Replay { command } => match command {
            ReplayCommand::Verify { file } => return report::replay_verify(&file),
            ReplayCommand::Show { file } => return report::replay_show(&file),
        },
        Command::Course { command } => return course::run(&command),
        Command::Dance { command } => return dance::run(&command),
        Command::Tournament(args) => return tournament::run(&args),
        Command::Lessons { command } => return lessons::lessons(command),
        Command::Grade(args) => return lessons::grade(args),
        Command::Bench(args) => bench::run(&args)?,
        #[cfg(not(target_family = "wasm"))]
        Command::Serve(args) => classroom::serve(args)?,
        #[cfg(not(target_family = "wasm"))]
        Command::Worker(args) => classroom::worker(args)?,
        #[cfg(not(target_family = "wasm"))]
        Command::Teacher { command } => classroom::teacher(command)?,
        #[cfg(not(target_family = "wasm"))]
        Command::Backup(args) => classroom::backup(args)?,
        Command::Schema { format } => {
            let text = match format.as_str() {
                "kit" => sim_core::schema::kit_schema(),
                "course" => sim_core::schema::course_schema(),
                "song" => sim_core::schema::song_schema(),
                "lesson-pack" => ::lessons::pack_schema(),
                "course-plan" => ::lessons::plan::plan_schema(),
                _ => sim_core::schema::scenario_schema(),
            };
            print!("{text}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
