//! The classroom server's commands: `arena serve` (the web app, the API and local grading workers), `arena worker`
//! (a grading worker, local or on another machine), `arena teacher add` and `arena backup`. Native only.

use std::io::{BufRead as _, Read as _};
use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::Context as _;
use server::{DATABASE_ENV, Limits, Location, ServeOptions, Store, WorkerOptions};

/// Where the classroom's data lives (shared by the commands).
#[derive(clap::Args, Clone)]
pub struct StoreArgs {
    /// The data directory for the embedded SQLite store (created on first start).
    #[arg(long, value_name = "DIR", default_value = "arena-data", conflicts_with = "database")]
    pub data: PathBuf,
    /// A database URL instead (`postgres://USER:PASSWORD@HOST/DB`), also read from ARENA_DATABASE_URL.
    #[arg(long, value_name = "URL", env = DATABASE_ENV, hide_env_values = true)]
    pub database: Option<String>,
}

impl StoreArgs {
    fn location(&self) -> Location {
        match &self.database {
            Some(url) => Location::Url(url.clone()),
            None => Location::DataDir(self.data.clone()),
        }
    }
}

/// Arguments of `arena serve`.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// Where to listen. `0.0.0.0:8080` lets the class's computers reach it; port 0 picks a free port.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    #[command(flatten)]
    pub store: StoreArgs,
    /// The web app's files (built by `cargo xtask serve` into web/dist). Without it only the API is served.
    #[arg(long, value_name = "DIR")]
    pub site: Option<PathBuf>,
    /// Grading worker processes to run on this machine (default: one per core; 0 when workers run elsewhere).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Requests per second each client may make.
    #[arg(long, default_value_t = 30)]
    pub rate: u32,
    /// Count clients for the rate limit by the address a reverse proxy (nginx, Caddy) appends to X-Forwarded-For:
    /// set it when the server is reachable only through that proxy (see docs/DEPLOY.md).
    #[arg(long)]
    pub behind_proxy: bool,
    /// Seconds a job stays its worker's without a renewal (renewed every third of it while grading): after a
    /// worker dies, its job goes to another this much later.
    #[arg(long, value_name = "SECS", default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=3600))]
    pub lease: u32,
    /// Open connections at once; more are closed at the door (keep it under the process's file limit).
    #[arg(long, value_name = "N", default_value_t = 768, value_parser = clap::value_parser!(u32).range(8..=100_000))]
    pub max_connections: u32,
    /// Open connections from one client address (a class behind one school address shares it); 0: no limit.
    /// Not counted with --behind-proxy.
    #[arg(long, value_name = "N", default_value_t = 256)]
    pub max_connections_per_address: u32,
    /// A connection that sends and receives nothing this long is closed (slow senders of headers included).
    #[arg(long, value_name = "SECS", default_value_t = 60, value_parser = clap::value_parser!(u32).range(1..=3600))]
    pub idle_secs: u32,
}

/// Arguments of `arena worker`.
#[derive(clap::Args)]
pub struct WorkerArgs {
    #[command(flatten)]
    pub store: StoreArgs,
    /// The worker's name in the job table (host:pid by default).
    #[arg(long)]
    pub name: Option<String>,
    /// Stop when the queue is empty instead of waiting for more jobs.
    #[arg(long)]
    pub drain: bool,
    /// Stop after this many jobs (to recycle workers from a process supervisor, or to step through a queue).
    #[arg(long, value_name = "N")]
    pub max_jobs: Option<u64>,
    /// Seconds a job stays this worker's without a renewal (see `arena serve --lease`).
    #[arg(long, value_name = "SECS", default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=3600))]
    pub lease: u32,
    /// Stop when stdin closes (how `arena serve` runs its local workers).
    #[arg(long, hide = true)]
    pub exit_with_stdin: bool,
}

