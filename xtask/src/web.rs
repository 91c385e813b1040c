//! Building and serving the browser app: the wasm (release), its JS glue
//! (wasm-bindgen, the library at the exact version of the crate), the page's
//! npm packages and bundle (esbuild), then a static server on 127.0.0.1.

use std::io::{BufRead as _, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use anyhow::{Context, bail};

use crate::compress::Effort;
use crate::{run, step};

/// Where the built site goes.
pub fn dist_dir(root: &Path) -> PathBuf {
    root.join("web/dist")
}

/// Builds everything the page needs into `web/dist/`, its compressed copies with brotli at `effort`; returns the
/// copies still to be made smaller.
pub fn build(root: &Path, effort: Effort) -> anyhow::Result<crate::compress::Pending> {
    build_wasm()?;
    assemble(root, effort)
}

/// Compiles the page's wasm.
pub fn build_wasm() -> anyhow::Result<()> {
    crate::wasm::ensure_target("wasm32-unknown-unknown")?;
    // The `web` profile (Cargo.toml) optimises for size: this is what schools download.
    run("cargo", &["build", "--profile", "web", "-p", "arena-web", "--target", "wasm32-unknown-unknown"])
}

/// Puts the site together around the compiled wasm (its JS glue, the scripts' bundles, the offline cache, the
/// compressed copies): half a minute, no compiling.
pub fn assemble(root: &Path, effort: Effort) -> anyhow::Result<crate::compress::Pending> {
    let dist = dist_dir(root);
    let pkg = dist.join("pkg");
    std::fs::create_dir_all(&pkg)?;
    step("wasm-bindgen (library, same version as the wasm-bindgen crate)");
    let wasm = crate::target_dir(root).join("wasm32-unknown-unknown/web/arena_web.wasm");
    let mut bindgen = wasm_bindgen_cli_support::Bindgen::new();
    bindgen.input_path(&wasm).web(true)?.typescript(false).remove_name_section(true).remove_producers_section(true);
    bindgen.generate(&pkg).context("wasm-bindgen failed")?;
    npm_ci(root)?;
    let esbuild = root.join("web/node_modules/.bin/esbuild");
    // The page, the lesson grader's Web Worker (the same wasm, so the page stays responsive while it grades) and
    // the teacher's dashboard of the classroom server.
    for (entry, out) in [("main.js", "app.js"), ("grader-worker.js", "grader.js"), ("teacher.js", "teacher.js")] {
        run(
            &esbuild.to_string_lossy(),
            &[
                &root.join("web/src-js").join(entry).to_string_lossy(),
                "--bundle",
                "--format=esm",
                "--minify",
                "--log-level=warning",
                &format!("--outfile={}", dist.join(out).display()),
            ],
        )?;
    }
    for file in ["index.html", "teacher.html", "style.css"] {
        std::fs::copy(root.join("web").join(file), dist.join(file)).with_context(|| format!("copying {file}"))?;
    }
    // Blockly's icons and sounds, served locally so nothing is fetched from the internet.
    copy_dir(&root.join("web/node_modules/blockly/media"), &dist.join("blockly-media"))?;
    // The tile pictures (and their licence) for the course editor's palette and grid.
    copy_dir(&root.join("assets/tiles/cms"), &dist.join("tiles"))?;
    // The offline cache's worker and the web app manifest (installable), after every other file.
    crate::offline::write(root, &dist)?;
    crate::compress::site(&dist, &brotli_cache(root), effort)
}

/// Where the best brotli copies of big files are kept between builds.
pub fn brotli_cache(root: &Path) -> PathBuf {
    crate::target_dir(root).join("brotli-cache")
}

fn copy_dir(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to)?;
    for entry in std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let entry = entry?;
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            copy_dir(&entry.path(), &target)?;
        } else {
            std::fs::copy(entry.path(), target)?;
        }
    }
    Ok(())
}

/// `npm ci` in `web/` unless `node_modules` is newer than the lock file.
pub fn npm_ci(root: &Path) -> anyhow::Result<()> {
    let web = root.join("web");
    let lock = web.join("package-lock.json");
    let marker = web.join("node_modules/.package-lock.json");
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    if let (Some(installed), Some(locked)) = (modified(&marker), modified(&lock))
        && installed >= locked
    {
        return Ok(());
    }
    step("npm ci (web/)");
    let status = Command::new("npm")
        .args(["ci", "--no-audit", "--no-fund", "--loglevel=error"])
        .current_dir(&web)
        .status()
        .context("cannot start npm (Node.js 20 or newer with npm is needed)")?;
    if !status.success() {
        bail!("npm ci failed in web/");
    }
    Ok(())
}

/// The classroom server (`arena serve`) serving `web/dist` on 127.0.0.1 with its data in `data`: what the Quick
/// start runs, and what the browser tests talk to (so they see the real server's headers, its content-security
/// policy included).
pub struct ClassroomServer {
    child: Child,
    /// Its address, e.g. `http://127.0.0.1:8080/`.
    pub url: String,
}

