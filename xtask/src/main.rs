//! Project automation. `cargo xtask <task>`:
//!
//! - `serve` — build the browser app and run the classroom server (`arena serve`) with it on 127.0.0.1 (the Quick start).
//! - `demo`  — build the `arena` CLI and run the line follower on `line-oval` headlessly.
//! - `test`  — everything CI checks: formatting, clippy, all tests, native-vs-wasm determinism, browser tests.
//! - `bench` — `arena bench` in release mode, the classroom server's load benchmark and the native frame-cost
//!   benchmark of the browser app.
//! - `bench-web` — the browser benchmark in headless Chromium (download size, frame CPU, in-page runs).
//! - `bless-hashes` — rewrite `tests/wasm/golden.json` after an intended change of results.
//! - `vendor-patch` — write `vendor/monty.patch`, the vendored interpreter's difference from the published crates.
//! - `schemas` — regenerate `assets/schema/*.schema.json` and `lessons/schema/lesson-pack.schema.json`.
//! - `screenshot` — the browser tests, keeping `docs/screenshot.png`.

#![forbid(unsafe_code)]

mod compress;
mod offline;
mod vendor;
mod wasm;
mod web;

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, bail};

fn main() -> anyhow::Result<()> {
    started();
    let task = std::env::args().nth(1).unwrap_or_default();
    let root = repo_root();
    std::env::set_current_dir(&root).context("cannot enter the repository root")?;
    match task.as_str() {
        "demo" => demo(&root),
        "serve" => serve(&root),
        "test" => test(&root),
        "bench" => bench(),
        "bench-web" => web::browser_bench(&root),
        "bless-hashes" => bless_hashes(),
        "schemas" => schemas(&root),
        "vendor-patch" => vendor::write_patch(&root),
        "vendor-check" => vendor::check(&root),
        "screenshot" => web::browser_tests(&root, Some(&root.join("docs"))),
        _ => {
            eprintln!(
                "usage: cargo xtask <task>\n\n  serve         build the browser app and serve it on http://127.0.0.1:8080/\n  demo          build and run the headless line-follower demo\n  test          run every check CI runs\n  bench         measure simulation speed and the browser app's frame cost (native)\n  bench-web     measure the browser app in headless Chromium (size, start-up, frame CPU, run speed)\n  bless-hashes  rewrite the golden state hashes after an intended change\n  schemas       regenerate assets/schema/*.schema.json from the Rust types\n  vendor-patch  write vendor/monty.patch from the vendored interpreter (after changing vendor/)\n  vendor-check  check that vendor/ is the published monty plus vendor/monty.patch\n  screenshot    run the browser tests and keep the main-screen screenshot in docs/"
            );
            if task.is_empty() || task == "help" || task == "--help" { Ok(()) } else { bail!("unknown task '{task}'") }
        }
    }
}

/// The workspace root (the parent of this crate's folder).
fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Where cargo puts what it builds: `CARGO_TARGET_DIR` when set (relative to the repository root, as cargo reads
/// it from here), else `target/`.
pub fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) if !dir.is_empty() => root.join(dir),
        _ => root.join("target"),
    }
}

/// The `arena` CLI that `cargo build --release -p arena-cli` writes.
pub fn arena_bin(root: &Path) -> PathBuf {
    target_dir(root).join("release/arena")
}

/// Runs a command, failing with its name if it fails.
pub fn run(program: &str, args: &[&str]) -> anyhow::Result<()> {
    step(&format!("{program} {}", args.join(" ")));
    let status = Command::new(program).args(args).status().with_context(|| format!("cannot start {program}"))?;
    if !status.success() {
        bail!("`{program} {}` failed ({status})", args.join(" "));
    }
    Ok(())
}

/// Prints a step heading, with the time since the task started (to see where a slow build spends it).
pub fn step(text: &str) {
    let elapsed = started().elapsed().as_secs();
    println!("\n==> [{:02}:{:02}] {text}", elapsed / 60, elapsed % 60);
}

/// When this task started.
fn started() -> std::time::Instant {
    static STARTED: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    *STARTED.get_or_init(std::time::Instant::now)
}

fn bench() -> anyhow::Result<()> {
    run("cargo", &["run", "--release", "--quiet", "-p", "arena-cli", "--", "bench"])?;
    // The classroom server under a class's load, and grading throughput with 1 and 2 workers on PostgreSQL.
    run("cargo", &["bench", "--quiet", "-p", "arena-cli", "--bench", "classroom"])?;
    run("cargo", &["bench", "--quiet", "-p", "arena-web"])
}