/// `arena teacher …`.
#[derive(clap::Subcommand)]
pub enum TeacherCommand {
    /// Add a teacher account, or set the password of an existing one (asked for, or read from stdin).
    Add {
        /// The login name.
        name: String,
        #[command(flatten)]
        store: StoreArgs,
        /// Read the password from the first line of stdin instead of asking.
        #[arg(long)]
        password_stdin: bool,
    },
}

/// Arguments of `arena backup`.
#[derive(clap::Args)]
pub struct BackupArgs {
    /// The file to write (a complete SQLite database; it must not exist yet).
    pub out: PathBuf,
    #[command(flatten)]
    pub store: StoreArgs,
}

fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread().enable_all().build().context("cannot start the async runtime")
}

/// `arena serve`.
pub fn serve(args: ServeArgs) -> anyhow::Result<()> {
    let workers = args.workers.unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()));
    let site = match args.site {
        Some(dir) if !dir.join("index.html").is_file() => {
            anyhow::bail!(
                "--site {}: there is no index.html there (build the web app with `cargo xtask serve`)",
                dir.display()
            )
        }
        other => other,
    };
    let options = ServeOptions {
        addr: args.addr,
        location: args.store.location(),
        site,
        workers,
        worker_program: std::env::current_exe().context("cannot find the arena program to start workers with")?,
        limits: Limits::new(64 * 1024, 5, args.rate, args.rate.saturating_mul(4)).with_proxy(args.behind_proxy),
        lease_secs: args.lease,
        connections: server::connections::ConnectionLimits {
            total: args.max_connections as usize,
            per_address: (args.max_connections_per_address > 0).then_some(args.max_connections_per_address as usize),
            idle: std::time::Duration::from_secs(u64::from(args.idle_secs)),
        },
    };
    runtime()?.block_on(server::serve(options))
}

/// `arena worker`.
pub fn worker(args: WorkerArgs) -> anyhow::Result<()> {
    if args.exit_with_stdin {
        std::thread::spawn(|| {
            let mut sink = Vec::new();
            let _ = std::io::stdin().read_to_end(&mut sink);
            std::process::exit(0);
        });
    }
    let mut options = WorkerOptions {
        drain: args.drain,
        max_jobs: args.max_jobs,
        lease_ms: i64::from(args.lease) * 1000,
        ..WorkerOptions::default()
    };
    if let Some(name) = args.name {
        options.name = name;
    }
    runtime()?.block_on(async {
        let store = Store::open_at(&args.store.location()).await?;
        let done = server::run_worker(&store, &options).await?;
        if args.drain || args.max_jobs.is_some() {
            println!("{done} jobs done");
        }
        Ok(())
    })
}

/// `arena teacher`.
pub fn teacher(command: TeacherCommand) -> anyhow::Result<()> {
    let TeacherCommand::Add { name, store, password_stdin } = command;
    anyhow::ensure!(!name.trim().is_empty(), "the teacher's name is empty");
    if !password_stdin {
        eprint!("Password for {name} (it shows as you type): ");
    }
    let mut password = String::new();
    std::io::stdin().lock().read_line(&mut password).context("cannot read the password")?;
    let password = password.trim_end_matches(['\n', '\r']).to_owned();
    anyhow::ensure!(password.chars().count() >= 8, "the password needs at least 8 characters");
    let hash = server::auth::hash_password(&password)?;
    runtime()?.block_on(async {
        let store = Store::open_at(&store.location()).await?;
        let created = store.upsert_teacher(name.trim(), &hash).await?;
        println!("{} the teacher account {}", if created { "Created" } else { "Changed the password of" }, name.trim());
        Ok(())
    })
}

/// `arena backup`.
pub fn backup(args: BackupArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let store = Store::open_at(&args.store.location()).await?;
        store.backup_to(&args.out).await?;
        println!("Wrote {} (a complete copy; restore it by starting arena serve with --data on a directory holding it as arena.db)", args.out.display());
        Ok(())
    })
}
