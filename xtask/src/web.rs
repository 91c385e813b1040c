//! Building and serving the browser app: the wasm (release), its JS glue
//! (wasm-bindgen, the library at the exact version of the crate), the page's
//! npm packages and bundle (esbuild), then a static server on 127.0.0.1.

use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, bail};

use crate::{run, step};

/// Where the built site goes.
pub fn dist_dir(root: &Path) -> PathBuf {
    root.join("web/dist")
}

/// The binaryen release whose `wasm-opt` `serve --optimize` uses (Debian's binaryen 108 breaks the module).
const BINARYEN_VERSION: &str = "132.0.0";

/// Builds everything the page needs into `web/dist/`; `optimize` also runs `wasm-opt` (takes minutes).
pub fn build(root: &Path, optimize: bool) -> anyhow::Result<()> {
    crate::wasm::ensure_target("wasm32-unknown-unknown")?;
    // The `web` profile (Cargo.toml) optimises for size: this is what schools download.
    run("cargo", &["build", "--profile", "web", "-p", "arena-web", "--target", "wasm32-unknown-unknown"])?;
    let dist = dist_dir(root);
    let pkg = dist.join("pkg");
    std::fs::create_dir_all(&pkg)?;
    step("wasm-bindgen (library, same version as the wasm-bindgen crate)");
    let wasm = root.join("target/wasm32-unknown-unknown/web/arena_web.wasm");
    let mut bindgen = wasm_bindgen_cli_support::Bindgen::new();
    bindgen.input_path(&wasm).web(true)?.typescript(false).remove_name_section(true).remove_producers_section(true);
    bindgen.generate(&pkg).context("wasm-bindgen failed")?;
    if optimize {
        let module = pkg.join("arena_web_bg.wasm").to_string_lossy().into_owned();
        let package = format!("--package=binaryen@{BINARYEN_VERSION}");
        run(
            "npm",
            &[
                "exec",
                "--yes",
                &package,
                "--",
                "wasm-opt",
                "-Os",
                "--enable-bulk-memory",
                "--enable-nontrapping-float-to-int",
                "--enable-sign-ext",
                "--enable-mutable-globals",
                &module,
                "-o",
                &module,
            ],
        )?;
    }
    npm_ci(root)?;
    let esbuild = root.join("web/node_modules/.bin/esbuild");
    // The page, and the lesson grader's Web Worker (the same wasm, so the page stays responsive while it grades).
    for (entry, out) in [("main.js", "app.js"), ("grader-worker.js", "grader.js")] {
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
    for file in ["index.html", "style.css"] {
        std::fs::copy(root.join("web").join(file), dist.join(file)).with_context(|| format!("copying {file}"))?;
    }
    // Blockly's icons and sounds, served locally so nothing is fetched from the internet.
    copy_dir(&root.join("web/node_modules/blockly/media"), &dist.join("blockly-media"))?;
    // The tile pictures (and their licence) for the course editor's palette and grid.
    copy_dir(&root.join("assets/tiles/cms"), &dist.join("tiles"))?;
    precompress(&dist)?;
    Ok(())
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

/// Writes `NAME.br` (brotli) and `NAME.gz` next to every compressible file so the server
/// can send it compressed; files whose compressed copies are newer are skipped (brotli at
/// its best setting takes about half a minute for the wasm).
fn precompress(dir: &Path) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            precompress(&path)?;
            continue;
        }
        let compressible =
            matches!(path.extension().and_then(|e| e.to_str()), Some("wasm" | "js" | "css" | "html" | "json"));
        if !compressible {
            continue;
        }
        let (gz, br) = (with_suffix(&path, ".gz"), with_suffix(&path, ".br"));
        if is_newer(&gz, &path) && is_newer(&br, &path) {
            continue;
        }
        let mut data = Vec::new();
        std::fs::File::open(&path)?.read_to_end(&mut data)?;
        let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
        encoder.write_all(&data)?;
        std::fs::write(&gz, encoder.finish()?)?;
        if data.len() > 1_000_000 {
            step(&format!("brotli-compressing {} ({:.1} MB)", path.display(), data.len() as f64 / 1e6));
        }
        let params = brotli::enc::BrotliEncoderParams {
            quality: 11,
            lgwin: 24,
            size_hint: data.len(),
            ..brotli::enc::BrotliEncoderParams::default()
        };
        let mut compressed = Vec::new();
        brotli::BrotliCompress(&mut data.as_slice(), &mut compressed, &params)
            .with_context(|| format!("brotli-compressing {}", path.display()))?;
        std::fs::write(&br, compressed)?;
    }
    Ok(())
}

fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// Whether `derived` exists and was written after `source` changed.
fn is_newer(derived: &Path, source: &Path) -> bool {
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    matches!((modified(derived), modified(source)), (Some(d), Some(s)) if d >= s)
}

