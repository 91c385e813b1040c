//! `arena bench`: simulated seconds per wall second on one core, per scenario
//! with a Python brain, and the cost of one robot-API round trip.

use std::collections::BTreeMap;
use std::time::Instant;

use serde::Serialize;
use sim_core::{Program, World};

/// Arguments of `arena bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Simulated seconds per measurement.
    #[arg(long, default_value_t = 300.0)]
    secs: f32,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// One measured case.
#[derive(Serialize)]
struct Case {
    name: String,
    scenario: String,
    program: String,
    sim_secs: f64,
    wall_secs: f64,
    realtime_factor: f64,
    api_calls: u64,
}

fn python(file_name: &str, source: &str) -> Program {
    Program::Python { file_name: file_name.to_owned(), source: source.to_owned() }
}

/// Runs `scenario` for `secs` with `programs` by slot; returns (wall seconds, sim seconds, API calls).
fn measure(scenario: &str, programs: &BTreeMap<String, Program>, secs: f32) -> anyhow::Result<(f64, f64, u64)> {
    let Some(scenario) = sim_core::builtin::scenario(scenario) else {
        anyhow::bail!("no built-in scenario {scenario}");
    };
    let mut scenario = scenario?;
    scenario.duration_secs = secs;
    // The fastest of three runs: the least disturbed by whatever else the machine is doing.
    let mut best = f64::INFINITY;
    let mut sim = 0.0;
    let mut calls = 0;
    for _ in 0..3 {
        let mut world = World::new(scenario.clone(), programs.clone())?;
        let start = Instant::now();
        world.run_to_end();
        best = best.min(start.elapsed().as_secs_f64());
        sim = world.sim_secs();
        calls = world.api_calls();
    }
    Ok((best, sim, calls))
}

