//! The `arena` binary as a user runs it: exit codes, JSON fields, replays.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn arena(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arena")).args(args).current_dir(repo()).output().unwrap()
}

fn json(output: &Output) -> serde_json::Value {
    serde_json::from_slice(&output.stdout).unwrap()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("arena-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn run_json_has_the_documented_fields() {
    let out =
        arena(&["run", "line-oval", "--program", "robot=examples/line_follower.py", "--duration", "30", "--json"]);
    assert_eq!(out.status.code(), Some(0));
    let v = json(&out);
    for field in
        ["scenario", "seed", "sim_secs", "ticks", "state_hash", "score", "events", "robots", "console", "errors"]
    {
        assert!(v.get(field).is_some(), "missing {field}");
    }
    assert_eq!(v["scenario"], "line-oval");
    assert_eq!(v["ticks"], 3000);
    assert!(v["state_hash"].as_str().unwrap().chars().all(|c| c.is_ascii_hexdigit()));
    let robot = &v["robots"][0];
    for field in ["slot", "x_cm", "y_cm", "heading_deg", "distance_travelled_cm", "program", "on_field"] {
        assert!(robot.get(field).is_some(), "robots[0] missing {field}");
    }
    assert!(v["score"]["robot"]["on_line_pct"].as_f64().unwrap() > 95.0, "{}", v["score"]);
    assert!(v["events"].as_array().unwrap().iter().all(|e| e["t_secs"].is_number() && e["kind"].is_string()));
}

#[test]
fn program_errors_are_part_of_the_result_and_exit_0() {
    let program = temp("bad.py");
    std::fs::write(&program, "motors(40, 40)\nwait(200)\nprint('hi')\nmoters(1, 2)\n").unwrap();
    let out = arena(&["run", "sandbox", "--program", &format!("robot={}", program.display()), "--json"]);
    assert_eq!(out.status.code(), Some(0));
    let v = json(&out);
    assert_eq!(v["errors"][0]["slot"], "robot");
    assert_eq!(v["errors"][0]["line"], 4);
    assert!(v["errors"][0]["message"].as_str().unwrap().contains("Did you mean motors()?"));
    assert_eq!(v["console"][0]["text"], "hi");
    assert_eq!(v["console"][0]["slot"], "robot");
    assert!(v["console"][0]["t_secs"].is_number());
}

#[test]
fn invalid_input_exits_2_with_a_message_naming_the_problem() {
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["run".into(), "no-such-scenario".into()], "no built-in scenario or file"),
        (vec!["run".into(), "sandbox".into(), "--program".into(), "robot=missing.py".into()], "cannot read missing.py"),
        (
            vec!["run".into(), "sandbox".into(), "--program".into(), "robt=examples/hello.py".into()],
            "no robot slot 'robt'",
        ),
        (vec!["run".into(), "sandbox".into(), "--program".into(), "robot=bot:nobody".into()], "no built-in bot"),
        (vec!["run".into(), "sandbox".into(), "--duration".into(), "-3".into()], "--duration"),
        (vec!["run".into(), "tests/cases/scenario-unknown-field/scenario.json".into()], "unknown field `colour`"),
        (vec!["replay".into(), "verify".into(), "README.md".into()], "not a Junior Arena replay"),
    ];
    for (args, wanted) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = arena(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(wanted), "{args:?}: {stderr}");
    }
}

