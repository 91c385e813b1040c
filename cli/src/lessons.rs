//! `arena lessons list|check` and `arena grade`: lesson packs and headless grading of one submission or a whole
//! class folder (a CSV of grades and a replay of every failed run).

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use lessons::LessonPack;
use lessons::export::spreadsheet_safe;
use lessons::pack::localised;

use crate::InputError;

/// `arena lessons …`.
#[derive(clap::Subcommand)]
pub enum LessonsCommand {
    /// One lesson per line: its PACK#LESSON id, title, challenge, skills and time.
    List {
        /// More packs to list besides the built-in ones (JSON files).
        #[arg(long = "pack", value_name = "FILE")]
        packs: Vec<PathBuf>,
        /// The language of the titles (`en`, `ja`).
        #[arg(long, default_value = "en")]
        language: String,
    },
    /// Check packs: schema, translations, scenarios, every reference solution passing, every starter failing.
    Check {
        /// Pack files to check (the built-in packs when none are given).
        files: Vec<PathBuf>,
    },
    /// The teacher's guide of a lesson (`PACK#LESSON`), of every lesson of a pack (`PACK`) or of a course plan's
    /// lessons week by week (`plan:ID`), as Markdown to print or read: objectives, prerequisites, misconceptions,
    /// the answer key, a rubric and the timing. With nothing given, lists the course plans.
    Guide {
        /// `PACK#LESSON`, `PACK` or `plan:ID` (see `arena lessons guide` for the plans).
        what: Option<String>,
        /// More packs besides the built-in ones (JSON files).
        #[arg(long = "pack", value_name = "FILE")]
        packs: Vec<PathBuf>,
        /// The language (`en`, `ja`).
        #[arg(long, default_value = "en")]
        language: String,
    },
    /// The Python a blocks workspace makes, as the grader makes it again from a blocks hand-in. Given a JSON list
    /// of `{ "blocks": …, "python": … }` instead, says for each whether that Python is what the blocks make
    /// (exit 2 when one is not).
    Blocks {
        /// A Blockly workspace (`.json`, as the page saves it), or a list of `{blocks, python}` pairs.
        file: PathBuf,
    },
}

