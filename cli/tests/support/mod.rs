//! What the classroom tests and the classroom benchmark share: `arena serve` as a process on a free port, an HTTP
//! client for its API, a class with students, `arena grade` for comparison, and a PostgreSQL server of its own.

#![allow(dead_code, clippy::unwrap_used)]

use std::io::{BufRead as _, BufReader, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

pub const ARENA: &str = env!("CARGO_BIN_EXE_arena");

/// A fresh directory for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("arena-classroom-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A running `arena serve`.
pub struct Server {
    pub child: Child,
    pub url: String,
}

impl Server {
    /// Starts `arena serve` on a free port with its data in `data` and two workers.
    pub fn start(data: &Path) -> Self {
        Self::start_with(&["--workers", "2", "--data", &data.to_string_lossy()])
    }

    /// Starts `arena serve` on a free port with `args`.
    pub fn start_with(args: &[&str]) -> Self {
        // A high rate limit unless the test is about the rate limit.
        let rate: &[&str] = if args.contains(&"--rate") { &[] } else { &["--rate", "10000"] };
        let mut child = Command::new(ARENA)
            .args(["serve", "--addr", "127.0.0.1:0"])
            .args(rate)
            .args(args)
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let stdout = child.stdout.take().unwrap();
        let mut lines = BufReader::new(stdout).lines();
        let url = loop {
            let line = lines.next().expect("arena serve stopped before it said where it listens").unwrap();
            if let Some(rest) = line.split("server on ").nth(1) {
                break rest.split('/').take(3).collect::<Vec<_>>().join("/");
            }
        };
        // Keep reading its output so it never blocks on a full pipe.
        std::thread::spawn(move || for _ in lines {});
        Self { child, url }
    }

    /// Kills it at once (SIGKILL: no shutdown of any kind).
    pub fn kill(mut self) {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
    }

    pub fn call(&self, method: &str, path: &str, token: Option<&str>, body: Option<Value>) -> (u16, Value) {
        let text = body.map(|b| b.to_string());
        self.raw(method, path, token, text.as_deref(), "application/json")
    }

    pub fn raw(
        &self,
        method: &str,
        path: &str,
        token: Option<&str>,
        body: Option<&str>,
        content_type: &str,
    ) -> (u16, Value) {
        let agent: ureq::Agent = ureq::Agent::config_builder().http_status_as_error(false).build().into();
        let url = format!("{}{path}", self.url);
        let request = ureq::http::Request::builder().method(method).uri(&url);
        let request = match token {
            Some(token) => request.header("Authorization", format!("Bearer {token}")),
            None => request,
        };
        let mut response = match body {
            Some(body) => agent.run(request.header("Content-Type", content_type).body(body.to_owned()).unwrap()),
            None => agent.run(request.body(()).unwrap()),
        }
        .unwrap_or_else(|e| panic!("{method} {path}: {e}"));
        let status = response.status().as_u16();
        let text = response.body_mut().read_to_string().unwrap();
        (status, serde_json::from_str(&text).unwrap_or(Value::String(text)))
    }

    pub fn ok(&self, method: &str, path: &str, token: Option<&str>, body: Option<Value>) -> Value {
        let (status, value) = self.call(method, path, token, body);
        assert!((200..300).contains(&status), "{method} {path}: {status} {value}");
        value
    }

    /// Waits until submission `id` has a grade (or failed); its JSON.
    pub fn graded(&self, id: i64, token: &str) -> Value {
        let deadline = Instant::now() + Duration::from_secs(600);
        loop {
            let value = self.ok("GET", &format!("/api/submissions/{id}"), Some(token), None);
            if value["status"] != "queued" {
                return value;
            }
            assert!(Instant::now() < deadline, "submission {id} was not graded: {value}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Adds the teacher `name` to the store in `data`.
pub fn add_teacher(data: &Path, name: &str, password: &str) {
    add_teacher_to(&["--data", &data.to_string_lossy()], name, password);
}

/// Adds the teacher `name` to the store `store` names (`--data DIR` or `--database URL`).
pub fn add_teacher_to(store: &[&str], name: &str, password: &str) {
    let mut child = Command::new(ARENA)
        .args(["teacher", "add", name, "--password-stdin"])
        .args(store)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    writeln!(child.stdin.take().unwrap(), "{password}").unwrap();
    assert!(child.wait().unwrap().success());
}

/// A teacher's token and a new class's code.
pub fn teacher_with_class(server: &Server, name: &str, password: &str) -> (String, String) {
    let login = server.ok("POST", "/api/teachers/login", None, Some(json!({ "name": name, "password": password })));
    let token = login["token"].as_str().unwrap().to_owned();
    let class = server.ok("POST", "/api/classes", Some(&token), Some(json!({ "name": "5B robotics" })));
    (token, class["code"].as_str().unwrap().to_owned())
}

/// A new student's token.
pub fn join(server: &Server, code: &str, nickname: &str) -> String {
    let joined = server.ok("POST", &format!("/api/classes/{code}/join"), None, Some(json!({ "nickname": nickname })));
    joined["token"].as_str().unwrap().to_owned()
}

/// What `arena grade --json` says about `python` for `lesson` in `language`.
pub fn native_grade(dir: &Path, lesson: &str, python: &str, language: &str) -> Value {
    let file = dir.join(format!("native-{}.py", python.len()));
    std::fs::write(&file, python).unwrap();
    let output = Command::new(ARENA)
        .args(["grade", "--lesson", lesson, "--json", "--language", language, "--submission"])
        .arg(&file)
        .output()
        .unwrap();
    serde_json::from_slice(&output.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&output.stderr)))
}

/// A PostgreSQL server of Debian's `postgresql` package in a temporary directory, started for one test (as the
/// `postgres` user when the tests run as root: PostgreSQL refuses to run as root) and stopped when dropped.
pub struct Postgres {
    bin: PathBuf,
    dir: PathBuf,
    port: u16,
}

impl Postgres {
    /// Starts one, or None (the test is skipped) when PostgreSQL is not installed and ARENA_REQUIRE_POSTGRES is
    /// not set (`cargo xtask test` sets it, after installing the package when missing).
    pub fn start(name: &str) -> Option<Self> {
        let bin = std::fs::read_dir("/usr/lib/postgresql").ok().and_then(|versions| {
            versions.filter_map(|v| Some(v.ok()?.path().join("bin"))).filter(|b| b.join("initdb").exists()).max()
        });
        let Some(bin) = bin else {
            assert!(
                std::env::var_os("ARENA_REQUIRE_POSTGRES").is_none(),
                "PostgreSQL is not installed (apt-get install -y postgresql)"
            );
            eprintln!("skipped: PostgreSQL is not installed (apt-get install -y postgresql)");
            return None;
        };
        let dir = temp_dir(name);
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let server = Self { bin, dir, port };
        if Self::as_root() {
            assert!(Command::new("chown").args(["-R", "postgres"]).arg(&server.dir).status().unwrap().success());
        }
        let data = server.dir.join("data").to_string_lossy().into_owned();
        server.run("initdb", &["-D", &data, "-U", "arena", "--auth=trust", "--no-sync", "-E", "UTF8"]);
        let options = format!("-p {port} -c listen_addresses=127.0.0.1 -k {} -c fsync=off", server.dir.display());
        let log = server.dir.join("postgres.log").to_string_lossy().into_owned();
        server.run("pg_ctl", &["-D", &data, "-o", &options, "-l", &log, "-w", "start"]);
        Some(server)
    }

    pub fn as_root() -> bool {
        Command::new("id").arg("-u").output().is_ok_and(|o| o.stdout.starts_with(b"0\n"))
    }

    pub fn run(&self, program: &str, args: &[&str]) {
        let path = self.bin.join(program);
        let mut command = if Self::as_root() {
            let mut command = Command::new("runuser");
            command.args(["-u", "postgres", "--"]).arg(&path);
            command
        } else {
            Command::new(&path)
        };
        let output = command.args(args).current_dir(&self.dir).output().unwrap();
        assert!(output.status.success(), "{program}: {}", String::from_utf8_lossy(&output.stderr));
    }

    pub fn url(&self) -> String {
        format!("postgres://arena@127.0.0.1:{}/postgres", self.port)
    }
}

impl Drop for Postgres {
    fn drop(&mut self) {
        let data = self.dir.join("data").to_string_lossy().into_owned();
        let _ = std::panic::catch_unwind(|| self.run("pg_ctl", &["-D", &data, "-m", "immediate", "stop"]));
    }
}
