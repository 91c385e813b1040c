//! `arena serve`: opens the store (creating it and a first teacher account on first start), starts the local
//! worker processes and keeps them running, and serves the API and the web app until Ctrl+C.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;

use anyhow::Context as _;
use tokio::process::Command;

use crate::api::{AppState, router};
use crate::auth::{hash_password, random_code};
use crate::limits::Limits;
use crate::store::{Dialect, Location, Store};

/// The environment variable a worker process reads its database URL from (kept off the command line, where
/// other users of the machine could read a password).
pub const DATABASE_ENV: &str = "ARENA_DATABASE_URL";

/// How `arena serve` runs.
#[derive(Clone)]
pub struct ServeOptions {
    /// Where to listen (port 0: any free port; the address is printed).
    pub addr: SocketAddr,
    /// Where the data lives.
    pub location: Location,
    /// The web app's files (`web/dist`), if served.
    pub site: Option<PathBuf>,
    /// How many local worker processes to run.
    pub workers: usize,
    /// The program to start workers with (`arena` itself).
    pub worker_program: PathBuf,
    /// Sizes and rates.
    pub limits: Limits,
    /// Seconds a job stays its worker's without a renewal.
    pub lease_secs: u32,
    /// Open connections at once and per address, and the idle timeout.
    pub connections: crate::connections::ConnectionLimits,
}

/// Runs the server until Ctrl+C.
pub async fn serve(options: ServeOptions) -> anyhow::Result<()> {
    let url = options.location.url()?;
    let store = Store::open(&url).await?;
    first_teacher(&store).await?;
    if store.dialect() == Dialect::Sqlite {
        let requeued = store.requeue_running().await?;
        if requeued > 0 {
            println!("{requeued} submissions were being graded when the server stopped: they are graded again now.");
        }
    }
    let listener = tokio::net::TcpListener::bind(options.addr)
        .await
        .with_context(|| format!("cannot listen on {} (is another server running there?)", options.addr))?;
    let addr = listener.local_addr()?;
    let mut workers = Vec::new();
    for index in 0..options.workers {
        let (program, url) = (options.worker_program.clone(), url.clone());
        workers.push(tokio::spawn(keep_worker_running(program, url, index + 1, options.lease_secs)));
    }
    let where_data = match &options.location {
        Location::DataDir(dir) => format!("data in {}", dir.display()),
        Location::Url(url) => format!("data in {}", crate::store::redact(url)),
    };
    println!(
        "Junior Arena classroom server on http://{addr}/ ({}, {where_data}, {} grading workers). Ctrl+C stops it.",
        store.dialect().name(),
        options.workers
    );
    if options.site.is_none() {
        println!("(no web app: only the API at http://{addr}/api/ — pass --site web/dist to serve the page)");
    }
    let state = AppState { store, limits: options.limits.clone() };
    let app = router(state, options.site.clone());
    // Within the connection limits: behind a proxy every connection comes from it, so only the total counts.
    let mut connections = options.connections;
    if options.limits.behind_proxy {
        connections.per_address = None;
    }
    let listener = crate::connections::GuardedListener::new(listener, connections);
    axum::serve(listener, app.into_make_service_with_connect_info::<crate::connections::ClientAddr>())
        .with_graceful_shutdown(async {
            let _ = tokio::signal::ctrl_c().await;
        })
        .await?;
    for worker in workers {
        worker.abort();
    }
    Ok(())
}

/// On first start (no teacher yet) creates the account `teacher` with a random password, shown once here.
async fn first_teacher(store: &Store) -> anyhow::Result<()> {
    if store.teacher_count().await? > 0 {
        return Ok(());
    }
    let password = random_code(10);
    let hash = tokio::task::spawn_blocking(move || hash_password(&password).map(|hash| (hash, password))).await??;
    store.upsert_teacher("teacher", &hash.0).await?;
    println!(
        "First start: created the teacher account `teacher` with the password {} — write it down; change it with `arena teacher add teacher`.",
        hash.1
    );
    Ok(())
}

/// Runs worker `index` as a child process and starts it again whenever it stops. Its stdin is a pipe this task
/// holds: when the server goes away (even killed), the pipe closes and the worker stops.
async fn keep_worker_running(program: PathBuf, url: String, index: usize, lease_secs: u32) {
    let name = format!("local-{index}-{}", std::process::id());
    loop {
        let child = Command::new(&program)
            .args(["worker", "--name", &name, "--lease", &lease_secs.to_string(), "--exit-with-stdin"])
            .env(DATABASE_ENV, &url)
            .stdin(Stdio::piped())
            .kill_on_drop(true)
            .spawn();
        match child {
            Ok(mut child) => {
                // Held, not dropped: `wait` would close it (and the worker would stop).
                let _stdin = child.stdin.take();
                let status = child.wait().await;
                eprintln!(
                    "grading worker {index} stopped ({}); starting it again",
                    status.map_or_else(|e| e.to_string(), |s| s.to_string())
                );
            }
            Err(e) => eprintln!("cannot start grading worker {index} ({}): {e}", program.display()),
        }
        tokio::time::sleep(Duration::from_secs(1)).await;
    }
}
