//! `arena run` and `arena replay`: run a scenario and print a readable summary or JSON.

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

use sim_core::outcome::Outcome;
use sim_core::replay::Replay;
use sim_core::{World, events::EventKind};

use crate::inputs::{load_programs, load_scenario, read_text};
use crate::{InputError, RunArgs};

/// `arena run`.
pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let mut scenario = load_scenario(&args.scenario)?;
    scenario.override_run(args.seed, args.duration).map_err(|message| InputError(format!("--{message}")))?;
    crate::inputs::apply_kits(&mut scenario, &args.kits)?;
    if let Some(music) = &args.music {
        crate::inputs::apply_music(&mut scenario, music)?;
    }
    let programs = load_programs(&args.programs)?;
    let mut world = World::new(scenario, programs).map_err(|err| InputError(err.to_string()))?;
    world.run_to_end();
    let outcome = world.outcome();
    if let Some(path) = &args.replay {
        let replay = Replay::from_world(&world);
        let text = serde_json::to_string(&replay)?;
        std::fs::write(path, text).map_err(|err| anyhow::anyhow!("cannot write {}: {err}", path.display()))?;
    }
    if let Some(path) = &args.cms_run {
        let Some(record) = outcome.score.get("cms_run") else {
            return Err(InputError(format!(
                "--cms-run: {} is not a Rescue Line run, so there is no CMS run record to write",
                outcome.scenario
            ))
            .into());
        };
        let text = serde_json::to_string_pretty(record)? + "\n";
        std::fs::write(path, text).map_err(|err| anyhow::anyhow!("cannot write {}: {err}", path.display()))?;
    }
    if let Some(path) = &args.svg {
        let picture = crate::svg::render(world.scenario(), world.recorder());
        std::fs::write(path, picture).map_err(|err| anyhow::anyhow!("cannot write {}: {err}", path.display()))?;
    }
    if args.json {
        crate::emit(&(serde_json::to_string_pretty(&outcome)? + "\n"));
    } else {
        crate::emit(&summary(&outcome, world.programs().is_empty()));
        if let Some(path) = &args.replay {
            println!("Replay written to {}", path.display());
        }
        if let Some(path) = &args.svg {
            println!("Picture of the paths written to {}", path.display());
        }
        if let Some(path) = &args.cms_run {
            println!(
                "CMS run record written to {} (arena course score MAP {} prints its breakdown)",
                path.display(),
                path.display()
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The readable summary of an outcome.
pub fn summary(outcome: &Outcome, no_programs: bool) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} · seed {} · {:.1} s simulated ({} ticks) · state {}",
        outcome.scenario, outcome.seed, outcome.sim_secs, outcome.ticks, outcome.state_hash
    );
    let _ = writeln!(out, "Score:");
    for line in sim_core::outcome::describe_score(&outcome.score) {
        let _ = writeln!(out, "  {line}");
    }
    let _ = writeln!(out, "Robots:");
    for robot in &outcome.robots {
        let _ = writeln!(
            out,
            "  {:<10} {:<16} {} ({:.1}, {:.1}) cm, heading {:.1}°, travelled {:.1} cm, program {}",
            robot.slot,
            robot.kit,
            if robot.on_field { "at" } else { "off the field, waiting at" },
            robot.x_cm,
            robot.y_cm,
            robot.heading_deg,
            robot.distance_travelled_cm,
            robot.program
        );
    }
    if no_programs {
        let _ = writeln!(
            out,
            "  (no programs given: add one with --program SLOT=FILE.py, e.g. --program robot=examples/line_follower.py)"
        );
    }
    write_events(&mut out, &outcome.events);
    if !outcome.console.is_empty() {
        const SHOWN: usize = 20;
        let _ = writeln!(out, "Console ({} lines):", outcome.console.len());
        for line in outcome.console.iter().take(SHOWN) {
            let _ = writeln!(out, "  {:>8.3} s  {}: {}", line.t_secs, line.slot, line.text);
        }
        if outcome.console.len() > SHOWN {
            let _ = writeln!(out, "  … {} more (use --json to see all)", outcome.console.len() - SHOWN);
        }
    }
    if !outcome.errors.is_empty() {
        let _ = writeln!(out, "Program errors:");
        for error in &outcome.errors {
            let _ = writeln!(out, "  {} at {:.3} s: {}", error.slot, error.t_secs, error.message);
        }
    }
    out
}