impl ClassroomServer {
    /// Builds `arena` and starts `arena serve` on `addr` (port 0: a free one) with `extra` arguments.
    pub fn start(root: &Path, addr: &str, data: &Path, extra: &[&str]) -> anyhow::Result<Self> {
        run("cargo", &["build", "--release", "--quiet", "-p", "arena-cli"])?;
        let mut child = Command::new(crate::arena_bin(root))
            .args(["serve", "--addr", addr, "--site"])
            .arg(dist_dir(root))
            .arg("--data")
            .arg(data)
            .args(extra)
            .stdout(Stdio::piped())
            .spawn()
            .context("cannot start arena serve")?;
        let stdout = child.stdout.take().context("no output from arena serve")?;
        let mut lines = BufReader::new(stdout).lines();
        let url = loop {
            let Some(line) = lines.next() else { bail!("arena serve stopped before it started listening") };
            let line = line?;
            println!("{line}");
            if let Some(rest) = line.split("server on ").nth(1) {
                break rest.split(' ').next().unwrap_or_default().to_owned();
            }
        };
        std::thread::spawn(move || {
            for line in lines.map_while(Result::ok) {
                println!("{line}");
            }
        });
        Ok(Self { child, url })
    }

    /// Waits until it stops (Ctrl+C).
    pub fn wait(mut self) -> anyhow::Result<()> {
        self.child.wait()?;
        Ok(())
    }
}

impl Drop for ClassroomServer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Installs Debian's Chromium when `/usr/bin/chromium` is missing (the browser tests need it).
pub fn ensure_chromium() -> anyhow::Result<()> {
    ensure_debian_package(Path::new("/usr/bin/chromium").exists(), "chromium", "the browser tests")
}

/// Installs Debian's PostgreSQL when it is missing (the classroom server's Postgres test starts one).
pub fn ensure_postgres() -> anyhow::Result<()> {
    let installed = std::fs::read_dir("/usr/lib/postgresql")
        .is_ok_and(|versions| versions.filter_map(Result::ok).any(|v| v.path().join("bin/initdb").exists()));
    ensure_debian_package(installed, "postgresql", "the classroom server's PostgreSQL test")
}

fn ensure_debian_package(installed: bool, package: &str, for_what: &str) -> anyhow::Result<()> {
    if installed {
        return Ok(());
    }
    step(&format!("installing {package} for {for_what} (apt-get install -y {package})"));
    let update = Command::new("apt-get").args(["update", "-qq"]).status();
    if !update.is_ok_and(|s| s.success()) {
        bail!("apt-get update failed; install {package} by hand (Debian: apt-get install {package})");
    }
    run("apt-get", &["install", "-y", "-qq", package])
}

/// Builds the site, serves it on a free port and runs `node --test web/tests/` against it.
pub fn browser_tests(root: &Path, screenshot_dir: Option<&Path>) -> anyhow::Result<()> {
    run(
        "cargo",
        &["clippy", "-p", "arena-web", "--release", "--target", "wasm32-unknown-unknown", "--", "-D", "warnings"],
    )?;
    let mut env = Vec::new();
    if let Some(dir) = screenshot_dir {
        env.push(("ARENA_SCREENSHOT_DIR", dir.to_string_lossy().into_owned()));
    }
    run_node_against_site(root, Effort::Quick, "browser tests", &["--test", "--test-concurrency=1", "web/tests/"], &env)
}

/// Builds the site, serves it and runs the browser benchmark (`web/bench/page.mjs`) against it.
pub fn browser_bench(root: &Path) -> anyhow::Result<()> {
    // The download as the classroom server sends it.
    run_node_against_site(root, Effort::Best, "browser benchmark", &["web/bench/page.mjs"], &[])
}

/// Builds the site, serves it on a spare port and runs `node ARGS` with `ARENA_URL` set.
fn run_node_against_site(
    root: &Path,
    effort: Effort,
    what: &str,
    args: &[&str],
    env: &[(&str, String)],
) -> anyhow::Result<()> {
    // The tests measure no download: quick copies are enough (and bench-web asks for the best ones now).
    let _quick_copies_kept = build(root, effort)?;
    ensure_chromium()?;
    let data = crate::target_dir(root).join("browser-tests-data");
    let _ = std::fs::remove_dir_all(&data);
    // The tests load pages again and again from one address: no rate limit to speak of.
    let server = ClassroomServer::start(root, "127.0.0.1:0", &data, &["--rate", "100000"])?;
    let url = server.url.clone();
    let mut env = env.to_vec();
    env.push(("ARENA_DATA_DIR", data.to_string_lossy().into_owned()));
    // The `arena` the server runs from: the blocks test compares its Python generator with Blockly's.
    env.push(("ARENA_BIN", crate::arena_bin(root).to_string_lossy().into_owned()));
    step(&format!("{what} (node {}, Chromium headless) against {url}", args.join(" ")));
    let status = Command::new("node")
        .args(args)
        .current_dir(root)
        .env("ARENA_URL", &url)
        .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
        .status()
        .context("cannot start node")?;
    if !status.success() {
        bail!("{what} failed");
    }
    Ok(())
}