/// Arguments of `arena grade`.
#[derive(clap::Args)]
pub struct GradeArgs {
    /// The lesson, `PACK#LESSON` (see `arena lessons list`); an exported submission names its own.
    #[arg(long)]
    pub lesson: Option<String>,
    /// One submission: a `.py` file or a submission the page exported (`.json`).
    #[arg(long, conflicts_with = "submissions")]
    pub submission: Option<PathBuf>,
    /// A folder of submissions (`*.py`, `*.json`), one per student (named by the file).
    #[arg(long)]
    pub submissions: Option<PathBuf>,
    /// With --submissions: the CSV of grades to write (replays go to a folder beside it).
    #[arg(long, value_name = "CSV")]
    pub out: Option<PathBuf>,
    /// A lesson pack file besides the built-in ones.
    #[arg(long = "pack", value_name = "FILE")]
    pub packs: Vec<PathBuf>,
    /// The language of the messages (`en`, `ja`).
    #[arg(long, default_value = "en")]
    pub language: String,
    /// Write the replays of failed runs into this folder (one submission).
    #[arg(long, value_name = "DIR")]
    pub replays: Option<PathBuf>,
    /// Print the grade as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The built-in packs and those in `files`.
fn packs(files: &[PathBuf]) -> anyhow::Result<Vec<LessonPack>> {
    let mut packs = lessons::builtin_packs().to_vec();
    for file in files {
        let text = crate::inputs::read_text(file)?;
        let pack = lessons::parse_pack(&file.display().to_string(), &text).map_err(|e| InputError(e.to_string()))?;
        packs.retain(|p| p.id != pack.id);
        packs.push(pack);
    }
    Ok(packs)
}

pub fn lessons(command: LessonsCommand) -> anyhow::Result<std::process::ExitCode> {
    match command {
        LessonsCommand::List { packs: files, language } => {
            let mut out = String::new();
            for pack in packs(&files)? {
                for lesson in &pack.lessons {
                    let skills: Vec<&str> = lesson.skills.iter().map(|s| s.as_str()).collect();
                    out.push_str(&format!(
                        "{:<34} {}  ({:?} · {} · {} min)\n",
                        format!("{}#{}", pack.id, lesson.id),
                        localised(&lesson.title, &language),
                        lesson.challenge,
                        skills.join(", "),
                        lesson.minutes
                    ));
                }
            }
            crate::emit(&out);
            Ok(std::process::ExitCode::SUCCESS)
        }
        LessonsCommand::Check { files } => check(&files),
        LessonsCommand::Blocks { file } => blocks(&file),
        LessonsCommand::Guide { what, packs: files, language } => {
            let packs = packs(&files)?;
            crate::emit(&guide(&packs, what.as_deref(), &language)?);
            Ok(std::process::ExitCode::SUCCESS)
        }
    }
}

fn blocks(file: &Path) -> anyhow::Result<std::process::ExitCode> {
    let text = crate::inputs::read_text(file)?;
    let value: serde_json::Value =
        lessons::json::from_str(&text).map_err(|e| InputError(format!("{}: not JSON: {e}", file.display())))?;
    let Some(pairs) = value.as_array() else {
        let python = lessons::blocks::python_of(&value).map_err(|e| InputError(format!("{}: {e}", file.display())))?;
        print!("{python}");
        return Ok(std::process::ExitCode::SUCCESS);
    };
    let mut all_same = true;
    let results: Vec<serde_json::Value> = pairs
        .iter()
        .map(|pair| {
            let given = pair["python"].as_str().unwrap_or_default();
            match lessons::blocks::python_of(&pair["blocks"]) {
                Ok(python) => {
                    let same = lessons::blocks::same_program(given, &python) == Some(true);
                    all_same &= same;
                    // And back: the Blocks tab makes these blocks again from the Python (lessons::python_blocks).
                    let back = lessons::python_blocks::blocks_of(given).err();
                    serde_json::json!({
                        "same": same, "exact": python == given, "python": python,
                        "back_to_blocks": back.is_none(), "no_block": back,
                    })
                }
                Err(problem) => {
                    all_same = false;
                    serde_json::json!({ "same": false, "exact": false, "problem": problem })
                }
            }
        })
        .collect();
    println!("{}", serde_json::to_string_pretty(&results)?);
    Ok(if all_same { std::process::ExitCode::SUCCESS } else { std::process::ExitCode::from(2) })
}

/// The Markdown `arena lessons guide WHAT` prints.
fn guide(packs: &[LessonPack], what: Option<&str>, language: &str) -> anyhow::Result<String> {
    let plans = lessons::plan::builtin_plans();
    let Some(what) = what else {
        let mut out = String::new();
        for plan in plans {
            let weeks = plan.weeks.len();
            out.push_str(&format!("plan:{:<24} {} ({weeks} weeks)\n", plan.id, localised(&plan.title, language)));
        }
        out.push_str("\nPrint one: arena lessons guide plan:ID, a pack's guides: arena lessons guide PACK, one lesson's: arena lessons guide PACK#LESSON\n");
        return Ok(out);
    };
    if let Some(id) = what.strip_prefix("plan:") {
        let plan = plans.iter().find(|p| p.id == id).ok_or_else(|| {
            let known: Vec<&str> = plans.iter().map(|p| p.id.as_str()).collect();
            InputError(format!("there is no course plan '{id}' (plans: {})", known.join(", ")))
        })?;
        return Ok(lessons::plan::plan_markdown(plan, packs, language));
    }
    if what.contains('#') {
        let (pack, lesson) = lessons::find(packs, what).map_err(InputError)?;
        return Ok(lessons::guide::guide_markdown(pack, lesson, language));
    }
    let pack = packs.iter().find(|p| p.id == what).ok_or_else(|| {
        let known: Vec<&str> = packs.iter().map(|p| p.id.as_str()).collect();
        InputError(format!("'{what}' is not a pack, PACK#LESSON or plan:ID (packs: {})", known.join(", ")))
    })?;
    let mut out = format!("# {}\n\n", localised(&pack.title, language));
    for lesson in &pack.lessons {
        out.push_str(&lessons::guide::guide_markdown(pack, lesson, language));
    }
    Ok(out)
}

fn check(files: &[PathBuf]) -> anyhow::Result<std::process::ExitCode> {
    // `(file name, JSON text)` of each pack to check: the files given, or the built-in packs.
    let sources: Vec<(String, String)> = if files.is_empty() {
        lessons::PACKS.iter().map(|(_, file, text)| ((*file).to_owned(), (*text).to_owned())).collect()
    } else {
        files
            .iter()
            .map(|file| {
                let text = crate::inputs::read_text(file)?;
                Ok((file.display().to_string(), text))
            })
            .collect::<anyhow::Result<_>>()?
    };
    let mut loaded = Vec::new();
    let mut problems: Vec<String> = Vec::new();
    for (file, text) in &sources {
        match lessons::parse_pack(file, text) {
            Ok(pack) => loaded.push(pack),
            Err(e) => problems.push(e.to_string()),
        }
    }
    let total: usize = loaded.iter().map(|p| p.lessons.len()).sum();
    let bar = progress(total as u64, "lessons checked");
    for pack in &loaded {
        problems.extend(lessons::verify::static_problems(pack).iter().map(ToString::to_string));
        for lesson in &pack.lessons {
            bar.set_message(format!("{}#{}", pack.id, lesson.id));
            problems.extend(lessons::verify::run_problems(pack, lesson).iter().map(ToString::to_string));
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    // The course plans string the built-in lessons together: checked with the built-in packs.
    let plans: &[lessons::plan::CoursePlan] = if files.is_empty() { lessons::plan::builtin_plans() } else { &[] };
    if files.is_empty() && plans.len() != lessons::plan::PLANS.len() {
        problems.push("a built-in course plan does not parse (run the lessons crate's tests)".to_owned());
    }
    for plan in plans {
        problems.extend(lessons::plan::plan_problems(plan, &loaded).iter().map(ToString::to_string));
    }
    if problems.is_empty() {
        println!(
            "{} packs, {total} lessons{}: all fine (every solution and alternative passes in every condition; every starter, do-nothing program and adversarial submission fails).",
            loaded.len(),
            if plans.is_empty() { String::new() } else { format!(", {} course plans", plans.len()) }
        );
        Ok(std::process::ExitCode::SUCCESS)
    } else {
        for problem in &problems {
            eprintln!("problem: {problem}");
        }
        eprintln!("{} problems in {} packs.", problems.len(), loaded.len());
        Ok(std::process::ExitCode::from(2))
    }
}

fn progress(len: u64, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{msg:>28}} [{{bar:32}}] {{pos}}/{{len}} {what}, {{eta}} left"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}

pub fn grade(args: GradeArgs) -> anyhow::Result<std::process::ExitCode> {
    if !lessons::messages::speaks(&args.language) {
        let known: Vec<&str> = lessons::messages::LANGUAGES.iter().map(|(l, _)| *l).collect();
        return Err(InputError(format!("--language {}: the grader speaks {}", args.language, known.join(", "))).into());
    }
    let packs = packs(&args.packs)?;
    match (&args.submission, &args.submissions) {
        (Some(file), None) => grade_one(&args, &packs, file),
        (None, Some(dir)) => grade_class(&args, &packs, dir),
        _ => Err(InputError("give --submission FILE or --submissions DIR".to_owned()).into()),
    }
}

/// Reads and grades one file; the lesson is `--lesson` or the one the file names.
fn grade_file(
    args: &GradeArgs,
    packs: &[LessonPack],
    file: &Path,
) -> anyhow::Result<(lessons::GradeReport, lessons::submission::ReadSubmission)> {
    // A hand-in is a program or a blocks file: a few KiB (a long blocks program is a few hundred).
    let text = crate::inputs::read_text_at_most(file, crate::inputs::MAX_PROGRAM_BYTES)?;
    let read = lessons::submission::read_submission(&file.display().to_string(), &text).map_err(InputError)?;
    let id = args.lesson.clone().or_else(|| read.lesson.clone()).ok_or_else(|| {
        InputError(format!("{}: say which lesson it is for with --lesson PACK#LESSON", file.display()))
    })?;
    let (pack, lesson) = lessons::find(packs, &id).map_err(InputError)?;
    let report = lessons::grade(pack, lesson, &read.submission, &args.language)?;
    Ok((report, read))
}

fn grade_one(args: &GradeArgs, packs: &[LessonPack], file: &Path) -> anyhow::Result<std::process::ExitCode> {
    let (report, read) = grade_file(args, packs, file)?;
    if let Some(dir) = &args.replays {
        write_replays(dir, "submission", &report)?;
    }
    if args.json {
        crate::emit(&format!("{}\n", serde_json::to_string_pretty(&report.grade)?));
    } else {
        crate::emit(&describe(&report.grade));
        if let Some(browser) = read.browser_grade
            && browser.score != report.grade.score
        {
            crate::emit(&format!(
                "note: the file says the browser gave {} — this grade is {} (engine {} / pack {})\n",
                browser.score, report.grade.score, report.grade.engine_version, report.grade.pack_version
            ));
        }
    }
    Ok(std::process::ExitCode::SUCCESS)
}

/// A grade as lines a teacher reads, in the grade's language: the score, then each check with a tick or a cross.
fn describe(grade: &lessons::Grade) -> String {
    let say = |key: &str, params: &[(&str, String)]| lessons::messages::say(&grade.language, key, params);
    let verdict = say(if grade.passed { "grade.report.passed" } else { "grade.report.not_passed" }, &[]);
    let mut out = format!("{}: {} / 100 — {verdict}\n", grade.lesson, grade.score);
    if let Some(cap) = grade.capped_at {
        out.push_str(&format!("  {}\n", say("grade.capped", &[("cap", cap.to_string())])));
    }
    for check in &grade.checks {
        let mark = if check.passed { "✓" } else { "✗" };
        let line = check.line.map_or_else(String::new, |l| say("grade.report.line", &[("line", l.to_string())]));
        let seed = match (check.passed, check.seed) {
            (false, Some(seed)) => say("grade.report.seed", &[("seed", seed.to_string())]),
            _ => String::new(),
        };
        out.push_str(&format!("  {mark} {}\n      {}{line}{seed}\n", check.goal, check.result));
    }
    out
}

fn write_replays(dir: &Path, student: &str, report: &lessons::GradeReport) -> anyhow::Result<Vec<String>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut names = Vec::new();
    for (index, replay) in &report.replays {
        let name = format!("{student}-check{}.replay.json", index + 1);
        std::fs::write(dir.join(&name), serde_json::to_string(replay)?)
            .with_context(|| format!("cannot write {}", dir.join(&name).display()))?;
        names.push(name);
    }
    Ok(names)
}

fn grade_class(args: &GradeArgs, packs: &[LessonPack], dir: &Path) -> anyhow::Result<std::process::ExitCode> {
    let out = args.out.clone().ok_or_else(|| InputError("--submissions needs --out results.csv".to_owned()))?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read the folder {}", dir.display()))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "py" || e == "json"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(InputError(format!("{} has no .py or .json submissions", dir.display())).into());
    }
    let replay_dir = out.with_extension("replays");
    let say = |key: &str, params: &[(&str, String)]| lessons::messages::say(&args.language, key, params);
    let bar = progress(files.len() as u64, &say("grade.csv.progress", &[]));
    let mut csv = csv::Writer::from_path(&out).with_context(|| format!("cannot write {}", out.display()))?;
    // The header in the teacher's language, as the rows are.
    let columns =
        ["student", "file", "lesson", "score", "passed", "checks_passed", "not_passed", "why", "replays", "report"];
    csv.write_record(columns.map(|column| say(&format!("grade.csv.{column}"), &[])))?;
    let (yes, no) = (say("grade.yes", &[]), say("grade.no", &[]));
    let (mut graded, mut unreadable) = (0, 0);
    for file in &files {
        let stem = file
            .file_stem()
            .map(|s| s.to_string_lossy().trim_end_matches(".submission").to_owned())
            .unwrap_or_default();
        bar.set_message(stem.clone());
        let file_name = file.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        match grade_file(args, packs, file) {
            Ok((report, read)) => {
                let student = read.student.unwrap_or(stem);
                let replays = write_replays(&replay_dir, &safe_name(&student), &report)?;
                let grade = &report.grade;
                let passed = grade.checks.iter().filter(|c| c.passed).count();
                let missing: Vec<&str> = grade.checks.iter().filter(|c| !c.passed).map(|c| c.goal.as_str()).collect();
                let why = grade.checks.iter().find(|c| !c.passed).map_or("", |c| c.result.as_str());
                csv.write_record([
                    spreadsheet_safe(&student).as_ref(),
                    &spreadsheet_safe(&file_name),
                    grade.lesson.as_str(),
                    &grade.score.to_string(),
                    if grade.passed { &yes } else { &no },
                    &format!("{passed}/{}", grade.checks.len()),
                    &missing.join(" | "),
                    why,
                    &replays.join(" "),
                    &spreadsheet_safe(read.report.as_deref().unwrap_or("")),
                ])?;
                graded += 1;
            }
            Err(err) => {
                // Nothing is lost on bad input: the student gets a row saying what is wrong with the file.
                csv.write_record([
                    spreadsheet_safe(&stem).as_ref(),
                    &spreadsheet_safe(&file_name),
                    args.lesson.as_deref().unwrap_or(""),
                    "0",
                    &no,
                    "0/0",
                    "",
                    &format!("{err:#}"),
                    "",
                    "",
                ])?;
                unreadable += 1;
            }
        }
        bar.inc(1);
    }
    csv.flush()?;
    bar.finish_and_clear();
    let unreadable =
        if unreadable > 0 { say("grade.csv.unreadable", &[("count", unreadable.to_string())]) } else { String::new() };
    let params = [
        ("graded", graded.to_string()),
        ("unreadable", unreadable),
        ("out", out.display().to_string()),
        ("replays", replay_dir.display().to_string()),
    ];
    println!("{}", say("grade.csv.summary", &params));
    Ok(std::process::ExitCode::SUCCESS)
}

/// A student's name as a file name: letters, digits, `-` and `_` kept, the rest `_`.
fn safe_name(name: &str) -> String {
    name.chars().map(|c| if c.is_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}