fn mime(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("wasm") => "application/wasm",
        Some("json") => "application/json",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("mp3") => "audio/mpeg",
        Some("ogg") => "audio/ogg",
        Some("wav") => "audio/wav",
        Some("cur") => "image/x-icon",
        _ => "application/octet-stream",
    }
}

/// A static server for `dir` on 127.0.0.1, trying ports from `first_port` up.
pub struct DevServer {
    server: tiny_http::Server,
    dir: PathBuf,
}

impl DevServer {
    /// Binds the first free port from `first_port`.
    pub fn bind(dir: PathBuf, first_port: u16) -> anyhow::Result<Self> {
        for port in first_port..first_port.saturating_add(20) {
            if let Ok(server) = tiny_http::Server::http(("127.0.0.1", port)) {
                return Ok(Self { server, dir });
            }
        }
        bail!("no free port between {first_port} and {}", first_port.saturating_add(19))
    }

    /// The URL it serves.
    pub fn url(&self) -> String {
        match self.server.server_addr().to_ip() {
            Some(addr) => format!("http://{addr}/"),
            None => "http://127.0.0.1/".to_owned(),
        }
    }

    /// Serves requests until the process ends.
    pub fn serve_forever(&self) {
        for request in self.server.incoming_requests() {
            self.respond(request);
        }
    }

    fn respond(&self, request: tiny_http::Request) {
        let url_path = request.url().split('?').next().unwrap_or("/").to_owned();
        let relative = url_path.trim_start_matches('/');
        let relative = if relative.is_empty() { "index.html" } else { relative };
        let safe = !relative.split('/').any(|part| part == ".." || part.is_empty());
        let path = self.dir.join(relative);
        if !safe || !path.is_file() {
            let _ = request.respond(tiny_http::Response::from_string("not found").with_status_code(404));
            return;
        }
        let accepted = request
            .headers()
            .iter()
            .filter(|h| h.field.equiv("Accept-Encoding"))
            .map(|h| h.value.as_str().to_owned())
            .collect::<Vec<_>>()
            .join(",");
        let accepts = |coding: &str| accepted.split(',').any(|c| c.split(';').next().map(str::trim) == Some(coding));
        // Brotli where the browser takes it (Chromium does on 127.0.0.1), else gzip, else plain.
        let (file, encoding) = [("br", ".br"), ("gzip", ".gz")]
            .into_iter()
            .map(|(coding, suffix)| (coding, with_suffix(&path, suffix)))
            .find(|(coding, file)| accepts(coding) && file.is_file())
            .map_or((path.clone(), None), |(coding, file)| (file, Some(coding)));
        let Ok(body) = std::fs::read(&file) else {
            let _ = request.respond(tiny_http::Response::from_string("cannot read file").with_status_code(500));
            return;
        };
        let mut response = tiny_http::Response::from_data(body);
        let mut headers =
            vec![("Content-Type", mime(&path)), ("Cache-Control", "no-cache"), ("Vary", "Accept-Encoding")];
        if let Some(coding) = encoding {
            headers.push(("Content-Encoding", coding));
        }
        for (name, value) in headers {
            if let Ok(header) = tiny_http::Header::from_bytes(name.as_bytes(), value.as_bytes()) {
                response.add_header(header);
            }
        }
        let _ = request.respond(response);
    }
}

/// Installs Debian's Chromium when `/usr/bin/chromium` is missing (the browser tests need it).
pub fn ensure_chromium() -> anyhow::Result<()> {
    if Path::new("/usr/bin/chromium").exists() {
        return Ok(());
    }
    step("installing Chromium for the browser tests (apt-get install -y chromium)");
    let update = Command::new("apt-get").args(["update", "-qq"]).status();
    if !update.is_ok_and(|s| s.success()) {
        bail!("apt-get update failed; install Chromium by hand (Debian: apt-get install chromium)");
    }
    run("apt-get", &["install", "-y", "-qq", "chromium"])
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
    run_node_against_site(root, "browser tests", &["--test", "--test-concurrency=1", "web/tests/"], &env)
}

/// Builds the site, serves it and runs the browser benchmark (`web/bench/page.mjs`) against it.
pub fn browser_bench(root: &Path) -> anyhow::Result<()> {
    run_node_against_site(root, "browser benchmark", &["web/bench/page.mjs"], &[])
}

/// Builds the site, serves it on a spare port and runs `node ARGS` with `ARENA_URL` set.
fn run_node_against_site(root: &Path, what: &str, args: &[&str], env: &[(&str, String)]) -> anyhow::Result<()> {
    build(root, false)?;
    ensure_chromium()?;
    let server = DevServer::bind(dist_dir(root), 18_080)?;
    let url = server.url();
    std::thread::spawn(move || server.serve_forever());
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