fn write_events(out: &mut String, events: &[sim_core::events::Event]) {
    const SHOWN: usize = 30;
    const SHOWN_CALLS: usize = 60;
    let call_text = |kind: &EventKind| match kind {
        EventKind::Referee(call) => Some(call.explanation.clone()),
        EventKind::Rescue(call) => {
            let points = if call.points == 0 { String::new() } else { format!(" [{:+}]", call.points) };
            Some(format!("{}{points}", call.explanation))
        }
        EventKind::Sumo(call) => Some(call.explanation.clone()),
        EventKind::Dance(call) => call.explanation.clone(),
        _ => None,
    };
    // Dance's beats and changes of move or LED are many: one line sums them up.
    let is_dance_tally =
        |e: &&sim_core::events::Event| matches!(&e.kind, EventKind::Dance(c) if c.explanation.is_none());
    let tally: Vec<&sim_core::events::DanceCall> = events
        .iter()
        .filter(is_dance_tally)
        .filter_map(|e| match &e.kind {
            EventKind::Dance(call) => Some(call),
            _ => None,
        })
        .collect();
    if !tally.is_empty() {
        use sim_core::events::DanceRule;
        let of = |kind| tally.iter().filter(|c| c.kind == kind).count();
        let on_beat = |kind| tally.iter().filter(|c| c.kind == kind && c.on_beat == Some(true)).count();
        let _ = writeln!(
            out,
            "Dance: {} beats, {} changes of move ({} on the beat), {} LED changes ({} on the beat)",
            of(DanceRule::Beat),
            of(DanceRule::MoveChange),
            on_beat(DanceRule::MoveChange),
            of(DanceRule::LedChange),
            on_beat(DanceRule::LedChange)
        );
    }
    let (calls, others): (Vec<&sim_core::events::Event>, Vec<&sim_core::events::Event>) =
        events.iter().filter(|e| !is_dance_tally(e)).partition(|event| call_text(&event.kind).is_some());
    if !calls.is_empty() {
        let _ = writeln!(out, "Referee ({} calls):", calls.len());
        for event in calls.iter().take(SHOWN_CALLS) {
            if let Some(text) = call_text(&event.kind) {
                let _ = writeln!(out, "  {:>8.3} s  {text}", event.t_secs);
            }
        }
        if calls.len() > SHOWN_CALLS {
            let _ = writeln!(out, "  … {} more (use --json to see all)", calls.len() - SHOWN_CALLS);
        }
    }
    if others.is_empty() {
        return;
    }
    let _ = writeln!(out, "Events ({}):", others.len());
    for event in others.iter().take(SHOWN) {
        let text = match &event.kind {
            EventKind::ProgramFinished { slot } => format!("{slot}: program finished"),
            EventKind::ProgramError { slot, message, .. } => format!("{slot}: program stopped: {message}"),
            EventKind::Led { slot, color } => format!("{slot}: LED {color}"),
            EventKind::Sound { slot, freq_hz, duration_ms } => {
                format!("{slot}: sound {freq_hz} Hz for {duration_ms} ms")
            }
            EventKind::Kick { slot, hit_ball } => {
                format!("{slot}: kick{}", if *hit_ball { " (hit the ball)" } else { "" })
            }
            EventKind::Lap { slot, laps } => format!("{slot}: lap {laps} completed"),
            EventKind::Referee(_) | EventKind::Rescue(_) | EventKind::Sumo(_) | EventKind::Dance(_) => String::new(),
        };
        let _ = writeln!(out, "  {:>8.3} s  {text}", event.t_secs);
    }
    if others.len() > SHOWN {
        let _ = writeln!(out, "  … {} more (use --json to see all)", others.len() - SHOWN);
    }
}

fn load_replay(path: &Path) -> Result<Replay, InputError> {
    let text = read_text(path)?;
    Replay::parse(&path.display().to_string(), &text).map_err(|err| InputError(err.to_string()))
}

/// `arena replay verify`.
pub fn replay_verify(path: &Path) -> anyhow::Result<ExitCode> {
    let replay = load_replay(path)?;
    let check = replay.verify(&path.display().to_string()).map_err(|err| InputError(err.to_string()))?;
    if check.matches() {
        println!(
            "OK: {} re-simulated {} ticks, state hash {} matches",
            path.display(),
            replay.ticks,
            check.actual_hash
        );
        return Ok(ExitCode::SUCCESS);
    }
    // Say what differs, not two equal hashes.
    println!("MISMATCH: {} is not what its programs do in its scenario:", path.display());
    if check.expected_hash != check.actual_hash {
        println!("  state hash: the file says {}, re-simulation gives {}", check.expected_hash, check.actual_hash);
    }
    if check.ticks.0 != check.ticks.1 {
        println!("  length: the file says {} ticks, the run ends after {}", check.ticks.0, check.ticks.1);
    }
    if let Some((index, recorded, replayed)) = &check.first_differing_event {
        println!("  event {}: the file has {recorded}; re-simulation has {replayed}", index + 1);
        println!("  events: the file has {}, re-simulation {}", check.event_counts.0, check.event_counts.1);
    }
    if let Some(frame) = check.first_differing_frame {
        println!("  first differing frame: {frame} ({:.2} s)", frame as f64 / 100.0);
    }
    if check.stopped_by_clock {
        println!(
            "  a program in it was stopped by the interpreter's clock (its steps are very heavy): where it stops \
             depends on the computer's speed, so this replay cannot be checked and the difference proves no edit"
        );
    }
    if !check.same_engine {
        println!(
            "  the replay was recorded by engine {}, this is {}: results are only guaranteed for the same version",
            replay.engine_version,
            sim_core::ENGINE_VERSION
        );
    }
    Ok(ExitCode::FAILURE)
}

/// `arena replay show`.
pub fn replay_show(path: &Path) -> anyhow::Result<ExitCode> {
    let replay = load_replay(path)?;
    println!(
        "{} · seed {} · {} ticks · state {} · engine {}",
        replay.scenario.name, replay.scenario.seed, replay.ticks, replay.state_hash, replay.engine_version
    );
    for (slot, program) in &replay.programs {
        let what = match program {
            sim_core::Program::Python { file_name, source } => {
                format!("{file_name} ({} lines)", source.lines().count())
            }
            sim_core::Program::Builtin { name } => format!("bot:{name}"),
            sim_core::Program::Remote { inputs } => {
                let secs = inputs.last().map_or(0.0, |last| last.at_us as f64 / 1e6);
                format!("driven by hand ({} changes over {secs:.1} s)", inputs.len())
            }
        };
        println!("  {slot}: {what}");
    }
    let mut out = String::new();
    write_events(&mut out, &replay.events);
    if replay.events.is_empty() {
        out.push_str("No events.\n");
    }
    crate::emit(&out);
    Ok(ExitCode::SUCCESS)
}
