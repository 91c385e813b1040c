//! The classroom's schema migrations (`server/migrations/{sqlite,postgres}/NNNN_what.sql`), embedded in the binary
//! and read the way sqlx reads a migrations folder: the version from the number, the description from the rest of
//! the name (`_` as spaces), the checksum of the SQL. So a database that an older `arena` migrated (built with
//! sqlx's `migrate!` macro) finds every checksum unchanged.
//!
//! Read at run time rather than by the macro because sqlx's macro crate compiles sqlx, its drivers and SQLite a
//! second time for the build machine: about a minute of a first build on two cores (docs/PERFORMANCE.md).

use include_dir::{Dir, include_dir};
use sqlx::SqlStr;
use sqlx::migrate::{Migration, MigrationType, Migrator};

use super::Dialect;

static SQLITE: Dir<'static> = include_dir!("$CARGO_MANIFEST_DIR/migrations/sqlite");
static POSTGRES: Dir<'static> = include_dir!("$CARGO_MANIFEST_DIR/migrations/postgres");

/// The migrations that bring a `dialect` database up to date, oldest first.
pub fn migrator(dialect: Dialect) -> anyhow::Result<Migrator> {
    let folder = match dialect {
        Dialect::Sqlite => &SQLITE,
        Dialect::Postgres => &POSTGRES,
    };
    let migrations = folder.files().map(migration).collect::<anyhow::Result<Vec<_>>>()?;
    Ok(Migrator::with_migrations(migrations))
}

/// One `NNNN_what.sql` file as sqlx's folder reader makes it.
fn migration(file: &'static include_dir::File<'static>) -> anyhow::Result<Migration> {
    let name = file.path().file_name().and_then(|n| n.to_str()).unwrap_or_default();
    let Some((version, rest)) = name.strip_suffix(".sql").and_then(|stem| stem.split_once('_')) else {
        anyhow::bail!("migration {name}: the name must be NNNN_what.sql");
    };
    let version = version.parse().map_err(|_| anyhow::anyhow!("migration {name}: {version} is not a number"))?;
    let Some(sql) = file.contents_utf8() else { anyhow::bail!("migration {name} is not UTF-8 text") };
    let no_transaction = sql.starts_with("-- no-transaction");
    Ok(Migration::new(
        version,
        rest.replace('_', " ").into(),
        MigrationType::Simple,
        SqlStr::from_static(sql),
        no_transaction,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded list is what sqlx itself reads from the folder: same versions, descriptions and checksums (a
    /// difference would make every existing classroom database refuse to open).
    #[tokio::test]
    async fn embedded_migrations_are_what_sqlx_reads_from_the_folder() {
        for (dialect, folder) in [(Dialect::Sqlite, "sqlite"), (Dialect::Postgres, "postgres")] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("migrations").join(folder);
            let from_folder = Migrator::new(path).await.expect("sqlx reads the folder");
            let embedded = migrator(dialect).expect("embedded migrations");
            let summary = |m: &Migrator| {
                m.iter()
                    .map(|m| (m.version, m.description.to_string(), m.checksum.to_vec(), m.no_tx, m.migration_type))
                    .collect::<Vec<_>>()
            };
            assert_eq!(summary(&embedded), summary(&from_folder), "{folder}");
            assert!(embedded.iter().count() >= 9, "{folder}: every migration is embedded");
        }
    }
}
