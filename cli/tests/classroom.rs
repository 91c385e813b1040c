//! The classroom server end to end over real HTTP on 127.0.0.1: `arena serve` as a process with its worker
//! processes and an SQLite store in a temporary directory. A class of 30 joins and submits at once and gets the
//! grades `arena grade` gives; the server is killed mid-grading and restarted without losing or re-grading
//! anything; nobody reads what is not theirs; bad requests get clear 4xx answers.

#![allow(clippy::unwrap_used)]

mod support;

use std::io::{BufRead as _, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use support::{ARENA, Postgres, Server, add_teacher, add_teacher_to, join, native_grade, teacher_with_class, temp_dir};

#[test]
fn a_class_of_30_joins_and_submits_at_once_and_gets_the_grades_arena_grade_gives() {
    let dir = temp_dir("class");
    add_teacher(&dir.join("data"), "ms-sato", "tea-time-42");
    let server = Server::start(&dir.join("data"));
    let (teacher, code) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    // Each student drives a different time, some with a syntax error or a function the lesson does not offer:
    // grades from 0 to 100. Every third asks for Japanese messages.
    let program = |i: usize| match i % 5 {
        0 => format!("motors(50, 50)\nwait({}\nstop()\n", 1000 * i),
        1 => format!("led(\"red\")\nmotors(50, 50)\nwait({})\nstop()\n", 4800 + 10 * i),
        _ => format!("motors(50, 50)\nwait({})\nstop()\n", 3000 + 100 * i),
    };
    let language = |i: usize| if i.is_multiple_of(3) { "ja" } else { "en" };
    // One nickname a spreadsheet would run as a formula, were it written as it is.
    let nickname = |i: usize| if i == 29 { "=1+1, or \"more\"".to_owned() } else { format!("student-{i:02}") };
    // Every fourth hands in report answers too; one of them starts like a formula.
    let report = |i: usize| match i % 4 {
        0 if i == 8 => Some("=HYPERLINK(\"x\")\nit drove 1 m".to_owned()),
        0 => Some(format!("Student {i}: the robot drove about a metre in 5 s, so 20 cm/s.")),
        _ => None,
    };
    let graded: Vec<(usize, Value)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..30)
            .map(|i| {
                let server = &server;
                let code = &code;
                scope.spawn(move || {
                    let token = join(server, code, &nickname(i));
                    let mut body =
                        json!({ "lesson": "first-steps#drive-forward", "python": program(i), "language": language(i) });
                    if let Some(report) = report(i) {
                        body["report"] = report.into();
                    }
                    let (status, submitted) = server.call("POST", "/api/submissions", Some(&token), Some(body));
                    assert_eq!(status, 202, "{submitted}");
                    (i, server.graded(submitted["id"].as_i64().unwrap(), &token))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut scores = std::collections::BTreeSet::new();
    for (i, submission) in &graded {
        assert_eq!(submission["status"], "graded", "{submission}");
        let native = native_grade(&dir, "first-steps#drive-forward", &program(*i), language(*i));
        assert_eq!(submission["grade"], native, "student {i}: the server's grade is arena grade's");
        scores.insert(native["score"].as_u64().unwrap());
    }
    assert!(scores.len() >= 3, "the programs differ, so do the grades: {scores:?}");
    assert!(scores.contains(&100));
    let health = server.ok("GET", "/api/health", None, None);
    assert_eq!(health["jobs"]["done"], 30, "{health}");
    assert_eq!(health["database"], "sqlite");
    // The teacher sees where the class is stuck: the checks most students fail, with how many.
    let class = server.ok("GET", &format!("/api/classes/{code}"), Some(&teacher), None);
    let stuck = class["problems"]["first-steps#drive-forward"].as_array().unwrap();
    let failed_end = graded.iter().filter(|(_, s)| s["grade"]["checks"][0]["passed"] == false).count();
    assert_eq!(
        (stuck[0]["kind"].as_str(), stuck[0]["failed"].as_u64(), stuck[0]["of"].as_u64()),
        (Some("end_in"), Some(failed_end as u64), Some(30)),
        "{stuck:?}"
    );
    // The grades for a spreadsheet: a row per submission, the formula-like nickname shown as text.
    let csv = server.ok("GET", &format!("/api/classes/{code}/grades.csv"), Some(&teacher), None);
    let mut rows = csv::Reader::from_reader(csv.as_str().unwrap().as_bytes());
    let header: Vec<String> = rows.headers().unwrap().iter().map(str::to_owned).collect();
    assert_eq!(header, ["submission", "student", "lesson", "submitted_ms", "status", "score", "passed", "report"]);
    let rows: Vec<csv::StringRecord> = rows.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 30);
    for (i, submission) in &graded {
        let id = submission["id"].as_i64().unwrap();
        let row = rows.iter().find(|r| r[0].parse() == Ok(id)).unwrap();
        let shown = if *i == 29 { format!("'{}", nickname(29)) } else { nickname(*i) };
        assert_eq!(&row[1], shown, "{row:?}");
        assert_eq!((&row[2], &row[4]), ("first-steps#drive-forward", "graded"));
        assert_eq!(row[5], submission["grade"]["score"].to_string());
        // The report answers, as handed in; one that looks like a formula shown as text.
        let expected = report(*i).map_or(String::new(), |r| if r.starts_with('=') { format!("'{r}") } else { r });
        assert_eq!(row[7], expected, "{row:?}");
        assert_eq!(submission["report"].as_str().map(str::to_owned), report(*i), "the submission keeps the report");
    }
    // The dashboard shows each student's newest answers for the lesson.
    let students = class["students"].as_array().unwrap();
    let with_reports = students.iter().filter(|s| s["lessons"]["first-steps#drive-forward"]["report"].is_string());
    assert_eq!(with_reports.count(), (0..30).filter(|i| report(*i).is_some()).count());
    // A report of a hundred pages is refused, with what is accepted.
    let token = join(&server, &code, "long-writer");
    let body = json!({ "lesson": "first-steps#drive-forward", "python": "stop()\n", "report": "x".repeat(40_000) });
    let (status, refused) = server.call("POST", "/api/submissions", Some(&token), Some(body));
    assert_eq!(status, 413, "{refused}");
    assert_eq!(refused["code"], "report_too_large", "{refused}");
    // `arena backup` while the server runs: a complete store another server starts from.
    let restored = dir.join("restored");
    std::fs::create_dir_all(&restored).unwrap();
    let backup = || {
        Command::new(ARENA)
            .arg("backup")
            .arg(restored.join("arena.db"))
            .arg("--data")
            .arg(dir.join("data"))
            .output()
            .unwrap()
    };
    let first = backup();
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let again = backup();
    assert!(!again.status.success() && String::from_utf8_lossy(&again.stderr).contains("exists already"));
    let copy = Server::start(&restored);
    assert_eq!(copy.ok("GET", "/api/health", None, None)["jobs"]["done"], 30);
}

/// Process ids of the `arena worker` processes the server with process id `pid` started (their worker ids are
/// `local-N-{pid}`). The id must end there: a server whose process id only starts with the same digits is another.
fn worker_pids_of(pid: u32) -> Vec<String> {
    std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(Result::ok)
        .filter(|entry| {
            let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else { return false };
            let text = String::from_utf8_lossy(&cmdline).replace('\0', " ");
            text.contains(" worker ") && (1..=2).any(|n| text.contains(&format!("local-{n}-{pid} ")))
        })
        .map(|entry| entry.file_name().to_string_lossy().into_owned())
        .collect()
}

/// How many worker processes the server with process id `pid` has running.
fn workers_of(pid: u32) -> usize {
    worker_pids_of(pid).len()
}

#[test]
fn a_server_killed_while_grading_loses_nothing_and_grades_nothing_twice() {
    let dir = temp_dir("kill");
    let data = dir.join("data");
    add_teacher(&data, "mr-ito", "pass-word-7");
    let server = Server::start(&data);
    let (teacher, code) = teacher_with_class(&server, "mr-ito", "pass-word-7");
    // Soccer lessons play several matches per grade; the second program also thinks hard every 10 ms, so its grade
    // takes seconds and the kill surely finds one being worked on.
    let goalie = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/soccer/goalie.py")).unwrap();
    let thinker = "while True:\n    x = sum(range(2000))\n    drive(0, 40, 0)\n    wait(10)\n";
    let programs = [goalie.clone(), thinker.to_owned()];
    let mut submitted = Vec::new();
    for i in 0..6 {
        let token = join(&server, &code, &format!("keeper-{i}"));
        let body = json!({ "lesson": "soccer#goalie", "python": programs[i % 2] });
        let id = server.ok("POST", "/api/submissions", Some(&token), Some(body))["id"].as_i64().unwrap();
        submitted.push((id, token, i % 2));
    }
    // Kill it once some grades are stored and some are being worked on.
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let jobs = server.ok("GET", "/api/health", None, None)["jobs"].clone();
        if jobs["done"].as_i64().unwrap() >= 1 && jobs["running"].as_i64().unwrap() >= 1 {
            break;
        }
        assert!(Instant::now() < deadline, "grading never started: {jobs}");
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = server.child.id();
    server.kill();
    // Its workers stop with it (their pipe to the server closed).
    let deadline = Instant::now() + Duration::from_secs(20);
    while workers_of(pid) > 0 {
        assert!(Instant::now() < deadline, "the workers outlived their server");
        std::thread::sleep(Duration::from_millis(50));
    }
    let server = Server::start(&data);
    for (id, token, _) in &submitted {
        let graded = server.graded(*id, token);
        assert_eq!(graded["status"], "graded", "{graded}");
    }
    let health = server.ok("GET", "/api/health", None, None);
    assert_eq!(health["jobs"]["done"], 6, "every submission graded once: {health}");
    assert!(health["jobs"]["retried"].as_i64().unwrap() >= 1, "the job cut off by the kill was done again: {health}");
    // Each student still has exactly one submission, graded as arena grade grades it.
    let class = server.ok("GET", &format!("/api/classes/{code}"), Some(&teacher), None);
    for student in class["students"].as_array().unwrap() {
        assert_eq!(student["lessons"]["soccer#goalie"]["submissions"], 1, "{student}");
    }
    let natives: Vec<Value> = programs.iter().map(|p| native_grade(&dir, "soccer#goalie", p, "en")).collect();
    for (id, token, program) in &submitted {
        let graded = server.ok("GET", &format!("/api/submissions/{id}"), Some(token), None);
        assert_eq!(graded["grade"], natives[*program]);
    }
}

/// Kills (SIGKILL) every worker process of the server with process id `pid`; how many.
fn kill_workers_of(pid: u32) -> usize {
    worker_pids_of(pid)
        .iter()
        .filter(|worker| Command::new("kill").args(["-KILL", worker]).status().is_ok_and(|s| s.success()))
        .count()
}

#[test]
fn a_job_that_brings_three_workers_down_is_failed_with_a_message_and_the_queue_goes_on() {
    let dir = temp_dir("crash");
    let data = dir.join("data");
    let server = Server::start_with(&["--workers", "2", "--lease", "1", "--data", &data.to_string_lossy()]);
    add_teacher(&data, "ms-kato", "crash-course");
    let (teacher, code) = teacher_with_class(&server, "ms-kato", "crash-course");
    let token = join(&server, &code, "tester");
    // A program that thinks hard every 10 ms, graded over several matches: seconds of work, so every worker that
    // takes it is caught in the middle (the kill comes within 100 ms).
    let python = "while True:\n    x = sum(range(20000))\n    drive(0, 40, 0)\n    wait(10)\n";
    let body = json!({ "lesson": "soccer#goalie", "python": python });
    let id = server.ok("POST", "/api/submissions", Some(&token), Some(body))["id"].as_i64().unwrap();
    // Every worker that takes the job dies (as if the program brought the interpreter down), until it is given up.
    let deadline = Instant::now() + Duration::from_secs(120);
    let pid = server.child.id();
    let failed = loop {
        kill_workers_of(pid);
        let now = server.ok("GET", &format!("/api/submissions/{id}"), Some(&token), None);
        if now["status"] != "queued" {
            break now;
        }
        assert!(Instant::now() < deadline, "the job was never given up: {now}");
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(failed["status"], "failed", "{failed}");
    let message = failed["error"].as_str().unwrap();
    assert!(message.contains("stopped 3 times") && message.contains("hand it in again"), "{message}");
    // … and in a form the page says in the student's language.
    assert_eq!((&failed["error_code"], &failed["error_params"]), (&json!("grader_stopped"), &json!({ "attempts": 3 })));
    // The server started its workers again, and the next submission is graded as usual.
    let body = json!({ "lesson": "first-steps#drive-forward", "python": "motors(50, 50)\nwait(5000)\nstop()\n" });
    let next = server.ok("POST", "/api/submissions", Some(&token), Some(body))["id"].as_i64().unwrap();
    assert_eq!(server.graded(next, &token)["status"], "graded");
    let health = server.ok("GET", "/api/health", None, None);
    assert_eq!((health["jobs"]["failed"].as_i64(), health["jobs"]["done"].as_i64()), (Some(1), Some(1)), "{health}");
    // A match that brings three workers down counts 0–0 with the reason, and the competition still finishes. (A
    // full 20-minute match takes a worker far longer than the 20 ms between kills.)
    for nickname in ["waiter-a", "waiter-b"] {
        let token = join(&server, &code, nickname);
        let body = json!({ "lesson": "soccer#beat-level1", "python": "while True:\n    wait(100)\n" });
        let id = server.ok("POST", "/api/submissions", Some(&token), Some(body))["id"].as_i64().unwrap();
        assert_eq!(server.graded(id, &token)["status"], "graded");
    }
    let cup = json!({ "class": code, "name": "Crash cup", "lesson": "soccer#beat-level1" });
    let (status, created) = server.call("POST", "/api/competitions", Some(&teacher), Some(cup));
    assert_eq!(status, 202, "{created}");
    let path = format!("/api/competitions/{}", created["id"]);
    let deadline = Instant::now() + Duration::from_secs(180);
    let done = loop {
        kill_workers_of(pid);
        let now = server.ok("GET", &path, Some(&teacher), None);
        if now["finished"] == true {
            break now;
        }
        assert!(Instant::now() < deadline, "the competition never finished: {now}");
        std::thread::sleep(Duration::from_millis(20));
    };
    for m in done["matches"].as_array().unwrap() {
        assert_eq!((m["status"].as_str(), m["yellow_score"].as_u64()), (Some("failed"), Some(0)), "{m}");
        assert!(m["error"].as_str().unwrap().contains("counts 0–0") && m["replay"].is_null(), "{m}");
        assert_eq!((&m["error_code"], &m["error_params"]), (&json!("match_stopped"), &json!({ "attempts": 3 })));
    }
    let table = done["standings"].as_array().unwrap();
    assert!(table.iter().all(|row| row["drawn"] == 2 && row["points"] == 2), "{table:?}");
}

/// Every operation of the OpenAPI document: `(method, path template, access)`.
fn operations() -> Vec<(String, String, String)> {
    let doc: Value = serde_json::from_str(include_str!("../../server/openapi.json")).unwrap();
    let mut list = Vec::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, operation) in item.as_object().unwrap().iter().filter(|(m, _)| *m != "parameters") {
            list.push((method.to_uppercase(), path.clone(), operation["x-access"].as_str().unwrap().to_owned()));
        }
    }
    list
}

/// The example lesson pack a teacher publishes to a class.
fn class_pack() -> Value {
    serde_json::from_str(include_str!("../../examples/lesson-pack/class-extras.json")).unwrap()
}

/// A body that passes validation for `path` in class `code`, so that only who calls decides the answer.
fn valid_body(path: &str, code: &str) -> Option<Value> {
    Some(match path {
        "/api/competitions" => {
            json!({ "class": code, "name": "Cup", "lesson": "first-steps#drive-forward", "scenario": "rescue-first-line" })
        }
        "/api/teachers/login" => json!({ "name": "nobody", "password": "x" }),
        "/api/classes" => json!({ "name": "Another class" }),
        "/api/classes/{code}/join" => json!({ "nickname": format!("visitor-{}", std::process::id()) }),
        "/api/classes/{code}/login" => json!({ "nickname": "nobody", "pin": "000000" }),
        "/api/submissions" => json!({ "lesson": "first-steps#drive-forward", "python": "stop()\n" }),
        "/api/classes/{code}/packs" => class_pack(),
        _ => return None,
    })
}

#[test]
fn nobody_reads_what_is_not_theirs_on_any_endpoint() {
    let dir = temp_dir("roles");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    add_teacher(&data, "mr-ito", "pass-word-7");
    let server = Server::start(&data);
    let (sato, code) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    let (ito, itos_class) = teacher_with_class(&server, "mr-ito", "pass-word-7");
    let aiko = join(&server, &code, "aiko");
    let ren = join(&server, &code, "ren");
    let kenji = join(&server, &itos_class, "kenji");
    let body = json!({ "lesson": "first-steps#drive-forward", "python": "motors(50, 50)\nwait(5000)\nstop()\n" });
    let aikos = server.ok("POST", "/api/submissions", Some(&aiko), Some(body))["id"].as_i64().unwrap();
    let aiko_id = server.ok("GET", "/api/me", Some(&aiko), None)["id"].as_i64().unwrap();
    // The page awaits the grade on the submission's event stream (an EventSource: the token in the URL): it ends
    // with the graded submission, without its program.
    let stream =
        ureq::get(format!("{}/api/submissions/{aikos}/events?access_token={aiko}", server.url)).call().unwrap();
    let text = stream.into_body().read_to_string().unwrap();
    let done = text
        .split("event: done\ndata: ")
        .nth(1)
        .and_then(|rest| rest.lines().next())
        .unwrap_or_else(|| panic!("{text}"));
    let done: Value = serde_json::from_str(done).unwrap();
    assert_eq!(
        (&done["id"], &done["status"], &done["python"]),
        (&json!(aikos), &json!("graded"), &Value::Null),
        "{done}"
    );
    assert_eq!(done, {
        let mut shown = server.graded(aikos, &aiko);
        shown.as_object_mut().unwrap().remove("python");
        shown
    });
    // A competition of the class (a one-entry trial), played to the end.
    server.graded(aikos, &aiko);
    let trial = json!({ "class": code, "name": "Trial", "lesson": "first-steps#drive-forward", "scenario": "rescue-first-line", "duration_secs": 10 });
    let (status, created) = server.call("POST", "/api/competitions", Some(&sato), Some(trial));
    assert_eq!(status, 202, "{created}");
    let competition = created["id"].as_i64().unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while server.ok("GET", &format!("/api/competitions/{competition}"), Some(&sato), None)["finished"] != true {
        assert!(Instant::now() < deadline, "the trial did not finish");
        std::thread::sleep(Duration::from_millis(100));
    }
    let concrete = |path: &str| {
        let id = if path.contains("students") {
            aiko_id
        } else if path.starts_with("/api/competitions/") {
            competition
        } else {
            aikos
        };
        path.replace("{code}", &code)
            .replace("{id}", &id.to_string())
            .replace("{fixture}", "run-01")
            .replace("{pack}", "class-extras")
    };
    let ops = operations();
    assert!(ops.len() >= 20, "{ops:?}");
    for (method, path, access) in &ops {
        let url = concrete(path);
        let call = |token: Option<&str>| server.call(method, &url, token, valid_body(path, &code)).0;
        if access != "public" {
            assert_eq!(call(None), 401, "{method} {path} without logging in");
        }
        match access.as_str() {
            "teacher" => {
                assert_eq!(call(Some(&ren)), 403, "{method} {path} as a student");
                if path.contains("{code}") {
                    assert_eq!(call(Some(&ito)), 403, "{method} {path} as another class's teacher");
                }
            }
            "student" => assert_eq!(call(Some(&sato)), 403, "{method} {path} as a teacher"),
            // The class's own: its students and its teacher, nobody else.
            "class" => {
                assert_eq!(call(Some(&ren)), 200, "{method} {path}: a student of the class");
                assert_eq!(call(Some(&sato)), 200, "{method} {path}: its teacher");
                assert_eq!(call(Some(&kenji)), 403, "{method} {path}: a student of another class");
                assert_eq!(call(Some(&ito)), 403, "{method} {path}: another class's teacher");
            }
            // A competition is the class's: its students and its teacher see it, nobody else.
            "any" if path.starts_with("/api/competitions/") => {
                assert_eq!(call(Some(&ren)), 200, "{method} {path}: a student of the class");
                assert_eq!(call(Some(&sato)), 200, "{method} {path}: its teacher");
                assert_eq!(call(Some(&kenji)), 404, "{method} {path}: a student of another class");
                assert_eq!(call(Some(&ito)), 404, "{method} {path}: another class's teacher");
            }
            "any" if path.contains("{id}") => {
                assert_eq!(call(Some(&ren)), 404, "{method} {path}: another student's submission");
                assert_eq!(call(Some(&ito)), 404, "{method} {path}: a submission of another teacher's class");
                assert_eq!(call(Some(&aiko)), 200, "{method} {path}: her own");
                assert_eq!(call(Some(&sato)), 200, "{method} {path}: her teacher");
            }
            _ => {}
        }
    }
    // A student's list holds only her own work.
    let mine = server.ok("GET", "/api/submissions", Some(&ren), None);
    assert_eq!(mine["submissions"].as_array().unwrap().len(), 0);
    // The cookie session needs the CSRF token for a change; with it, the change goes through.
    let login =
        server.ok("POST", "/api/teachers/login", None, Some(json!({ "name": "ms-sato", "password": "tea-time-42" })));
    let cookie = format!("arena_session={}", login["token"].as_str().unwrap());
    let agent: ureq::Agent = ureq::Agent::config_builder().http_status_as_error(false).build().into();
    let post = |csrf: Option<&str>| {
        let request = agent.post(format!("{}/api/classes", server.url)).header("Cookie", &cookie);
        let request = match csrf {
            Some(csrf) => request.header("X-CSRF-Token", csrf),
            None => request,
        };
        request.send_json(json!({ "name": "Cookie class" })).unwrap().status().as_u16()
    };
    assert_eq!(post(None), 403, "a change with the cookie and no CSRF token");
    assert_eq!(post(Some("guess")), 403);
    assert_eq!(post(login["csrf"].as_str()), 200);
    assert_eq!(
        server.call("POST", "/api/teachers/login", None, Some(json!({ "name": "ms-sato", "password": "wrong" }))).0,
        401
    );
}

#[test]
fn oversized_and_malformed_requests_get_clear_errors() {
    let dir = temp_dir("bad");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    let server = Server::start(&data);
    let (_, code) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    let student = join(&server, &code, "aiko");
    // The refusals a student meets carry a code and its values, so the page can say them in the student's language.
    let (status, wrong_code) = server.call("POST", "/api/classes/QQQQQQ/join", None, Some(json!({ "nickname": "x" })));
    assert_eq!(
        (status, &wrong_code["code"], &wrong_code["params"]["code"]),
        (404, &json!("class_not_found"), &json!("QQQQQQ"))
    );
    let (status, taken) =
        server.call("POST", &format!("/api/classes/{code}/join"), None, Some(json!({ "nickname": "aiko" })));
    assert_eq!((status, &taken["code"], &taken["params"]["nickname"]), (409, &json!("nickname_taken"), &json!("aiko")));
    let submit = |body: &str| server.raw("POST", "/api/submissions", Some(&student), Some(body), "application/json");
    let message = |answer: &(u16, Value)| answer.1["error"].as_str().unwrap_or_default().to_owned();
    let broken = submit("{\"lesson\": \"first-steps#drive-forward\", \"python\": ");
    assert_eq!(broken.0, 400, "{broken:?}");
    assert!(message(&broken).contains("line 1"), "{broken:?}");
    let wrong_type = submit("{\"lesson\": \"first-steps#drive-forward\", \"python\": 42}");
    assert_eq!(wrong_type.0, 422);
    assert!(message(&wrong_type).contains("python"), "{wrong_type:?}");
    let unknown = submit("{\"lesson\": \"first-steps#drive-forward\", \"python\": \"\", \"colour\": 1}");
    assert!(unknown.0 == 422 && message(&unknown).contains("colour"), "{unknown:?}");
    let no_lesson = server.call(
        "POST",
        "/api/submissions",
        Some(&student),
        Some(json!({ "lesson": "first-steps#fly", "python": "" })),
    );
    assert_eq!((no_lesson.0, no_lesson.1["field"].as_str()), (422, Some("lesson")), "{no_lesson:?}");
    assert!(message(&no_lesson).contains("fly"));
    let huge = json!({ "lesson": "first-steps#drive-forward", "python": "# x\n".repeat(30_000) });
    let too_big = server.call("POST", "/api/submissions", Some(&student), Some(huge));
    assert_eq!(too_big.0, 413, "{too_big:?}");
    assert!(message(&too_big).contains("KiB"));
    // Far over the request limit: the server answers 413 without reading it all (and may close the connection
    // while the client still sends, which the client sees as a broken pipe).
    let enormous = format!("{{\"lesson\": \"x\", \"python\": \"{}\"}}", "a".repeat(2_000_000));
    let agent: ureq::Agent = ureq::Agent::config_builder().http_status_as_error(false).build().into();
    let answer = agent
        .post(format!("{}/api/submissions", server.url))
        .header("Authorization", format!("Bearer {student}"))
        .header("Content-Type", "application/json")
        .send(&enormous);
    match answer {
        Ok(response) => assert_eq!(response.status().as_u16(), 413),
        Err(ureq::Error::Io(e)) => assert_eq!(e.kind(), std::io::ErrorKind::BrokenPipe, "{e}"),
        Err(e) => panic!("{e}"),
    }
    let not_json = server.raw("POST", "/api/submissions", Some(&student), Some("lesson=x"), "text/plain");
    assert_eq!(not_json.0, 415, "{not_json:?}");
    assert!(message(&not_json).contains("application/json"), "{not_json:?}");
    let empty_name = server.call("POST", &format!("/api/classes/{code}/join"), None, Some(json!({ "nickname": "  " })));
    assert_eq!((empty_name.0, empty_name.1["field"].as_str()), (422, Some("nickname")));
    let taken = server.call("POST", &format!("/api/classes/{code}/join"), None, Some(json!({ "nickname": "aiko" })));
    assert_eq!(taken.0, 409);
    assert!(message(&taken).contains("PIN"), "{taken:?}");
    let no_class = server.call("POST", "/api/classes/NOSUCH/join", None, Some(json!({ "nickname": "ren" })));
    assert_eq!(no_class.0, 404);
    assert_eq!(server.call("GET", "/api/nothing-here", None, None).0, 404);
    // Five waiting submissions at most: the sixth is refused until grades come.
    let statuses: Vec<u16> = (0..12)
        .map(|_| {
            server
                .call(
                    "POST",
                    "/api/submissions",
                    Some(&student),
                    Some(json!({ "lesson": "soccer#goalie", "python": "stop()\n" })),
                )
                .0
        })
        .collect();
    assert!(statuses.contains(&429), "{statuses:?}");
}

#[test]
fn with_postgres_two_workers_on_their_own_share_the_queue() {
    let Some(postgres) = Postgres::start("postgres") else { return };
    let url = postgres.url();
    add_teacher_to(&["--database", &url], "ms-sato", "tea-time-42");
    // The server runs no workers of its own: two `arena worker` processes (as on two other machines) do the work.
    let server = Server::start_with(&["--workers", "0", "--database", &url]);
    assert_eq!(server.ok("GET", "/api/health", None, None)["database"], "postgres");
    let (teacher, code) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    let program = |i: usize| format!("motors(50, 50)\nwait({})\nstop()\n", 3000 + 250 * (i % 12));
    let submitted: Vec<(i64, String, usize)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..30)
            .map(|i| {
                let (server, code) = (&server, &code);
                scope.spawn(move || {
                    let token = join(server, code, &format!("student-{i:02}"));
                    let body = json!({ "lesson": "first-steps#drive-forward", "python": program(i) });
                    (server.ok("POST", "/api/submissions", Some(&token), Some(body))["id"].as_i64().unwrap(), token, i)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let workers: Vec<_> = ["north", "south"]
        .iter()
        .map(|name| {
            Command::new(ARENA)
                .args(["worker", "--drain", "--name", name])
                .env("ARENA_DATABASE_URL", &url)
                .stdout(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let done: Vec<u64> = workers
        .into_iter()
        .map(|worker| {
            let output = worker.wait_with_output().unwrap();
            assert!(output.status.success());
            let text = String::from_utf8_lossy(&output.stdout).into_owned();
            text.split_whitespace().next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("{text}"))
        })
        .collect();
    assert_eq!(done.iter().sum::<u64>(), 30, "each job taken once: {done:?}");
    assert!(done.iter().all(|&n| n > 0), "both workers took jobs from the queue: {done:?}");
    let dir = temp_dir("postgres-native");
    let mut natives = std::collections::BTreeMap::new();
    for (id, token, i) in &submitted {
        let graded = server.graded(*id, token);
        let native = natives
            .entry(i % 12)
            .or_insert_with(|| native_grade(&dir, "first-steps#drive-forward", &program(*i), "en"));
        assert_eq!(&graded["grade"], native, "student {i}");
    }
    let class = server.ok("GET", &format!("/api/classes/{code}"), Some(&teacher), None);
    assert_eq!(class["students"].as_array().unwrap().len(), 30);
    assert_eq!(server.ok("GET", "/api/health", None, None)["jobs"]["done"], 30);
}

/// Runs `arena worker` on the store in `data` with `args` (`--drain`, `--max-jobs N`) until it stops.
fn run_worker(data: &std::path::Path, args: &[&str]) {
    let status = Command::new(ARENA).args(["worker", "--data"]).arg(data).args(args).output().unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
}

#[test]
fn a_class_competition_is_played_by_the_workers_and_its_standings_arrive_live() {
    let dir = temp_dir("cup");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    // No workers of its own: the test runs them one job at a time, so every match's standings event is seen.
    let server = Server::start_with(&["--workers", "0", "--data", &data.to_string_lossy()]);
    let worker = |args: &[&str]| run_worker(&data, args);
    let (teacher, code) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    let example = |name: &str| {
        std::fs::read_to_string(format!("{}/../examples/soccer/{name}.py", env!("CARGO_MANIFEST_DIR"))).unwrap()
    };
    let programs = [
        ("aiko", example("striker")),
        ("ren", example("chaser")),
        ("kenji", "while True:\n    wait(100)\n".to_owned()),
    ];
    for (nickname, python) in &programs {
        let token = join(&server, &code, nickname);
        let id = server.ok(
            "POST",
            "/api/submissions",
            Some(&token),
            Some(json!({ "lesson": "soccer#beat-level1", "python": python })),
        )["id"]
            .as_i64()
            .unwrap();
        worker(&["--drain"]);
        server.graded(id, &token);
    }
    let cup =
        json!({ "class": code, "name": "Friday cup", "lesson": "soccer#beat-level1", "seeds": 1, "duration_secs": 60 });
    let (status, created) = server.call("POST", "/api/competitions", Some(&teacher), Some(cup));
    assert_eq!(status, 202, "{created}");
    assert_eq!(
        (created["kind"].as_str(), created["entries"].as_u64(), created["matches"].as_u64()),
        (Some("soccer"), Some(3), Some(6))
    );
    let id = created["id"].as_i64().unwrap();
    // The projector's live stream: a standings event at once and after every match, until the last.
    let events =
        ureq::get(format!("{}/api/competitions/{id}/events?access_token={teacher}", server.url)).call().unwrap();
    assert!(events.headers()["content-type"].to_str().unwrap().starts_with("text/event-stream"));
    let mut lines = BufReader::new(events.into_body().into_reader()).lines();
    let mut next_event = || -> Value {
        loop {
            let line = lines.next().expect("the stream ended early").unwrap();
            if let Some(data) = line.strip_prefix("data: ") {
                return serde_json::from_str(data).unwrap();
            }
        }
    };
    let mut standings = vec![next_event()];
    for played in 1..=6 {
        worker(&["--max-jobs", "1"]);
        let event = next_event();
        assert_eq!(event["progress"]["played"], played, "an event after each match");
        standings.push(event);
    }
    let rest: Vec<String> = lines.map(Result::unwrap).collect();
    assert!(!rest.iter().any(|line| line.starts_with("data: ")), "the stream ends with the last match: {rest:?}");
    let progress: Vec<u64> = standings.iter().map(|s| s["progress"]["played"].as_u64().unwrap()).collect();
    assert_eq!(progress, [0, 1, 2, 3, 4, 5, 6]);
    let last = standings.last().unwrap();
    assert_eq!((last["finished"].as_bool(), last["progress"]["played"].as_u64()), (Some(true), Some(6)));
    let table = last["standings"].as_array().unwrap();
    assert_eq!(table.len(), 3);
    assert!(table.iter().all(|row| row["played"] == 4), "everyone played everyone twice: {table:?}");
    assert_eq!(table[2]["team"], "kenji", "the robot that only waits comes last: {table:?}");
    // Each match is what `arena run` gives for the same seed and duration, and its replay verifies.
    let matches = last["matches"].as_array().unwrap();
    let first = &matches[0];
    let file = |name: &str| {
        let path = dir.join(format!("{name}.py"));
        std::fs::write(&path, &programs.iter().find(|(n, _)| *n == name).unwrap().1).unwrap();
        path.to_string_lossy().into_owned()
    };
    let (yellow, blue) = (file(first["yellow"].as_str().unwrap()), file(first["blue"].as_str().unwrap()));
    let seed = first["seed"].to_string();
    let native = Command::new(ARENA)
        .args(["run", "soccer-1v1", "--seed", &seed, "--duration", "60", "--json"])
        .args(["--program", &format!("yellow1={yellow}"), "--program", &format!("blue1={blue}")])
        .output()
        .unwrap();
    let native: Value = serde_json::from_slice(&native.stdout).unwrap();
    assert_eq!(
        (first["yellow_score"].as_u64(), first["blue_score"].as_u64()),
        (native["score"]["yellow"].as_u64(), native["score"]["blue"].as_u64())
    );
    let replay = server.ok("GET", first["replay"].as_str().unwrap(), Some(&teacher), None);
    let replay_file = dir.join("match.replay.json");
    std::fs::write(&replay_file, replay.to_string()).unwrap();
    let verified = Command::new(ARENA).args(["replay", "verify"]).arg(&replay_file).output().unwrap();
    assert!(verified.status.success(), "{}", String::from_utf8_lossy(&verified.stdout));
    let list = server.ok("GET", &format!("/api/classes/{code}/competitions"), Some(&teacher), None);
    assert_eq!(list["competitions"][0]["progress"]["played"], 6);
}

/// Starts competition `body` and follows its live stream to the end; the last standings.
fn play_to_the_end(server: &Server, teacher: &str, body: Value) -> Value {
    let (status, created) = server.call("POST", "/api/competitions", Some(teacher), Some(body));
    assert_eq!(status, 202, "{created}");
    let id = created["id"].as_i64().unwrap();
    let events =
        ureq::get(format!("{}/api/competitions/{id}/events?access_token={teacher}", server.url)).call().unwrap();
    let mut last = Value::Null;
    for line in BufReader::new(events.into_body().into_reader()).lines() {
        if let Some(data) = line.unwrap().strip_prefix("data: ") {
            last = serde_json::from_str(data).unwrap();
        }
    }
    assert_eq!(last["finished"], true, "{last}");
    last
}

#[test]
fn a_knockout_plays_round_after_round_and_friendship_games_mix_the_class() {
    let dir = temp_dir("ko-friendship");
    let data = dir.join("data");
    add_teacher(&data, "mr-ito", "bracket-time");
    let server = Server::start(&data);
    let (teacher, code) = teacher_with_class(&server, "mr-ito", "bracket-time");
    let example = |name: &str| {
        std::fs::read_to_string(format!("{}/../examples/soccer/{name}.py", env!("CARGO_MANIFEST_DIR"))).unwrap()
    };
    let programs = [
        ("aiko", example("striker")),
        ("ren", example("chaser")),
        ("mai", example("level2")),
        ("yuki", example("level1")),
        ("kenji", "while True:\n    wait(100)\n".to_owned()),
    ];
    for (nickname, python) in &programs {
        let token = join(&server, &code, nickname);
        let body = json!({ "lesson": "soccer#beat-level1", "python": python });
        let id = server.ok("POST", "/api/submissions", Some(&token), Some(body))["id"].as_i64().unwrap();
        server.graded(id, &token);
    }

    // A knockout of five: three byes in the quarter-finals, then semi-finals and the final, queued as they come.
    let cup = json!({ "class": code, "name": "Knockout cup", "lesson": "soccer#beat-level1", "format": "knockout",
                      "duration_secs": 30 });
    let done = play_to_the_end(&server, &teacher, cup);
    let rounds = done["bracket"].as_array().unwrap();
    let names: Vec<&str> = rounds.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["quarter-final", "semi-final", "final"]);
    let byes = rounds[0]["ties"].as_array().unwrap().iter().filter(|t| t["decided_by"] == "bye").count();
    assert_eq!(byes, 3);
    let played: Vec<&Value> = done["matches"].as_array().unwrap().iter().collect();
    assert!(played.iter().all(|m| m["status"] == "played" && m["replay"].is_string()));
    for tie in rounds.iter().flat_map(|r| r["ties"].as_array().unwrap()) {
        // Each tie's winner is the side with more goals over its matches (or the higher seed when level).
        let (home, away) = (tie["home"].as_str().unwrap(), tie["away"].as_str());
        let Some(away) = away else { continue };
        let goals = |team: &str| -> u64 {
            tie["matches"]
                .as_array()
                .unwrap()
                .iter()
                .map(|id| played.iter().find(|m| &m["fixture"] == id).unwrap())
                .map(|m| if m["yellow"] == team { m["yellow_score"].as_u64() } else { m["blue_score"].as_u64() })
                .map(Option::unwrap)
                .sum()
        };
        let expected = match goals(home).cmp(&goals(away)) {
            std::cmp::Ordering::Less => away,
            _ => home,
        };
        assert_eq!(tie["winner"], expected, "{tie}");
    }
    assert_eq!(done["champion"], rounds[2]["ties"][0]["winner"]);
    assert_ne!(done["champion"], "kenji", "the robot that only waits does not win the cup");
    assert_eq!(done["progress"]["played"], done["progress"]["total"]);

    // Friendship games: two rounds; five students make a match of three (and a house robot) and one of two.
    let friendly = json!({ "class": code, "name": "Friendship games", "lesson": "soccer#beat-level1",
                           "format": "friendship", "seeds": 2, "duration_secs": 30 });
    let done = play_to_the_end(&server, &teacher, friendly);
    let matches = done["matches"].as_array().unwrap();
    assert_eq!(matches.len(), 4);
    assert!(matches.iter().all(|m| m["yellow"].as_str().unwrap().contains(" & ")));
    let table = done["standings"].as_array().unwrap();
    assert_eq!(table.len(), 5);
    assert!(table.iter().all(|row| row["played"] == 2), "everyone plays once a round: {table:?}");
    // A match is what `arena run soccer-friendship` gives with the same four robots.
    let with_house = matches.iter().find(|m| m["blue"].as_str().unwrap().contains("house robot")).unwrap();
    let program = |name: &str| -> String {
        if name == "house robot" {
            return "bot:level2".to_owned();
        }
        let path = dir.join(format!("{name}.py"));
        std::fs::write(&path, &programs.iter().find(|(n, _)| *n == name).unwrap().1).unwrap();
        path.to_string_lossy().into_owned()
    };
    let side =
        |m: &Value, colour: &str| -> Vec<String> { m[colour].as_str().unwrap().split(" & ").map(program).collect() };
    let (yellow, blue) = (side(with_house, "yellow"), side(with_house, "blue"));
    let native = Command::new(ARENA)
        .args(["run", "soccer-friendship", "--seed", &with_house["seed"].to_string(), "--duration", "30", "--json"])
        .args(["--program", &format!("yellow1={}", yellow[0]), "--program", &format!("yellow2={}", yellow[1])])
        .args(["--program", &format!("blue1={}", blue[0]), "--program", &format!("blue2={}", blue[1])])
        .output()
        .unwrap();
    let native: Value = serde_json::from_slice(&native.stdout).unwrap();
    assert_eq!(
        (with_house["yellow_score"].as_u64(), with_house["blue_score"].as_u64()),
        (native["score"]["yellow"].as_u64(), native["score"]["blue"].as_u64())
    );

    // Formats are checked.
    let bad = json!({ "class": code, "name": "x", "lesson": "soccer#beat-level1", "format": "swiss" });
    let (status, error) = server.call("POST", "/api/competitions", Some(&teacher), Some(bad));
    assert_eq!(status, 422);
    assert!(error["error"].as_str().unwrap().contains("round-robin, knockout or friendship"), "{error}");
    let one_a_side = json!({ "class": code, "name": "x", "lesson": "soccer#beat-level1", "format": "friendship",
                             "scenario": "soccer-1v1" });
    let (status, error) = server.call("POST", "/api/competitions", Some(&teacher), Some(one_a_side));
    assert_eq!(status, 422);
    assert!(error["error"].as_str().unwrap().contains("two robots a side"), "{error}");
}

#[test]
fn a_teacher_publishes_a_lesson_pack_of_their_own_and_only_that_class_hands_it_in() {
    let dir = temp_dir("packs");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    // The test grades with `arena worker --drain`, so a hand-in can wait while its pack is taken off.
    let server = Server::start_with(&["--workers", "0", "--data", &data.to_string_lossy()]);
    let (teacher, code) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    let (_, other_class) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    let aiko = join(&server, &code, "aiko");
    let kenji = join(&server, &other_class, "kenji");
    let packs = format!("/api/classes/{code}/packs");
    // A pack with mistakes: every problem is named with where it is.
    let mut broken = class_pack();
    broken["lessons"][0]["checks"][0]["wieght"] = json!(3);
    let (status, error) = server.call("PUT", &packs, Some(&teacher), Some(broken));
    assert_eq!(status, 422);
    let message = error["error"].as_str().unwrap();
    assert!(message.contains("lessons[0].checks[0]") && message.contains("wieght"), "{message}");
    let mut builtin_id = class_pack();
    builtin_id["id"] = json!("first-steps");
    let (status, error) = server.call("PUT", &packs, Some(&teacher), Some(builtin_id));
    assert_eq!(status, 422);
    assert!(error["error"].as_str().unwrap().contains("built-in pack"), "{error}");
    // Published: the class sees it, another class does not.
    let published = server.ok("PUT", &packs, Some(&teacher), Some(class_pack()));
    assert_eq!((published["id"].as_str(), published["lessons"].as_u64()), (Some("class-extras"), Some(1)));
    assert_eq!(server.ok("PUT", &packs, Some(&teacher), Some(class_pack()))["replaced"], true);
    let seen = server.ok("GET", &packs, Some(&aiko), None);
    assert_eq!(seen["packs"][0], class_pack());
    // Its lessons are handed in and graded as `arena grade --pack` grades them.
    let lesson = "class-extras#drive-to-the-far-spot";
    let solution = "motors(50, 50)\nwait(7000)\nstop()\n";
    let body = json!({ "lesson": lesson, "python": solution });
    let id = server.ok("POST", "/api/submissions", Some(&aiko), Some(body.clone()))["id"].as_i64().unwrap();
    run_worker(&data, &["--drain"]);
    let graded = server.graded(id, &aiko);
    let file = dir.join("far-spot.py");
    std::fs::write(&file, solution).unwrap();
    let pack_file = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/lesson-pack/class-extras.json");
    let native = Command::new(ARENA)
        .args(["grade", "--pack", pack_file, "--lesson", lesson, "--json", "--submission"])
        .arg(&file)
        .output()
        .unwrap();
    let native: Value = serde_json::from_slice(&native.stdout).unwrap();
    assert_eq!(graded["grade"], native, "{graded}");
    assert_eq!(graded["grade"]["passed"], true);
    let (status, error) = server.call("POST", "/api/submissions", Some(&kenji), Some(body.clone()));
    assert_eq!(status, 422, "another class has no such lesson: {error}");
    // Taken off again: the grade stays, new hand-ins are refused, and one still waiting says why it is not graded
    // (with a code the page translates).
    let waiting = server.ok("POST", "/api/submissions", Some(&aiko), Some(body.clone()))["id"].as_i64().unwrap();
    server.ok("DELETE", &format!("{packs}/class-extras"), Some(&teacher), None);
    assert!(server.ok("GET", &packs, Some(&aiko), None)["packs"].as_array().unwrap().is_empty());
    assert_eq!(server.call("POST", "/api/submissions", Some(&aiko), Some(body)).0, 422);
    assert_eq!(server.ok("GET", &format!("/api/submissions/{id}"), Some(&aiko), None)["status"], "graded");
    run_worker(&data, &["--drain"]);
    let failed = server.graded(waiting, &aiko);
    assert_eq!(failed["status"], "failed", "{failed}");
    assert_eq!(
        (&failed["error_code"], &failed["error_params"]),
        (&json!("no_such_lesson"), &json!({ "lesson": lesson }))
    );
}
