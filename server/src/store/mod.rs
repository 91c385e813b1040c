//! The store: every table of the classroom in SQLite (the embedded default: one file in the data directory, WAL
//! mode) or PostgreSQL, through one query layer (sqlx's `Any` driver; the SQL is written so both accept it, and the
//! one place they differ — taking a job — asks [`Dialect`]). Migrations are versioned in `server/migrations/`.

pub(crate) mod accounts;
mod competitions;
mod jobs;
mod migrations;
mod packs;
mod submissions;

use std::path::Path;
use std::time::Duration;

use anyhow::Context as _;
use sqlx::any::{AnyPoolOptions, install_default_drivers};
use sqlx::{AnyPool, Executor as _};

pub use accounts::{ClassRow, StudentRow, TeacherRow};
pub use competitions::{CompetitionRow, EntryRow, MatchRow, NewMatch};
pub use jobs::{ClaimedJob, JobCounts, JobFailure, JobKind};
pub use submissions::{GradeRow, HandedIn, SubmissionError, SubmissionRow, SubmissionStatus};

/// Which database the store talks to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dialect {
    /// An SQLite file (one writer at a time, so taking a job needs no row locks).
    Sqlite,
    /// A PostgreSQL server (workers on several machines take jobs with `FOR UPDATE SKIP LOCKED`).
    Postgres,
}

impl Dialect {
    /// The name `/api/health` reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sqlite => "sqlite",
            Self::Postgres => "postgres",
        }
    }
}

/// Where the data lives: `--data DIR` or `--database URL`.
#[derive(Clone, Debug)]
pub enum Location {
    /// `DIR/arena.db`, created on first start.
    DataDir(std::path::PathBuf),
    /// `postgres://…` or `sqlite://…`.
    Url(String),
}

impl Location {
    /// The connection URL (a data directory is created when missing).
    pub fn url(&self) -> anyhow::Result<String> {
        match self {
            Self::DataDir(dir) => {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("cannot create the data directory {}", dir.display()))?;
                Ok(format!("sqlite://{}?mode=rwc", dir.join("arena.db").display()))
            }
            Self::Url(url) => Ok(url.clone()),
        }
    }
}

/// The classroom's data.
#[derive(Clone, Debug)]
pub struct Store {
    pool: AnyPool,
    dialect: Dialect,
}

impl Store {
    /// Connects to `url` (`sqlite://FILE?mode=rwc` or `postgres://…`) and brings its tables up to date.
    pub async fn open(url: &str) -> anyhow::Result<Self> {
        install_default_drivers();
        let dialect = if url.starts_with("sqlite:") {
            Dialect::Sqlite
        } else if url.starts_with("postgres:") || url.starts_with("postgresql:") {
            Dialect::Postgres
        } else {
            anyhow::bail!("--database {url}: use a postgres://… or sqlite://… URL (or --data DIR for SQLite)");
        };
        let pool = AnyPoolOptions::new()
            .max_connections(if dialect == Dialect::Sqlite { 4 } else { 8 })
            .acquire_timeout(Duration::from_secs(30))
            .after_connect(move |connection, _| {
                Box::pin(async move {
                    if dialect == Dialect::Sqlite {
                        // Several processes (the server and its workers) share the file: wait for the writer.
                        connection.execute("PRAGMA busy_timeout = 15000").await?;
                        connection.execute("PRAGMA foreign_keys = ON").await?;
                        connection.execute("PRAGMA synchronous = NORMAL").await?;
                    }
                    Ok(())
                })
            })
            .connect(url)
            .await
            .with_context(|| format!("cannot open the database {}", redact(url)))?;
        if dialect == Dialect::Sqlite {
            pool.execute("PRAGMA journal_mode = WAL").await.context("cannot switch the SQLite file to WAL mode")?;
        }
        migrations::migrator(dialect)?.run(&pool).await.context("cannot bring the database tables up to date")?;
        Ok(Self { pool, dialect })
    }

    /// Opens the store at `location`.
    pub async fn open_at(location: &Location) -> anyhow::Result<Self> {
        Self::open(&location.url()?).await
    }

    /// The database in use.
    pub fn dialect(&self) -> Dialect {
        self.dialect
    }

    /// The connection pool (for the queries in this module's children).
    pub(crate) fn pool(&self) -> &AnyPool {
        &self.pool
    }

    /// Writes a consistent copy of an SQLite store to `file` (`VACUUM INTO`, safe while the server runs).
    pub async fn backup_to(&self, file: &Path) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.dialect == Dialect::Sqlite,
            "arena backup copies the SQLite store; back up PostgreSQL with pg_dump (docs/DEPLOY.md)"
        );
        anyhow::ensure!(!file.exists(), "{} exists already: choose a new file name", file.display());
        let path = file.to_str().context("the backup path is not valid UTF-8")?;
        sqlx::query("VACUUM INTO $1").bind(path).execute(&self.pool).await?;
        Ok(())
    }
}

/// `url` without its password, for messages.
pub fn redact(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(scheme), Some(at)) if at > scheme => {
            let credentials = &url[scheme + 3..at];
            match credentials.find(':') {
                Some(colon) => format!("{}{}:***{}", &url[..scheme + 3], &credentials[..colon], &url[at..]),
                None => url.to_owned(),
            }
        }
        _ => url.to_owned(),
    }
}

/// Milliseconds since 1970 (the server's clock: creation times, sessions, job leases).
pub fn now_ms() -> i64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_millis() as i64)
}

/// For the store's tests: a fresh SQLite store in a temporary folder named after `name`, with one teacher, one
/// class and its student `aiko`; the folder, to remove at the end.
#[cfg(test)]
#[allow(clippy::unwrap_used)]
pub(crate) async fn scratch_store(name: &str) -> (Store, StudentRow, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("arena-store-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let store = Store::open(&format!("sqlite://{}?mode=rwc", dir.join("arena.db").display())).await.unwrap();
    store.upsert_teacher("t", "hash").await.unwrap();
    let class = store.create_class(1, "ABC123", "5B").await.unwrap();
    let student = store.add_student(class.id, "aiko", "123456").await.unwrap();
    (store, student, dir)
}

#[cfg(test)]
mod tests {
    use super::redact;

    #[test]
    fn passwords_are_kept_out_of_messages() {
        assert_eq!(redact("postgres://arena:secret@db:5432/arena"), "postgres://arena:***@db:5432/arena");
        assert_eq!(redact("postgres://arena@db/arena"), "postgres://arena@db/arena");
        assert_eq!(redact("sqlite://x.db"), "sqlite://x.db");
    }
}
