//! The classroom server under a class's load (a benchmark, not a test; loopback only, bounded): 30 students join
//! and hand in within 10 seconds — a third each a First steps square, a Rescue Line proportional follower and a
//! Soccer goalie (three matches), the lessons' own solutions — and poll until graded, on SQLite with the server's two local
//! workers. Prints the time until every grade is stored and the API's latency percentiles. Then, on a PostgreSQL
//! server of its own (when installed), the grading throughput of one and of two `arena worker` processes.
//!
//! `cargo bench -p arena-cli --bench classroom`; the figures go into docs/PERFORMANCE.md.

#![allow(clippy::unwrap_used)]

#[path = "../tests/support/mod.rs"]
mod support;

use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::json;
use support::{ARENA, Postgres, Server, add_teacher, add_teacher_to, join, teacher_with_class, temp_dir};

const LESSONS: [&str; 3] = ["first-steps#square-dance", "rescue-line#proportional", "soccer#goalie"];

/// The reference solution of lesson `id`.
fn solution(id: &str) -> String {
    let (_, lesson) = lessons::find(lessons::builtin_packs(), id).unwrap();
    lesson.solution.python.clone()
}

/// The `q` quantile (0–1) of sorted `values`.
fn quantile(values: &[Duration], q: f64) -> Duration {
    values[((values.len() - 1) as f64 * q).round() as usize]
}

/// The class's load on a server started with `rate` (`None`: no rate limit to speak of; `Some("30")`: the
/// default, every student behind the one loopback address as a class behind one school address).
fn class_load(rate: Option<&str>) {
    let dir = temp_dir("bench-class");
    add_teacher(&dir.join("data"), "bench", "bench-pass-1");
    let data = dir.join("data").to_string_lossy().into_owned();
    let mut args = vec!["--workers", "2", "--data", &data];
    if let Some(rate) = rate {
        args.extend(["--rate", rate]);
    }
    let server = Server::start_with(&args);
    let refused = std::sync::atomic::AtomicUsize::new(0);
    let (_, code) = teacher_with_class(&server, "bench", "bench-pass-1");
    let latencies = Mutex::new(Vec::new());
    let timed = |method: &str, path: &str, token: Option<&str>, body: Option<serde_json::Value>| {
        let start = Instant::now();
        let mut answer = server.call(method, path, token, body.clone());
        // Refused by the rate limit: counted, and asked again a moment later as the page does.
        while answer.0 == 429 {
            refused.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            std::thread::sleep(Duration::from_millis(500));
            answer = server.call(method, path, token, body.clone());
        }
        latencies.lock().unwrap().push(start.elapsed());
        answer
    };
    let start = Instant::now();
    let last_graded = Mutex::new(Duration::ZERO);
    std::thread::scope(|scope| {
        for i in 0..30 {
            let (timed, code, start, last_graded) = (&timed, &code, &start, &last_graded);
            scope.spawn(move || {
                // Hand-ins spread evenly over 10 seconds.
                std::thread::sleep(Duration::from_millis(i * 10_000 / 30));
                let (_, joined) = timed(
                    "POST",
                    &format!("/api/classes/{code}/join"),
                    None,
                    Some(json!({ "nickname": format!("s{i}") })),
                );
                let token = joined["token"].as_str().unwrap().to_owned();
                let lesson = LESSONS[i as usize % 3];
                let body = json!({ "lesson": lesson, "python": solution(lesson) });
                let (status, submitted) = timed("POST", "/api/submissions", Some(&token), Some(body));
                assert_eq!(status, 202, "{submitted}");
                let id = submitted["id"].as_i64().unwrap();
                loop {
                    std::thread::sleep(Duration::from_millis(250));
                    let (_, state) = timed("GET", &format!("/api/submissions/{id}"), Some(&token), None);
                    if state["status"] != "queued" {
                        assert_eq!(state["status"], "graded");
                        let mut last = last_graded.lock().unwrap();
                        *last = (*last).max(start.elapsed());
                        break;
                    }
                }
            });
        }
    });
    let mut latencies = latencies.into_inner().unwrap();
    latencies.sort();
    let last = last_graded.into_inner().unwrap();
    match rate {
        None => println!("SQLite, arena serve with 2 local workers, 30 students handing in over 10 s:"),
        Some(rate) => println!("The same behind one shared address, --rate {rate} (the default):"),
    }
    println!(
        "  every grade stored {:.1} s after the first hand-in ({:.1} s after the last)",
        last.as_secs_f64(),
        last.as_secs_f64() - 9.67
    );
    println!(
        "  {} API requests: p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        latencies.len(),
        quantile(&latencies, 0.5).as_secs_f64() * 1000.0,
        quantile(&latencies, 0.99).as_secs_f64() * 1000.0,
        latencies.last().unwrap().as_secs_f64() * 1000.0
    );
    println!("  {} requests refused by the rate limit", refused.into_inner());
}

/// Queues `count` hand-ins (the three lessons in turn) through `server`.
fn queue(server: &Server, code: &str, round: usize, count: usize) {
    for i in 0..count {
        let token = join(server, code, &format!("r{round}-{i}"));
        let lesson = LESSONS[i % 3];
        server.ok(
            "POST",
            "/api/submissions",
            Some(&token),
            Some(json!({ "lesson": lesson, "python": solution(lesson) })),
        );
    }
}

fn postgres_throughput() {
    let Some(postgres) = Postgres::start("bench-postgres") else {
        println!("PostgreSQL is not installed: no throughput figures (apt-get install -y postgresql)");
        return;
    };
    let url = postgres.url();
    add_teacher_to(&["--database", &url], "bench", "bench-pass-1");
    let server = Server::start_with(&["--workers", "0", "--database", &url]);
    let (_, code) = teacher_with_class(&server, "bench", "bench-pass-1");
    const JOBS: usize = 120;
    println!("PostgreSQL, {JOBS} queued hand-ins (the three lessons in turn), arena worker --drain processes:");
    let mut single = 0.0;
    for (round, workers) in [1usize, 2].into_iter().enumerate() {
        queue(&server, &code, round, JOBS);
        let start = Instant::now();
        let children: Vec<_> = (0..workers)
            .map(|_| {
                Command::new(ARENA)
                    .args(["worker", "--drain"])
                    .env("ARENA_DATABASE_URL", &url)
                    .stdout(Stdio::null())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for mut child in children {
            assert!(child.wait().unwrap().success());
        }
        let secs = start.elapsed().as_secs_f64();
        let per_minute = JOBS as f64 / secs * 60.0;
        if workers == 1 {
            single = per_minute;
        }
        println!(
            "  {workers} worker(s): {secs:.1} s, {per_minute:.0} grades a minute ({:.2}× one worker)",
            per_minute / single
        );
    }
}

fn main() {
    // `cargo bench` passes --bench; a filter or --list has nothing to pick from here.
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    class_load(None);
    class_load(Some("30"));
    postgres_throughput();
}