fn serve(root: &Path) -> anyhow::Result<()> {
    // One build after the other, not side by side: both use every core, and on 2 cores running them together was
    // slower than the two in turn (docs/PERFORMANCE.md). The site is put together (no compiling) while the server
    // builds.
    web::build_wasm()?;
    step("cargo build --release -p arena-cli (the classroom server; the site is put together meanwhile)");
    let mut server_build = Command::new("cargo")
        .args(["build", "--release", "--quiet", "-p", "arena-cli"])
        .spawn()
        .context("cannot start cargo")?;
    // Quick brotli copies of the wasm first (seconds, not the minutes its best copy takes on 2 cores: that comes
    // once the server runs, below, and is kept for the next build).
    let page = web::assemble(root, compress::Effort::Quick);
    let server_built = server_build.wait().context("waiting for the server's build")?;
    let pending = page?;
    if !server_built.success() {
        bail!("building the classroom server (`cargo build --release -p arena-cli`) failed");
    }
    let port = std::env::var("PORT").ok().and_then(|p| p.parse::<u16>().ok()).unwrap_or(8080);
    // The classroom server with the app: its data (classes, submissions) in arena-data/ at the repository root.
    let server = web::ClassroomServer::start(root, &format!("127.0.0.1:{port}"), &root.join("arena-data"), &[])?;
    println!("\nJunior Arena is ready: open {} in a browser (Ctrl+C stops the server).", server.url);
    let cache = web::brotli_cache(root);
    std::thread::spawn(move || match compress::upgrade(pending, &cache) {
        Ok(0) => {}
        Ok(_) => step("the best-compressed copies are in place (a smaller download from now on)"),
        Err(error) => eprintln!("warning: the best-compressed copies were not made ({error:#}); the quick ones stay"),
    });
    server.wait()
}

fn demo(root: &Path) -> anyhow::Result<()> {
    run("cargo", &["build", "--release", "--quiet", "-p", "arena-cli"])?;
    let arena = arena_bin(root);
    let out = root.join("out");
    std::fs::create_dir_all(&out)?;
    let replay = out.join("line-oval.replay.json");
    let svg = out.join("line-oval.svg");
    let arena = arena.to_string_lossy().into_owned();
    run(
        &arena,
        &[
            "run",
            "line-oval",
            "--program",
            "robot=examples/line_follower.py",
            "--replay",
            &replay.to_string_lossy(),
            "--svg",
            &svg.to_string_lossy(),
        ],
    )?;
    run(&arena, &["replay", "verify", &replay.to_string_lossy()])?;
    println!(
        "\nThe robot's path is drawn in {} (open it in a browser).\nTry your own program: {} run line-oval --program robot=my_program.py",
        svg.display(),
        arena
    );
    Ok(())
}

fn test(root: &Path) -> anyhow::Result<()> {
    run("cargo", &["fmt", "--all", "--check"])?;
    vendor::check(root)?;
    run("cargo", &["clippy", "--workspace", "--all-targets", "--release", "--", "-D", "warnings"])?;
    // The classroom server is also tested against a real PostgreSQL server the test starts.
    web::ensure_postgres()?;
    step("cargo test --workspace --release (ARENA_REQUIRE_POSTGRES=1)");
    let status = Command::new("cargo")
        .args(["test", "--workspace", "--release"])
        .env("ARENA_REQUIRE_POSTGRES", "1")
        .status()
        .context("cannot run cargo test")?;
    if !status.success() {
        bail!("cargo test failed");
    }
    // Every lesson pack: translated, solutions passing, starters failing.
    run("cargo", &["run", "--release", "--quiet", "-p", "arena-cli", "--", "lessons", "check"])?;
    cms_differential(root)?;
    wasm::determinism(root)?;
    web::browser_tests(root, None)?;
    println!("\nAll checks passed.");
    Ok(())
}

/// The official Rescue CMS's own scorer and path finder (vendored under `tests/cms-official/`) against
/// `arena course score` and `arena course export` on generated maps and records.
fn cms_differential(root: &Path) -> anyhow::Result<()> {
    step("node --test tests/cms-official/ (the official CMS's scorer against arena course score)");
    let status = Command::new("node")
        .args(["--test", "tests/cms-official/"])
        .current_dir(root)
        .env("ARENA_BIN", arena_bin(root))
        .status()
        .context("cannot run node")?;
    if !status.success() {
        bail!("the CMS differential test failed");
    }
    Ok(())
}

fn schemas(root: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(root.join("assets/schema"))?;
    for (format, file) in [
        ("scenario", "assets/schema/scenario.schema.json"),
        ("kit", "assets/schema/robot-kit.schema.json"),
        ("course", "assets/schema/course.schema.json"),
        ("song", "assets/schema/song.schema.json"),
        ("lesson-pack", "lessons/schema/lesson-pack.schema.json"),
        ("course-plan", "lessons/schema/course-plan.schema.json"),
    ] {
        step(&format!("arena schema {format} > {file}"));
        let output = Command::new("cargo")
            .args(["run", "--release", "--quiet", "-p", "arena-cli", "--", "schema", format])
            .output()?;
        if !output.status.success() {
            bail!("arena schema {format} failed: {}", String::from_utf8_lossy(&output.stderr));
        }
        std::fs::write(root.join(file), output.stdout)?;
    }
    Ok(())
}

fn bless_hashes() -> anyhow::Result<()> {
    step("ARENA_BLESS=1 cargo test -p arena-sim-core --test golden_hashes");
    let status = Command::new("cargo")
        .args(["test", "--release", "-p", "arena-sim-core", "--test", "golden_hashes"])
        .env("ARENA_BLESS", "1")
        .status()?;
    if !status.success() {
        bail!("blessing failed");
    }
    println!("tests/wasm/golden.json rewritten; review `git diff` and say why in the commit.");
    Ok(())
}