#[test]
fn replay_verify_and_show() {
    let replay = temp("run.replay.json");
    let svg = temp("run.svg");
    let out = arena(&[
        "run",
        "line-oval",
        "--program",
        "robot=examples/line_follower.py",
        "--duration",
        "40",
        "--replay",
        &replay.to_string_lossy(),
        "--svg",
        &svg.to_string_lossy(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let verify = arena(&["replay", "verify", &replay.to_string_lossy()]);
    assert_eq!(verify.status.code(), Some(0), "{}", String::from_utf8_lossy(&verify.stdout));
    assert!(String::from_utf8_lossy(&verify.stdout).starts_with("OK"));
    let show = arena(&["replay", "show", &replay.to_string_lossy()]);
    assert!(String::from_utf8_lossy(&show.stdout).contains("lap 1 completed"));
    // Change the recorded program: verification must fail with exit 1.
    let text = std::fs::read_to_string(&replay).unwrap().replace("SPEED = 30", "SPEED = 35");
    std::fs::write(&replay, text).unwrap();
    let verify = arena(&["replay", "verify", &replay.to_string_lossy()]);
    assert_eq!(verify.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&verify.stdout).contains("MISMATCH"));
}

/// Issue 20: `replay verify` re-derives what a replay claims. A goal given to the other team, a goal deleted, all
/// events deleted or an absurd length all verified "OK" before.
#[test]
fn an_edited_replay_is_refused_with_what_differs() {
    let replay = temp("goal.replay.json");
    let out = arena(&[
        "run",
        "soccer-empty-goal",
        "--program",
        "yellow1=bot:chaser",
        "--duration",
        "20",
        "--replay",
        &replay.to_string_lossy(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let original: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&replay).unwrap()).unwrap();
    let goal = original["events"].as_array().unwrap().iter().position(|e| e["kind"] == "goal");
    let goal = goal.expect("the chaser scores in 20 s");
    let verify = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut edited = original.clone();
        edit(&mut edited);
        let file = temp("edited.replay.json");
        std::fs::write(&file, edited.to_string()).unwrap();
        let out = arena(&["replay", "verify", &file.to_string_lossy()]);
        (out.status.code(), format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
    };
    assert_eq!(verify(&|_| {}).0, Some(0));
    let (code, text) = verify(&|r| {
        let team = &mut r["events"][goal]["team"];
        *team = if team == "yellow" { "blue".into() } else { "yellow".into() };
    });
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains(&format!("event {}", goal + 1)) && !text.contains("state hash:"), "{text}");
    let (code, text) = verify(&|r| {
        r["events"].as_array_mut().unwrap().remove(goal);
    });
    assert!(code == Some(1) && text.contains("events: the file has"), "{text}");
    let (code, text) = verify(&|r| r["events"] = serde_json::json!([]));
    assert!(code == Some(1) && text.contains("the file has nothing"), "{text}");
    let (code, text) = verify(&|r| r["ticks"] = serde_json::json!(1_000_000_000_000u64));
    assert!(code == Some(2) && text.contains("claims 1000000000000 ticks"), "{text}");
    // A shorter claim re-simulates only that far, and the recorded frames and events then say it was longer.
    let (code, text) = verify(&|r| r["ticks"] = serde_json::json!(500));
    assert!(code == Some(1) && text.contains("first differing frame: 501"), "{text}");
}

/// Issue 20: a 600 MB program or `/dev/zero` aborted `arena` instead of a message and exit 2.
#[test]
fn endless_or_huge_program_files_are_refused_before_they_are_read() {
    let huge = temp("huge.py");
    std::fs::write(&huge, "# x\n".repeat(1_500_000)).unwrap();
    for file in ["/dev/zero", huge.to_str().unwrap()] {
        let out = arena(&["grade", "--lesson", "first-steps#drive-forward", "--submission", file]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains("larger than 4 MiB"), "{file}: {err}");
        let out = arena(&["run", "sandbox", "--program", &format!("robot={file}")]);
        assert_eq!(out.status.code(), Some(2), "{file}: {}", String::from_utf8_lossy(&out.stderr));
    }
}

#[test]
fn the_same_run_twice_gives_the_same_hash_and_seed_is_reported() {
    let a = json(&arena(&["run", "sandbox", "--program", "robot=examples/wanderer.py", "--seed", "5", "--json"]));
    let b = json(&arena(&["run", "sandbox", "--program", "robot=examples/wanderer.py", "--seed", "5", "--json"]));
    assert_eq!(a["state_hash"], b["state_hash"]);
    assert_eq!(a["seed"], 5);
}

#[test]
fn every_command_has_help() {
    for args in [
        vec!["--help"],
        vec!["run", "--help"],
        vec!["replay", "verify", "--help"],
        vec!["replay", "show", "--help"],
        vec!["bench", "--help"],
        vec!["scenarios", "--help"],
    ] {
        let out = arena(&args);
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"), "{args:?}");
    }
}

#[test]
fn listing_commands_name_the_builtins() {
    let scenarios = String::from_utf8_lossy(&arena(&["scenarios"]).stdout).into_owned();
    assert!(scenarios.contains("sandbox") && scenarios.contains("line-oval"));
    let kits = String::from_utf8_lossy(&arena(&["kits"]).stdout).into_owned();
    assert!(kits.contains("lego-small") && kits.contains("fischer-large") && kits.contains("omni-soccer"));
}

#[test]
fn committed_schemas_match_the_rust_types() {
    for (format, file) in [
        ("scenario", "assets/schema/scenario.schema.json"),
        ("kit", "assets/schema/robot-kit.schema.json"),
        ("course", "assets/schema/course.schema.json"),
        ("song", "assets/schema/song.schema.json"),
        ("lesson-pack", "lessons/schema/lesson-pack.schema.json"),
        ("course-plan", "lessons/schema/course-plan.schema.json"),
    ] {
        let out = arena(&["schema", format]);
        let committed = std::fs::read_to_string(repo().join(file)).unwrap_or_default();
        assert_eq!(String::from_utf8_lossy(&out.stdout), committed, "{file} is out of date: run `cargo xtask schemas`");
    }
}

#[test]
fn soccer_run_json_follows_the_contract() {
    let student = temp("striker.py");
    std::fs::write(&student, include_str!("../../examples/soccer/striker.py")).unwrap();
    let out = arena(&[
        "run",
        "soccer-2v2",
        "--program",
        &format!("yellow1={}", student.display()),
        "--program",
        "blue1=bot:chaser",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v = json(&out);
    assert_eq!(v["sim_secs"], 1200.0, "two 10-minute halves by default");
    let score = v["score"].as_object().unwrap();
    assert_eq!(score.keys().collect::<Vec<_>>(), ["blue", "yellow"]);
    assert!(score.values().all(serde_json::Value::is_u64));
    let kinds: std::collections::BTreeSet<&str> =
        v["events"].as_array().unwrap().iter().filter_map(|e| e["kind"].as_str()).collect();
    for kind in ["kickoff", "half_time", "full_time"] {
        assert!(kinds.contains(kind), "no {kind} event among {kinds:?}");
    }
    let goals = v["events"].as_array().unwrap().iter().filter(|e| e["kind"] == "goal").count() as u64;
    assert_eq!(goals, score.values().map(|s| s.as_u64().unwrap()).sum::<u64>(), "every goal is an event");
}

#[test]
fn a_kit_too_big_for_the_rules_is_refused_before_kick_off() {
    let out = arena(&["run", "soccer-2v2", "--kit", "yellow1=fischer-large", "--duration", "5"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("yellow1 fails the inspection") && err.contains("22 cm"), "{err}");
    let out = arena(&["run", "soccer-2v2", "--kit", "yellow1=omni-soccer", "--duration", "5", "--json"]);
    assert_eq!(out.status.code(), Some(0));
}

/// A folder of four teams: a team.json team, a bot team, a single-file team and one whose program crashes.
fn tournament_teams() -> PathBuf {
    let dir = temp("teams");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("rockets")).unwrap();
    std::fs::create_dir_all(dir.join("ladder")).unwrap();
    std::fs::write(dir.join("rockets/striker.py"), include_str!("../../examples/soccer/striker.py")).unwrap();
    std::fs::write(dir.join("rockets/goalie.py"), include_str!("../../examples/soccer/goalie.py")).unwrap();
    std::fs::write(dir.join("rockets/team.json"), r#"{"name": "Rockets", "programs": ["striker.py", "goalie.py"]}"#)
        .unwrap();
    std::fs::write(dir.join("ladder/team.json"), r#"{"name": "Ladder", "programs": ["bot:level3"]}"#).unwrap();
    std::fs::write(dir.join("chasers.py"), include_str!("../../examples/soccer/chaser.py")).unwrap();
    std::fs::write(dir.join("crashers.py"), "while True:\n    drive(0, 50, 0)\n    x = 1 / 0\n").unwrap();
    dir
}

#[test]
fn a_round_robin_gives_standings_files_and_replays_whatever_the_jobs() {
    let teams = tournament_teams();
    let run = |jobs: &str, out: &Path| {
        let args = ["tournament", "--teams", &teams.to_string_lossy(), "--duration", "20", "--jobs", jobs, "--json"];
        let output = arena(&[&args[..], &["--out", &out.to_string_lossy()]].concat());
        assert_eq!(output.status.code(), Some(0), "{}", String::from_utf8_lossy(&output.stderr));
        output.stdout
    };
    let (one, two) = (temp("t-jobs1"), temp("t-jobs2"));
    let (a, b) = (run("1", &one), run("2", &two));
    assert_eq!(a, b, "--jobs must not change the results");
    let v: serde_json::Value = serde_json::from_slice(&a).unwrap();
    let standings = v["standings"].as_array().unwrap();
    assert_eq!(standings.len(), 4);
    assert_eq!(v["matches"].as_array().unwrap().len(), 12, "6 pairings × 1 seed × both sides");
    for row in standings {
        assert_eq!(row["played"], 6);
        assert_eq!(row["points"].as_u64(), Some(3 * row["won"].as_u64().unwrap() + row["drawn"].as_u64().unwrap()));
    }
    let crashes: Vec<&serde_json::Value> =
        v["matches"].as_array().unwrap().iter().flat_map(|m| m["crashes"].as_array().unwrap()).collect();
    assert!(crashes.iter().all(|c| c["team"] == "crashers") && !crashes.is_empty(), "the crash is in the report");
    for file in ["results.json", "standings.csv", "matches.csv", "report.html"] {
        assert!(one.join(file).is_file(), "{file} written");
    }
    let replay = v["matches"][0]["replay"].as_str().unwrap();
    let verify = arena(&["replay", "verify", &one.join(replay).to_string_lossy()]);
    assert_eq!(verify.status.code(), Some(0), "{}", String::from_utf8_lossy(&verify.stdout));
    assert!(std::fs::read_to_string(one.join("report.html")).unwrap().contains("Rockets"));
}

#[test]
fn a_knockout_has_a_bracket_and_a_champion() {
    let teams = tournament_teams();
    let out = temp("t-ko");
    let args =
        ["tournament", "--teams", &teams.to_string_lossy(), "--duration", "20", "--format", "knockout", "--json"];
    let output = arena(&[&args[..], &["--out", &out.to_string_lossy()]].concat());
    assert_eq!(output.status.code(), Some(0), "{}", String::from_utf8_lossy(&output.stderr));
    let v: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let rounds: Vec<&str> = v["bracket"].as_array().unwrap().iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(rounds, ["semi-final", "final"]);
    let final_tie = &v["bracket"][1]["ties"][0];
    assert_eq!(v["champion"], final_tie["winner"]);
}

#[test]
fn a_bad_team_json_names_the_file_and_field() {
    let dir = temp("bad-teams");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("oops")).unwrap();
    std::fs::write(dir.join("oops/team.json"), r#"{"name": "Oops", "program": ["a.py"]}"#).unwrap();
    std::fs::write(dir.join("other.py"), "stop()").unwrap();
    let output = arena(&["tournament", "--teams", &dir.to_string_lossy(), "--out", &temp("t-bad").to_string_lossy()]);
    assert_eq!(output.status.code(), Some(2));
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(err.contains("team.json") && err.contains("program"), "{err}");
}

#[test]
fn rescue_run_json_follows_the_contract() {
    let out = arena(&["run", "rescue-first-line", "--program", "robot=bot:line-follower", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let outcome = json(&out);
    let score = &outcome["score"];
    assert_eq!(score["total"], 105);
    assert!(score["breakdown"].as_array().unwrap().iter().all(|a| a["item"].is_string() && a["tile"].is_array()));
    assert_eq!(score["lack_of_progress"], 0);
    assert!(score["victims"].is_object());
    let kinds: Vec<&str> = outcome["events"].as_array().unwrap().iter().filter_map(|e| e["kind"].as_str()).collect();
    for kind in ["tile", "checkpoint", "exit"] {
        assert!(kinds.contains(&kind), "{kind} in {kinds:?}");
    }
}

#[test]
fn course_check_lists_every_problem_with_its_tile_and_exits_2() {
    let bad = temp("bad-course.json");
    std::fs::write(
        &bad,
        r#"{"name":"x","description":"d","start":[0,0],"tiles":[{"at":[0,0],"tile":"tile-0"},
           {"at":[1,0],"tile":"tile-3","turns":5},{"at":[1,0],"tile":"tile-99"}]}"#,
    )
    .unwrap();
    let out = arena(&["course", "check", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let text = String::from_utf8_lossy(&out.stderr);
    for expected in ["tiles[1].turns", "tiles[2].tile", "'tile-99'", "two tiles at [1, 0]", "3 problems"] {
        assert!(text.contains(expected), "{expected} in {text}");
    }
    let good = arena(&["course", "check", "rescue-first-line"]);
    assert!(good.status.success());
    assert!(String::from_utf8_lossy(&good.stdout).contains("a path of 9 tiles"));
}

#[test]
fn course_generate_writes_a_valid_course_the_same_for_the_same_seed_and_rescue_random_takes_the_seed() {
    let course = temp("generated.json");
    let args = ["course", "generate", "--seed", "9", "--tiles", "14", "--difficulty", "4", "--out"];
    let out = arena(&[&args[..], &[course.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let check = arena(&["course", "check", course.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&check.stdout).contains("a path of 14 tiles"), "{check:?}");
    let again = arena(&["course", "generate", "--seed", "9", "--tiles", "14", "--difficulty", "4"]);
    assert_eq!(
        json(&again),
        serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&course).unwrap()).unwrap()
    );
    let bad = arena(&["course", "generate", "--difficulty", "7"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("1 (easy) to 5 (hard)"));
    // rescue-random: another seed, another course (and the robot on its start tile).
    let runs: Vec<serde_json::Value> = ["1", "2"]
        .iter()
        .map(|seed| json(&arena(&["run", "rescue-random", "--seed", seed, "--duration", "2", "--json"])))
        .collect();
    assert_ne!(runs[0]["state_hash"], runs[1]["state_hash"]);
    assert_eq!(runs[0]["score"]["path_tiles"], 12);
    assert_eq!(runs[0]["score"]["lack_of_progress"], 0, "the robot starts on the course: {}", runs[0]["score"]);
}

#[test]
fn a_course_file_runs_on_its_own_and_a_broken_one_is_refused_with_its_tile() {
    let course = temp("own-course.json");
    std::fs::write(
        &course,
        r#"{ "name": "own", "description": "three tiles", "start": [0, 0], "time_limit_secs": 60, "tiles": [
            { "at": [0, 0], "tile": "tile-0" }, { "at": [1, 0], "tile": "tile-0", "checkpoint": true },
            { "at": [2, 0], "tile": "exit", "turns": 1 } ] }"#,
    )
    .unwrap();
    let run = json(&arena(&["run", course.to_str().unwrap(), "--json"]));
    assert_eq!(run["scenario"], "own");
    let kinds: Vec<&str> = run["events"].as_array().unwrap().iter().filter_map(|e| e["kind"].as_str()).collect();
    assert!(kinds.contains(&"checkpoint") && kinds.contains(&"exit"), "{kinds:?}");
    // The exit turned the wrong way: refused with the check's message, naming the tile.
    let broken = temp("own-broken.json");
    std::fs::write(&broken, std::fs::read_to_string(&course).unwrap().replace("\"turns\": 1", "\"turns\": 3")).unwrap();
    let out = arena(&["run", broken.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("[2, 0]"), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn a_cms_map_imports_as_a_course_exports_back_and_renders() {
    let course = temp("imported.json");
    let out = arena(&["course", "import", "assets/courses/cms-example-6x5.json", "--out", course.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(arena(&["course", "check", course.to_str().unwrap()]).status.success());
    let exported = arena(&["course", "export", course.to_str().unwrap()]);
    let map = json(&exported);
    let original: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(repo().join("assets/courses/cms-example-6x5.json")).unwrap())
            .unwrap();
    for key in ["0,0,0", "4,1,0", "1,3,0", "0,1,0"] {
        assert_eq!(map["tiles"][key]["index"], original["tiles"][key]["index"], "tile {key}");
        assert_eq!(map["tiles"][key]["tileType"]["_id"], original["tiles"][key]["tileType"]["_id"], "tile {key}");
    }
    assert_eq!(map["tiles"]["1,3,0"]["evacExit"], 270);
    let picture = temp("course.png");
    let out = arena(&["course", "render", course.to_str().unwrap(), "--out", picture.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let png = std::fs::read(&picture).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn a_judged_rescue_run_is_written_as_a_cms_record_and_scored_with_its_breakdown() {
    let record = temp("championship-run.json");
    let out = arena(&["run", "rescue-championship", "--cms-run", record.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let total = json(&out)["score"]["total"].clone();
    let scored = arena(&["course", "score", "rescue-championship", record.to_str().unwrap(), "--json"]);
    assert!(scored.status.success(), "{}", String::from_utf8_lossy(&scored.stderr));
    assert_eq!(json(&scored)["score"], total, "the CMS formula on the record gives the run's total");
    let text = arena(&["course", "score", "rescue-championship", record.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&text.stdout).into_owned();
    for line in [
        "Checkpoints",
        "gaps",
        "seesaws",
        "Lacks of progress by section",
        "evacuation zone's section",
        "Victims",
        "Exit: bonus",
        "Score: 210 × 2.4604 = 517 points",
    ] {
        assert!(text.contains(line), "{line} in\n{text}");
    }
    // The example record of the CMS's own worked example: 155 × 2.744 = 425.
    let example = arena(&[
        "course",
        "score",
        "assets/courses/cms-example-6x5.json",
        "sim-core/tests/data/cms-example-run-max.json",
        "--json",
    ]);
    assert_eq!(json(&example)["score"], 425);
    // Not a Rescue run: nothing to write, said so.
    let out = arena(&["run", "line-oval", "--duration", "1", "--cms-run", temp("nothing.json").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a Rescue Line run"));
}

#[test]
fn a_run_record_the_cms_cannot_score_is_refused_naming_the_field() {
    let cases = [
        (r#"{"tiles": [], "LoPs": [], "exitBonus": true}"#, "`LoPs[0]` is missing"),
        (
            r#"{"tiles": [{"scoredItems": [{"item": "gap", "scored": "yes"}]}], "LoPs": [0]}"#,
            "tiles[0].scoredItems[0].scored",
        ),
        (r#"{"tiles": [], "LoPs": [-1]}"#, "LoPs[0]"),
        (r#"{"tiles": [], "LoPs": [0], "rescueOrder": [{"victimType": "ALIVE"}]}"#, "rescueOrder[0].victimType"),
        (r#"{"LoPs": [0]}"#, "tiles"),
        ("not json", "(top level)"),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let file = temp(&format!("bad-record-{i}.json"));
        std::fs::write(&file, text).unwrap();
        let out = arena(&["course", "score", "rescue-first-line", file.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {stderr}");
        assert!(stderr.contains(expected), "{text}: expected {expected} in {stderr}");
    }
    // The CMS's own shapes are read: a rescue kit, a live victim without a zone, a `null` exit side in a map.
    let file = temp("kit-record.json");
    std::fs::write(&file, r#"{"_id": "x", "tiles": [], "LoPs": [0, 0], "showedUp": true, "rescueOrder": [{"victimType": "KIT"}, {"victimType": "LIVE"}]}"#).unwrap();
    let out = arena(&["course", "score", "rescue-zone", file.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(json(&out)["multiplier"], 1400.0 * 1400.0 / 1e6, "as the CMS divides: once, at the end");
    assert_eq!(json(&out)["score"], 10);
}

#[test]
fn dance_run_json_follows_the_contract_and_music_is_chosen_by_name() {
    let out = arena(&[
        "run",
        "dance-stage",
        "--program",
        "robot1=examples/dance/duet_left.py",
        "--program",
        "robot2=examples/dance/duet_right.py",
        "--music",
        "waltz",
        "--json",
    ]);
    let run = json(&out);
    let metrics = &run["score"]["metrics"];
    for key in ["duration_secs", "on_stage_fraction", "beat_sync", "coverage", "variety", "coordination", "reactions"] {
        assert!(metrics.get(key).is_some(), "score.metrics.{key} in {}", run["score"]);
    }
    assert!(run["score"]["automatic_total"].as_f64().unwrap() > 0.0);
    let kinds: std::collections::BTreeSet<&str> =
        run["events"].as_array().unwrap().iter().filter_map(|e| e["kind"].as_str()).collect();
    for kind in ["beat", "move_change", "led_change", "routine_end"] {
        assert!(kinds.contains(kind), "{kind} in {kinds:?}");
    }
    assert!((metrics["duration_secs"].as_f64().unwrap() - 96.93).abs() < 0.1, "the waltz lasts 96.9 s");
    let bad = arena(&["run", "line-oval", "--music", "waltz"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("is not a dance"));
    let unknown = arena(&["run", "dance-stage", "--music", "tango"]);
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("march, matsuri, pop-beat, waltz"));
}

#[test]
fn dance_sheets_are_printed_with_the_feedback_and_a_panel_is_combined() {
    let sheet = temp("sheet.html");
    let out = arena(&[
        "dance",
        "sheet",
        "--team",
        "Stars & Co",
        "--program",
        "robot1=examples/dance/solo.py",
        "--judges",
        "2",
        "--out",
        sheet.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let html = std::fs::read_to_string(&sheet).unwrap();
    assert_eq!(html.matches("class=\"sheet\"").count(), 2);
    assert!(html.contains("Stars &amp; Co") && html.contains("beat sync") && html.contains("Visual impact"));
    let panel = temp("panel.csv");
    std::fs::write(
        &panel,
        "team,judge,visual,interaction,f1,f2,f3,f4,restarts,interventions,overtime_10s,duration_secs\n\
         Stars,A,10,9,3,3,4,2,1,0,0,104\nStars,B,9,8,3,2,3,3,0,0,0,104\nMoons,A,11,10,4,4,3,3,0,0,0,80\n",
    )
    .unwrap();
    let results = temp("results.csv");
    let out = arena(&["dance", "combine", panel.to_str().unwrap(), "--out", results.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        std::fs::read_to_string(&results).unwrap(),
        "rank,team,judges,performance,performances\n1,Stars,2,28.00,1: 28.00\n2,Moons,1,0.00,1: 0.00\n",
        "Stars: (28 + 28) / 2; Moons under 90 s scores 0"
    );
    // The page's CSV: comments (quoted, with commas and quotes) and the head judge's reason for counting a
    // routine measured under 90 s.
    std::fs::write(
        &panel,
        "team,judge,visual,interaction,f1,f2,f3,f4,restarts,interventions,overtime_10s,duration_secs,comments,length_override\n\
         Moons,A,11,10,4,4,3,3,0,0,0,80,\"Lovely, \"\"really\"\"\",the timer started 12 s late\n\
         Moons,B,11,10,4,4,3,3,0,0,0,80,,\n",
    )
    .unwrap();
    let out = arena(&["dance", "combine", panel.to_str().unwrap(), "--out", results.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        std::fs::read_to_string(&results).unwrap(),
        "rank,team,judges,performance,performances\n1,Moons,2,17.50,1: 17.50\n",
        "judge A's sheet counts (35) with the reason, judge B's without one scores 0"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("counted by the head judge: the timer started 12 s late"));
    assert!(String::from_utf8_lossy(&out.stdout).contains("Moons (judge A): Lovely, \"really\""));
    // Two performances: the better one counts (rules 2025, Totaling), not the mean of both.
    std::fs::write(
        &panel,
        "performance,team,judge,visual,interaction,f1,f2,f3,f4,restarts,interventions,overtime_10s,duration_secs\n\
         1,Stars,A,10,9,3,3,4,2,1,0,0,104\n1,Stars,B,9,8,3,2,3,3,0,0,0,104\n\
         2,Stars,A,12,11,4,4,4,4,0,0,0,104\n2,Stars,B,11,11,4,4,4,4,0,0,0,104\n",
    )
    .unwrap();
    let out = arena(&["dance", "combine", panel.to_str().unwrap(), "--out", results.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        std::fs::read_to_string(&results).unwrap(),
        "rank,team,judges,performance,performances\n1,Stars,2,38.50,1: 28.00; 2: 38.50\n",
    );
    std::fs::write(&panel, "team,judge,visual,interaction,f1,f2,f3,f4,restarts,interventions,overtime_10s,duration_secs\nX,A,14,0,0,0,0,0,0,0,0,100\n").unwrap();
    let bad = arena(&["dance", "combine", panel.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("visual impact is 14: give 0 to 12"));
}

/// `arena grade` of a class folder for the first lesson, into the CSV `out`, with `more` arguments.
fn grade_folder(dir: &Path, out: &Path, more: &[&str]) -> Output {
    let mut args = vec![
        "grade",
        "--lesson",
        "first-steps#drive-forward",
        "--submissions",
        dir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(more);
    arena(&args)
}

#[test]
fn report_answers_in_a_handed_in_file_reach_the_grades_csv() {
    let dir = temp("reports");
    std::fs::create_dir_all(&dir).unwrap();
    let file = serde_json::json!({
        "format": "junior-arena-submission",
        "lesson": "first-steps#drive-forward",
        "student": "aiko",
        "python": "motors(50, 50)\nwait(4960)\nstop()\n",
        "report": "=1+2 is what I thought, but it drove 99 cm in 4.96 s: 20 cm/s.",
    });
    std::fs::write(dir.join("aiko.submission.json"), file.to_string()).unwrap();
    std::fs::write(dir.join("ben.py"), "stop()\n").unwrap();
    let out = temp("reports.csv");
    let run = grade_folder(&dir, &out, &[]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let text = std::fs::read_to_string(out).unwrap();
    let mut rows = csv::Reader::from_reader(text.as_bytes());
    assert_eq!(rows.headers().unwrap().iter().next_back(), Some("report answers"));
    let rows: Vec<csv::StringRecord> = rows.records().map(Result::unwrap).collect();
    assert_eq!(&rows[0][0], "aiko");
    assert_eq!(
        &rows[0][9], "'=1+2 is what I thought, but it drove 99 cm in 4.96 s: 20 cm/s.",
        "shown as text, not run"
    );
    assert_eq!(&rows[1][9], "", "a .py has no report");
}

#[test]
fn a_class_folder_is_graded_into_a_csv_with_replays_the_same_every_time() {
    let dir = temp("class");
    std::fs::create_dir_all(&dir).unwrap();
    // 30 students: waits from 1000 to 7000 ms (five reach the spot), one syntax error, one file not UTF-8.
    for i in 0..28 {
        let wait = 1000 + i * 220;
        std::fs::write(dir.join(format!("student{i:02}.py")), format!("motors(50, 50)\nwait({wait})\nstop()\n"))
            .unwrap();
    }
    std::fs::write(dir.join("student28.py"), "motors(50, 50)\nwhile True\n").unwrap();
    std::fs::write(dir.join("student29.py"), [0xff, 0xfe, 0x00]).unwrap();
    let grade_all = |csv: &str| {
        let out = temp(csv);
        let run = grade_folder(&dir, &out, &[]);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        assert!(String::from_utf8_lossy(&run.stdout).contains("29 submissions graded, 1 could not be graded"));
        std::fs::read_to_string(out).unwrap()
    };
    let first = grade_all("results-a.csv");
    assert_eq!(first, grade_all("results-b.csv"), "grades are the same every run");
    let rows: Vec<&str> = first.lines().collect();
    assert_eq!(rows.len(), 31, "a header and a row per student");
    assert!(rows[1].starts_with("student00,student00.py,first-steps#drive-forward,"), "{}", rows[1]);
    // student18 waits 4960 ms: 99.2 cm, on the spot.
    assert!(rows[19].contains(",100,yes,"), "{}", rows[19]);
    assert!(rows[29].contains("Python cannot understand this line"), "{}", rows[29]);
    assert!(rows[30].contains(",0,no,") && rows[30].contains("not a text file"), "{}", rows[30]);
    let replays = temp("results-a.replays");
    assert!(replays.join("student00-check1.replay.json").exists(), "a failed run's replay");
    let verify = arena(&["replay", "verify", replays.join("student00-check1.replay.json").to_str().unwrap()]);
    assert!(verify.status.success(), "{}", String::from_utf8_lossy(&verify.stdout));

    // In Japanese the whole sheet is Japanese: header, yes/no and the summary.
    let ja = temp("results-ja.csv");
    let run = grade_folder(&dir, &ja, &["--language", "ja"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(String::from_utf8_lossy(&run.stdout).contains("29 件の提出を採点しました、1 件は採点できませんでした"));
    let sheet = std::fs::read_to_string(ja).unwrap();
    let rows: Vec<&str> = sheet.lines().collect();
    assert!(rows[0].starts_with("生徒,ファイル,レッスン,点数,合格,"), "{}", rows[0]);
    assert!(rows[19].contains(",100,はい,") && rows[1].contains(",いいえ,"), "{}\n{}", rows[19], rows[1]);
    assert!(!rows.iter().skip(1).take(28).any(|r| r.contains("passed") || r.contains("[seed")), "{sheet}");
}

#[test]
fn grading_one_submission_prints_each_check_and_json_on_request() {
    let file = temp("mine.py");
    std::fs::write(&file, "motors(50, 50)\nwait(5000)\nstop()\nprint(light(0))\n").unwrap();
    let out = arena(&["grade", "--lesson", "first-steps#drive-forward", "--submission", file.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("80 / 100") && text.contains("✗ Use only the functions") && text.contains("light()"),
        "{text}"
    );
    assert!(text.contains("[line 4]"), "{text}");
    let out =
        arena(&["grade", "--lesson", "first-steps#drive-forward", "--submission", file.to_str().unwrap(), "--json"]);
    let grade = json(&out);
    assert_eq!(grade["score"], 80);
    assert_eq!(grade["checks"][2]["kind"], "allowed");
    let wrong = arena(&["grade", "--lesson", "first-steps#no-such", "--submission", file.to_str().unwrap()]);
    assert_eq!(wrong.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("its lessons: drive-forward"));
}

#[test]
fn lessons_are_listed_by_id_and_the_built_in_packs_check_out() {
    let out = arena(&["lessons", "list"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.lines().all(|l| l.contains('#')), "{text}");
    assert!(text.starts_with("first-steps#drive-forward"), "{text}");
    let check = arena(&["lessons", "check"]);
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
}

#[test]
fn lessons_guide_prints_a_plan_a_pack_or_a_lesson_and_names_what_there_is_when_asked_wrongly() {
    let plans = arena(&["lessons", "guide"]);
    let text = String::from_utf8_lossy(&plans.stdout).into_owned();
    assert!(
        plans.status.success() && text.contains("plan:soccer-ten-weeks") && text.contains("plan:dance-ten-weeks"),
        "{text}"
    );
    let plan = arena(&["lessons", "guide", "plan:rescue-line-ten-weeks", "--language", "ja"]);
    let text = String::from_utf8_lossy(&plan.stdout).into_owned();
    assert!(
        plan.status.success() && text.contains("# 10 週間でレスキューライン") && text.contains("## 第 10 週"),
        "{text}"
    );
    assert!(text.contains("### 評価の目安"), "the plan prints every lesson's guide");
    let lesson = arena(&["lessons", "guide", "first-steps#count-the-lines"]);
    let text = String::from_utf8_lossy(&lesson.stdout).into_owned();
    assert!(
        text.contains("## Count the lines (first-steps#count-the-lines, 25 min)") && text.contains("### Answer key"),
        "{text}"
    );
    let wrong = arena(&["lessons", "guide", "plan:chess"]);
    let err = String::from_utf8_lossy(&wrong.stderr).into_owned();
    assert!(
        !wrong.status.success() && err.contains("no course plan 'chess'") && err.contains("soccer-ten-weeks"),
        "{err}"
    );
    let wrong = arena(&["lessons", "guide", "socer"]);
    let err = String::from_utf8_lossy(&wrong.stderr).into_owned();
    assert!(!wrong.status.success() && err.contains("'socer' is not a pack") && err.contains("first-steps"), "{err}");
}