/// `arena bench`.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let secs = args.secs.clamp(1.0, 3600.0);
    let line_follower = include_str!("../../examples/line_follower.py");
    let wanderer = include_str!("../../examples/wanderer.py");
    // Robot API calls cost 1 ms of robot time each: this loop makes 1000 calls per simulated second.
    let tight_loop = "while True:\n    light(0)\n";
    // The least a soccer brain can do: three robot calls and a 20 ms wait per loop (about 175 calls per
    // simulated second). Four of them bound what any four Python soccer brains can reach.
    let minimal_soccer =
        "while True:\n    seen = ball()\n    drive(seen[0] if seen else 180, 60, -heading())\n    wait(20)\n";
    let robot = |program: Program| BTreeMap::from([("robot".to_owned(), program)]);
    let team = |programs: [(&str, Program); 4]| programs.into_iter().map(|(s, p)| (s.to_owned(), p)).collect();
    let (striker, goalie, chaser) = (
        python("striker.py", include_str!("../../examples/soccer/striker.py")),
        python("goalie.py", include_str!("../../examples/soccer/goalie.py")),
        python("chaser.py", include_str!("../../examples/soccer/chaser.py")),
    );
    let bot = |name: &str| Program::Builtin { name: name.to_owned() };
    let cases: Vec<(&str, &str, BTreeMap<String, Program>, &str)> = vec![
        ("physics only (no program)", "line-oval", BTreeMap::new(), "none"),
        (
            "line follower (Python)",
            "line-oval",
            robot(python("line_follower.py", line_follower)),
            "examples/line_follower.py",
        ),
        ("line follower (built-in Rust bot)", "line-oval", robot(bot("line-follower")), "bot:line-follower"),
        ("wanderer (Python)", "sandbox", robot(python("wanderer.py", wanderer)), "examples/wanderer.py"),
        (
            "soccer 2 v 2, four Python brains",
            "soccer-2v2",
            team([("yellow1", striker), ("yellow2", goalie.clone()), ("blue1", chaser), ("blue2", goalie)]),
            "examples/soccer/{striker,goalie,chaser,goalie}.py",
        ),
        (
            "soccer 2 v 2, four built-in Rust bots",
            "soccer-2v2",
            team([
                ("yellow1", bot("striker")),
                ("yellow2", bot("goalie")),
                ("blue1", bot("chaser")),
                ("blue2", bot("goalie")),
            ]),
            "bot:striker, bot:goalie, bot:chaser, bot:goalie",
        ),
        (
            "soccer 2 v 2, four minimal Python brains",
            "soccer-2v2",
            team(["yellow1", "yellow2", "blue1", "blue2"].map(|slot| (slot, python("minimal.py", minimal_soccer)))),
            "while True: ball(), drive(), heading(), wait(20)",
        ),
        (
            "Rescue championship, line_pro.py (Python)",
            "rescue-championship",
            robot(python("line_pro.py", include_str!("../../examples/rescue/line_pro.py"))),
            "examples/rescue/line_pro.py",
        ),
        (
            "Rescue championship, line_basic.py (Python)",
            "rescue-championship",
            robot(python("line_basic.py", include_str!("../../examples/rescue/line_basic.py"))),
            "examples/rescue/line_basic.py",
        ),
        ("Rescue championship, built-in Rust bot", "rescue-championship", robot(bot("line-pro")), "bot:line-pro"),
        (
            "Dance, 3-robot story (Python, pop-beat)",
            "dance-stage",
            [
                ("robot1", python("sun.py", include_str!("../../examples/dance/story/sun.py"))),
                ("robot2", python("bee.py", include_str!("../../examples/dance/story/bee.py"))),
                ("robot3", python("flower.py", include_str!("../../examples/dance/story/flower.py"))),
            ]
            .into_iter()
            .map(|(s, p)| (s.to_owned(), p))
            .collect(),
            "examples/dance/story/*.py",
        ),
        (
            "tight loop: light() with no wait (Python)",
            "line-oval",
            robot(python("tight.py", tight_loop)),
            "while True: light(0)",
        ),
    ];
    let mut results = Vec::new();
    for (name, scenario, program, label) in cases {
        let program: BTreeMap<String, Program> = program;
        let (wall, sim, api_calls) = measure(scenario, &program, secs)?;
        results.push(Case {
            name: name.to_owned(),
            scenario: scenario.to_owned(),
            program: label.to_owned(),
            sim_secs: sim,
            wall_secs: wall,
            realtime_factor: sim / wall.max(1e-9),
            api_calls,
        });
    }
    let physics_wall_per_sim = results[0].wall_secs / results[0].sim_secs.max(1e-9);
    let tight = &results[results.len() - 1];
    let per_call_us = if tight.api_calls > 0 {
        (tight.wall_secs - physics_wall_per_sim * tight.sim_secs).max(0.0) / tight.api_calls as f64 * 1e6
    } else {
        0.0
    };
    if args.json {
        let json = serde_json::json!({
            "engine_version": sim_core::ENGINE_VERSION,
            "tick_hz": 1e6 / sim_core::SimParams::STANDARD.tick_us as f64,
            "cases": results,
            "api_call_us": per_call_us,
        });
        println!("{}", serde_json::to_string_pretty(&json)?);
        return Ok(());
    }
    println!("Junior Arena {} benchmark, one core, {secs} simulated s per case (best of 3)", sim_core::ENGINE_VERSION);
    println!("{:<44} {:>8} {:>8} {:>12} {:>13}", "case", "sim s", "wall s", "calls/sim s", "× real time");
    for case in &results {
        let calls_per_sim_sec = case.api_calls as f64 / case.sim_secs.max(1e-9);
        println!(
            "{:<44} {:>8.1} {:>8.3} {:>12.0} {:>12.0}×",
            case.name, case.sim_secs, case.wall_secs, calls_per_sim_sec, case.realtime_factor
        );
    }
    println!("one robot-API round trip (Python → simulator → Python): {per_call_us:.2} µs");
    Ok(())
}
